//! Property tests over case files and `SceneSpec` values: no input makes the TOML parser,
//! the validation, the set-up or the first steps panic, and a run that is accepted either
//! steps to finite energies or stops with a typed error.
//!
//! Inputs are built by mutating the presets' own case files (values replaced by zero,
//! negatives, NaN, infinities, huge and tiny numbers, wrong types; lines deleted or
//! duplicated; bytes flipped), and by drawing `SceneSpec` fields directly, extremes included.
//! Cases are kept small (at most 20 000 lattice sites) so that each one sets up and steps in
//! milliseconds; capacity limits of big cases are the CLI's memory check (tests in host-cli).

use proptest::prelude::*;
use shearband_cli::case::CaseFile;
use shearband_cli::Buffers;
use shearband_core::presets::{preset, PresetOptions};
use shearband_core::{Boundary, Face, Refine, Scene, SceneSpec, Sim, Slot};

const MAX_SITES: u32 = 20_000;

/// Validation, set-up and a few steps: must not panic. Returns whether it got to stepping.
fn exercise(spec: SceneSpec) -> bool {
    let Ok(scene) = Scene::new_checked(spec) else {
        return false;
    };
    if scene.sites() > MAX_SITES {
        return false;
    }
    let mut b = Buffers::for_scene(&scene);
    let Ok(mut sim) = Sim::new(scene, &mut b.f64s, &mut b.u32s) else {
        return false; // a typed BuildError
    };
    for _ in 0..5 {
        if sim.step().is_err() {
            return true; // a typed StepError (it names step, point and quantity)
        }
    }
    let e = sim.energy();
    assert!(
        e.kinetic.is_finite() && e.internal.is_finite() && e.external.is_finite(),
        "accepted run with non-finite energy {e:?}"
    );
    true
}

fn base_text(which: u8) -> String {
    let mut o = PresetOptions::default();
    let name = match which % 4 {
        0 => "smoke",
        1 => {
            o.spacing = Some(4e-3);
            "zrr"
        }
        2 => {
            o.spacing = Some(4e-3);
            o.refine = Some(2);
            "kalthoff"
        }
        _ => {
            o.dim = 3;
            o.spacing = Some(2e-3);
            "plane-wave"
        }
    };
    CaseFile::from(&preset(name, o).unwrap()).to_toml()
}

const VALUES: [&str; 16] = [
    "0",
    "-1",
    "-0.0",
    "nan",
    "inf",
    "-inf",
    "1e308",
    "1e-308",
    "\"x\"",
    "[]",
    "[1.0, 2.0]",
    "3.5",
    "100000",
    "true",
    "4294967296",
    "-4294967297",
];

#[derive(Clone, Debug)]
enum Edit {
    Value(usize, usize),
    Number(usize, f64),
    Delete(usize),
    Duplicate(usize),
    Flip(usize, u8),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), 0..VALUES.len()).prop_map(|(l, v)| Edit::Value(l, v)),
        (any::<usize>(), any::<f64>()).prop_map(|(l, v)| Edit::Number(l, v)),
        any::<usize>().prop_map(Edit::Delete),
        any::<usize>().prop_map(Edit::Duplicate),
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Flip(i, b)),
    ]
}

fn apply(text: &str, edits: &[Edit]) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    for e in edits {
        let n = lines.len().max(1);
        match *e {
            Edit::Value(l, v) => {
                if let Some((k, _)) = lines[l % n].clone().split_once(" = ") {
                    lines[l % n] = format!("{k} = {}", VALUES[v]);
                }
            }
            Edit::Number(l, x) => {
                if let Some((k, _)) = lines[l % n].clone().split_once(" = ") {
                    lines[l % n] = format!("{k} = {x:?}");
                }
            }
            Edit::Delete(l) => {
                if !lines.is_empty() {
                    lines.remove(l % n);
                }
            }
            Edit::Duplicate(l) => {
                if !lines.is_empty() {
                    let d = lines[l % n].clone();
                    lines.insert(l % n, d);
                }
            }
            Edit::Flip(i, b) => {
                let joined = lines.join("\n");
                let mut bytes = joined.into_bytes();
                if !bytes.is_empty() {
                    let k = i % bytes.len();
                    bytes[k] ^= b | 1;
                }
                lines = String::from_utf8_lossy(&bytes)
                    .lines()
                    .map(str::to_string)
                    .collect();
            }
        }
    }
    lines.join("\n")
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    /// Mutated case files: parse, convert, validate, set up and step without a panic.
    #[test]
    fn mutated_case_files_never_panic(which in 0u8..4, edits in prop::collection::vec(edit(), 1..4)) {
        let text = apply(&base_text(which), &edits);
        if let Ok(file) = CaseFile::parse(&text) {
            if let Ok(spec) = file.to_spec() {
                exercise(spec);
            }
        }
    }
}

fn extreme() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -0.02f64..0.12,
        1 => Just(0.0),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(-f64::INFINITY),
        1 => Just(1e300),
        1 => Just(-1e-300),
        1 => any::<f64>(),
    ]
}

prop_compose! {
    fn boundary()(face in 0u8..6, r in (point(), point()), c in 0u8..4, v in extreme(),
                  ramp in extreme(), hold in extreme()) -> Boundary {
        let face = [Face::XMin, Face::XMax, Face::YMin, Face::YMax, Face::ZMin, Face::ZMax]
            [face as usize];
        Boundary {
            face,
            range: [r.0[0], r.1[1]],
            component: c,
            amplitude: v * 1000.0,
            shape: shearband_core::Shape::RampHold { ramp: ramp * 1e-4 },
            hold_until: hold * 1e-3,
            after: shearband_core::After::Release,
        }
    }
}

fn length() -> impl Strategy<Value = f64> {
    prop_oneof![20 => 6e-3f64..2e-2, 1 => extreme()]
}

fn point() -> impl Strategy<Value = [f64; 2]> {
    prop_oneof![20 => (0.0f64..6e-3, 0.0f64..6e-3).prop_map(|(x, y)| [x, y]),
                1 => (extreme(), extreme()).prop_map(|(x, y)| [x, y])]
}

prop_compose! {
    fn drawn_spec()(
        dim in prop_oneof![20 => Just(2u8), 2 => Just(3u8), 1 => any::<u8>()],
        size in (length(), length(), length()),
        spacing in prop_oneof![20 => 0.6e-3f64..1.5e-3, 1 => extreme()],
        layers in prop_oneof![20 => Just(0u32), 1 => 0u32..10, 1 => any::<u32>()],
        jitter in prop_oneof![20 => 0.0f64..0.45, 1 => extreme()],
        slots in prop::collection::vec((point(), point(), prop_oneof![20 => 0.0f64..1e-3, 1 => extreme()]), 0..2),
        bcs in prop::collection::vec(boundary(), 0..2),
        levels in prop::collection::vec((point(), point(), 0u32..10, 0u32..10, any::<bool>()), 0..2),
        end in prop_oneof![20 => 1e-7f64..1e-6, 1 => extreme()],
        dt_safety in prop_oneof![20 => 0.05f64..1.0, 1 => extreme()],
        young in prop_oneof![20 => Just(200e9), 1 => extreme()],
        poisson in prop_oneof![20 => Just(0.3), 1 => -1.5f64..1.0, 1 => extreme()],
        density in prop_oneof![20 => Just(7830.0), 1 => extreme()],
        dilation in prop_oneof![20 => Just(1.1), 1 => extreme()],
        velocity in prop_oneof![20 => -200.0f64..200.0, 1 => extreme()],
    ) -> SceneSpec {
        let mut s = preset("smoke", PresetOptions::default()).unwrap();
        s.dim = dim;
        s.size = [size.0, size.1, size.2 * 0.3];
        s.spacing = spacing;
        s.layers = layers;
        s.jitter = jitter;
        s.slots = slots.into_iter().map(|(a, b, w)| Slot { a, b, width: w }).collect();
        // keep the smoke impact (valid) and add drawn ones
        s.boundaries[0].amplitude = velocity;
        s.boundaries[0].range = [0.0, 0.5 * size.1];
        for b in bcs {
            let _ = s.boundaries.push(b);
        }
        s.refine = levels
            .into_iter()
            .map(|(a, b, f, fz, sort)| {
                // half of the rectangles ordered (lo < hi), the rest as drawn
                let (lo, hi) = if sort {
                    ([a[0].min(b[0]), a[1].min(b[1])], [a[0].max(b[0]), a[1].max(b[1])])
                } else {
                    (a, b)
                };
                Refine { lo, hi, factor: f, factor_z: fz, disc: None }
            })
            .collect();
        s.end_time = end;
        s.dt_safety = dt_safety;
        s.material.young = young;
        s.material.poisson = poisson;
        s.material.density = density;
        s.kernel.dilation = if dilation == 1.1 { 1.1 } else { dilation * 20.0 };
        s
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    /// `SceneSpec` values drawn field by field (extremes included): validation rejects with a
    /// typed error or the case sets up and steps without a panic or a silent NaN.
    #[test]
    fn drawn_scene_specs_never_panic(s in drawn_spec()) {
        exercise(s);
    }
}

/// The strategies reach the interesting part of the input space: some drawn and mutated
/// cases are accepted and stepped (so the properties above are not only about rejection).
#[test]
fn some_inputs_are_accepted_and_stepped() {
    let mut stepped = 0;
    for which in 0..4u8 {
        for l in 0..12usize {
            let text = apply(&base_text(which), &[Edit::Value(l * 7, 11)]);
            if let Ok(spec) = CaseFile::parse(&text).and_then(|f| f.to_spec()) {
                stepped += exercise(spec) as u32;
            }
        }
    }
    assert!(stepped >= 8, "only {stepped} mutated cases got to stepping");
    // and a fair share of drawn specs pass validation and step
    use proptest::strategy::ValueTree;
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let (mut drawn, mut ran) = (0, 0);
    for _ in 0..200 {
        let s = drawn_spec().new_tree(&mut runner).unwrap().current();
        drawn += 1;
        ran += exercise(s) as u32;
    }
    assert!(
        ran * 10 >= drawn,
        "only {ran} of {drawn} drawn specs got to stepping"
    );
}
