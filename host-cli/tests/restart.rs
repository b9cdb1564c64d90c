//! Checkpoint and restart, bit for bit (issue 30): a run stopped at any step (by
//! `--stop-at`, SIGTERM or SIGKILL) and continued by `shearband resume` ends with the digest,
//! the summary (all but its wall times), the histories, the events and the snapshots of the
//! run that never stopped, for any thread count; a checkpoint that is truncated, corrupted
//! or another run's is refused (exit 2) and leaves the run directory as it was.
//!
//! The cases have the band (its fluid) and cleavage in the stretch that is interrupted:
//! 2D zrr at 1 mm and 50 m/s to 50 µs (band onset at 18 µs, the first cleavage at 27.2 µs,
//! 10 000 particles), and 3D zrr at 2 mm with the strip refined 2× to 40 µs (cleavage from
//! 29.0 µs, band cells from 29.8 µs, 12 204 particles).

mod common;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_shearband"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "shearband-restart-test-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(args: &[&str], dir: &Path) -> Output {
    bin().args(args).arg("--out-dir").arg(dir).output().unwrap()
}

fn resume(dir: &Path, extra: &[&str]) -> Output {
    bin().arg("resume").arg(dir).args(extra).output().unwrap()
}

fn code(o: &Output) -> i32 {
    o.status.code().unwrap_or(-1)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

/// summary.json without its wall times (the one thing a resumed run cannot share).
fn summary(dir: &Path) -> serde_json::Value {
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let o = v.as_object_mut().unwrap();
    o.remove("wall_s");
    o.remove("setup_wall_s");
    v
}

/// The files of `dir` that a resumed run must share byte for byte with the reference.
fn same_outputs(reference: &Path, resumed: &Path, what: &str) {
    assert_eq!(summary(reference), summary(resumed), "{what}: summary.json");
    let mut names = vec!["history.csv", "events.csv", "snapshots.pvd", "band.svg"];
    let snaps: Vec<String> = std::fs::read_dir(reference)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().to_string())
        .filter(|n| n.starts_with("snap_") && n.ends_with(".vtu"))
        .collect();
    assert!(!snaps.is_empty(), "{what}: the reference has snapshots");
    names.extend(snaps.iter().map(|s| s.as_str()));
    for n in names {
        let a = std::fs::read(reference.join(n)).unwrap_or_else(|e| panic!("{n}: {e}"));
        let b = std::fs::read(resumed.join(n)).unwrap_or_else(|e| panic!("{what}: {n}: {e}"));
        assert!(a == b, "{what}: {n} differs from the uninterrupted run's");
    }
    // no snapshot beyond the reference's is left over
    let extra = std::fs::read_dir(resumed)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().to_string())
        .filter(|n| n.starts_with("snap_") && !snaps.contains(n))
        .count();
    assert_eq!(extra, 0, "{what}: stale snapshots");
    // a run that ended has no checkpoint left to resume
    assert!(!resumed.join("checkpoint.sbc").exists(), "{what}");
}

const CASE_2D: [&str; 12] = [
    "run",
    "zrr",
    "--spacing",
    "1mm",
    "--velocity",
    "50",
    "--end",
    "50us",
    "-q",
    "--vtu-every",
    "10us",
    "--no-mcap",
];

fn with<'a>(base: &[&'a str], extra: &[&'a str]) -> Vec<&'a str> {
    base.iter().chain(extra).copied().collect()
}

#[test]
fn resumed_2d_runs_end_with_the_uninterrupted_bits() {
    let reference = tmp("ref2d");
    assert_eq!(
        code(&run(&with(&CASE_2D, &["--threads", "1"]), &reference)),
        0
    );
    let s = summary(&reference);
    // the stretch interrupted below has the band fluid and cleavage in it
    assert!(s["band_initiation_us"].as_f64().unwrap() < 23.0, "{s}");
    assert!(s["first_cleavage_us"].as_f64().is_some(), "{s}");
    // before the band; mid-way through its growth; one step after the first erosion
    // (27.2 µs: the steps are 0.0853 µs); then stopped twice, resumed on two threads
    for (stops, threads) in [
        (&["12us"][..], "1"),
        (&["23us"][..], "2"),
        (&["27.25us"][..], "1"),
        (&["15us", "35us"][..], "2"),
    ] {
        let what = format!("stopped at {stops:?}, {threads} thread(s)");
        let d = tmp(&format!("2d-{}", stops.join("-")));
        let o = run(
            &with(&CASE_2D, &["--threads", threads, "--stop-at", stops[0]]),
            &d,
        );
        assert_eq!(code(&o), 130, "{what}: {}", stderr(&o));
        assert!(d.join("checkpoint.sbc").exists(), "{what}");
        assert_eq!(summary(&d)["stop"], "interrupted");
        for t in &stops[1..] {
            let o = resume(&d, &["--threads", threads, "--stop-at", t]);
            assert_eq!(code(&o), 130, "{what}: {}", stderr(&o));
        }
        let o = resume(&d, &["--threads", threads]);
        assert_eq!(code(&o), 0, "{what}: {}", stderr(&o));
        same_outputs(&reference, &d, &what);
    }
}

#[test]
fn a_killed_run_resumes_from_its_last_periodic_checkpoint() {
    let reference = tmp("ref-kill");
    let base = with(&CASE_2D, &["--threads", "1", "--checkpoint-every", "5us"]);
    assert_eq!(code(&run(&base, &reference)), 0);
    for signal in ["-TERM", "-KILL"] {
        let d = tmp(&format!("kill{signal}"));
        // with the MCAP log: a killed run's log is cut short, the resumed one is whole
        let mut args = base.clone();
        args.retain(|a| *a != "--no-mcap");
        let mut child = bin().args(&args).arg("--out-dir").arg(&d).spawn().unwrap();
        // once a periodic checkpoint exists (5 µs is ~60 steps)
        let t0 = std::time::Instant::now();
        while !d.join("checkpoint.sbc").exists() && t0.elapsed().as_secs() < 60 {
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        std::thread::sleep(std::time::Duration::from_millis(300));
        let st = Command::new("kill")
            .args([signal, &child.id().to_string()])
            .status()
            .unwrap();
        assert!(st.success());
        let status = child.wait().unwrap();
        if status.success() {
            // (the run finished before the signal came: nothing to test on this machine)
            eprintln!("{signal}: the run finished before the signal");
            continue;
        }
        let o = resume(&d, &["-q"]);
        assert_eq!(code(&o), 0, "{signal}: {}", stderr(&o));
        // the MCAP log's messages are not compared (the resumed log holds one more line,
        // where it resumed); the rest is the reference's
        let a = summary(&reference);
        let b = summary(&d);
        assert_eq!(a, b, "{signal}");
        for n in ["history.csv", "events.csv"] {
            assert!(
                std::fs::read(reference.join(n)).unwrap() == std::fs::read(d.join(n)).unwrap(),
                "{signal}: {n}"
            );
        }
        let info = bin().arg("info").arg(d.join("run.mcap")).output().unwrap();
        let text = String::from_utf8_lossy(&info.stdout).to_string();
        assert!(info.status.success(), "{signal}: {}", stderr(&info));
        // whole: one point cloud per output step (history row), before and after the
        // restart, none lost, none twice, and the finished run's last line
        let rows = std::fs::read_to_string(d.join("history.csv"))
            .unwrap()
            .lines()
            .count()
            - 1;
        let clouds = text
            .lines()
            .find(|l| l.trim_start().starts_with("/particles"))
            .and_then(|l| l.split_whitespace().nth(2))
            .and_then(|n| n.parse::<usize>().ok());
        assert_eq!(clouds, Some(rows), "{signal}: {text}");
        assert!(text.contains("last log line: finished"), "{signal}: {text}");
        assert!(!text.contains("lost"), "{signal}: {text}");
        // and Python's `mcap` reads it as a whole run: one scene, a cloud with every energy
        // and band message, times that never go backwards, the summary's last energy
        let py = std::env::var_os("SHEARBAND_PYTHON")
            .map(PathBuf::from)
            .unwrap_or_else(|| {
                PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../.venv/bin/python")
            });
        if !common::have(
            "Python's mcap",
            &py,
            &["-c", "import mcap"],
            "the MCAP decoding",
        ) {
            continue;
        }
        let o = Command::new(py)
            .arg(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../tools/check_mcap.py"))
            .arg(d.join("run.mcap"))
            .arg(d.join("summary.json"))
            .arg(d.join("samples.json"))
            .output()
            .expect("python with the `mcap` package (scripts/test-all.sh makes .venv)");
        let out = String::from_utf8_lossy(&o.stdout).to_string();
        assert!(
            o.status.success() && out.starts_with("ok:"),
            "{signal}: {out}"
        );
    }
}

#[test]
fn resumed_3d_run_ends_with_the_uninterrupted_bits() {
    let base = [
        "run",
        "zrr",
        "--dim",
        "3",
        "--spacing",
        "2mm",
        "--refine",
        "2",
        "--velocity",
        "50",
        "--end",
        "40us",
        "-q",
        "--vtu-every",
        "20us",
        "--no-mcap",
    ];
    let reference = tmp("ref3d");
    assert_eq!(code(&run(&with(&base, &["--threads", "2"]), &reference)), 0);
    let s = summary(&reference);
    assert!(s["first_cleavage_us"].as_f64().unwrap() < 30.1, "{s}");
    // after the first erosions and the first band cells (29.0, 29.8 µs), resumed on one
    // thread where the reference ran on two
    let d = tmp("3d");
    let o = run(&with(&base, &["--threads", "2", "--stop-at", "30.1us"]), &d);
    assert_eq!(code(&o), 130, "{}", stderr(&o));
    let o = resume(&d, &["--threads", "1"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    same_outputs(&reference, &d, "3D");
    assert!(
        std::fs::read(reference.join("layers.csv")).unwrap()
            == std::fs::read(d.join("layers.csv")).unwrap(),
        "3D: layers.csv"
    );
    // split into two parts, stopped at the same step and resumed: the same digest
    let d = tmp("3d-split");
    let o = run(&with(&base, &["--ranks", "2", "--stop-at", "30.1us"]), &d);
    assert_eq!(code(&o), 130, "{}", stderr(&o));
    let o = resume(&d, &["-q"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let (a, b) = (summary(&reference), summary(&d));
    for k in [
        "digest",
        "outcome",
        "first_cleavage_us",
        "band_length_mm",
        "steps",
    ] {
        assert_eq!(a[k], b[k], "3D split: {k}");
    }
}

/// Every file of `dir` with its bytes.
fn snapshot_dir(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| {
            (
                e.file_name().to_string_lossy().to_string(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

#[test]
fn bad_checkpoints_are_refused_and_change_nothing() {
    let small = [
        "run",
        "zrr",
        "--spacing",
        "2mm",
        "--end",
        "20us",
        "-q",
        "--vtu-every",
        "5us",
        "--threads",
        "1",
    ];
    let d = tmp("refuse");
    let o = run(&with(&small, &["--velocity", "30", "--stop-at", "8us"]), &d);
    assert_eq!(code(&o), 130, "{}", stderr(&o));
    let other = tmp("refuse-other");
    let o = run(
        &with(&small, &["--velocity", "40", "--stop-at", "8us"]),
        &other,
    );
    assert_eq!(code(&o), 130, "{}", stderr(&o));
    let ck = d.join("checkpoint.sbc");
    let good = std::fs::read(&ck).unwrap();
    let mut corrupt = good.clone();
    let mid = corrupt.len() / 2;
    corrupt[mid] ^= 0x10;
    let foreign = std::fs::read(other.join("checkpoint.sbc")).unwrap();
    let cases: [(&str, Vec<u8>, &str); 4] = [
        ("truncated", good[..good.len() - 1000].to_vec(), "truncated"),
        ("corrupted", corrupt, "corrupted"),
        ("foreign", foreign, "not this run's"),
        (
            "not a checkpoint",
            b"hello".to_vec(),
            "not a shearband checkpoint",
        ),
    ];
    for (what, bytes, reason) in cases {
        std::fs::write(&ck, &bytes).unwrap();
        let before = snapshot_dir(&d);
        let o = resume(&d, &["-q"]);
        assert_eq!(code(&o), 2, "{what}: {}", stderr(&o));
        assert!(stderr(&o).contains(reason), "{what}: {}", stderr(&o));
        assert!(stderr(&o).contains("unchanged"), "{what}: {}", stderr(&o));
        assert!(
            snapshot_dir(&d) == before,
            "{what}: the refusal changed the run directory"
        );
    }
    std::fs::remove_file(&ck).unwrap();
    let o = resume(&d, &[]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("no checkpoint"), "{}", stderr(&o));
    // and the good one still resumes
    std::fs::write(&ck, &good).unwrap();
    assert_eq!(code(&resume(&d, &["-q"])), 0);
}

#[test]
fn an_interrupted_sweep_resumes_without_running_ended_runs_again() {
    let sweep = |dir: &Path, extra: &[&str]| {
        bin()
            .args([
                "sweep",
                "zrr",
                "--spacing",
                "1mm",
                "--end",
                "50us",
                "--velocities",
                "30,50,70",
                "--jobs",
                "1",
                "--out-dir",
            ])
            .arg(dir)
            .args(extra)
            .output()
            .unwrap()
    };
    let reference = tmp("sweep-ref");
    let o = sweep(&reference, &[]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let d = tmp("sweep");
    let mut child = bin()
        .args([
            "sweep",
            "zrr",
            "--spacing",
            "1mm",
            "--end",
            "50us",
            "--velocities",
            "30,50,70",
            "--jobs",
            "1",
            "--out-dir",
        ])
        .arg(&d)
        .stderr(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // interrupted once the first run has ended (its final checkpoint is kept) and the
    // second has stepped a little
    let t0 = std::time::Instant::now();
    while !(d.join("v30/checkpoint.sbc").exists() && d.join("v50/history.csv").exists())
        && t0.elapsed().as_secs() < 120
    {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::thread::sleep(std::time::Duration::from_millis(500));
    let st = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(st.success());
    let status = child.wait().unwrap();
    if status.success() {
        eprintln!("the sweep finished before the signal: nothing to test on this machine");
        return;
    }
    assert_eq!(status.code(), Some(130));
    // the run queued behind the interrupted one was not set up and checkpointed at its
    // first step: the resumed sweep runs it from the start (if v50 had ended before the
    // signal, v70 had started before it too: nothing to check)
    if summary(&d.join("v50"))["stop"] == "interrupted" {
        assert!(
            !d.join("v70").exists(),
            "v70 was started after the interrupt"
        );
    }
    let first = std::fs::read(d.join("v30/summary.json")).unwrap();
    let o = sweep(&d, &["--resume"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    // the ended run was not run again: its summary, wall time included, is the same file
    assert!(std::fs::read(d.join("v30/summary.json")).unwrap() == first);
    for v in ["v30", "v50", "v70"] {
        assert_eq!(summary(&reference.join(v)), summary(&d.join(v)), "{v}");
        assert!(
            std::fs::read(reference.join(v).join("history.csv")).unwrap()
                == std::fs::read(d.join(v).join("history.csv")).unwrap(),
            "{v}: history.csv"
        );
    }
    // the table: the same rows but for the wall times
    let rows = |dir: &Path| -> Vec<String> {
        let t = std::fs::read_to_string(dir.join("sweep.csv")).unwrap();
        let head: Vec<&str> = t.lines().next().unwrap().split(',').collect();
        let wall = head.iter().position(|h| *h == "wall_s").unwrap();
        t.lines()
            .map(|l| {
                let mut c: Vec<&str> = l.split(',').collect();
                c.remove(wall);
                c.join(",")
            })
            .collect()
    };
    assert_eq!(rows(&reference), rows(&d));
}

#[test]
fn resumed_split_run_ends_with_the_uninterrupted_bits() {
    let reference = tmp("ref-split");
    let base = with(&CASE_2D, &["--ranks", "2"]);
    assert_eq!(code(&run(&base, &reference)), 0);
    let single = tmp("ref-split-single");
    assert_eq!(code(&run(&with(&CASE_2D, &["--threads", "1"]), &single)), 0);
    // the split run's digest is the single process's, and so is the resumed one's
    assert_eq!(summary(&reference)["digest"], summary(&single)["digest"]);
    // and `compare` reads a split run's .pvtu pieces: the same fields, no difference
    let o = bin()
        .args(["compare"])
        .arg(&reference)
        .arg(&single)
        .args(["--time", "40us"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        text.contains("10000 points, RMS difference 0.0000e0"),
        "{text}"
    );
    let d = tmp("split");
    // one step after the first erosion, every part writes its own checkpoint
    let o = run(&with(&base, &["--stop-at", "27.25us"]), &d);
    assert_eq!(code(&o), 130, "{}", stderr(&o));
    assert!(d.join("checkpoint.sbc").exists() && d.join("checkpoint_r1.sbc").exists());
    // a part's checkpoint of another step is refused, and changes nothing
    let part1 = std::fs::read(d.join("checkpoint_r1.sbc")).unwrap();
    let other = tmp("split-other");
    assert_eq!(
        code(&run(&with(&base, &["--stop-at", "20us"]), &other)),
        130
    );
    std::fs::copy(other.join("checkpoint_r1.sbc"), d.join("checkpoint_r1.sbc")).unwrap();
    let before = snapshot_dir(&d);
    let o = resume(&d, &["-q"]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(stderr(&o).contains("different steps"), "{}", stderr(&o));
    assert!(
        snapshot_dir(&d) == before,
        "the refusal changed the run directory"
    );
    std::fs::write(d.join("checkpoint_r1.sbc"), part1).unwrap();
    let o = resume(&d, &["-q"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert_eq!(summary(&reference), summary(&d));
    for n in [
        "history.csv",
        "events.csv",
        "snapshots.pvd",
        "snap_000004_r1.vtu",
    ] {
        assert!(
            std::fs::read(reference.join(n)).unwrap() == std::fs::read(d.join(n)).unwrap(),
            "split: {n}"
        );
    }
    assert!(!d.join("checkpoint.sbc").exists() && !d.join("checkpoint_r1.sbc").exists());
}

/// A split run of the regularised band with cleavage with a length (its parts exchange the
/// averaging cells' sums inside the step), stopped between the notch root's first two
/// cleavages and resumed, ends with the single process's bits and events.
#[test]
fn a_resumed_split_regularised_run_ends_with_the_single_process_bits() {
    let base = with(&CASE_2D, &["--band-length", "4mm", "--sigma-cr-nl", "1"]);
    let single = tmp("nl-single");
    assert_eq!(code(&run(&with(&base, &["--threads", "1"]), &single)), 0);
    let events = std::fs::read_to_string(single.join("events.csv")).unwrap();
    assert!(
        events.lines().filter(|l| l.contains("cleavage")).count() >= 2,
        "the case must cleave: {events}"
    );
    let d = tmp("nl-split");
    let split = with(&base, &["--ranks", "2"]);
    let o = run(&with(&split, &["--stop-at", "30us"]), &d);
    assert_eq!(code(&o), 130, "{}", stderr(&o));
    let o = resume(&d, &["-q"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert_eq!(summary(&d)["digest"], summary(&single)["digest"]);
    assert_eq!(
        std::fs::read_to_string(d.join("events.csv")).unwrap(),
        events
    );
}

#[test]
fn a_finished_run_kept_with_its_checkpoint_extends_to_the_longer_run() {
    let reference = tmp("ref-extend");
    assert_eq!(
        code(&run(&with(&CASE_2D, &["--threads", "1"]), &reference)),
        0
    );
    // the same case to 30 µs (an output step and a snapshot time), kept
    let mut short = with(&CASE_2D, &["--threads", "1", "--keep-checkpoint"]);
    let at = short.iter().position(|a| *a == "50us").unwrap();
    short[at] = "30us";
    let d = tmp("extend");
    let o = run(&short, &d);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(d.join("checkpoint.sbc").exists(), "kept");
    // an ended run is not resumed without a new end, nor to an earlier one
    let o = resume(&d, &["-q"]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("--end LATER"), "{}", stderr(&o));
    let o = resume(&d, &["-q", "--end", "20us"]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    let o = resume(&d, &["-q", "--end", "50us"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    same_outputs_kept(&reference, &d, "extended");
    // and its case is now the longer one
    let case = std::fs::read_to_string(d.join("case.toml")).unwrap();
    assert_eq!(
        case,
        std::fs::read_to_string(reference.join("case.toml")).unwrap()
    );
}

/// [`same_outputs`] for a run that keeps its final checkpoint.
fn same_outputs_kept(reference: &Path, resumed: &Path, what: &str) {
    let ck = resumed.join("checkpoint.sbc");
    let kept = std::fs::read(&ck).unwrap();
    std::fs::remove_file(&ck).unwrap();
    same_outputs(reference, resumed, what);
    std::fs::write(&ck, kept).unwrap();
}

/// The multi-rate case of the tests below: zrr at 2 mm with its strip refined 4× (step ratios
/// 4, 2 and 1), 37 m/s (band onset at 18 µs).
const MULTI: [&str; 12] = [
    "run",
    "zrr",
    "--spacing",
    "2mm",
    "--refine",
    "4",
    "--velocity",
    "37",
    "--time-stepping",
    "multi",
    "-q",
    "--no-mcap",
];

/// A multi-rate run (a graded plate whose coarse points step every 4th step) stopped between
/// two of its synchronised steps, mid-way through a coarse point's interval, and resumed,
/// ends with the uninterrupted run's outputs: the points' last displacement gradients are
/// in the checkpoint.
#[test]
fn resumed_multi_rate_run_ends_with_the_uninterrupted_bits() {
    let case = with(&MULTI, &["--end", "36us", "--vtu-every", "10us"]);
    let reference = tmp("ref-multi");
    assert_eq!(code(&run(&with(&case, &["--threads", "1"]), &reference)), 0);
    let s = summary(&reference);
    assert_eq!(s["time_stepping"], "multi", "{s}");
    assert!(s["band_initiation_us"].as_f64().is_some(), "{s}");
    let d = tmp("multi-stopped");
    // (13.4 µs: step 314 of 0.0426 µs, not a multiple of 4)
    let o = run(&with(&case, &["--threads", "2", "--stop-at", "13.4us"]), &d);
    assert_eq!(code(&o), 130, "{}", stderr(&o));
    // (no switch to single-rate stepping between two synchronised steps: refused, and the
    // directory unchanged)
    let before = snapshot_dir(&d);
    let o = resume(&d, &["--time-stepping", "single"]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(stderr(&o).contains("synchronised"), "{}", stderr(&o));
    assert_eq!(snapshot_dir(&d), before, "a refused switch changes nothing");
    let o = resume(&d, &["--threads", "1"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    same_outputs(&reference, &d, "multi-rate, stopped at 13.4 µs");
}

/// `resume --time-stepping single` on a multi-rate run kept at its end (a synchronised
/// step): the run goes on single-rate, its case.toml and summary say so, and its band goes on
/// (the physics of the switch is `multirate.rs`'s test). A single-rate run is not switched to
/// multi-rate.
#[test]
fn a_multi_rate_run_goes_on_single_rate_from_its_checkpoint() {
    let case = with(
        &MULTI,
        &[
            "--end",
            "24us",
            "--vtu-every",
            "0",
            "--no-plots",
            "--keep-checkpoint",
        ],
    );
    let d = tmp("switch");
    let o = run(&case, &d);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let before = summary(&d);
    assert_eq!(before["max_step_ratio"], 4, "{before}");
    let o = resume(&d, &["--time-stepping", "single", "--end", "30us", "-q"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let after = summary(&d);
    assert_eq!(after["time_stepping"], "single", "{after}");
    assert_eq!(
        after["time_us"].as_f64().map(|t| t.round()),
        Some(30.0),
        "{after}"
    );
    assert!(
        after["band_length_mm"].as_f64() >= before["band_length_mm"].as_f64(),
        "{before} {after}"
    );
    let toml = std::fs::read_to_string(d.join("case.toml")).unwrap();
    assert!(
        !toml.contains("time_stepping"),
        "single is the default: {toml}"
    );
    // and back is refused
    let o = resume(&d, &["--time-stepping", "multi", "--end", "32us"]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(stderr(&o).contains("single-rate"), "{}", stderr(&o));
}

/// A split run writes every output the single process writes, from the parts' reduced
/// figures and gathered fields: the histories, the events, the band plot, the temperature
/// map and the MCAP log (equal message for message when decoded) are the single process's,
/// and so are they when the split run is stopped and resumed.
#[test]
fn a_split_run_writes_the_single_process_outputs() {
    let base = [
        "run",
        "zrr",
        "--spacing",
        "1mm",
        "--velocity",
        "50",
        "--end",
        "30us",
        "-q",
    ];
    let single = tmp("outputs-single");
    assert_eq!(code(&run(&with(&base, &["--threads", "1"]), &single)), 0);
    let split = tmp("outputs-split");
    assert_eq!(code(&run(&with(&base, &["--ranks", "2"]), &split)), 0);
    let stopped = tmp("outputs-split-resumed");
    let o = run(
        &with(&base, &["--ranks", "2", "--stop-at", "23us"]),
        &stopped,
    );
    assert_eq!(code(&o), 130, "{}", stderr(&o));
    let o = resume(&stopped, &["-q"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let log = |d: &Path| shearband_cli::outputs::log::messages(&d.join("run.mcap")).unwrap();
    let reference = log(&single);
    // (the point clouds at every output step: 0, 1, ..., 30 µs)
    let clouds = reference.iter().filter(|m| m.0 == "/particles").count();
    assert_eq!(clouds, 31);
    for d in [&split, &stopped] {
        for n in [
            "history.csv",
            "events.csv",
            "case.toml",
            "band.svg",
            "temperature.png",
        ] {
            let a = std::fs::read(single.join(n)).unwrap_or_else(|e| panic!("{n}: {e}"));
            let b =
                std::fs::read(d.join(n)).unwrap_or_else(|e| panic!("{}: {n}: {e}", d.display()));
            assert!(
                a == b,
                "{}: {n} differs from the single process's",
                d.display()
            );
        }
        let got = log(d);
        // the resumed log says where it was resumed: one line more, on /log
        let resumed: Vec<_> = got
            .iter()
            .filter(|m| !(m.0 == "/log" && String::from_utf8_lossy(&m.3).contains("resumed from")))
            .collect();
        assert_eq!(resumed.len(), reference.len(), "{}", d.display());
        for (a, b) in reference.iter().zip(resumed) {
            assert_eq!(
                (&a.0, a.2, &a.3),
                (&b.0, b.2, &b.3),
                "{}: a message",
                d.display()
            );
        }
        let s = summary(d);
        assert_eq!(s["digest"], summary(&single)["digest"]);
    }
}

/// A split run killed while its parts put a new set of checkpoints in place (rank 0's new
/// one committed, rank 1's not yet) resumes from the previous set, which every part still
/// has, and ends with the uninterrupted run's bits.
#[test]
fn a_split_run_killed_between_two_parts_commits_resumes_from_the_previous_set() {
    let base = with(&CASE_2D, &["--ranks", "2"]);
    let reference = tmp("commit-ref");
    assert_eq!(code(&run(&base, &reference)), 0);
    let early = tmp("commit-early");
    assert_eq!(
        code(&run(&with(&base, &["--stop-at", "12us"]), &early)),
        130
    );
    let d = tmp("commit-late");
    assert_eq!(code(&run(&with(&base, &["--stop-at", "23us"]), &d)), 130);
    // rank 0 has committed its 23 µs checkpoint (the 12 µs one is its previous), rank 1 not
    std::fs::copy(early.join("checkpoint.sbc"), d.join("checkpoint.sbc.prev")).unwrap();
    std::fs::copy(early.join("checkpoint_r1.sbc"), d.join("checkpoint_r1.sbc")).unwrap();
    let o = resume(&d, &["-q"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert_eq!(summary(&reference), summary(&d));
    for n in ["history.csv", "events.csv", "snapshots.pvd"] {
        assert!(
            std::fs::read(reference.join(n)).unwrap() == std::fs::read(d.join(n)).unwrap(),
            "{n}"
        );
    }
    assert!(!d.join("checkpoint.sbc.prev").exists() && !d.join("checkpoint.sbc").exists());
    // with no previous checkpoint to fall back on, the mixed set is refused
    let d = tmp("commit-mixed");
    assert_eq!(code(&run(&with(&base, &["--stop-at", "23us"]), &d)), 130);
    std::fs::copy(early.join("checkpoint_r1.sbc"), d.join("checkpoint_r1.sbc")).unwrap();
    let o = resume(&d, &["-q"]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(stderr(&o).contains("different steps"), "{}", stderr(&o));
}
