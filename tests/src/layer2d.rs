//! The adiabatic shear layer in the solver itself (issue 39): a 2D plane-strain strip in simple
//! shear, the same law and band fluid as the zrr plate, with the local or the regularised band
//! (`Material::band_length`). It is what the regularised band's width is measured on, against
//! the spacing, and what its work per unit band area is compared with the 1D reference
//! ([`crate::layer1d`]).
//!
//! **Set-up.** A strip `0 ≤ x ≤ W`, `0 ≤ y ≤ H` ([`Setup::width`] 4 mm, [`Setup::height`]
//! 8 mm, so a band a few `ℓ` = 1 mm wide lies well inside it). The bottom face is held
//! (`v = 0`), the top face moves at `v_x = V = γ̇ₙ H`, `v_y = 0`; the two ends are rollers in
//! `y` (`v_y = 0`, `v_x` free), which leave the homogeneous simple shear (`v_y = 0`,
//! `σ_xx = 0` to first order, `σ_xy` uniform) an exact solution, so no end effect starts the
//! band. The strip starts stress-free in the homogeneous motion `v_x = γ̇ₙ y` (no wave, as in
//! the 1D layer), with the imperfection a temperature bump `ΔT₀ exp(−((y − H/2)/w)²)` on the
//! Gauss points ([`Setup::bump`] 20 K, [`Setup::bump_width`] 0.5 mm: resolved by the coarsest
//! spacing used, `ℓ/2`). A 2 K bump does not localise before the whole strip reaches the
//! band-fluid strain (`ε̄_cr` = 0.114 at 1e5 /s, nominal shear strain 0.2): the strip then
//! turns fluid nearly everywhere at once (docs/validation.md).
//!
//! **Measured** ([`Measured`]): the layer's mean shear stress (the volume average of `τ_xy`
//! over the intact and fluid points); the collapse time `t_c`, the first time after its peak
//! that it is at most half the peak (the 1D layer's rule); at `t_c`, the full widths at half
//! maximum, across `y`, of the `x`-averaged effective plastic strain rate and of `ΔT`, each of
//! its excess over its value at the strip's faces ([`fwhm`]); the work per unit band area `Γ`,
//! the inelastic work ([`shearband_core::Sim::dissipation`]) over the strip up to `t_c` per
//! unit length of band minus `H` times the least row's inelastic work density (the
//! homogeneous part); and the time of the first band-fluid point.

use shearband_cli::Buffers;
use shearband_core::presets::{preset, PresetOptions};
use shearband_core::{After, Boundary, Face, Material, Scene, Shape, Sim};

/// A run's choices.
#[derive(Clone, Copy, Debug)]
pub struct Setup {
    /// Material (C-300, with its `band_length` and `nonlocal_m`).
    pub mat: Material,
    /// Nominal shear rate `V/H` (1/s).
    pub rate: f64,
    /// Particle spacing (m).
    pub h: f64,
    /// Strip length `W` along the band (m). 4 mm.
    pub width: f64,
    /// Strip height `H` across the band (m). 8 mm.
    pub height: f64,
    /// Temperature bump at mid-height (K). 20.
    pub bump: f64,
    /// Its 1/e half-width (m). 0.5 mm.
    pub bump_width: f64,
    /// Stop after this nominal shear strain `γ̇ₙ t` if the stress has not collapsed. 1.
    pub max_strain: f64,
}

impl Setup {
    /// The defaults above at `rate`, spacing `h` and band length `ell` (0: the local model).
    pub fn new(rate: f64, h: f64, ell: f64) -> Self {
        let mut mat = Material::c300();
        mat.band_length = ell;
        Self {
            mat,
            rate,
            h,
            width: 4e-3,
            height: 8e-3,
            bump: 20.0,
            bump_width: 0.5e-3,
            max_strain: 1.0,
        }
    }
}

/// What a run measured (SI).
#[derive(Clone, Copy, Debug, Default)]
pub struct Measured {
    /// Peak of the mean shear stress (Pa).
    pub peak: f64,
    /// Collapse time `t_c` (s); `None` if the stress did not halve by `max_strain`.
    pub collapse: Option<f64>,
    /// FWHM of the plastic strain rate at `t_c` (m).
    pub width_rate: f64,
    /// FWHM of `ΔT` at `t_c` (m).
    pub width_temp: f64,
    /// Work per unit band area up to `t_c` (J/m²).
    pub work: f64,
    /// First band-fluid point (s).
    pub first_fluid: Option<f64>,
    /// FWHM of the plastic strain rate at the first band fluid: the solid band's width (m).
    pub fluid_width_rate: f64,
    /// FWHM of `ΔT` at the first band fluid (m).
    pub fluid_width_temp: f64,
    /// Steps taken.
    pub steps: u64,
    /// Gauss points.
    pub qpoints: usize,
}

/// Full width at half maximum of the excess of `f` (a profile over rows of pitch `dy`) over
/// the mean of its first and last rows, with linear interpolation between rows; 0 for a
/// profile with no positive excess.
pub fn fwhm(f: &[f64], dy: f64) -> f64 {
    let n = f.len();
    if n < 3 {
        return 0.0;
    }
    let base = 0.5 * (f[0] + f[n - 1]);
    let e: Vec<f64> = f.iter().map(|v| v - base).collect();
    let (imax, &emax) = e
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .unwrap();
    if emax.is_nan() || emax <= 0.0 {
        return 0.0;
    }
    let half = 0.5 * emax;
    let mut lo = 0.0;
    for i in (0..imax).rev() {
        if e[i] < half {
            lo = i as f64 + (half - e[i]) / (e[i + 1] - e[i]);
            break;
        }
    }
    let mut hi = (n - 1) as f64;
    for i in imax + 1..n {
        if e[i] < half {
            hi = (i - 1) as f64 + (e[i - 1] - half) / (e[i - 1] - e[i]);
            break;
        }
    }
    (hi - lo) * dy
}

/// Row profiles across the strip: the volume means of the plastic strain rate and of ΔT, the
/// row's inelastic work and volume.
struct Profiles {
    rate: Vec<f64>,
    temp: Vec<f64>,
    work: Vec<f64>,
    wrow: Vec<f64>,
}

fn profiles(
    sim: &Sim<'_>,
    xq: &[f64],
    wq: &[f64],
    rows: usize,
    row_of: impl Fn(f64) -> usize,
    t0: f64,
) -> Profiles {
    let mut p = Profiles {
        rate: vec![0.0; rows],
        temp: vec![0.0; rows],
        work: vec![0.0; rows],
        wrow: vec![0.0; rows],
    };
    for q in 0..wq.len() {
        let r = row_of(xq[3 * q + 1]);
        let w = wq[q];
        p.rate[r] += w * sim.strain_rate()[q];
        p.temp[r] += w * (sim.temperature()[q] - t0);
        p.work[r] += sim.dissipation()[q];
        p.wrow[r] += w;
    }
    for r in 0..rows {
        p.rate[r] /= p.wrow[r];
        p.temp[r] /= p.wrow[r];
    }
    p
}

/// Run the layer to its collapse (or `max_strain`).
pub fn run(s: Setup) -> Measured {
    let mut spec = preset(
        "plane-wave",
        PresetOptions {
            spacing: Some(s.h),
            ..Default::default()
        },
    )
    .unwrap();
    spec.size = [s.width, s.height, 4.0 * s.h];
    spec.material = s.mat;
    spec.end_time = s.max_strain / s.rate;
    spec.boundaries.clear();
    let v = s.rate * s.height;
    let fix = |face, component, amplitude, range: [f64; 2]| Boundary {
        face,
        range,
        component,
        amplitude,
        shape: Shape::RampHold { ramp: 0.0 },
        hold_until: f64::INFINITY,
        after: After::Clamp,
    };
    let all = [-1.0, 1.0];
    let _ = spec.boundaries.push(fix(Face::YMin, 0, 0.0, all));
    let _ = spec.boundaries.push(fix(Face::YMin, 1, 0.0, all));
    let _ = spec.boundaries.push(fix(Face::YMax, 0, v, all));
    let _ = spec.boundaries.push(fix(Face::YMax, 1, 0.0, all));
    // (the ends' rollers leave out the corner particles, which the faces already hold)
    let inner = [0.75 * s.h, s.height - 0.75 * s.h];
    let _ = spec.boundaries.push(fix(Face::XMin, 1, 0.0, inner));
    let _ = spec.boundaries.push(fix(Face::XMax, 1, 0.0, inner));
    let scene = Scene::new_checked(spec).expect("layer scene");
    let mut b = Buffers::for_scene(&scene);
    let mut sim = Sim::new(scene, &mut b.f64s, &mut b.u32s).expect("layer set-up");
    sim.set_energy_check(0.0);
    let dim = 2;
    let np = sim.particles();
    let x0 = sim.reference_positions().to_vec();
    for i in 0..np {
        sim.velocities_mut()[dim * i] = s.rate * x0[3 * i + 1];
    }
    let nq = sim.qpoints();
    let xq = sim.qp_positions().to_vec();
    let t0 = s.mat.t0;
    let yc = 0.5 * s.height;
    for q in 0..nq {
        let y = xq[3 * q + 1];
        sim.temperature_mut()[q] = t0 + s.bump * (-((y - yc) / s.bump_width).powi(2)).exp();
    }
    // rows of Gauss points (2 per cell)
    let rows = (2.0 * s.height / s.h).round() as usize;
    let row_of = |y: f64| (((y / s.height) * rows as f64).floor() as usize).min(rows - 1);
    let wq = sim.qp_weights().to_vec();
    let vol: f64 = wq.iter().sum();
    let mut m = Measured {
        qpoints: nq,
        ..Default::default()
    };
    let mean_shear = |sim: &Sim<'_>| {
        let tau = sim.stress();
        let mut a = 0.0;
        for q in 0..nq {
            if sim.phases()[q] != 2 {
                a += wq[q] * tau[6 * q + 3];
            }
        }
        a / vol
    };
    let end = s.max_strain / s.rate;
    while sim.time() < end {
        sim.step().expect("layer step");
        m.steps += 1;
        if m.first_fluid.is_none() && sim.phases().contains(&1) {
            m.first_fluid = Some(sim.time());
            let p = profiles(&sim, &xq, &wq, rows, row_of, t0);
            m.fluid_width_rate = fwhm(&p.rate, s.height / rows as f64);
            m.fluid_width_temp = fwhm(&p.temp, s.height / rows as f64);
        }
        let t = mean_shear(&sim);
        if t > m.peak {
            m.peak = t;
        } else if m.peak > 0.0 && t <= 0.5 * m.peak {
            m.collapse = Some(sim.time());
            break;
        }
    }
    // profiles across the strip
    let Profiles {
        rate,
        temp,
        work,
        wrow,
    } = profiles(&sim, &xq, &wq, rows, row_of, t0);
    let dy = s.height / rows as f64;
    m.width_rate = fwhm(&rate, dy);
    m.width_temp = fwhm(&temp, dy);
    let total: f64 = work.iter().sum();
    let least = (0..rows)
        .map(|r| work[r] / wrow[r])
        .fold(f64::INFINITY, f64::min);
    m.work = (total - least * vol) / s.width;
    m
}
