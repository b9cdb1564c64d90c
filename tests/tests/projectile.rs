//! The projectile (an elastic rod in unilateral contact with the impact face) against 1D
//! impact theory, on the uniaxial-strain strip (the plane-wave preset with its piston replaced
//! by the rod's contact; docs/model.md#impact-estimates).
//!
//! With `Z_t = ρ c_d` the strip's impedance per unit face area and `Z_p = ρ c₀ A_rod / A_face`
//! the rod's (spread over the face patch `A_face = ℓ t`):
//! * the face moves at `V Z_p / (Z_p + Z_t)` while in contact;
//! * for `Z_p ≤ Z_t` the rod's release wave separates the two at `2 L_p / c₀`;
//! * for `Z_p > Z_t` they stay in contact, and each round trip of the release wave scales the
//!   contact stress by `(Z_p − Z_t) / (Z_p + Z_t)`.
//!
//! Tolerances: 1 % on the face velocity and 2 % on the times and steps, as the issue states;
//! the strip's own discretisation error at 0.5 mm is 0.1 % on the plateau and a dispersive
//! ringing of a few % right behind a step front (docs/validation.md), which the windows
//! below average over.

use shearband_cli::Buffers;
use shearband_core::presets::{preset, PresetOptions};
use shearband_core::{Projectile, Scene, SceneSpec, Shape, Sim};

/// The strip at `spacing` in `dim`, hit by a steel rod of length `l` whose area is `ratio`
/// times the face patch (20 mm × the thickness), at 10 m/s, to `end`.
fn strip(dim: u8, spacing: f64, l: f64, ratio: f64, end: f64) -> SceneSpec {
    let mut s = preset(
        "plane-wave",
        PresetOptions {
            dim,
            spacing: Some(spacing),
            end_time: Some(end),
            ..Default::default()
        },
    )
    .unwrap();
    s.boundaries[0].shape = Shape::Contact;
    let face = s.size[1] * s.size[2];
    let area = ratio * face;
    let mut p = Projectile::of(&s.material, 10.0);
    p.length = l;
    p.diameter = (4.0 * area / core::f64::consts::PI).sqrt();
    s.projectile = Some(p);
    s
}

/// One step's record: time, contact force (N), face and front velocity, contact flag, and the
/// x-momentum of plate and rod.
#[derive(Clone, Copy, Debug)]
struct Rec {
    t: f64,
    force: f64,
    face_v: f64,
    front_v: f64,
    on: bool,
    momentum: f64,
}

fn history(spec: SceneSpec) -> (Vec<Rec>, Vec<(f64, bool)>, f64, shearband_core::Energy) {
    let scene = Scene::new_checked(spec).unwrap();
    let mut b = Buffers::for_scene(&scene);
    let mut sim = Sim::new(scene, &mut b.f64s, &mut b.u32s).unwrap();
    let end = sim.scene().spec().end_time;
    let p0 = sim.projectile_state().unwrap().momentum;
    let mut out = Vec::new();
    while !sim.reached(end) {
        sim.step().unwrap();
        let c = sim.projectile_state().unwrap();
        let (m, v) = (sim.masses(), sim.velocities());
        let dim = sim.dim();
        let mut plate = 0.0;
        for i in 0..m.len() {
            plate += m[i] * v[i * dim];
        }
        out.push(Rec {
            t: sim.time(),
            force: c.force,
            face_v: c.face_velocity,
            front_v: c.front_velocity,
            on: c.in_contact,
            momentum: plate + c.momentum,
        });
    }
    let changes = sim.contact_changes().0.to_vec();
    (out, changes, p0, sim.energy())
}

fn mean(h: &[Rec], t0: f64, t1: f64, f: impl Fn(&Rec) -> f64) -> f64 {
    let w: Vec<f64> = h.iter().filter(|r| r.t >= t0 && r.t <= t1).map(f).collect();
    assert!(!w.is_empty());
    w.iter().sum::<f64>() / w.len() as f64
}

const V: f64 = 10.0;

/// `(Z_p, Z_t)` per unit face area for the rod of `ratio`, and `c₀`.
fn impedances(spec: &SceneSpec, ratio: f64) -> (f64, f64, f64) {
    let m = spec.material;
    let p = spec.projectile.unwrap();
    let c0 = p.bar_speed();
    (
        p.density * c0 * ratio,
        m.density * m.dilatational_speed(),
        c0,
    )
}

#[test]
fn rod_of_lower_impedance_pushes_at_the_impedance_ratio_and_separates_at_two_transits() {
    for dim in [2u8, 3] {
        let l = 0.040;
        let spec = strip(dim, if dim == 2 { 0.5e-3 } else { 1e-3 }, l, 1.0, 25e-6);
        let (zp, zt, c0) = impedances(&spec, 1.0);
        assert!(zp <= zt);
        let (h, changes, p0, e) = history(spec);
        let t_sep = 2.0 * l / c0;
        let want = V * zp / (zp + zt);
        let fv = mean(&h, 2e-6, t_sep - 2e-6, |r| r.face_v);
        let rv = mean(&h, 2e-6, t_sep - 2e-6, |r| r.front_v);
        // the first touch is at the first step; the first separation ends the contact. The
        // face sees the release wave as a front spread over a few spacings (as the plane
        // wave's front), so the contact force falls through half its plateau at 2L/c₀ and
        // reaches zero (the separation) a rise time later: the fall's midpoint is the time
        // to compare, as the plane wave's front is its half-amplitude crossing
        let sep = changes.iter().find(|c| !c.1).map(|c| c.0).unwrap();
        let f0 = mean(&h, 2e-6, t_sep - 2e-6, |r| r.force);
        let end = h
            .iter()
            .find(|r| r.t > 0.5 * t_sep && r.force < 0.5 * f0)
            .unwrap()
            .t;
        let h_sp = if dim == 2 { 0.5e-3 } else { 1e-3 };
        let rise = 4.0 * h_sp / 5864.0;
        eprintln!(
            "dim {dim}: face {fv:.4} m/s (front {rv:.4}), theory {want:.4} ({:+.3} %); force half-fall {:.3} us, 2L/c0 {:.3} us ({:+.2} %), separation {:.3} us; changes {changes:?}",
            100.0 * (fv / want - 1.0),
            end * 1e6,
            t_sep * 1e6,
            100.0 * (end / t_sep - 1.0),
            sep * 1e6
        );
        assert!(
            (fv / want - 1.0).abs() < 0.01,
            "dim {dim}: face {fv} vs {want}"
        );
        assert!(
            (rv / fv - 1.0).abs() < 1e-9,
            "dim {dim}: front {rv} vs face {fv}"
        );
        assert!(
            (end / t_sep - 1.0).abs() < 0.02,
            "dim {dim}: end {end} vs {t_sep}"
        );
        assert!(
            sep >= end && sep <= end + rise,
            "dim {dim}: separation {sep}, fall {end}"
        );
        // momentum of rod and plate: conserved to round-off while in contact (and after:
        // nothing else pushes along x; the rollers hold y and z)
        let worst = h
            .iter()
            .map(|r| (r.momentum - p0).abs())
            .fold(0.0f64, f64::max);
        eprintln!(
            "dim {dim}: worst momentum drift {:.3e} of {p0:.4e}; system balance {:.3e} of E_rod0 {:.4e} (plate balance {:.3e})",
            worst / p0,
            e.system_balance(),
            e.projectile0,
            e.balance()
        );
        assert!(
            worst <= 1e-9 * p0,
            "dim {dim}: momentum drift {worst} of {p0}"
        );
        assert!(
            e.system_balance().abs() < 0.01 * e.projectile0,
            "dim {dim}: {e:?}"
        );
        assert!(e.balance().abs() < 0.01 * e.external, "dim {dim}: {e:?}");
    }
}

#[test]
fn rod_of_higher_impedance_stays_in_contact_and_unloads_in_steps() {
    let l = 0.025;
    // the ZRR-like 50 mm rod on a 50 mm × 6 mm face (docs/model.md#impact-estimates)
    let ratio = 6.5;
    let spec = strip(2, 0.5e-3, l, ratio, 30e-6);
    let (zp, zt, c0) = impedances(&spec, ratio);
    let r = (zp - zt) / (zp + zt);
    let (h, changes, _, _) = history(spec);
    let tr = 2.0 * l / c0;
    let f: Vec<f64> = (0..3)
        .map(|k| {
            let t0 = k as f64 * tr;
            mean(&h, t0 + 0.25 * tr, t0 + 0.75 * tr, |x| x.force)
        })
        .collect();
    let fv = mean(&h, 0.25 * tr, 0.75 * tr, |x| x.face_v);
    let want = V * zp / (zp + zt);
    eprintln!(
        "Z_p/Z_t {:.3}: face {fv:.4} vs {want:.4} ({:+.3} %); force plateaus {f:?}; steps {:.4}, {:.4} vs r = {r:.4}; changes {changes:?}",
        zp / zt,
        100.0 * (fv / want - 1.0),
        f[1] / f[0],
        f[2] / f[1]
    );
    assert!((fv / want - 1.0).abs() < 0.01, "face {fv} vs {want}");
    assert!(
        (f[1] / f[0] / r - 1.0).abs() < 0.02,
        "first step {}",
        f[1] / f[0]
    );
    assert!(
        (f[2] / f[1] / r - 1.0).abs() < 0.02,
        "second step {}",
        f[2] / f[1]
    );
    // in contact throughout: touched once, never separated
    assert!(h.iter().all(|x| x.on), "separated: {changes:?}");
    assert_eq!(changes.len(), 1);
}

#[test]
fn contact_needs_its_projectile_and_one_face() {
    let mut s = strip(2, 1e-3, 0.04, 1.0, 5e-6);
    s.projectile = None;
    assert!(
        Scene::new_checked(s.clone()).is_err(),
        "contact face without a rod"
    );
    let mut s = strip(2, 1e-3, 0.04, 1.0, 5e-6);
    s.boundaries[0].shape = shearband_core::Shape::RampHold { ramp: 0.0 };
    assert!(
        Scene::new_checked(s).is_err(),
        "a rod without a contact face"
    );
    let mut s = strip(2, 1e-3, 0.04, 1.0, 5e-6);
    s.projectile.as_mut().unwrap().length = 1e-4;
    let e = Scene::new_checked(s).unwrap_err();
    assert!(e.to_string().contains("too short"), "{e}");
}
