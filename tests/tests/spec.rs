//! Scene validation: every invalid field is a typed error that names it, never a panic.

use shearband_core::presets::{preset, PresetOptions};
use shearband_core::{Boundary, Face, Refine, Scene, SceneSpec, Shape, Slot, SpecError};

fn base() -> SceneSpec {
    preset(
        "zrr",
        PresetOptions {
            spacing: Some(2e-3),
            ..Default::default()
        },
    )
    .unwrap()
}

fn err(f: impl FnOnce(&mut SceneSpec)) -> SpecError {
    let mut s = base();
    f(&mut s);
    Scene::new_checked(s).expect_err("must be rejected")
}

#[test]
fn every_field_is_checked() {
    assert!(Scene::new_checked(base()).is_ok());
    assert_eq!(err(|s| s.dim = 4), SpecError::Dim(4));
    assert!(matches!(
        err(|s| s.size[0] = -1.0),
        SpecError::NotPositive("size[0]", _)
    ));
    assert!(matches!(
        err(|s| s.size[1] = f64::NAN),
        SpecError::NotPositive("size[1]", _)
    ));
    assert!(matches!(
        err(|s| {
            s.dim = 3;
            s.size[2] = 0.0
        }),
        SpecError::NotPositive("size[2] (thickness)", _)
    ));
    assert!(matches!(
        err(|s| s.spacing = 0.0),
        SpecError::NotPositive("spacing", _)
    ));
    assert!(matches!(
        err(|s| s.spacing = f64::INFINITY),
        SpecError::NotPositive("spacing", _)
    ));
    assert!(matches!(
        err(|s| s.end_time = -1.0),
        SpecError::NotPositive("end_time", _)
    ));
    assert!(matches!(
        err(|s| s.output_interval = 0.0),
        SpecError::NotPositive("output_interval", _)
    ));
    assert!(matches!(
        err(|s| s.dt_safety = 3.0),
        SpecError::OutOfRange("dt_safety", ..)
    ));
    assert!(matches!(
        err(|s| s.jitter = 0.6),
        SpecError::OutOfRange("jitter", ..)
    ));
    for b in [-0.1, 1.5, f64::NAN] {
        assert!(matches!(
            err(|s| s.bulk_viscosity = b),
            SpecError::OutOfRange("bulk_viscosity", ..)
        ));
    }
    assert!(matches!(
        err(|s| s.kernel.dilation = 0.1),
        SpecError::OutOfRange("kernel.dilation", ..)
    ));
    assert!(matches!(
        err(|s| s.origin[0] = f64::NAN),
        SpecError::NotFinite("origin[0]")
    ));
    assert_eq!(
        err(|s| s.material.density = -7830.0),
        SpecError::Material("density")
    );
    assert_eq!(
        err(|s| s.material.young = 0.0),
        SpecError::Material("young")
    );
    assert_eq!(
        err(|s| s.material.poisson = 0.5),
        SpecError::Material("poisson")
    );
    assert_eq!(
        err(|s| s.material.poisson = -1.0),
        SpecError::Material("poisson")
    );
    assert_eq!(
        err(|s| s.material.rate_exponent = f64::NAN),
        SpecError::Material("rate_exponent")
    );
    assert_eq!(
        err(|s| s.material.taylor_quinney = 1.5),
        SpecError::Material("taylor_quinney")
    );
    assert_eq!(
        err(|s| s.material.theta = 2.0),
        SpecError::Material("theta")
    );
    assert_eq!(
        err(|s| s.material.sigma_cr = -1.0),
        SpecError::Material("sigma_cr")
    );
    assert_eq!(
        err(|s| s.slots[0].b = [0.5, 0.05]),
        SpecError::SlotOutside(0)
    );
    assert!(matches!(
        err(|s| s.slots[0].width = -1.0),
        SpecError::OutOfRange("slots[].width", ..)
    ));
    assert!(matches!(
        err(|s| s.slots[0].b = s.slots[0].a),
        SpecError::NotPositive(..)
    ));
    assert_eq!(
        err(|s| s.slots[0].b = [1e-3, 50e-3]),
        SpecError::TooCoarse(0)
    );
    assert_eq!(err(|s| s.spacing = 30e-3), SpecError::TooCoarse(usize::MAX));
    assert_eq!(err(|s| s.spacing = 1e-7), SpecError::TooMany);
    assert_eq!(
        err(|s| s.boundaries[0].range = [0.2, 0.3]),
        SpecError::BoundaryEmpty(0)
    );
    assert_eq!(
        err(|s| s.boundaries[0].component = 2),
        SpecError::BoundaryComponent(0, 2)
    );
    assert!(matches!(
        err(|s| s.boundaries[0].amplitude = f64::NAN),
        SpecError::NotFinite(_)
    ));
    assert!(matches!(
        err(|s| s.boundaries[0].shape = Shape::RampHold { ramp: -1.0 }),
        SpecError::OutOfRange(..)
    ));
    assert!(matches!(
        err(|s| s.boundaries[0].hold_until = f64::NAN),
        SpecError::NotPositive(..)
    ));
    let dup = |s: &mut SceneSpec| {
        let b: Boundary = s.boundaries[0];
        let _ = s.boundaries.push(b);
    };
    assert_eq!(err(dup), SpecError::BoundaryOverlap(0, 1));
    let level = |lo: [f64; 2], hi: [f64; 2], f: u32| Refine::new(lo, hi, f);
    // outside the plate
    assert_eq!(
        err(|s| s.refine = [level([0.05, 0.04], [0.2, 0.06], 2)].into_iter().collect()),
        SpecError::Refine(0)
    );
    // factor out of range
    assert_eq!(
        err(|s| s.refine = [level([0.05, 0.04], [0.1, 0.06], 9)].into_iter().collect()),
        SpecError::Refine(0)
    );
    assert_eq!(
        err(|s| s.refine = [level([0.05, 0.04], [0.1, 0.06], 1)].into_iter().collect()),
        SpecError::Refine(0)
    );
    // empty rectangle
    assert_eq!(
        err(|s| s.refine = [level([0.05, 0.06], [0.1, 0.04], 2)].into_iter().collect()),
        SpecError::Refine(0)
    );
    // a nested level outside the level it refines
    assert_eq!(
        err(|s| {
            s.refine = [
                level([0.05, 0.04], [0.1, 0.06], 2),
                level([0.03, 0.045], [0.08, 0.055], 2),
            ]
            .into_iter()
            .collect()
        }),
        SpecError::Refine(1)
    );
    // 3D: through-thickness factor out of range (in 2D it is ignored)
    assert_eq!(
        err(|s| {
            s.dim = 3;
            let mut r = level([0.05, 0.04], [0.1, 0.06], 2);
            r.factor_z = 0;
            s.refine = [r].into_iter().collect();
        }),
        SpecError::Refine(0)
    );
    // covering the impacted particles
    assert_eq!(
        err(|s| s.refine = [level([0.0, 0.01], [0.02, 0.03], 2)].into_iter().collect()),
        SpecError::RefineBoundary(0)
    );
    // 3D: a level spans the whole thickness, so it must not cover z-face constraints either
    assert_eq!(
        err(|s| {
            s.dim = 3;
            let _ = s.boundaries.push(Boundary {
                face: Face::ZMin,
                range: [0.0, 1.0],
                component: 2,
                amplitude: 0.0,
                shape: Shape::RampHold { ramp: 0.0 },
                hold_until: f64::INFINITY,
                after: shearband_core::After::Clamp,
            });
            s.refine = [level([0.05, 0.04], [0.1, 0.06], 2)].into_iter().collect();
        }),
        SpecError::RefineBoundary(1)
    );
    // a fine level too big for u32 site indices is a typed error, not an overflow
    assert_eq!(
        err(|s| {
            s.dim = 3;
            s.size = [0.8, 0.8, 0.8];
            s.spacing = 1e-3;
            let mut r = level([0.0, 0.0], [0.8, 0.8], 8);
            r.factor_z = 8;
            s.refine = [r].into_iter().collect();
        }),
        SpecError::TooMany
    );
    // too many layers
    assert!(matches!(
        err(|s| {
            s.dim = 3;
            s.layers = 1_000_000;
        }),
        SpecError::OutOfRange("layers", ..)
    ));
    // an end time, step or material that would need more than MAX_STEPS steps, or a zero
    // step, is an error (it would be a run that never ends)
    assert!(matches!(err(|s| s.end_time = 1e300), SpecError::Steps(..)));
    assert!(matches!(
        err(|s| s.material.density = 1e-300),
        SpecError::Steps(..) | SpecError::Material(_)
    ));
    assert!(matches!(
        err(|s| s.dt_safety = 1e-300),
        SpecError::Steps(..)
    ));
    // and a long but plausible run is not: 2 mm to 1 s is 2.3·10⁶ steps
    let mut long = base();
    long.end_time = 1.0;
    assert!(Scene::new_checked(long).is_ok());
    // a plate smaller than four cells is too coarse, not "too many sites"
    assert_eq!(err(|s| s.spacing = 1e300), SpecError::TooCoarse(usize::MAX));
    // two constraints of one component on one face overlap whichever way a range is written
    let mut two = base();
    let mut b = two.boundaries[0];
    b.range = [0.06, 0.02];
    b.amplitude = -10.0;
    two.boundaries[0].range = [0.0, 0.05];
    let _ = two.boundaries.push(b);
    assert_eq!(
        Scene::new_checked(two.clone()).expect_err("overlapping constraints"),
        SpecError::BoundaryOverlap(0, 1)
    );
    // ... and when they only share the particle at a common end (y = 49 mm at 2 mm spacing:
    // both ranges include their ends)
    two.boundaries[0].range = [0.0, 0.049];
    two.boundaries[1].range = [0.049, 0.08];
    assert_eq!(
        Scene::new_checked(two).expect_err("constraints sharing an end particle"),
        SpecError::BoundaryOverlap(0, 1)
    );
    // every error has a message that names something
    for e in [
        SpecError::Dim(4),
        SpecError::Refine(0),
        SpecError::RefineBoundary(0),
        SpecError::TooMany,
        SpecError::Material("young"),
    ] {
        assert!(!e.to_string().is_empty());
    }
    let _ = (
        Face::XMin,
        Slot {
            a: [0.0; 2],
            b: [0.0; 2],
            width: 0.0,
        },
    );
}

/// The zrr plate height option moves the notch to mid-height and the impact and the refined
/// strip with it; the default height (100 mm) is the unshifted preset.
#[test]
fn zrr_height_keeps_the_notch_at_mid_height() {
    use shearband_core::presets::{preset, PresetOptions};
    let o = |h: Option<f64>| PresetOptions {
        refine: Some(4),
        height: h,
        ..Default::default()
    };
    let base = preset("zrr", o(None)).unwrap();
    assert_eq!(preset("zrr", o(Some(0.1))).unwrap(), base);
    let tall = preset("zrr", o(Some(0.2))).unwrap();
    assert_eq!(tall.size[1], 0.2);
    assert!((tall.slots[0].a[1] - 0.1).abs() < 1e-15 && (tall.slots[0].b[1] - 0.1).abs() < 1e-15);
    let r = tall.boundaries[0].range;
    assert!(
        (r[0] - 0.05).abs() < 1e-15 && (r[1] - 0.1).abs() < 1e-15,
        "{r:?}"
    );
    for (a, b) in tall.refine.iter().zip(base.refine.iter()) {
        assert!(
            (a.lo[1] - b.lo[1] - 0.05).abs() < 1e-12 && (a.hi[1] - b.hi[1] - 0.05).abs() < 1e-12
        );
        assert_eq!(a.lo[0], b.lo[0]);
    }
    shearband_core::Scene::new_checked(tall).unwrap();
}
