//! The MPI transport (`--features mpi`): `mpirun -n 1` and `-n 2` give the single-process
//! digest on coarse 2D and 3D plates (and with the regularised band), report their halo, write per-rank snapshots, and a case
//! too small to split stops with a clear error (no hang).
#![cfg(feature = "mpi")]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn exe() -> &'static str {
    env!("CARGO_BIN_EXE_shearband")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sb-mpi-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn mpirun(n: usize, args: &[&str]) -> Output {
    Command::new("mpirun")
        // root in CI containers; more ranks than cores is allowed here (2-core machine)
        .args([
            "--allow-run-as-root",
            "--oversubscribe",
            "-n",
            &n.to_string(),
            exe(),
        ])
        .args(args)
        .output()
        .expect("mpirun (Debian: openmpi-bin) must be installed for this test")
}

fn digest(dir: &Path) -> String {
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    j["digest"].as_str().unwrap().to_string()
}

fn check_case(name: &str, args: &[&str]) {
    let single = tmp(&format!("{name}-single"));
    let mut a: Vec<&str> = args.to_vec();
    let s = single.to_str().unwrap().to_string();
    a.extend(["--vtu-every", "0", "--quiet", "--out-dir", &s]);
    let out = Command::new(exe()).args(&a).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let want = digest(&single);
    for n in [1, 2] {
        let d = tmp(&format!("{name}-n{n}"));
        let ds = d.to_str().unwrap().to_string();
        let mut a: Vec<&str> = args.to_vec();
        a.extend(["--quiet", "--out-dir", &ds]);
        let out = mpirun(n, &a);
        assert!(
            out.status.success(),
            "mpirun -n {n}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert_eq!(
            digest(&d),
            want,
            "{name}: mpirun -n {n} vs the single process"
        );
        let j: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap())
                .unwrap();
        assert_eq!(j["ranks"].as_u64(), Some(n as u64));
        let halo: u64 = j["per_rank"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| r["halo_bytes_per_step"].as_u64().unwrap())
            .sum();
        assert_eq!(halo > 0, n > 1, "{name}: halo traffic only when split");
        // snapshots: one VTU piece per rank under a .pvtu index, all in snapshots.pvd
        let pvd = std::fs::read_to_string(d.join("snapshots.pvd")).unwrap();
        let first = pvd
            .split("file=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap();
        let pvtu = std::fs::read_to_string(d.join(first)).unwrap();
        assert_eq!(pvtu.matches("<Piece Source").count(), n);
        for r in 0..n {
            assert!(d
                .join(first.replace(".pvtu", &format!("_r{r}.vtu")))
                .exists());
        }
        // every other output is the single process's: the histories, the figures, the log
        for f in ["history.csv", "events.csv", "band.svg", "temperature.png"] {
            assert!(
                std::fs::read(single.join(f)).unwrap() == std::fs::read(d.join(f)).unwrap(),
                "{name}: mpirun -n {n}: {f} differs from the single process's"
            );
        }
        let log = |d: &Path| shearband_cli::outputs::log::messages(&d.join("run.mcap")).unwrap();
        assert!(log(&single) == log(&d), "{name}: mpirun -n {n}: run.mcap");
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert_eq!(
            stdout.matches("digest ").count(),
            1,
            "only rank 0 reports:\n{stdout}"
        );
        let _ = std::fs::remove_dir_all(&d);
    }
    let _ = std::fs::remove_dir_all(&single);
}

#[test]
fn mpirun_gives_the_single_process_digest_2d() {
    check_case(
        "zrr2d",
        &[
            "run",
            "zrr",
            "--spacing",
            "2mm",
            "--velocity",
            "33",
            "--end",
            "60us",
        ],
    );
}

/// The regularised band with cleavage with a length (the notch root first cleaves at 26.9 µs):
/// the parts also exchange the averaging cells' sums inside each step (twice a step).
#[test]
fn mpirun_gives_the_single_process_digest_regularised() {
    check_case(
        "zrr2d-nl",
        &[
            "run",
            "zrr",
            "--spacing",
            "1mm",
            "--velocity",
            "50",
            "--end",
            "30us",
            "--band-length",
            "4mm",
            "--sigma-cr-nl",
            "1",
        ],
    );
}

#[test]
fn mpirun_gives_the_single_process_digest_3d() {
    check_case(
        "zrr3d",
        &[
            "run",
            "zrr",
            "--dim",
            "3",
            "--spacing",
            "4mm",
            "--velocity",
            "33",
            "--end",
            "15us",
        ],
    );
}

#[test]
fn too_small_to_split_is_a_clear_error_on_every_rank() {
    let d = tmp("small");
    let ds = d.to_str().unwrap().to_string();
    let out = mpirun(
        2,
        &[
            "run",
            "plane-wave",
            "--spacing",
            "4mm",
            "--quiet",
            "--out-dir",
            &ds,
        ],
    );
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    // every rank stops with the error (mpirun may end the job after the first one exits, so
    // the message can appear once or twice); none panics or waits
    assert!(err.contains("cannot split the scene into 2 parts"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

/// A run stopped under `mpirun` keeps its checkpoint set whole for any rank count (one rank
/// too, whose one part is put in place as a single process's) and resumes to the
/// uninterrupted run's digest.
#[test]
fn mpirun_stops_and_resumes_with_one_and_two_ranks() {
    let args = [
        "run",
        "zrr",
        "--spacing",
        "2mm",
        "--velocity",
        "50",
        "--end",
        "30us",
        "--quiet",
        "--no-plots",
        "--vtu-every",
        "0",
    ];
    let single = tmp("resume-single");
    let s = single.to_str().unwrap().to_string();
    let mut a: Vec<&str> = args.to_vec();
    a.extend(["--out-dir", &s]);
    let out = Command::new(exe()).args(&a).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for n in [1, 2] {
        let d = tmp(&format!("resume-n{n}"));
        let ds = d.to_str().unwrap().to_string();
        let mut a: Vec<&str> = args.to_vec();
        a.extend(["--out-dir", &ds, "--stop-at", "15us"]);
        let out = mpirun(n, &a);
        assert_eq!(
            out.status.code(),
            Some(130),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(
            d.join("checkpoint.sbc").exists(),
            "mpirun -n {n}: no checkpoint"
        );
        assert!(!d.join("checkpoint.sbc.tmp").exists() && !d.join("checkpoint.sbc.prev").exists());
        let out = mpirun(n, &["resume", &ds, "--quiet"]);
        assert!(
            out.status.success(),
            "mpirun -n {n} resume: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert_eq!(digest(&d), digest(&single), "mpirun -n {n}: resumed");
        let _ = std::fs::remove_dir_all(&d);
    }
    let _ = std::fs::remove_dir_all(&single);
}
