//! The `shearband` binary end to end: outputs and their formats, case files and their
//! errors, Ctrl-C, and the MCAP log decoded by Python's `mcap` and checked against
//! Foxglove's official schemas (the tools in `tools/`, installed by `scripts/test-all.sh`).

mod common;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_shearband"))
}

fn ws() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("shearband-cli-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn ok(o: &Output) -> String {
    assert!(
        o.status.success(),
        "exit {:?}\nstdout {}\nstderr {}",
        o.status,
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).to_string()
}

fn json(p: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

#[test]
fn run_writes_every_output_in_a_readable_form() {
    let d = tmp("run");
    let out = ok(&bin()
        .args(["run", "smoke", "-q", "--vtu-every", "1us", "--out-dir"])
        .arg(&d)
        .output()
        .unwrap());
    assert!(out.contains("outcome") && out.contains("energy"), "{out}");
    let s = json(&d.join("summary.json"));
    assert_eq!(s["stop"], "finished");
    assert_eq!(s["case"], "smoke");
    let particles = s["particles"].as_u64().unwrap() as usize;
    // CSV: a header and rows of the same width with increasing time
    let csv = std::fs::read_to_string(d.join("history.csv")).unwrap();
    let mut lines = csv.lines();
    let cols = lines.next().unwrap().split(',').count();
    let mut last = -1.0;
    let mut rows = 0;
    for l in lines {
        let f: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        assert_eq!(f.len(), cols);
        assert!(f[0] > last);
        last = f[0];
        rows += 1;
    }
    assert!(rows >= 6, "{rows} rows");
    assert!((last - s["time_us"].as_f64().unwrap()).abs() < 1e-3);
    // VTU: structure ParaView needs, and counts that match
    let pvd = std::fs::read_to_string(d.join("snapshots.pvd")).unwrap();
    let files: Vec<&str> = pvd
        .split("file=\"")
        .skip(1)
        .map(|x| x.split('"').next().unwrap())
        .collect();
    assert!(files.len() >= 3);
    for f in files {
        let v = std::fs::read_to_string(d.join(f)).unwrap();
        assert!(
            v.starts_with("<?xml")
                && v.contains("<VTKFile type=\"UnstructuredGrid\"")
                && v.trim_end().ends_with("</VTKFile>")
        );
        assert!(v.contains(&format!("NumberOfPoints=\"{particles}\"")));
        let pts = v
            .split("NumberOfComponents=\"3\" format=\"ascii\">")
            .nth(1)
            .unwrap()
            .split("</DataArray>")
            .next()
            .unwrap();
        assert_eq!(pts.split_whitespace().count(), 3 * particles);
        for name in [
            "temperature_rise",
            "eff_plastic_strain",
            "strain_rate",
            "von_mises",
            "max_principal_stress",
            "state",
            "connectivity",
            "offsets",
            "types",
        ] {
            let arr = v
                .split(&format!("Name=\"{name}\" format=\"ascii\">"))
                .nth(1)
                .unwrap_or_else(|| panic!("{name}"))
                .split("</DataArray>")
                .next()
                .unwrap();
            assert_eq!(arr.split_whitespace().count(), particles, "{name}");
            if name == "max_principal_stress" {
                // the cleavage measure: a cell that reaches σ_cr = 6 GPa is eroded (zero
                // stress) in the same step, so no snapshot holds a value at or above it
                let top = arr
                    .split_whitespace()
                    .map(|x| x.parse::<f64>().unwrap())
                    .fold(f64::NEG_INFINITY, f64::max);
                assert!(top < 6e9, "σ₁ {top}");
            }
        }
    }
    // plots
    assert!(std::fs::read_to_string(d.join("band.svg"))
        .unwrap()
        .starts_with("<svg"));
    let png = std::fs::read(d.join("temperature.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    // the case copy parses back to the same case
    let toml = std::fs::read_to_string(d.join("case.toml")).unwrap();
    assert!(toml.contains("spacing_mm"));
}

/// The time (µs) of the last row of a run directory's history.csv.
fn last_history_time(dir: &Path) -> f64 {
    let hist = std::fs::read_to_string(dir.join("history.csv")).unwrap();
    let row = hist
        .lines()
        .last()
        .unwrap_or_else(|| panic!("empty history"));
    row.split(',').next().unwrap().parse().unwrap()
}

fn python() -> PathBuf {
    std::env::var_os("SHEARBAND_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| ws().join(".venv/bin/python"))
}

fn check_mcap(dir: &Path) {
    let py = python();
    let schemas = ws().join("tools/node_modules/ajv");
    if !common::have(
        "Python's mcap",
        &py,
        &["-c", "import mcap"],
        "the MCAP decoding",
    ) || !common::have(
        "the node tools (npm ci in tools/)",
        "node",
        &[
            "-e",
            &format!("require({:?})", schemas.display().to_string()),
        ],
        "the schema check",
    ) {
        return;
    }
    let samples = dir.join("samples.json");
    let o = Command::new(python())
        .arg(ws().join("tools/check_mcap.py"))
        .arg(dir.join("run.mcap"))
        .arg(dir.join("summary.json"))
        .arg(&samples)
        .output()
        .expect("python with the `mcap` package (scripts/test-all.sh makes .venv)");
    let text = ok(&o);
    assert!(text.starts_with("ok:"), "{text}");
    let o = Command::new("node")
        .arg(ws().join("tools/validate_schemas.mjs"))
        .arg(&samples)
        .output()
        .expect("node");
    let text = ok(&o);
    assert!(text.contains("0 invalid"), "{text}");
}

#[test]
fn mcap_log_decodes_and_matches_foxglove_schemas() {
    let d = tmp("mcap");
    ok(&bin()
        .args(["run", "smoke", "-q", "--vtu-every", "0", "--out-dir"])
        .arg(&d)
        .output()
        .unwrap());
    check_mcap(&d);
}

/// The arguments of a run long enough to be signalled while it steps (zrr at 1 mm to 100 µs,
/// no snapshots), without `--out-dir`.
const LONG_RUN: [&str; 7] = ["run", "zrr", "--spacing", "1mm", "-q", "--vtu-every", "0"];

/// Wait until the run writing into `d` has written a few history rows (at most 60 s).
fn wait_until_stepping(d: &Path) {
    let t0 = std::time::Instant::now();
    while std::fs::read_to_string(d.join("history.csv")).map_or(0, |s| s.lines().count()) < 3
        && t0.elapsed().as_secs() < 60
    {
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
}

/// Send `signal` (`-INT`, `-TERM`) once the run has written a few history rows; the run
/// must stop as interrupted (exit 130).
fn signal_when_stepping(mut child: std::process::Child, d: &Path, signal: &str) {
    wait_until_stepping(d);
    let st = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(st.success());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130), "exit status after {signal}");
}

/// Under `nohup` SIGHUP stays ignored (closing the terminal must not end the run), while
/// SIGTERM still stops it cleanly.
#[test]
fn nohup_keeps_sighup_ignored() {
    let d = tmp("nohup");
    let mut child = Command::new("nohup")
        .arg(env!("CARGO_BIN_EXE_shearband"))
        .args(LONG_RUN)
        .arg("--out-dir")
        .arg(&d)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    wait_until_stepping(&d);
    let pid = child.id().to_string();
    assert!(Command::new("kill")
        .args(["-HUP", &pid])
        .status()
        .unwrap()
        .success());
    // an interrupted run would have written its summary and exited by now (`kill -0` would
    // also succeed on an unreaped child that has exited)
    std::thread::sleep(std::time::Duration::from_millis(2000));
    assert!(
        child.try_wait().unwrap().is_none() && !d.join("summary.json").exists(),
        "the run ended on SIGHUP under nohup"
    );
    signal_when_stepping(child, &d, "-TERM");
    assert_eq!(json(&d.join("summary.json"))["stop"], "interrupted");
}

/// A run that fails (here at its first step: an impact at 1e300 m/s) exits non-zero, and
/// what it wrote stays valid: the history ends at the last output step before the failure,
/// with no NaN or infinite value, and the summary is valid JSON (its non-finite energies
/// are `null`).
#[test]
fn a_failed_run_writes_no_non_finite_value() {
    let d = tmp("failed");
    let o = bin()
        .args([
            "run",
            "zrr",
            "--spacing",
            "2mm",
            "--end",
            "1us",
            "--velocity",
            "1e300",
        ])
        .args(["-q", "--no-mcap", "--vtu-every", "0", "--out-dir"])
        .arg(&d)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("runaway velocity"));
    let h = std::fs::read_to_string(d.join("history.csv")).unwrap();
    assert!(h.lines().count() >= 2, "the t = 0 row is kept");
    for l in h.lines().skip(1) {
        for v in l.split(',') {
            let x: f64 = v.parse().unwrap_or_else(|_| panic!("{v} in {l}"));
            assert!(x.is_finite(), "{l}");
        }
    }
    let s = json(&d.join("summary.json"));
    assert!(s["stop"].as_str().unwrap().starts_with("failed"));
    assert!(s["energy_J"]["kinetic"].is_null() || s["energy_J"]["kinetic"].is_f64());
}

/// Ctrl-C, and SIGTERM (what `timeout`, batch schedulers and `kill` send), end a run with a
/// readable MCAP log and a summary, not a log cut off mid-chunk.
#[test]
fn ctrl_c_finishes_the_outputs() {
    for signal in ["-INT", "-TERM"] {
        let d = tmp(&format!("signal{signal}"));
        let child = bin()
            .args(LONG_RUN)
            .arg("--out-dir")
            .arg(&d)
            .spawn()
            .unwrap();
        signal_when_stepping(child, &d, signal);
        let s = json(&d.join("summary.json"));
        assert_eq!(s["stop"], "interrupted", "{signal}");
        assert!(s["time_us"].as_f64().unwrap() < 100.0, "{signal}");
        check_mcap(&d);
    }
}

#[test]
fn preset_toml_round_trips_and_runs() {
    let d = tmp("preset");
    for name in ["zrr", "zrr-fatigue", "kalthoff", "plane-wave", "smoke"] {
        let text = ok(&bin().args(["preset", name]).output().unwrap());
        let p = d.join(format!("{name}.toml"));
        std::fs::write(&p, &text).unwrap();
        let o = ok(&bin().args(["check"]).arg(&p).output().unwrap());
        assert!(o.contains("valid"), "{o}");
        // the parsed file equals the preset
        let file = shearband_cli::case::CaseFile::parse(&text).unwrap();
        let spec = file.to_spec().unwrap();
        let want = shearband_core::presets::preset(name, Default::default()).unwrap();
        assert_eq!(
            shearband_cli::case::CaseFile::from(&spec),
            shearband_cli::case::CaseFile::from(&want),
            "{name}"
        );
    }
    // with options: graded refinement in 3D with coarse layers, a new velocity
    let text = ok(&bin()
        .args([
            "preset", "zrr", "--dim", "3", "--refine", "8", "--layers", "2",
        ])
        .args(["--velocity", "25m/s", "--spacing", "4mm"])
        .output()
        .unwrap());
    assert_eq!(text.matches("[[refine]]").count(), 3, "{text}");
    let p = d.join("zrr-graded.toml");
    std::fs::write(&p, &text).unwrap();
    let o = ok(&bin().args(["check"]).arg(&p).output().unwrap());
    assert!(o.contains("valid"), "{o}");
    let spec = shearband_cli::case::CaseFile::parse(&text)
        .unwrap()
        .to_spec()
        .unwrap();
    let want = shearband_core::presets::preset(
        "zrr",
        shearband_core::presets::PresetOptions {
            dim: 3,
            refine: Some(8),
            layers: Some(2),
            velocity: Some(25.0),
            spacing: Some(4e-3),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(
        shearband_cli::case::CaseFile::from(&spec),
        shearband_cli::case::CaseFile::from(&want)
    );
    assert_eq!(spec.refine.len(), 3);
    assert_eq!(spec.layers, 2);
    // a notch-tip disc: two nested disc levels after the strip's, through the file and back
    let text = ok(&bin()
        .args(["preset", "zrr", "--refine", "2", "--refine-tip", "4"])
        .args(["--spacing", "2mm"])
        .output()
        .unwrap());
    assert_eq!(text.matches("radius_mm").count(), 2, "{text}");
    let p = d.join("zrr-tip.toml");
    std::fs::write(&p, &text).unwrap();
    let o = ok(&bin().args(["check"]).arg(&p).output().unwrap());
    assert!(o.contains("valid"), "{o}");
    let spec = shearband_cli::case::CaseFile::parse(&text)
        .unwrap()
        .to_spec()
        .unwrap();
    let discs: Vec<_> = spec.refine.iter().filter_map(|r| r.disc).collect();
    assert_eq!(discs.len(), 2);
    assert!(discs.iter().all(|d| d.centre == [50e-3, 50e-3]));
    assert!((discs[1].radius - shearband_core::presets::TIP_RADIUS).abs() < 1e-15);
}

/// Each bad input gives exit code 2 and a message that names the problem.
#[test]
fn bad_input_is_a_clear_error() {
    let d = tmp("bad");
    let good = ok(&bin().args(["preset", "smoke"]).output().unwrap());
    let cases: Vec<(&str, String, &str)> = vec![
        ("malformed", "dim = 2\nsize_mm = [1, 2".into(), "TOML"),
        (
            "unknown-key",
            format!("{good}\ncolour = 3\n"),
            "unknown field",
        ),
        (
            "negative-density",
            good.replace("density = 7830.0", "density = -1.0"),
            "material.density",
        ),
        (
            "poisson",
            good.replace("poisson = 0.3", "poisson = 0.5"),
            "material.poisson",
        ),
        (
            "zero-spacing",
            good.replace("spacing_mm = 1.0", "spacing_mm = 0.0"),
            "spacing",
        ),
        (
            "nan-end",
            good.replace("end_time_us = 3.0", "end_time_us = nan"),
            "end_time",
        ),
        (
            "slot-outside",
            good.replace("b_mm = [5.0, 5.0]", "b_mm = [50.0, 5.0]"),
            "slots[0]",
        ),
        (
            "bad-face",
            good.replace("face = \"xmin\"", "face = \"left\""),
            "boundaries[0].face",
        ),
        (
            "bc-outside",
            good.replace("range_mm = [0.0, 5.0]", "range_mm = [20.0, 30.0]"),
            "boundaries[0]",
        ),
        (
            "coarse",
            good.replace("spacing_mm = 1.0", "spacing_mm = 4.0"),
            "spacing",
        ),
        (
            "enforcement",
            good.replace("enforcement = \"projection\"", "enforcement = \"rows\""),
            "kernel.enforcement",
        ),
        (
            "long-array",
            good.replace("range_mm = [0.0, 5.0]", "range_mm = [0.0, 5.0, 9.0]"),
            "3 numbers where 2 are expected",
        ),
        (
            "endless",
            good.replace("end_time_us = 3.0", "end_time_us = 1e300"),
            "end_time",
        ),
        (
            "band-width",
            good.replace("[material]\n", "[material]\nband_width = -1e-4\n"),
            "material.band_width",
        ),
        (
            "band-length",
            good.replace("[material]\n", "[material]\nband_length = 0.5\n"),
            "material.band_length",
        ),
        (
            "band-both",
            good.replace(
                "[material]\n",
                "[material]\nband_length = 1e-3\nband_width = 1e-4\n",
            ),
            "material.band_length",
        ),
        (
            "nonlocal-m",
            good.replace("[material]\n", "[material]\nnonlocal_m = 0.5\n"),
            "material.nonlocal_m",
        ),
        (
            "cleavage-without-length",
            good.replace("[material]\n", "[material]\nsigma_cr_nl = 3e9\n"),
            "material.sigma_cr_nl",
        ),
        (
            "averaging-cell-without-length",
            good.replace("[material]\n", "[material]\nband_cell = 1e-3\n"),
            "material.band_cell",
        ),
    ];
    for (name, text, want) in cases {
        assert_ne!(text, good, "{name}: the edit did not apply");
        let p = d.join(format!("{name}.toml"));
        std::fs::write(&p, &text).unwrap();
        let o = bin().args(["check"]).arg(&p).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        assert!(
            err.contains(want) && err.contains(&format!("{name}.toml")),
            "{name}: {err}"
        );
        assert!(!err.contains("panicked"), "{name}: {err}");
    }
    // bad options and units
    for (args, want) in [
        (
            vec!["check", "smoke", "--velocity", "33 furlongs"],
            "--velocity",
        ),
        (vec!["check", "smoke", "--spacing=-1mm"], "spacing"),
        (
            vec!["check", "smoke", "--band-width=-0.1mm"],
            "--band-width",
        ),
        (
            vec!["check", "smoke", "--band-width", "2cm"],
            "--band-width",
        ),
        (
            vec!["check", "smoke", "--band-length", "5um"],
            "--band-length",
        ),
        (
            vec![
                "check",
                "smoke",
                "--band-length",
                "1mm",
                "--band-width",
                "0.1mm",
            ],
            "use one",
        ),
        (vec!["check", "smoke", "--nonlocal-m", "5"], "--nonlocal-m"),
        (
            vec!["check", "smoke", "--sigma-cr-nl", "3 bar"],
            "--sigma-cr-nl",
        ),
        (
            vec![
                "check",
                "smoke",
                "--band-length",
                "1mm",
                "--sigma-cr-nl=-3GPa",
            ],
            "--sigma-cr-nl",
        ),
        (
            vec!["check", "smoke", "--sigma-cr-nl", "3GPa"],
            "give one (--band-length",
        ),
        (
            vec![
                "check",
                "smoke",
                "--band-length",
                "1mm",
                "--band-cell",
                "2mm",
            ],
            "--band-cell",
        ),
        (
            vec![
                "check",
                "zrr",
                "--spacing",
                "2mm",
                "--refine",
                "4",
                "--band-length",
                "2mm",
                "--band-cell",
                "0.75mm",
            ],
            "material.band_cell",
        ),
        (
            vec!["check", "smoke", "--critical-strains", "0.04"],
            "--critical-strains",
        ),
        (
            vec!["check", "smoke", "--critical-strains", "0.04,1.5"],
            "at most 1",
        ),
        (
            vec!["check", "smoke", "--regularised", "--band-width", "0.1mm"],
            "use one",
        ),
        (vec!["check", "zrr", "--velocity=-5"], "above 0 m/s"),
        (vec!["check", "kalthoff", "--velocity", "0"], "above 0 m/s"),
        (
            vec!["sweep", "zrr", "--velocities=-5,10"],
            "must be above 0",
        ),
        (vec!["check", "nonsense"], "presets are"),
        (vec!["check", "smoke", "--dim", "4"], "--dim"),
        (
            vec!["check", "smoke", "--enforcement", "lagrange"],
            "--enforcement",
        ),
        (
            vec!["check", "smoke", "--bulk-viscosity", "2"],
            "bulk_viscosity",
        ),
        (vec!["check", "zrr", "--height", "30mm"], "60 mm to 1 m"),
        (
            vec!["check", "kalthoff", "--height", "200mm"],
            "zrr-fatigue presets",
        ),
        (vec!["check", "zrr", "--height", "tall"], "--height"),
        (vec!["bench", "--repeat", "0"], "--repeat"),
        (
            vec!["check", "smoke", "--dilation", "0.5"],
            "kernel.dilation",
        ),
        (vec!["check", "smoke", "--dt-safety", "3"], "dt_safety"),
        // 4e8 sites, ~1 TB: refused from the estimate, without counting the plan
        (
            vec![
                "run",
                "zrr",
                "--spacing",
                "0.005mm",
                "--out-dir",
                "/tmp/sb-too-fine",
            ],
            "too fine for this machine",
        ),
        (vec!["point", "--rate", "1e300/s"], "--rate × --dt"),
        (vec!["point", "--until", "1e9"], "steps"),
        (vec!["run", "smoke", "--ranks", "0"], "--ranks 0"),
        (
            vec![
                "run",
                "smoke",
                "--out-dir",
                "/tmp/sb-own",
                "--out",
                "/tmp/sb-own/history.csv",
            ],
            "own output files",
        ),
        (
            vec!["sweep", "smoke", "--velocities", "30,30"],
            "listed twice",
        ),
        (
            vec!["sweep", "smoke", "--velocities", "30,1e300"],
            "at most",
        ),
        (vec!["run", "smoke", "--vtu-every=-1us"], "--vtu-every"),
        (vec!["check", "smoke", "--dt-safety", "0"], "above 0"),
        (
            vec!["bench", "--peer-case", "1mm", "--dt-safety", "0"],
            "dt_safety",
        ),
        (
            vec!["bench", "--peer-case", "1mm", "--bulk-viscosity", "1.5"],
            "bulk_viscosity",
        ),
    ] {
        let o = bin().args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err}");
    }
    // a case path that is not a regular file (here a link to /dev/zero, which would be read
    // until memory ran out) is refused before it is read
    let zero = d.join("zero.toml");
    let _ = std::fs::remove_file(&zero);
    std::os::unix::fs::symlink("/dev/zero", &zero).unwrap();
    let o = bin().arg("check").arg(&zero).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("not a regular file") && err.contains("zero.toml"),
        "{err}"
    );
    // `check` still checks a case too big for this machine (it may be meant for a bigger
    // one), from the lattice estimate when counting would take long
    let o = ok(&bin()
        .args(["check", "zrr", "--spacing", "0.005mm"])
        .output()
        .unwrap());
    assert!(o.contains("valid") && o.contains("lattice estimate"), "{o}");
    // preset options with a case file would be ignored: an error instead
    let p = d.join("opts.toml");
    std::fs::write(&p, &good).unwrap();
    for opt in [["--dim", "3"], ["--refine", "4"], ["--layers", "2"]] {
        let o = bin().arg("check").arg(&p).args(opt).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{opt:?}: {err}");
        assert!(err.contains("options of the presets"), "{opt:?}: {err}");
    }
    // an accepted step that turns out unstable: the bench stops with the step's report
    // (exit 3), not a panic
    let o = bin()
        .args(["bench", "--peer-case", "1mm", "--dt-safety", "1.9"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(
        err.contains("bench run stopped") && !err.contains("panicked"),
        "{err}"
    );
    // `classify` on a directory that is not a run, or with a broken history: exit 2 and a
    // message with every one of `want`
    let run = d.join("not-a-run");
    std::fs::create_dir_all(&run).unwrap();
    let fails = |extra: &[&str], want: &[&str]| {
        let o = bin()
            .arg("classify")
            .arg(&run)
            .args(extra)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {err}");
        assert!(want.iter().all(|w| err.contains(w)), "{want:?}: {err}");
    };
    let write = |name: &str, text: &str| std::fs::write(run.join(name), text).unwrap();
    fails(&[], &["case.toml"]);
    write("case.toml", &good);
    write("events.csv", "time_us,kind,point,x_mm,y_mm,z_mm\n");
    write("history.csv", "time_us,band_cells\n0,0\n");
    fails(&[], &["history.csv", "band_length_mm"]);
    write(
        "history.csv",
        "time_us,band_cells,band_length_mm,tip_x_mm,tip_y_mm,peak_temperature_K\n0,0,0,5,x,293\n",
    );
    fails(&[], &["history.csv:2", "`x`"]);
    fails(&["--grow=-1mm"], &["--grow"]);
    fails(&["--near", "0"], &["--near"]);
    write(
        "events.csv",
        "time_us,kind,point,x_mm,y_mm,z_mm\n1.0,cleavage,3,nan,1,0\n",
    );
    fails(&[], &["events.csv:2", "not finite"]);
    // a spacing too fine for the machine's memory: a clear error with the size, no attempt
    let o = bin()
        .args(["run", "zrr", "--spacing", "0.01mm", "-q", "--out-dir"])
        .arg(d.join("huge"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("GiB") && err.contains("too fine"), "{err}");
    // an unwritable output directory
    let o = bin()
        .args([
            "run",
            "smoke",
            "-q",
            "--out-dir",
            "/proc/shearband-cannot-write",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(3));
    assert!(String::from_utf8_lossy(&o.stderr).contains("/proc/shearband-cannot-write"));
}

#[test]
fn point_driver_writes_a_history() {
    let d = tmp("point");
    let p = d.join("p.csv");
    let o = ok(&bin()
        .args([
            "point",
            "--path",
            "simple-shear",
            "--rate",
            "1e4/s",
            "--until",
            "0.3",
            "--no-failure",
            "--csv",
        ])
        .arg(&p)
        .output()
        .unwrap());
    assert!(o.contains("rows written"));
    let text = std::fs::read_to_string(&p).unwrap();
    let last: Vec<f64> = text
        .lines()
        .last()
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    assert!((last[1] - 0.3).abs() < 1e-3, "strain {}", last[1]);
    assert!(last[9] > 293.0 + 50.0, "adiabatic heating: T = {}", last[9]);
}

#[test]
fn sweep_writes_table_json_and_figure() {
    let d = tmp("sweep");
    let out = ok(&bin()
        .args([
            "sweep",
            "smoke",
            "--velocities",
            "40..80/20",
            "--jobs",
            "2",
            "--find-transition",
            "2",
            "--out-dir",
        ])
        .arg(&d)
        .output()
        .unwrap());
    assert!(out.contains("velocity_m_s"), "{out}");
    let csv = std::fs::read_to_string(d.join("sweep.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert_eq!(rows.len(), 3, "{csv}");
    for (r, v) in rows.iter().zip(["40", "60", "80"]) {
        assert!(r.starts_with(&format!("{v},")), "{r}");
    }
    let j = json(&d.join("sweep.json"));
    assert_eq!(j["runs"].as_array().unwrap().len(), 3);
    // each reported change joins two runs with those outcomes
    assert!(j["monotonic"].is_boolean(), "{j}");
    let outcome_at = |v: f64| {
        j["runs"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["velocity_m_s"].as_f64() == Some(v))
            .map(|r| r["outcome"].clone())
    };
    for c in j["changes"].as_array().unwrap() {
        assert_ne!(c["from"], c["to"], "{c}");
        assert_eq!(
            outcome_at(c["from_m_s"].as_f64().unwrap()),
            Some(c["from"].clone())
        );
        assert_eq!(
            outcome_at(c["to_m_s"].as_f64().unwrap()),
            Some(c["to"].clone())
        );
    }
    assert!(
        std::fs::read_to_string(d.join("sweep.svg"))
            .unwrap()
            .matches("<polyline")
            .count()
            >= 6
    );
    for bad in ["40..20/5", "1..2/0", "a,b", "10..20"] {
        let o = bin()
            .args(["sweep", "smoke", "--velocities", bad])
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{bad}");
    }
}

/// A disk that fills up during a run: the run stops at that output step with exit code 3 and
/// a message, and the MCAP log, the CSV histories and the summary are still closed and
/// valid (from the reserve). A real full filesystem: a 9 MiB tmpfs in a private mount
/// namespace (needs root and `unshare`, as on the CI machine; elsewhere the test says it
/// did not run). The zrr case at 2 mm writes ~0.2 MiB per output step with a snapshot at
/// every microsecond, so the disk fills around 25 µs of the 60 µs asked for.
#[test]
fn full_disk_stops_the_run_and_keeps_the_log_valid() {
    let root = std::process::Command::new("id")
        .arg("-u")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
        .unwrap_or(false);
    let unshare = std::process::Command::new("unshare")
        .arg("--version")
        .output()
        .is_ok();
    if !(root && unshare) {
        eprintln!("full_disk test NOT RUN: needs root and unshare for a private tmpfs");
        return;
    }
    let d = tmp("full");
    let mnt = d.join("mnt");
    let keep = d.join("keep");
    std::fs::create_dir_all(&mnt).unwrap();
    let exe = env!("CARGO_BIN_EXE_shearband");
    let script = format!(
        "mount -t tmpfs -o size=9m tmpfs {m} || exit 90
{exe} run zrr --spacing 2mm --end 60us --vtu-every 1us --out-dir {m}/r -q > {k}.out 2> {k}.err
echo $? > {k}.rc
{exe} info {m}/r/run.mcap > {k}.info 2>&1
cp -r {m}/r {k}",
        m = mnt.display(),
        k = keep.display()
    );
    let o = std::process::Command::new("unshare")
        .args(["-m", "sh", "-c", &script])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let read = |ext: &str| std::fs::read_to_string(format!("{}.{ext}", keep.display())).unwrap();
    assert_eq!(read("rc").trim(), "3", "exit code; stderr: {}", read("err"));
    let err = read("err");
    assert!(err.contains("disk is full"), "{err}");
    // the log is finished: its summary section is readable and its last line says why
    let info = read("info");
    assert!(info.contains("the disk is full"), "{info}");
    let sim_t: f64 = info
        .lines()
        .find_map(|l| l.strip_prefix("simulated time: "))
        .and_then(|l| l.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("{info}"));
    assert!(sim_t > 1.0 && sim_t < 59.0, "stopped at {sim_t} us");
    // the history is complete up to the same output step, and the summary is written
    let last = last_history_time(&keep);
    assert!(
        (last - sim_t).abs() < 0.01,
        "history ends at {last}, log at {sim_t}"
    );
    let summary = std::fs::read_to_string(keep.join("summary.json")).unwrap();
    assert!(summary.contains("\"disk full\""), "{summary}");
    // the reserve is gone
    assert!(!keep.join(".shearband-reserve").exists());
    // every snapshot kept is whole (the one that did not fit was removed)
    for e in std::fs::read_dir(&keep).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "vtu") {
            let t = std::fs::read_to_string(&p).unwrap();
            assert!(t.trim_end().ends_with("</VTKFile>"), "{}", p.display());
        }
    }
}

/// A 3D run also writes `layers.csv` (mid-plane and free-surface band fronts) and the
/// surface temperature map; the layers' peak temperatures are bounded by the run's peak.
#[test]
fn three_d_run_writes_layer_histories() {
    let d = tmp("run3d");
    ok(&bin()
        .args(["run", "smoke", "--dim", "3", "-q", "--no-mcap", "--out-dir"])
        .arg(&d)
        .output()
        .unwrap());
    let s = json(&d.join("summary.json"));
    let peak = s["peak_temperature_K"].as_f64().unwrap() - 293.0;
    let csv = std::fs::read_to_string(d.join("layers.csv")).unwrap();
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(head[0], "time_us");
    assert_eq!(head.len(), 7);
    let mut rows = 0;
    for l in lines {
        let f: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        assert_eq!(f.len(), 7);
        // layer peaks are at most the run's peak (cell averages of point values), and >= 0
        for v in [f[3], f[4]] {
            assert!((0.0..=peak + 1e-6).contains(&v) || v.abs() < 1e-3, "{l}");
        }
        rows += 1;
    }
    assert!(rows >= 6);
    for png in ["temperature.png", "temperature_surface.png"] {
        let b = std::fs::read(d.join(png)).unwrap();
        assert_eq!(&b[1..4], b"PNG");
    }
    let svg = std::fs::read_to_string(d.join("layers.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("free surface"));
    // and it can be redrawn from layers.csv alone
    std::fs::remove_file(d.join("layers.svg")).unwrap();
    ok(&bin().arg("layers").arg(&d).output().unwrap());
    assert!(std::fs::read_to_string(d.join("layers.svg"))
        .unwrap()
        .contains("mid-plane"));
}

/// A closed stdout (`shearband ... | head`) ends the program quietly, never with a panic.
#[test]
fn closed_stdout_is_not_a_panic() {
    for args in [vec!["preset", "zrr"], vec!["--help"]] {
        let mut child = bin()
            .args(&args)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take()); // the reader goes away before the first line
        let o = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(
            matches!(o.status.code(), Some(0) | Some(141)),
            "{args:?}: {:?}",
            o.status
        );
    }
}

/// `compare`: a run against itself differs by exactly 0; a window that pairs nothing is a
/// clear error (exit 2), not a NaN.
#[test]
fn compare_same_run_and_empty_window() {
    let d = tmp("compare");
    let a = d.join("a");
    ok(&bin()
        .args([
            "run",
            "smoke",
            "--quiet",
            "--no-mcap",
            "--no-plots",
            "--vtu-every",
            "1us",
        ])
        .arg("--out-dir")
        .arg(&a)
        .output()
        .unwrap());
    let out = ok(&bin()
        .args(["compare", "--time", "2us"])
        .arg(&a)
        .arg(&a)
        .output()
        .unwrap());
    assert!(out.contains("RMS difference 0.0000e0"), "{out}");
    let o = bin()
        .args(["compare", "--time", "2us", "--window", "500,500,600,600"])
        .arg(&a)
        .arg(&a)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("no particle of") && !err.contains("NaN"),
        "{err}"
    );
}

/// Ctrl-C in a split run: the parts agree to stop, the histories are complete up to the
/// interruption and the summary says so (exit 130).
#[test]
fn ctrl_c_stops_a_split_run_cleanly() {
    let d = tmp("sigint-split");
    let child = bin()
        .args([
            "run",
            "zrr",
            "--spacing",
            "0.5mm",
            "-q",
            "--vtu-every",
            "0",
            "--ranks",
            "2",
            "--out-dir",
        ])
        .arg(&d)
        .spawn()
        .unwrap();
    signal_when_stepping(child, &d, "-INT");
    let s = json(&d.join("summary.json"));
    assert_eq!(s["stop"], "interrupted");
    let t = s["time_us"].as_f64().unwrap();
    assert!(t < 100.0, "{t}");
    // the last history row is the interruption's
    let last = last_history_time(&d);
    assert!((last - t).abs() < 1e-6, "{last} vs {t}");
}

/// A run loaded by a projectile writes the contact's columns, its summary entry and its log
/// channel: the face moves with the rod's front while in contact (the contact solve sets both
/// to one velocity), at a fraction of V between the equal-impedance V/2 and V
/// (docs/model.md#impact-estimates: ≈ 0.85 V for the default rod on the zrr face).
#[test]
fn projectile_run_writes_the_contact() {
    let d = tmp("projectile");
    ok(&bin()
        .args([
            "run",
            "zrr",
            "--spacing",
            "2mm",
            "--velocity",
            "30",
            "--loading",
            "projectile",
            "--end",
            "6us",
            "-q",
            "--vtu-every",
            "0",
            "--out-dir",
        ])
        .arg(&d)
        .output()
        .unwrap());
    let h = std::fs::read_to_string(d.join("history.csv")).unwrap();
    let mut lines = h.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| {
        head.iter()
            .position(|c| *c == n)
            .unwrap_or_else(|| panic!("{n}"))
    };
    let (cf, cv, cr, on) = (
        col("contact_force_N"),
        col("face_velocity_m_s"),
        col("rod_front_velocity_m_s"),
        col("in_contact"),
    );
    let last: Vec<f64> = lines
        .last()
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert_eq!(last[on], 1.0, "in contact at 6 µs");
    assert!(last[cf] > 0.0, "compressive contact force {}", last[cf]);
    assert!(
        (last[cv] - last[cr]).abs() < 1e-6 * 30.0,
        "{} vs {}",
        last[cv],
        last[cr]
    );
    assert!(
        last[cv] > 15.0 && last[cv] < 30.0,
        "face at {} m/s",
        last[cv]
    );
    let s = json(&d.join("summary.json"));
    let p = &s["projectile"];
    assert_eq!(p["length_mm"].as_f64(), Some(119.0));
    assert_eq!(p["contact_starts_us"].as_array().unwrap().len(), 1);
    assert!(p["contact_ends_us"].as_array().unwrap().is_empty());
    if !common::have(
        "Python's mcap",
        python(),
        &["-c", "import mcap"],
        "the /projectile count",
    ) {
        return;
    }
    let o = Command::new(python())
        .args([
            "-c",
            "import sys\nfrom mcap.reader import make_reader\nr = make_reader(open(sys.argv[1], 'rb'))\nprint(sum(1 for _, c, _ in r.iter_messages() if c.topic == '/projectile'))",
        ])
        .arg(d.join("run.mcap"))
        .output()
        .expect("python with the `mcap` package (scripts/test-all.sh makes .venv)");
    let n: usize = ok(&o).trim().parse().unwrap();
    assert!(n >= 6, "{n} /projectile messages");
    check_mcap(&d);
}

/// `bands` draws several runs' band histories on one figure, one legend entry per run; a
/// label list of the wrong length is bad input.
#[test]
fn bands_overlays_runs() {
    let d = tmp("bands");
    let (a, b) = (d.join("a"), d.join("b"));
    for (dir, v) in [(&a, "40"), (&b, "60")] {
        ok(&bin()
            .args([
                "run",
                "smoke",
                "-q",
                "--no-mcap",
                "--vtu-every",
                "0",
                "--velocity",
                v,
            ])
            .arg("--out-dir")
            .arg(dir)
            .output()
            .unwrap());
    }
    let out = d.join("bands.svg");
    ok(&bin()
        .arg("bands")
        .args([&a, &b])
        .args(["--labels", "slow run,fast run", "--out"])
        .arg(&out)
        .output()
        .unwrap());
    let svg = std::fs::read_to_string(&out).unwrap();
    assert!(
        svg.starts_with("<svg") || svg.contains("<svg"),
        "not an SVG"
    );
    assert!(svg.contains("slow run") && svg.contains("fast run"));
    let o = bin()
        .arg("bands")
        .args([&a, &b])
        .args(["--labels", "one"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("1 labels for 2 runs"));
}

/// A grid sweep runs every height × loading × velocity into its own directory, with the
/// case of that cell, and tabulates and maps them; an unknown loading is bad input.
#[test]
fn grid_sweep_runs_every_cell() {
    let d = tmp("grid");
    let o = bin()
        .args(["sweep", "zrr", "--spacing", "4mm", "--end", "10us"])
        .args(["--velocities", "30", "--heights", "100mm,150mm"])
        .args(["--loadings", "clamp,projectile", "--jobs", "2", "--out-dir"])
        .arg(&d)
        .output()
        .unwrap();
    ok(&o);
    let grid = std::fs::read_to_string(d.join("grid.csv")).unwrap();
    let rows: Vec<&str> = grid.lines().collect();
    assert!(
        rows[0].starts_with("loading,height_mm,velocity_m_s,outcome"),
        "{grid}"
    );
    assert_eq!(rows.len(), 5, "{grid}");
    for (cell, h, rod) in [
        ("h100-clamp", 100.0, false),
        ("h150-clamp", 150.0, false),
        ("h100-projectile", 100.0, true),
        ("h150-projectile", 150.0, true),
    ] {
        let case = std::fs::read_to_string(d.join(cell).join("v30/case.toml")).unwrap();
        assert_eq!(case.contains("[projectile]"), rod, "{cell}");
        let spec = shearband_cli::case::CaseFile::parse(&case)
            .unwrap()
            .to_spec()
            .unwrap();
        assert!((spec.size[1] * 1e3 - h).abs() < 1e-9, "{cell}");
        // the sweep's velocity reaches the rod too (the preset's own is 33 m/s)
        assert_eq!(spec.impact_velocity(), 30.0, "{cell}");
        assert_eq!(
            spec.projectile.map(|p| p.velocity),
            rod.then_some(30.0),
            "{cell}"
        );
        let loading = cell.split('-').nth(1).unwrap();
        assert!(
            rows.iter()
                .any(|r| r.starts_with(&format!("{loading},{h},30,"))),
            "{grid}"
        );
    }
    let map = std::fs::read_to_string(d.join("map.svg")).unwrap();
    assert!(map.contains("clamp") && map.contains("projectile") && map.contains("undecided"));
    let o = bin()
        .args([
            "sweep",
            "zrr",
            "--spacing",
            "4mm",
            "--loadings",
            "hammer",
            "--out-dir",
        ])
        .arg(&d)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("allowed are clamp, release and projectile")
    );
}

/// A regularised band shorter than 4 cells on the band path warns that it is under-resolved,
/// and summary.json reports ℓ and ℓ/h (and the strength of cleavage with a length).
#[test]
fn an_under_resolved_band_length_warns() {
    let d = tmp("nl-warn");
    let o = bin()
        .args([
            "run",
            "smoke",
            "--band-length",
            "1mm",
            "--sigma-cr-nl",
            "3GPa",
            "--end",
            "0.5us",
            "-q",
            "--out-dir",
        ])
        .arg(&d)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("under the 4 it needs"), "{err}");
    let s = json(&d.join("summary.json"));
    assert_eq!(s["regularisation_length_mm"].as_f64(), Some(1.0));
    let r = s["regularisation_length_over_h"].as_f64().unwrap();
    assert!(r > 0.0 && r < 4.0, "{r}");
    assert_eq!(s["sigma_cr_nl_gpa"].as_f64(), Some(3.0));
}

/// `--regularised` names the convergence study's model (docs/model.md, "The regularised
/// model, named"): ℓ = 1 mm, m = 2, critical strains 0.34 × the paper's 0.04 / 0.30, σ_nl
/// 1.702 GPa; an option given beside it wins.
/// `--implicit-above N` writes the implicit step's threshold into the case; without it the
/// case file has no such line (the sub-steps everywhere, the default's bits); a value that is
/// not a count is refused with the flag's name.
#[test]
fn the_implicit_step_option_is_written_to_the_case_and_checked() {
    let o = bin()
        .args(["preset", "zrr", "--implicit-above", "4"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("\nimplicit_above = 4\n"));
    let o = bin().args(["preset", "zrr"]).output().unwrap();
    assert!(!String::from_utf8_lossy(&o.stdout).contains("implicit_above"));
    for bad in ["-1", "2.5", "many"] {
        let o = bin()
            .args(["preset", "zrr", &format!("--implicit-above={bad}")])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{bad}: {err}");
        assert!(err.contains("--implicit-above"), "{bad}: {err}");
    }
}

#[test]
fn the_regularised_option_sets_the_named_model_and_its_options_win() {
    let o = bin()
        .args(["preset", "zrr", "--regularised", "--nonlocal-m", "3"])
        .output()
        .unwrap();
    let toml = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let field = |k: &str| -> f64 {
        toml.lines()
            .find_map(|l| l.strip_prefix(&format!("{k} = ")))
            .unwrap_or_else(|| panic!("{k} in\n{toml}"))
            .parse()
            .unwrap()
    };
    assert_eq!(field("band_length"), 1e-3);
    assert_eq!(field("nonlocal_m"), 3.0, "--nonlocal-m wins");
    assert_eq!(field("eps1"), 0.0136);
    assert_eq!(field("eps2"), 0.102);
    assert_eq!(field("sigma_cr_nl"), 1.702e9);
    let o = bin()
        .args(["preset", "zrr", "--critical-strains", "0.02,0.2"])
        .output()
        .unwrap();
    let toml = String::from_utf8_lossy(&o.stdout);
    assert!(
        toml.contains("eps1 = 0.02\n") && toml.contains("eps2 = 0.2\n"),
        "{toml}"
    );
    assert!(
        !toml.contains("band_length"),
        "the local model stays: {toml}"
    );
}
