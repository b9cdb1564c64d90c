//! Split runs (the distributed code path, with ranks as threads of this process): the same
//! case gives the single-process bits for any number of parts, through the viscoplastic,
//! band and erosion paths, in 2D and 3D. The MPI transport is checked by `host-cli/tests/mpi.rs`.

use shearband_cli::dist::{self, Comm};
use shearband_cli::run::{self, RunOptions};
use shearband_core::presets::{preset, PresetOptions};
use shearband_core::{Part, Plan, Scene, SceneSpec, Sim};
use shearband_tests::cases::*;

/// The single-process digest after `steps` steps and the number of eroded points.
fn serial(spec: SceneSpec, steps: u64) -> ((u64, u64), usize) {
    let scene = Scene::new_checked(spec).unwrap();
    let mut b = shearband_cli::Buffers::for_scene(&scene);
    let mut sim = Sim::new(scene, &mut b.f64s, &mut b.u32s).unwrap();
    for _ in 0..steps {
        sim.step().unwrap();
    }
    let eroded = sim
        .phases()
        .iter()
        .filter(|&&p| p == shearband_core::Phase::Cleaved as u32)
        .count();
    (sim.digest(), eroded)
}

/// Outputs that write nothing but their directory (a single-process reference run).
fn no_outputs(dir: &std::path::Path) -> shearband_cli::outputs::Outputs {
    shearband_cli::outputs::Outputs::new(shearband_cli::outputs::OutputSpec {
        dir: dir.to_path_buf(),
        csv: false,
        vtu_every: None,
        plots: false,
        mcap: None,
        summary_json: None,
        case_toml: String::new(),
        dim3: false,
    })
    .unwrap()
}

/// A split run's outputs into `dir`: the histories, the summary and snapshots every `vtu`.
fn split_outputs(dir: &std::path::Path, vtu: Option<f64>) -> shearband_cli::outputs::OutputSpec {
    shearband_cli::outputs::OutputSpec {
        dir: dir.to_path_buf(),
        csv: true,
        vtu_every: vtu,
        plots: false,
        mcap: None,
        summary_json: None,
        case_toml: String::new(),
        dim3: false,
    }
}

fn split(spec: SceneSpec, steps: u64, n: usize) -> (u64, u64) {
    dist::first_error(dist::on_local_ranks(n, |c: &dyn Comm| {
        dist::digest_after(spec.clone(), steps, c)
    }))
    .unwrap()
}

fn block3d_fine() -> SceneSpec {
    preset(
        "plane-wave",
        PresetOptions {
            spacing: Some(1.5e-3),
            dim: 3,
            ..Default::default()
        },
    )
    .unwrap()
}

fn chunks(spec: &SceneSpec) -> u32 {
    let scene = Scene::new_checked(spec.clone()).unwrap();
    shearband_core::part::share(&scene, Part::WHOLE)
        .map(|s| s.blocks.1)
        .unwrap()
}

#[test]
fn one_part_is_the_pinned_single_process_run() {
    // ranks = 1 takes the distributed driver (halo, agreement, gathered digest) over the
    // whole scene: the pinned digests of tests/determinism.rs
    assert_eq!(split(zrr33(), 300, 1), ZRR33);
    assert_eq!(split(cleave(), 35, 1), CLEAVE);
    assert_eq!(split(block3d(), 10, 1), BLOCK3D);
}

#[test]
fn zrr_split_gives_the_pinned_bits_for_any_part_count() {
    // 2 mm zrr, 300 steps: elastic, viscoplastic and band-onset paths, the impact boundary
    // (solved by every part) and events merged across parts
    let c = chunks(&zrr33());
    assert!(c >= 3, "zrr at 2 mm has {c} particle chunks");
    for n in [2, c as usize] {
        assert_eq!(split(zrr33(), 300, n), ZRR33, "zrr split into {n} parts");
    }
}

#[test]
fn erosion_and_3d_split_match_the_single_process_run() {
    // the smoke plate at 0.2 mm with a low cleavage stress erodes cells (cell rule across a
    // part's halo)
    let spec = cleave_fine();
    assert!(chunks(&spec) >= 3, "{} chunks", chunks(&spec));
    let (want, eroded) = serial(spec.clone(), CLEAVE_FINE_STEPS);
    assert!(eroded > 0, "the case erodes");
    for n in [2, 3] {
        assert_eq!(
            split(spec.clone(), CLEAVE_FINE_STEPS, n),
            want,
            "eroding smoke in {n} parts"
        );
    }
    let b = block3d_fine();
    assert!(chunks(&b) >= 3);
    let (want, _) = serial(b.clone(), 12);
    for n in [2, 3] {
        assert_eq!(split(b.clone(), 12, n), want, "3D block in {n} parts");
    }
    // the notched plate in 3D (the slot cuts through the thickness; impact face on a part)
    let z = preset(
        "zrr",
        PresetOptions {
            spacing: Some(4e-3),
            dim: 3,
            velocity: Some(33.0),
            ..Default::default()
        },
    )
    .unwrap();
    assert!(chunks(&z) >= 2);
    let (want, _) = serial(z.clone(), 60);
    assert_eq!(split(z, 60, 2), want, "3D zrr in 2 parts");
}

#[test]
fn parts_own_every_particle_and_point_exactly_once() {
    let scene = Scene::new_checked(zrr33()).unwrap();
    let whole = Plan::new(&scene);
    let n = 3u32;
    let mut scratch = vec![0u32; 2 * scene.sites() as usize];
    let (mut np, mut nq, mut kept) = (0u32, 0u32, 0u32);
    let mut last = (0u32, 0u32);
    for r in 0..n {
        let p = Plan::new_part(&scene, Part { rank: r, ranks: n }, &mut scratch).unwrap();
        let s = p.share;
        assert_eq!(
            (s.particles.0, s.qpoints.0),
            last,
            "rank {r} starts where {} ended",
            r.max(1) - 1
        );
        last = (s.particles.1, s.qpoints.1);
        np += s.particles.1 - s.particles.0;
        nq += s.qpoints.1 - s.qpoints.0;
        kept += p.particles;
        assert!(p.particles >= s.particles.1 - s.particles.0);
        assert!(p.qpoints >= s.qpoints.1 - s.qpoints.0);
    }
    assert_eq!((np, nq), (whole.particles, whole.qpoints));
    // a halo exists, and it is not the whole plate on every part
    assert!(kept > whole.particles && kept < n * whole.particles);
}

#[test]
fn too_many_parts_is_a_clear_error() {
    let scene = Scene::new_checked(tiny()).unwrap();
    let mut scratch = vec![0u32; 2 * scene.sites() as usize];
    let e = Plan::new_part(&scene, Part { rank: 0, ranks: 2 }, &mut scratch).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("cannot split the scene into 2 parts"), "{msg}");
    let e = Plan::new_part(&scene, Part { rank: 2, ranks: 2 }, &mut scratch).unwrap_err();
    assert!(matches!(e, shearband_core::BuildError::Partition { .. }));
    let e = Plan::new_part(&scene, Part { rank: 0, ranks: 1 }, &mut []).map(|_| ());
    assert!(e.is_ok(), "the whole scene needs no scratch");
}

#[test]
fn a_split_run_reports_what_the_single_process_run_reports() {
    // the full driver: outputs, band tracking, events, energies and the outcome
    let mut spec = zrr33();
    spec.end_time = 60e-6;
    spec.output_interval = 10e-6;
    let dir = std::env::temp_dir().join(format!("sb-split-{}", std::process::id()));
    let mut out = no_outputs(&dir.join("single"));
    let opts = RunOptions::default();
    let one = run::run("zrr", checked(spec.clone()), &opts, &mut out).unwrap();
    let three = dist::run_local(
        "zrr",
        checked(spec),
        &opts,
        3,
        Some(&split_outputs(&dir, Some(20e-6))),
    )
    .unwrap();
    assert_eq!(one.digest, three.digest);
    assert_eq!(one.steps, three.steps);
    assert_eq!(one.band.outcome, three.band.outcome);
    assert_eq!(one.band.initiation, three.band.initiation);
    assert_eq!(one.band.length, three.band.length);
    assert_eq!(one.band.peak_temperature, three.band.peak_temperature);
    // energies are summed per chunk and then in chunk order in both
    assert_eq!(one.energy.kinetic.to_bits(), three.energy.kinetic.to_bits());
    assert_eq!(
        one.energy.internal.to_bits(),
        three.energy.internal.to_bits()
    );
    let info = three.dist.unwrap();
    assert_eq!(info.ranks, 3);
    assert!(
        info.per_rank.iter().all(|r| r[4] > 0),
        "every part sends halo data"
    );
    let hist = std::fs::read_to_string(dir.join("history.csv")).unwrap();
    assert_eq!(
        hist.lines().count(),
        1 + 7,
        "header + outputs at 0, 10, ..., 60 us"
    );
    let sum = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    assert!(sum.contains("\"ranks\": 3"));
    // snapshots at 0, 20, 40, 60 us: one piece per rank, together every particle once
    let pvd = std::fs::read_to_string(dir.join("snapshots.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet").count(), 4);
    let pvtu = std::fs::read_to_string(dir.join("snap_000003.pvtu")).unwrap();
    assert_eq!(pvtu.matches("<Piece Source").count(), 3);
    let points: usize = (0..3)
        .map(|r| {
            let v = std::fs::read_to_string(dir.join(format!("snap_000003_r{r}.vtu"))).unwrap();
            let i = v.find("NumberOfPoints=\"").unwrap() + 16;
            v[i..].split('"').next().unwrap().parse::<usize>().unwrap()
        })
        .sum();
    assert_eq!(points, one.particles);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A run that fails (here the band fluid's viscous step limit with the cap off,
/// tests/stability.rs) stops every part at the stage where the single process stops, with the
/// same report and state. With the cap on, the same case runs through, and its split runs
/// have the single process's bits and band-fluid statistics (peak ratio, capped updates).
#[test]
fn a_failing_split_run_stops_where_the_single_process_does() {
    let mut spec = preset(
        "smoke",
        PresetOptions {
            spacing: Some(0.125e-3),
            velocity: Some(60.0),
            ..Default::default()
        },
    )
    .unwrap();
    spec.material.eps1 = 0.005;
    spec.material.eps2 = 0.01;
    spec.material.viscosity = 16000.0;
    spec.material.fluid_ratio_cap = 0.0;
    for b in spec.boundaries.iter_mut() {
        b.hold_until = 6e-6;
    }
    spec.end_time = 4e-6;
    let dir = std::env::temp_dir().join(format!("sb-split-fail-{}", std::process::id()));
    let mut out = no_outputs(&dir.join("single"));
    let opts = RunOptions::default();
    let one = run::run("smoke", checked(spec.clone()), &opts, &mut out).unwrap();
    let run::Stop::Failed(e1) = &one.stop else {
        panic!("the case must fail: {:?}", one.stop)
    };
    for n in [2, 3] {
        let s = dist::run_local("smoke", checked(spec.clone()), &opts, n, None).unwrap();
        let run::Stop::Failed(e) = &s.stop else {
            panic!("{n} parts: {:?}", s.stop)
        };
        assert_eq!(e.to_string(), e1.to_string(), "{n} parts");
        assert_eq!((s.steps, s.digest), (one.steps, one.digest), "{n} parts");
    }
    spec.material.fluid_ratio_cap = 0.5;
    let one = run::run("smoke", checked(spec.clone()), &opts, &mut out).unwrap();
    assert!(matches!(one.stop, run::Stop::Finished), "{:?}", one.stop);
    assert!(one.fluid.capped_updates > 0, "{:?}", one.fluid);
    let s = dist::run_local("smoke", checked(spec), &opts, 2, None).unwrap();
    assert_eq!((s.steps, s.digest), (one.steps, one.digest));
    assert_eq!(s.fluid, one.fluid);
    let _ = std::fs::remove_dir_all(&dir);
}

/// An output that fails on one rank ends every rank with an error (no rank waits for ever).
#[test]
fn an_output_error_on_one_rank_ends_the_split_run() {
    let dir = std::env::temp_dir().join(format!("sb-split-io-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    // rank 0 cannot create history.csv: a directory is in the way
    std::fs::create_dir_all(dir.join("history.csv")).unwrap();
    let mut spec = zrr33();
    spec.end_time = 1e-6;
    let e = dist::run_local(
        "zrr",
        checked(spec),
        &RunOptions::default(),
        2,
        Some(&split_outputs(&dir, None)),
    )
    .expect_err("the run cannot write its history");
    assert!(e.contains("history.csv"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Parts own fixed blocks of 1024 particles, so a large plate splits into as many parts as it
/// has blocks (not capped by the executor's chunk count): zrr at 0.125 mm (640 000 particles,
/// 625 blocks) into 600 parts, contiguous and complete; 626 parts is an error.
#[test]
fn large_plates_split_into_hundreds_of_parts() {
    let spec = preset(
        "zrr",
        PresetOptions {
            spacing: Some(0.125e-3),
            ..Default::default()
        },
    )
    .unwrap();
    let scene = Scene::new_checked(spec).unwrap();
    let n = 600u32;
    let share = |r| shearband_core::part::share(&scene, Part { rank: r, ranks: n }).unwrap();
    // neighbouring ranks meet exactly (sampled: each share streams the whole lattice)
    for r in [0u32, 299, 598] {
        let (a, b) = (share(r), share(r + 1));
        assert_eq!(
            (a.particles.1, a.qpoints.1),
            (b.particles.0, b.qpoints.0),
            "ranks {r}, {}",
            r + 1
        );
        assert!(a.particles.1 > a.particles.0 && b.particles.1 > b.particles.0);
    }
    let (first, end) = (share(0), share(n - 1));
    assert_eq!((first.particles.0, first.qpoints.0), (0, 0));
    assert_eq!(
        (end.particles.1, end.qpoints.1),
        (end.global_particles, end.global_qpoints)
    );
    let total = end.global_particles;
    let blocks = shearband_core::part::blocks(total);
    assert!(blocks > 600);
    assert!(shearband_core::part::share(
        &scene,
        Part {
            rank: 0,
            ranks: blocks + 1
        }
    )
    .is_err());
}

/// The energy sums one part per block of 1024 particles with no cap on the number of blocks:
/// the kinetic energy of a 312 500-particle plate (306 blocks) moving at 2 m/s is ½ M v².
#[test]
fn energy_covers_every_block_of_a_large_plate() {
    let spec = preset(
        "plane-wave",
        PresetOptions {
            spacing: Some(0.08e-3),
            ..Default::default()
        },
    )
    .unwrap();
    let scene = Scene::new_checked(spec).unwrap();
    let mut b = shearband_cli::Buffers::for_scene(&scene);
    let mut sim = Sim::new(scene, &mut b.f64s, &mut b.u32s).unwrap();
    assert!(shearband_core::part::blocks(sim.particles() as u32) > 256);
    for (i, v) in sim.velocities_mut().iter_mut().enumerate() {
        *v = if i % 2 == 0 { 2.0 } else { 0.0 };
    }
    let m: f64 = sim.masses().iter().sum();
    let k = sim.energy().kinetic;
    let want = 0.5 * m * 4.0;
    // summation order differs (per block vs one pass): n ε ≈ 3e-11 over 312 500 terms
    assert!((k / want - 1.0).abs() < 1e-9, "{k} vs {want}");
}

/// A plate loaded by the projectile: every part holds the whole contact face and the same
/// rod, so the split run gives the single-process bits (the rod hashed once), in 2D and 3D,
/// through the first touch and the contact's steps.
#[test]
fn projectile_split_matches_the_single_process_run() {
    use shearband_core::presets::Loading;
    for (dim, spacing, steps) in [(2u8, 1e-3, 120u64), (3, 4e-3, 40)] {
        let z = preset(
            "zrr",
            PresetOptions {
                spacing: Some(spacing),
                dim,
                velocity: Some(33.0),
                loading: Some(Loading::Projectile),
                ..Default::default()
            },
        )
        .unwrap();
        assert!(chunks(&z) >= 2);
        let (want, _) = serial(z.clone(), steps);
        for n in [2, 3] {
            if chunks(&z) >= n as u32 {
                assert_eq!(
                    split(z.clone(), steps, n),
                    want,
                    "{dim}D zrr with a projectile in {n} parts"
                );
            }
        }
    }
}

/// Multi-rate stepping in split runs: every part steps its points at the same ratios (they
/// come from the global lattice) and outputs at the same synchronised steps, so 2 and 3 parts
/// give the single-process bits, in 2D and 3D.
#[test]
fn multi_rate_split_matches_the_single_process_run() {
    for (dim, spacing, steps) in [(2u8, 2e-3, 200u64), (3, 4e-3, 40)] {
        let mut z = preset(
            "zrr",
            PresetOptions {
                spacing: Some(spacing),
                dim,
                velocity: Some(37.0),
                refine: Some(4),
                ..Default::default()
            },
        )
        .unwrap();
        z.time_stepping = shearband_core::TimeStepping::Multi;
        let (want, _) = serial(z.clone(), steps);
        for n in [2, 3] {
            if chunks(&z) >= n as u32 {
                assert_eq!(
                    split(z.clone(), steps, n),
                    want,
                    "{dim}D multi-rate zrr in {n} parts"
                );
            }
        }
    }
}

/// The scene of a case the test builds (valid by construction).
fn checked(spec: shearband_core::SceneSpec) -> shearband_core::Scene {
    shearband_core::Scene::new_checked(spec).unwrap()
}
