//! The solid: one intact point's thermo-elasto-viscoplastic update over a step, by the
//! adiabatic rate-tangent scheme, sub-stepped to the error tolerance, or where that asks for
//! more than [`Material::implicit_above`] sub-steps by one implicit step (`super::implicit`;
//! the equations are in the parent module's documentation).

use super::{Effort, Material, Model, Path, PointState};
use crate::linalg::{cayley, rotate_sym, sym_dot, sym_tr, Sym, M3};

/// The solid part of an intact point's update over `dt`: sub-stepped rate-tangent steps (or
/// one, with `substep_tol = 0`), with the flow-stress cache `g_cache` (see [`update_cached`]).
pub(super) fn solid_update(
    m: &Material,
    s: &mut PointState,
    d: &Sym,
    w: &M3,
    dt: f64,
    g_cache: &mut f64,
    effort: &mut Effort,
) -> Path {
    if m.model == Model::Viscoplastic && m.substep_tol > 0.0 {
        // Sub-steps: the trial stress increment of one sub-step stays below
        // `substep_tol · g` (checked only where the point is near or above the flow stress).
        let dev = [
            d[0] - (d[0] + d[1] + d[2]) / 3.0,
            d[1] - (d[0] + d[1] + d[2]) / 3.0,
            d[2] - (d[0] + d[1] + d[2]) / 3.0,
            d[3],
            d[4],
            d[5],
        ];
        let deq = libm::sqrt(2.0 / 3.0 * sym_dot(&dev, &dev));
        let inc = 3.0 * m.shear_modulus() * deq * dt;
        let sbar = crate::linalg::von_mises(&s.tau);
        // (the flow stress at the start state, handed to the first sub-step and to every
        // one after an elastic sub-step, which leaves ε̄ and T as they were)
        let (ebar0, temp0) = (s.ebar, s.temp);
        let mut known = if s.ebar == 0.0 && s.temp == m.t0 {
            None
        } else if !g_cache.is_nan() {
            Some(Flow {
                g: *g_cache,
                slopes: None,
            })
        } else {
            effort.flows += 1;
            let (g, de, dt_) = m.flow_stress(s.ebar, s.temp);
            *g_cache = g;
            Some(Flow {
                g,
                slopes: Some((de, dt_)),
            })
        };
        let g = known.map_or(m.sigma0, |k| k.g);
        let n = if g > 0.0 && sbar + inc >= m.elastic_ratio * g {
            libm::ceil(inc / (m.substep_tol * g)).clamp(1.0, MAX_SUBSTEPS as f64) as u32
        } else {
            1
        };
        // (a stiff step: one implicit step instead of the sub-steps, where it applies)
        if m.implicit_above > 0 && n > m.implicit_above && m.backstress == 0.0 {
            if let Some(flows) = super::implicit::implicit_step(m, s, d, w, dt, g, sbar, deq) {
                effort.flows += flows;
                effort.substeps = 1;
                *g_cache = f64::NAN;
                return Path::Viscoplastic;
            }
        }
        let h = dt / n as f64;
        // (worth computing ahead only for several sub-steps; an elastic one needs none)
        let ln_cap = if n > 1 { Some(m.ln_rate_cap()) } else { None };
        let mut p = Path::Elastic;
        for _ in 0..n {
            let (sp, flows) = solid_step(m, s, d, w, h, known, ln_cap);
            effort.flows += flows;
            if sp == Path::Viscoplastic {
                p = Path::Viscoplastic;
                known = None;
            }
        }
        if p == Path::Viscoplastic {
            effort.substeps = n;
        }
        if s.ebar.to_bits() != ebar0.to_bits() || s.temp.to_bits() != temp0.to_bits() {
            *g_cache = f64::NAN;
        }
        p
    } else {
        *g_cache = f64::NAN;
        let (sp, flows) = solid_step(m, s, d, w, dt, None, None);
        effort.flows += flows;
        if sp == Path::Viscoplastic {
            effort.substeps = 1;
        }
        sp
    }
}

/// Most sub-steps of one solid update.
pub const MAX_SUBSTEPS: u32 = 64;

/// The flow stress `g` at a state, and its slopes `(∂g/∂ε̄, ∂g/∂T)` if they were evaluated
/// with it (see [`Material::flow_stress`]).
#[derive(Clone, Copy)]
struct Flow {
    g: f64,
    slopes: Option<(f64, f64)>,
}

/// One rate-tangent (or elastic) step of an intact point over `dt`. `known` is the flow
/// stress at `(s.ebar, s.temp)` if the caller has it (a pure function of the state, so
/// passing it changes no bit; it saves a `pow` and an `exp` on every yielded point), and
/// `ln_cap` is [`Material::ln_rate_cap`] if the caller has it. Returns the path and the
/// number of flow-stress evaluations it made.
fn solid_step(
    m: &Material,
    s: &mut PointState,
    d: &Sym,
    w: &M3,
    dt: f64,
    known: Option<Flow>,
    ln_cap: Option<f64>,
) -> (Path, u32) {
    let mut flows = 0;
    let g2 = m.shear_modulus() * 2.0;
    let lam = m.lame();
    let trd = d[0] + d[1] + d[2];
    // Elastic predictor rate C:D.
    let mut rate = [
        lam * trd + g2 * d[0],
        lam * trd + g2 * d[1],
        lam * trd + g2 * d[2],
        g2 * d[3],
        g2 * d[4],
        g2 * d[5],
    ];
    let mut path = Path::Elastic;
    if m.model == Model::Viscoplastic {
        let b = m.backstress;
        let tr = sym_tr(&s.tau) / 3.0;
        let sd = [
            s.tau[0] - tr - s.alpha[0],
            s.tau[1] - tr - s.alpha[1],
            s.tau[2] - tr - s.alpha[2],
            s.tau[3] - s.alpha[3],
            s.tau[4] - s.alpha[4],
            s.tau[5] - s.alpha[5],
        ];
        let sbar2 = 1.5 * sym_dot(&sd, &sd);
        // Cheap bound first: an untouched point has g = σ₀ exactly.
        let fresh = s.ebar == 0.0 && s.temp == m.t0;
        let gk = match known {
            Some(k) => k,
            // (σ₀ exactly; its slopes at ε̄ = 0 are not zero, so they are evaluated below)
            None if fresh => Flow {
                g: m.sigma0,
                slopes: None,
            },
            None => {
                flows += 1;
                let (g, de, dt_) = m.flow_stress(s.ebar, s.temp);
                Flow {
                    g,
                    slopes: Some((de, dt_)),
                }
            }
        };
        let lim = m.elastic_ratio * gk.g;
        if sbar2 > 0.0 && (gk.g <= 0.0 || sbar2 >= lim * lim) {
            path = Path::Viscoplastic;
            let (g, dg_de, dg_dt) = match gk.slopes {
                Some((de, dt_)) => (gk.g, de, dt_),
                None => {
                    flows += 1;
                    m.flow_stress(s.ebar, s.temp)
                }
            };
            let sbar = libm::sqrt(sbar2);
            let ln_cap = ln_cap.unwrap_or_else(|| m.ln_rate_cap());
            let rate_n = m.plastic_rate_below(sbar, g, ln_cap);
            let heat = m.taylor_quinney / (m.density * m.specific_heat);
            let ratio = if g > 0.0 { sbar / g } else { 0.0 };
            let h = 1.5 * g2 + 1.5 * b + ratio * dg_de + ratio * dg_dt * heat * sbar;
            let k = 1.5 / sbar;
            let pdir = [
                k * sd[0],
                k * sd[1],
                k * sd[2],
                k * sd[3],
                k * sd[4],
                k * sd[5],
            ];
            let pd = g2 * sym_dot(&pdir, d); // P:D
            let (mut e_theta, xi);
            if h > 0.0 {
                xi = m.theta * dt * h * m.rate_exponent * rate_n / sbar;
                e_theta = rate_n / (1.0 + xi) + xi / (h * (1.0 + xi)) * pd;
            } else {
                // Softening beyond the tangent's range: fall back to the explicit rate.
                e_theta = rate_n;
            }
            if e_theta < 0.0 {
                e_theta = 0.0;
            }
            let kt = 3.0 * m.bulk_modulus() * m.expansion * heat * sbar;
            for c in 0..6 {
                rate[c] -= e_theta * g2 * pdir[c];
            }
            for c in 0..3 {
                rate[c] -= e_theta * kt;
            }
            s.ebar += dt * e_theta;
            s.temp += dt * heat * sbar * e_theta;
            s.rate = e_theta;
            if b != 0.0 {
                let q = cayley(w, dt);
                let ar = rotate_sym(&q, &s.alpha);
                for c in 0..6 {
                    s.alpha[c] = ar[c] + dt * b * e_theta * pdir[c];
                }
            }
        } else {
            s.rate = 0.0;
        }
    }
    // τ_{n+1} = Q τ_n Qᵀ + Δt τ^∇ (Hughes-Winget rotation of the Jaumann rate).
    let q = cayley(w, dt);
    let tr = rotate_sym(&q, &s.tau);
    for c in 0..6 {
        s.tau[c] = tr[c] + dt * rate[c];
    }
    (path, flows)
}
