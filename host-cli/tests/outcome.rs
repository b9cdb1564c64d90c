//! Reduced `zrr` runs decide by themselves, end to end (issues 5 and 31).
//!
//! 37 m/s on the 1 mm plate with the band-path strip refined 4× (graded: 0.5 mm, then 0.25 mm
//! along the band path; 23.5 k particles): the band runs through the plate at ~98 µs, the
//! paper's outcome (docs/validation.md). It takes ~2.5 min on one core. 35 m/s on the same
//! plate mode-switches at ~61 µs. Every bound below is a physical one from `docs/model.md`,
//! not these runs' own numbers.

use std::path::PathBuf;
use std::process::Command;

/// P-wave arrival at the 50 mm notch tip: l / c_d = 50 mm / 5864 m/s (docs/model.md#wave-speeds).
const FIRST_WAVE_AT_TIP_US: f64 = 8.5;
/// Shear wave speed c_s = √(G/ρ) of the C-300 constants (docs/model.md#wave-speeds): the paper's
/// bands stay below it (docs/model.md#what-the-paper-reports: up to ≈ 2 km/s).
const C_S: f64 = 3134.0;
/// Initial temperature (docs/model.md#material-constants).
const T0: f64 = 293.0;

/// Runs the reduced `zrr` case (1 mm, the band-path strip refined 4×, one thread, until
/// decided or `end`) at `velocity` with only `summary.json`, history and events written, and
/// returns its directory and summary.
fn reduced_zrr(tag: &str, velocity: &str, end: &str) -> (PathBuf, serde_json::Value) {
    zrr_with(tag, velocity, end, &["--refine", "4"])
}

/// [`reduced_zrr`] with the options `extra` in place of the 4× strip.
fn zrr_with(tag: &str, velocity: &str, end: &str, extra: &[&str]) -> (PathBuf, serde_json::Value) {
    zrr_on(tag, velocity, end, "1", extra)
}

/// [`zrr_with`] on `threads` threads (the same bits for any count).
fn zrr_on(
    tag: &str,
    velocity: &str,
    end: &str,
    threads: &str,
    extra: &[&str],
) -> (PathBuf, serde_json::Value) {
    let d = std::env::temp_dir().join(format!("shearband-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_shearband"))
        .args([
            "run",
            "zrr",
            "--velocity",
            velocity,
            "--spacing",
            "1mm",
            "--end",
            end,
            "--stop-when-decided",
            "--threads",
            threads,
            "-q",
            "--no-mcap",
            "--no-plots",
            "--vtu-every",
            "0",
        ])
        .args(extra)
        .arg("--out-dir")
        .arg(&d)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "exit {:?}\n{}",
        o.status,
        String::from_utf8_lossy(&o.stderr)
    );
    let s =
        serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap();
    (d, s)
}

#[test]
fn reduced_zrr_at_37_m_s_penetrates() {
    let (d, s) = reduced_zrr("outcome", "37", "140us");
    // the paper's and the experiment's outcome at 37 m/s (docs/model.md#what-the-paper-reports)
    assert_eq!(s["outcome"], "penetrates", "{s}");
    assert_eq!(s["stop"], "decided", "decided before the end time: {s}");
    // the band reached the far edge (x = 100 mm) within a few spacings
    let tip_x = s["band_tip_mm"][0].as_f64().unwrap();
    assert!(tip_x >= 99.0, "band tip at x = {tip_x} mm");
    // it starts only after the first wave has reached the notch tip
    let t_init = s["band_initiation_us"].as_f64().unwrap();
    assert!(t_init > FIRST_WAVE_AT_TIP_US, "initiation at {t_init} µs");
    // it runs at the paper's order of speed (1-2 km/s), below the shear wave speed
    let v = s["peak_band_speed_m_s"].as_f64().unwrap();
    assert!(v > 500.0 && v < C_S, "peak band speed {v} m/s");
    // heated by hundreds of K (docs/model.md#what-the-paper-reports: several hundred K, an
    // estimate)
    let rise = s["peak_temperature_K"].as_f64().unwrap() - T0;
    assert!((100.0..1300.0).contains(&rise), "peak rise {rise} K");

    // `shearband classify` replays the written history and events through the tracker: the
    // run's own classification, up to the files' rounding (0.1 µm, 1 ps)
    let o = Command::new(env!("CARGO_BIN_EXE_shearband"))
        .arg("classify")
        .arg(&d)
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let decided = s["decided_at_us"].as_f64().unwrap();
    assert!(
        out.contains(&format!(
            "outcome     penetrates (decided at {decided:.1} us)"
        )),
        "{out}"
    );
    let peak = out
        .split("peak speed ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|v| v.parse::<f64>().ok())
        .expect("peak speed in the replay");
    assert!(
        (peak - v).abs() <= 1.0,
        "replay peak {peak} m/s, run {v} m/s"
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// The reduced case's ligament: the notch tip at x = 50 mm, the far edge at 100 mm.
const LIGAMENT_MM: f64 = 50.0;

/// A reduced `zrr` run that decides a mode switch by itself (issue 31): 35 m/s on the same
/// 1 mm plate with the 4× strip. Its band arrests in the ligament and a cleavage crack starts
/// at the arrested tip and grows away from the band's line (docs/validation.md, "The
/// failure-mode map"; about 1 min on one core). The experiment's 35 m/s band penetrates: this
/// is the reduced model's outcome, not the paper's, and the bounds below are those of a mode
/// switch (docs/model.md#outcomes: the band arrested, a crack near its tip that grows), not this
/// run's numbers.
#[test]
fn reduced_zrr_at_35_m_s_mode_switches() {
    let (d, s) = reduced_zrr("outcome-ms", "35", "100us");
    assert_mode_switch(&s);
    let _ = std::fs::remove_dir_all(&d);
}

/// The bounds of a decided mode switch (docs/model.md#outcomes), not a run's own numbers: the
/// band started after the first wave reached the notch tip, ran below c_s and stopped well
/// inside the ligament, and a crack at its tip grew off its line.
fn assert_mode_switch(s: &serde_json::Value) {
    assert_eq!(s["outcome"], "mode-switch", "{s}");
    assert_eq!(s["stop"], "decided", "decided before the end time: {s}");
    let f = |k: &str| s[k].as_f64().unwrap_or_else(|| panic!("{k} in {s}"));
    let xy = |k: &str, i: usize| s[k][i].as_f64().unwrap_or_else(|| panic!("{k} in {s}"));
    // the band started after the first wave reached the notch tip, ran below c_s, and stopped
    // well inside the ligament
    assert!(f("band_initiation_us") > FIRST_WAVE_AT_TIP_US, "{s}");
    assert!(f("peak_band_speed_m_s") < C_S, "{s}");
    let length = f("band_length_mm");
    assert!(
        length > 1.0 && length < 0.8 * LIGAMENT_MM,
        "band length {length} mm"
    );
    // the deciding crack starts at the band's tip (within 3 mm: a few spacings of the strip's
    // 0.25 mm, docs/model.md#outcomes)...
    let (tx, ty) = (xy("band_tip_mm", 0), xy("band_tip_mm", 1));
    let (cx, cy) = (xy("deciding_crack_at_mm", 0), xy("deciding_crack_at_mm", 1));
    let dist = ((cx - tx).powi(2) + (cy - ty).powi(2)).sqrt();
    assert!(dist <= 3.0, "crack {dist} mm from the band tip: {s}");
    // ... and runs off the band's line, by tens of degrees (docs/model.md#what-the-paper-reports:
    // the kink at an arrested tip is expected to be tens of degrees). The tracker now requires
    // it (docs/model.md#outcomes); here it is also read from +x, along which the band runs.
    let kink = f("crack_kink_deg");
    assert!(
        (30.0..=150.0).contains(&kink),
        "crack {kink} deg off the band"
    );
    let angle = f("crack_angle_deg");
    assert!(
        angle.abs() >= 30.0 && angle.abs() <= 150.0,
        "crack at {angle} deg"
    );
    assert!(f("crack_reach_mm") > 0.5, "{s}");
}

/// The end of the clamp's hold (the zrr preset's `hold_until_us`, docs/model.md#loadings):
/// from then the impact segment is held still and sends a tensile wave into the plate.
const CLAMP_AT_US: f64 = 47.0;
/// Dilatational wave speed c_d of the C-300 constants (docs/model.md#wave-speeds).
const C_D_MM_PER_US: f64 = 5.864;

/// The regularised band at half its length (ℓ = 0.5 mm, each constant by the rule that gave
/// the 1 mm ones: docs/model.md, "The regularised model, named"), 35 m/s on the 1 mm plate
/// with the band-path strip refined 8× (0.125 mm, ℓ/h = 4): the cheapest mode switch the
/// regularised model has found (docs/validation.md, "The transition's sensitivity to ℓ"; at
/// ℓ = 1 mm none comes above 0.0625 mm). Beside the bounds of any mode switch, its crack is the
/// clamp's: it cannot start before the front of the clamp's tensile wave reaches the tip's x.
#[test]
fn reduced_regularised_zrr_at_half_length_and_35_m_s_mode_switches() {
    let (d, s) = zrr_with("outcome-reg-ms", "35", "100us", &half_length("8"));
    assert_mode_switch(&s);
    let start = s["deciding_crack_us"].as_f64().unwrap();
    let x = s["deciding_crack_at_mm"][0].as_f64().unwrap();
    let front = CLAMP_AT_US + x / C_D_MM_PER_US;
    assert!(
        start > front,
        "crack at {start} µs before the clamp's front reaches x = {x} mm at {front} µs"
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// The regularised model at half its length on the strip refined `refine`× (see
/// [`reduced_regularised_zrr_at_half_length_and_35_m_s_mode_switches`]).
fn half_length(refine: &str) -> [&str; 9] {
    [
        "--refine",
        refine,
        "--regularised",
        "--band-length",
        "0.5mm",
        "--critical-strains",
        "0.0168,0.126",
        "--sigma-cr-nl",
        "2.4074GPa",
    ]
}

/// The finer twin of [`reduced_regularised_zrr_at_half_length_and_35_m_s_mode_switches`]:
/// the same cell at 0.0625 mm (ℓ/h = 8, 252 564 particles) **penetrates** (87.0 µs): its band
/// runs farther before it pauses, and runs past the crack at its paused tip
/// (docs/validation.md, "ℓ/2 at 0.0625 mm"). The experiment's outcome at 35 m/s, and the
/// bounds of [`reduced_zrr_at_37_m_s_penetrates`]. About 77 min on two threads:
/// `cargo test --release -p shearband-cli --test outcome -- --ignored half_length`.
#[test]
#[ignore = "about 77 min on two threads"]
fn reduced_regularised_zrr_at_half_length_and_35_m_s_penetrates_at_0_0625_mm() {
    let (d, s) = zrr_on("outcome-reg-ms16", "35", "120us", "2", &half_length("16"));
    assert_penetrates(&d, &s);
    let _ = std::fs::remove_dir_all(&d);
}

/// The regularised model (`--regularised`, docs/model.md "The regularised band") on the
/// reduced plate: 37 m/s penetrates, the paper's and the experiment's outcome, and what the
/// same model gives on the strip refined 8× (0.125 mm; `reduced_regularised_zrr_at_37_m_s_
/// penetrates_at_0_125_mm`, ignored here: docs/validation.md, "First convergence pairs of the
/// candidate model"). The bounds are the physical ones of [`reduced_zrr_at_37_m_s_penetrates`].
/// About 2.7 min on one core.
///
/// At its own length (ℓ = 1 mm) the regularised model has no reduced mode switch to test
/// beside it: at 0.25 and 0.125 mm its 100 mm plate decides nothing but penetrations (40 and
/// 45 m/s with the clamp at 0.25 mm, 33, 37 and 45 m/s at 0.125 mm); the other cells stay
/// undecided at 120 µs (docs/validation.md). Its one mode switch is at 0.0625 mm (37 m/s,
/// hours of two cores); the cheapest the model has is at half the length
/// ([`reduced_regularised_zrr_at_half_length_and_35_m_s_mode_switches`]).
#[test]
fn reduced_regularised_zrr_at_37_m_s_penetrates() {
    regularised_penetrates("4", "outcome-reg");
}

/// [`reduced_regularised_zrr_at_37_m_s_penetrates`] at 0.125 mm along the band path (69 k
/// particles, about 10 min on one core): `cargo test --release -p shearband-cli --test
/// outcome -- --ignored`.
#[test]
#[ignore = "about 10 min on one core"]
fn reduced_regularised_zrr_at_37_m_s_penetrates_at_0_125_mm() {
    regularised_penetrates("8", "outcome-reg8");
}

fn regularised_penetrates(refine: &str, tag: &str) {
    let (d, s) = zrr_with(tag, "37", "140us", &["--refine", refine, "--regularised"]);
    assert_penetrates(&d, &s);
    let _ = std::fs::remove_dir_all(&d);
}

/// The bounds of a regularised run that penetrates (run directory `d`, summary `s`).
fn assert_penetrates(d: &std::path::Path, s: &serde_json::Value) {
    assert_eq!(s["outcome"], "penetrates", "{s}");
    assert_eq!(s["stop"], "decided", "decided before the end time: {s}");
    let f = |k: &str| s[k].as_f64().unwrap_or_else(|| panic!("{k} in {s}"));
    let tip_x = s["band_tip_mm"][0].as_f64().unwrap();
    assert!(tip_x >= 99.0, "band tip at x = {tip_x} mm");
    assert!(f("band_initiation_us") > FIRST_WAVE_AT_TIP_US, "{s}");
    // The bound is a running tip's. The last 3 mm of ligament (the tracker's `near`) fail
    // as a whole, all within one output interval (at 0.25 mm: 3.6 mm between 103 and 104 µs,
    // every point by its band test), and the length's slope over that is the collapse's, not
    // a tip's speed (3986 m/s there; docs/validation.md, "A fully softened point turns
    // fluid"). So the speed is bounded while the tip is short of it, read from the history;
    // the summary's peak leaves that collapse out too, with a cut `edge` tighter (the samples
    // within `near` of the penetration line, itself `edge` short of the far edge:
    // docs/model.md#outcomes).
    let near_mm = shearband_core::TrackParams::default().near * 1e3;
    let v = running_tip_peak_speed(d, 100.0 - near_mm);
    assert!(
        v > 500.0 && v < C_S,
        "peak band speed {v} m/s short of the edge"
    );
    let peak = f("peak_band_speed_m_s");
    assert!(
        peak > 500.0 && peak < C_S,
        "summary's peak band speed {peak} m/s"
    );
}

/// The largest tracked tip speed in `history.csv` of run `d` while the tip is at
/// `x ≤ x_max` mm.
fn running_tip_peak_speed(d: &std::path::Path, x_max: f64) -> f64 {
    let h = std::fs::read_to_string(d.join("history.csv")).unwrap();
    let mut lines = h.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| head.iter().position(|c| *c == n).unwrap();
    let (x, v) = (col("tip_x_mm"), col("tip_speed_m_s"));
    lines
        .map(|l| {
            l.split(',')
                .map(|c| c.parse::<f64>().unwrap())
                .collect::<Vec<_>>()
        })
        .filter(|r| r[x] <= x_max)
        .map(|r| r[v])
        .fold(0.0, f64::max)
}
