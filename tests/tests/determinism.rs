#![allow(clippy::needless_range_loop)]
//! The determinism contract: the same case gives the same bits on every target and for any
//! thread count. Digests are FNV-1a 64 over the bits of every state value
//! ([`shearband_core::Sim::digest`]), pinned as `(count, digest)`: the count catches a change
//! in what is hashed (layout drift), the digest a change in any value.
//!
//! Re-minting after an intended change of the numerics: run
//! `cargo test -p shearband-tests --test determinism -- --nocapture`, check that every target
//! still agrees with every other (the cross-target tests below compare against the same
//! constant, so they all move together), and paste the printed pair into the constant.

use shearband_cli::{pool, Buffers, Rayon, Team};
use shearband_core::{Scene, SceneSpec, Sim};
use std::path::PathBuf;
use std::process::Command;

use shearband_core::presets::{preset, PresetOptions};
use shearband_tests::cases::*;

/// The digest after `steps` steps: serially for `threads == 0`, else on a [`Team`] of
/// `threads` threads (the CLI's executor).
fn digest_after(spec: SceneSpec, steps: u64, threads: usize) -> (u64, u64) {
    if threads == 0 {
        return digest_on(spec, steps, None::<&Team>);
    }
    digest_on(spec, steps, Some(&Team::new(threads)))
}

/// As [`digest_after`], on a rayon pool of `threads` threads (work stealing: any item on any
/// thread, in any order).
fn digest_after_rayon(spec: SceneSpec, steps: u64, threads: usize) -> (u64, u64) {
    let p = pool(threads);
    digest_on(spec, steps, Some(&Rayon { pool: &p }))
}

/// After one step on `threads` threads: the fusion groups, the particles left to the gather
/// and all particles.
fn fusion_after_one_step(spec: SceneSpec, threads: usize) -> (usize, usize, usize) {
    let scene = Scene::new_checked(spec).unwrap();
    let mut b = Buffers::for_scene(&scene);
    let mut sim = Sim::new(scene, &mut b.f64s, &mut b.u32s).unwrap();
    sim.step_with(&Team::new(threads)).unwrap();
    let (g, gathered) = sim.fusion();
    (g, gathered, sim.particles())
}

fn workspace() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

#[test]
fn pinned_digest_native() {
    let d = digest_after(tiny(), 20, 0);
    eprintln!("tiny plane-wave after 20 steps: ({}, {:#018x})", d.0, d.1);
    assert_eq!(
        d, TINY_PLANE_WAVE,
        "digest changed: re-mint only for an intended numerical change"
    );
}

#[test]
fn pinned_canonical_cases() {
    let z = digest_after(zrr33(), 300, 0);
    let c = digest_after(cleave(), 35, 0);
    let b = digest_after(block3d(), 10, 0);
    eprintln!(
        "zrr33 ({}, {:#018x})  cleave ({}, {:#018x})  block3d ({}, {:#018x})",
        z.0, z.1, c.0, c.1, b.0, b.1
    );
    assert_eq!(z, ZRR33, "zrr 33 m/s");
    assert_eq!(c, CLEAVE, "cleavage case");
    assert_eq!(b, BLOCK3D, "3D block");
}

/// The canonical cases exercise what they claim to: a band past initiation (the tracker's
/// ΔT ≥ 50 K band at the notch), erosion.
#[test]
fn canonical_cases_reach_their_states() {
    let run = |spec: SceneSpec, steps: u64| {
        let scene = Scene::new_checked(spec).unwrap();
        let mut b = Buffers::for_scene(&scene);
        let mut sim = Sim::new(scene, &mut b.f64s, &mut b.u32s).unwrap();
        let mut tr = shearband_core::BandTracker::new(&sim, Default::default());
        let mut cleaved = false;
        for _ in 0..steps {
            sim.step().unwrap();
            sim.drain_events(|e| cleaved |= e.kind == shearband_core::EventKind::Cleavage);
        }
        sim.track_band(&mut tr);
        (tr.initiation.is_some(), cleaved)
    };
    assert!(
        run(zrr33(), 300).0,
        "zrr33: no band at the notch after 300 steps"
    );
    assert!(run(cleave(), 35).1, "cleave: no cleavage");
}

/// The fusion borders move to equal shares of the measured work (`load_balance.rs`) and change
/// no bit. A zrr plate at 1 mm (20 point chunks) hit at 100 m/s yields under the impact
/// face within a few steps, where sub-stepped updates cost several times an elastic one, so
/// the borders leave equal chunk counts. With a low cleavage stress the same plate also
/// erodes points (whose force scatter is skipped) while the borders move.
#[test]
fn borders_placed_by_work_give_the_serial_bits() {
    let spec = preset(
        "zrr",
        PresetOptions {
            spacing: Some(1e-3),
            velocity: Some(100.0),
            ..Default::default()
        },
    )
    .unwrap();
    let mut eroding = spec.clone();
    eroding.material.sigma_cr = 1.2e9;
    for (name, spec, steps, threads) in [
        ("yielding", spec, 100u64, &[2usize, 3][..]),
        ("eroding", eroding, 200, &[2][..]),
    ] {
        let serial = digest_after(spec.clone(), steps, 0);
        for &t in threads {
            let scene = Scene::new_checked(spec.clone()).unwrap();
            let mut b = Buffers::for_scene(&scene);
            let mut sim = Sim::new(scene, &mut b.f64s, &mut b.u32s).unwrap();
            let team = Team::new(t);
            let mut moved = 0;
            for _ in 0..steps {
                sim.step_with(&team).unwrap();
                let b = sim.fusion_borders();
                let (g, n) = (b.len() - 1, *b.last().unwrap() as usize);
                assert_eq!(g, t, "one group per thread");
                if (0..=g).any(|k| b[k] as usize != k * n / g) {
                    moved += 1;
                }
            }
            let eroded = sim.path_counts().eroded;
            eprintln!(
                "{name}, {t} threads: borders moved in {moved} of {steps} steps: {:?}; {eroded} points eroded",
                sim.fusion_borders()
            );
            assert!(
                moved > 0,
                "{name}, {t} threads: the borders never left equal counts"
            );
            if name == "eroding" {
                assert!(eroded > 0, "eroding: no point eroded");
            }
            assert_eq!(
                sim.digest(),
                serial,
                "{name}, {t} threads, borders placed by work"
            );
        }
    }
}

#[test]
fn any_thread_count_gives_the_serial_bits() {
    // 1 mm plane wave: 8000 Gauss points in 4 chunks, 2000 particles in 2 chunks.
    let spec = preset("plane-wave", PresetOptions::default()).unwrap();
    let serial = digest_after(spec.clone(), 60, 0);
    // (3 threads: 3 fusion groups over 4 chunks, of unequal sizes)
    for t in [1, 2, 3, 4] {
        assert_eq!(digest_after(spec.clone(), 60, t), serial, "{t} threads");
        assert_eq!(
            digest_after_rayon(spec.clone(), 60, t),
            serial,
            "{t} rayon threads"
        );
    }
    for (spec, steps) in [(zrr33(), 300u64), (cleave(), 35), (block3d(), 10)] {
        let serial = digest_after(spec.clone(), steps, 0);
        for t in [2, 4] {
            assert_eq!(digest_after(spec.clone(), steps, t), serial, "{t} threads");
        }
        assert_eq!(
            digest_after_rayon(spec.clone(), steps, 3),
            serial,
            "3 rayon threads"
        );
    }
    // erosion in a multi-chunk case (the cell rule zeroes a cell's stresses before its
    // forces are fused)
    let eroding = cleave_fine();
    let serial = digest_after(eroding.clone(), CLEAVE_FINE_STEPS, 0);
    for t in [2, 3] {
        assert_eq!(
            digest_after(eroding.clone(), CLEAVE_FINE_STEPS, t),
            serial,
            "eroding smoke, {t} threads"
        );
    }
    let (g, gathered, _) = fusion_after_one_step(eroding, 3);
    assert!(
        g >= 2 && gathered > 0,
        "eroding smoke: {g} groups, {gathered} gathered"
    );
    // ... and these runs take both force paths: with more than one thread the point chunks
    // run in fusion groups, whose own particles get fused sums while the particles on the
    // group borders are gathered (one group, the serial step, fuses every particle; the
    // cleavage case is a single point chunk, so it has one group for any thread count)
    assert_eq!(fusion_after_one_step(cleave(), 4).0, 1, "cleave: one chunk");
    for (name, spec) in [
        ("plane-wave", spec.clone()),
        ("zrr33", zrr33()),
        ("block3d", block3d()),
    ] {
        for t in [1, 2, 3, 4] {
            let (g, gathered, n) = fusion_after_one_step(spec.clone(), t);
            if t == 1 {
                assert_eq!((g, gathered), (1, 0), "{name}, 1 thread");
            } else {
                assert!(g >= 2, "{name}, {t} threads: {g} groups");
                assert!(
                    gathered > 0 && gathered < n,
                    "{name}, {t} threads: {gathered} of {n} particles gathered"
                );
            }
        }
    }
}

/// The quiescent skip (points at rest ahead of the first wave) is exercised by the pinned
/// cases, which were minted before the skip existed: equal digests show it changes no bit.
#[test]
fn quiescent_skip_is_exercised() {
    let scene = Scene::new_checked(tiny()).unwrap();
    let mut b = Buffers::for_scene(&scene);
    let mut sim = Sim::new(scene, &mut b.f64s, &mut b.u32s).unwrap();
    sim.step().unwrap();
    let p = sim.path_counts();
    assert!(p.quiescent > 0 && p.elastic > 0, "{p:?}");
    // and skipping changes no bit: the pinned cases with the skip switched off
    for (spec, steps, want) in [(tiny(), 20, TINY_PLANE_WAVE), (zrr33(), 300, ZRR33)] {
        let scene = Scene::new_checked(spec).unwrap();
        let mut b = Buffers::for_scene(&scene);
        let mut sim = Sim::new(scene, &mut b.f64s, &mut b.u32s).unwrap();
        sim.set_quiescent_skip(false);
        for _ in 0..steps {
            sim.step().unwrap();
        }
        assert_eq!(sim.path_counts().quiescent, 0);
        assert_eq!(sim.digest(), want);
    }
}

#[test]
fn one_flipped_input_bit_changes_the_digest() {
    let mut spec = tiny();
    spec.boundaries[0].amplitude = f64::from_bits(spec.boundaries[0].amplitude.to_bits() ^ 1);
    assert_ne!(digest_after(spec, 20, 0), TINY_PLANE_WAVE);
}

/// The `(count, digest)` of the bare-metal program's line `LABEL <count> <hex>`.
fn digest_line(text: &str, label: &str) -> (u64, u64) {
    let line = text
        .lines()
        .find(|l| l.split_whitespace().next() == Some(label))
        .unwrap_or_else(|| panic!("no `{label}` line in: {text}"));
    let mut it = line.split_whitespace().skip(1);
    let n: u64 = it.next().unwrap().parse().unwrap();
    let d = u64::from_str_radix(it.next().unwrap(), 16).unwrap();
    (n, d)
}

/// The bare-metal program (thumbv7em, no allocator) under QEMU's Cortex-M4F prints the same
/// digest. `.ci/run` installs Debian's qemu-system-arm and the thumb target.
#[test]
fn bare_metal_under_qemu_matches() {
    let test = "bare_metal_under_qemu_matches";
    if !shearband_tests::have("qemu-system-arm", "qemu-system-arm", &["--version"], test)
        || !shearband_tests::have(
            "the thumbv7em-none-eabihf target (rustup target add)",
            "sh",
            &[
                "-c",
                "rustup target list --installed | grep -qx thumbv7em-none-eabihf",
            ],
            test,
        )
    {
        return;
    }
    let ws = workspace();
    let st = Command::new(env!("CARGO"))
        .args([
            "build",
            "--quiet",
            "--release",
            "--target",
            "thumbv7em-none-eabihf",
            "--manifest-path",
        ])
        .arg(ws.join("baremetal/Cargo.toml"))
        .env_remove("RUSTFLAGS")
        .status()
        .expect("cargo");
    assert!(st.success(), "building the bare-metal program failed");
    let elf = ws.join("baremetal/target/thumbv7em-none-eabihf/release/shearband-baremetal");
    let out = Command::new("timeout")
        .args([
            "120",
            "qemu-system-arm",
            "-machine",
            "mps2-an386",
            "-cpu",
            "cortex-m4",
            "-nographic",
            "-monitor",
            "none",
            "-serial",
            "none",
            "-semihosting-config",
            "enable=on,target=native",
            "-kernel",
        ])
        .arg(&elf)
        .stdin(std::process::Stdio::null())
        .output()
        .expect("qemu-system-arm is needed (apt-get install qemu-system-arm; .ci/run does this)");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "qemu exit {:?}: {text}", out.status);
    let (n, d) = digest_line(&text, "digest");
    assert_eq!(
        (n, d),
        TINY_PLANE_WAVE,
        "Cortex-M4F digest differs from native"
    );
    // the second case: multi-rate stepping, against the same case natively
    let (n, d) = digest_line(&text, "digest-multi");
    let native = digest_after(tiny_multi(), 20, 0);
    assert_ne!(native, digest_after(tiny(), 20, 0));
    assert_eq!(
        (n, d),
        native,
        "Cortex-M4F multi-rate digest differs from native"
    );
    // the third case: the regularised band, against the same case natively
    let (n, d) = digest_line(&text, "digest-nonlocal");
    let native = digest_after(tiny_regularised(), 20, 0);
    let mut local = tiny_regularised();
    local.material.band_length = 0.0;
    assert_ne!(native, digest_after(local, 20, 0), "the averages act");
    assert_eq!(
        (n, d),
        native,
        "Cortex-M4F regularised-band digest differs from native"
    );
    // the fourth case: cleavage with a length, against the same case natively
    let (n, d) = digest_line(&text, "digest-cleaving");
    let native = digest_after(tiny_cleaving(), 20, 0);
    let mut point = tiny_cleaving();
    point.material.sigma_cr_nl = 0.0;
    assert_ne!(native, digest_after(point, 20, 0), "the rule acts");
    assert_eq!(
        (n, d),
        native,
        "Cortex-M4F cleavage-with-a-length digest differs from native"
    );
}

/// The projectile's contact (a serial solve in the constraint stage) gives the same bits for
/// any thread count, and its rod is part of the digest: a different rod, a different digest.
#[test]
fn projectile_runs_are_thread_count_independent() {
    use shearband_core::presets::{preset, Loading, PresetOptions};
    let o = PresetOptions {
        spacing: Some(2e-3),
        velocity: Some(33.0),
        loading: Some(Loading::Projectile),
        ..Default::default()
    };
    let spec = preset("zrr", o).unwrap();
    let d0 = digest_after(spec.clone(), 150, 0);
    for t in [1, 2, 4] {
        assert_eq!(digest_after(spec.clone(), 150, t), d0, "{t} threads");
    }
    let mut longer = spec.clone();
    longer.projectile.as_mut().unwrap().length *= 1.5;
    assert_ne!(
        digest_after(longer, 150, 0),
        d0,
        "the rod's length shows in the digest"
    );
}

/// Disc levels about the notch tip (`--refine-tip`) keep every digest property: the same bits
/// for any thread count, and split runs give them too (`tests/tests/partition.rs` shares the
/// machinery; here the threads).
#[test]
fn disc_refined_runs_are_thread_count_independent() {
    use shearband_core::presets::{preset, PresetOptions};
    let o = PresetOptions {
        spacing: Some(2e-3),
        velocity: Some(37.0),
        refine_tip: Some(4),
        ..Default::default()
    };
    let spec = preset("zrr", o).unwrap();
    assert_eq!(spec.refine.iter().filter(|r| r.disc.is_some()).count(), 2);
    let d0 = digest_after(spec.clone(), 120, 0);
    for t in [1, 2, 3] {
        assert_eq!(digest_after(spec.clone(), 120, t), d0, "{t} threads");
    }
}

/// The band width (`Material::band_width`): at or above every cell size it changes no bit
/// (the pinned 2 mm zrr digest), and below it the scaled critical strain changes the run,
/// the same bits on any thread count.
#[test]
fn band_width_runs_keep_the_digest_properties() {
    let mut at_cell = zrr33();
    at_cell.material.band_width = at_cell.spacing;
    assert_eq!(
        digest_after(at_cell, 300, 0),
        ZRR33,
        "w_b = h must be the paper's bits"
    );
    let mut below = zrr33();
    // (a tenth: `shearband run zrr --spacing 2mm --velocity 33 --end 52us --band-width W`
    // turns no point fluid with W = 1 mm, 44 with 0.2 mm)
    below.material.band_width = 0.1 * below.spacing;
    let d0 = digest_after(below.clone(), 300, 0);
    assert_ne!(d0, ZRR33, "w_b = h / 10: the notch's points turn fluid");
    for t in [1, 2, 3] {
        assert_eq!(digest_after(below.clone(), 300, t), d0, "{t} threads");
    }
}

/// With a band width the tracker counts band-fluid points as band (`TrackParams::fluid`, set
/// by the tracker itself for such a scene): the scaled points turn fluid before they are
/// 50 K hot, so the fluid-counting band has more cells than the temperature contour.
#[test]
fn band_width_runs_track_the_fluid() {
    let mut spec = zrr33();
    spec.material.band_width = 0.1 * spec.spacing;
    let scene = Scene::new_checked(spec).unwrap();
    let mut b = Buffers::for_scene(&scene);
    let mut sim = Sim::new(scene, &mut b.f64s, &mut b.u32s).unwrap();
    for _ in 0..300 {
        sim.step().unwrap();
    }
    let mut with = shearband_core::BandTracker::new(&sim, Default::default());
    assert!(with.params.fluid, "a band-width scene must track its fluid");
    let mut hot_only = with.clone();
    hot_only.params.fluid = false;
    sim.track_band(&mut with);
    sim.track_band(&mut hot_only);
    let fluid = sim.path_counts().fluid;
    eprintln!(
        "fluid updates {fluid}; band cells {} (fluid counted) vs {} (50 K only)",
        with.cells, hot_only.cells
    );
    assert!(fluid > 0, "no fluid: the case does not test the flag");
    assert!(with.cells > hot_only.cells);
}

/// Multi-rate stepping keeps every digest property: the same bits for any thread count and on
/// a work-stealing pool, through the band and the cleavage of a graded zrr plate whose three
/// levels step at ratios 4, 2 and 1, and the bits differ from the single-rate run's (the
/// coarse points do step less often).
#[test]
fn multi_rate_runs_are_thread_count_independent() {
    use shearband_core::presets::{preset, PresetOptions};
    let o = PresetOptions {
        spacing: Some(2e-3),
        velocity: Some(37.0),
        refine: Some(4),
        ..Default::default()
    };
    let single = preset("zrr", o).unwrap();
    let mut multi = single.clone();
    multi.time_stepping = shearband_core::TimeStepping::Multi;
    let scene = Scene::new_checked(multi.clone()).unwrap();
    assert_eq!(scene.max_step_ratio(), 4);
    // (400 steps reach 34 µs at 0.5 mm: past the band's onset and the first cleavage)
    let d0 = digest_after(multi.clone(), 400, 0);
    assert_ne!(
        d0,
        digest_after(single, 400, 0),
        "multi-rate changes the bits"
    );
    for t in [1, 2, 3] {
        assert_eq!(digest_after(multi.clone(), 400, t), d0, "{t} threads");
    }
    assert_eq!(digest_after_rayon(multi, 400, 2), d0, "rayon, 2 threads");
}
