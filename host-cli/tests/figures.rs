//! Every figure kind, drawn from small plates with synthetic fields (a hot band, eroded
//! cells, a tracked tip) or synthetic histories, and from a smoke run of the binary: the PNG
//! maps must decode at a readable size with the colour map, the crack and impact colours in
//! them; the SVG charts must parse and carry their title and axis labels as text.
//!
//! Set `SHEARBAND_FIGURES_DIR` to keep the figures there for a look
//! (`SHEARBAND_FIGURES_DIR=/tmp/figs cargo test --release -p shearband-cli --test figures`).

use shearband_cli::plot::{self, RunLabel};
use shearband_cli::records::fields::{particle_fields, Layer, ParticleFields};
use shearband_cli::studies::profile::{Profile, Profiles};
use shearband_cli::Buffers;
use shearband_core::presets::{preset, PresetOptions};
use shearband_core::{BandTracker, Scene, Sim, TrackParams};
use std::collections::HashSet;
use std::path::PathBuf;
use std::process::Command;

/// The crack (eroded cells) and impacted-edge colours of the maps.
const CRACK: [u8; 3] = [230, 20, 60];
const IMPACT: [u8; 3] = [255, 140, 0];

/// Keep a figure in `SHEARBAND_FIGURES_DIR`, if set.
fn keep(name: &str, bytes: &[u8]) {
    if let Some(d) = std::env::var_os("SHEARBAND_FIGURES_DIR").map(PathBuf::from) {
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join(name), bytes).unwrap();
    }
}

fn label() -> RunLabel<'static> {
    RunLabel {
        case: "zrr",
        velocity: 33.0,
        outcome: "mode switch",
        stop: None,
    }
}

/// Decoded RGB8 pixels and the size of a PNG.
fn decode(bytes: &[u8]) -> (Vec<u8>, u32, u32) {
    let dec = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut r = dec.read_info().unwrap();
    let mut buf = vec![0; r.output_buffer_size()];
    let info = r.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf.truncate(info.buffer_size());
    (buf, info.width, info.height)
}

/// Checks a map PNG and returns its width.
fn check_map(bytes: &[u8], name: &str, cracks: bool) -> u32 {
    keep(name, bytes);
    let (px, w, h) = decode(bytes);
    assert!(w >= 1000 && h >= 700, "{name}: {w} × {h}");
    let pixels: Vec<[u8; 3]> = px.chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
    let distinct: HashSet<[u8; 3]> = pixels.iter().copied().collect();
    // the colour map's gradient plus anti-aliased text
    assert!(distinct.len() > 300, "{name}: {} colours", distinct.len());
    let count = |c: [u8; 3]| pixels.iter().filter(|p| **p == c).count();
    let white = count([255; 3]);
    assert!(
        white < pixels.len() * 7 / 10,
        "{name}: {white} of {} pixels white",
        pixels.len()
    );
    // viridis' cold end (the unheated plate) and its hot end (the band, and the colour bar)
    let near = |a: [u8; 3], b: [u8; 3]| a.iter().zip(&b).all(|(x, y)| x.abs_diff(*y) <= 6);
    assert!(
        pixels.iter().filter(|p| near(**p, [68, 1, 84])).count() > 10_000,
        "{name}: no cold plate"
    );
    assert!(
        pixels.iter().filter(|p| near(**p, [254, 232, 37])).count() > 100,
        "{name}: no hot end"
    );
    assert!(count(IMPACT) > 200, "{name}: no impacted edge");
    if cracks {
        assert!(count(CRACK) >= 9, "{name}: no eroded cells drawn");
    }
    w
}

/// Run `f` on a `dim`-D preset plate stepped a few times, its fields, and a fresh tracker.
fn with_plate<R>(
    name: &str,
    o: PresetOptions,
    f: impl FnOnce(&Sim<'_>, ParticleFields, BandTracker) -> R,
) -> R {
    let spec = preset(name, o).unwrap();
    let scene = Scene::new_checked(spec).unwrap();
    let mut buf = Buffers::for_scene(&scene);
    let mut sim = Sim::with_plan(scene, buf.plan, &mut buf.f64s, &mut buf.u32s).unwrap();
    for _ in 0..5 {
        sim.step().unwrap();
    }
    let tracker = BandTracker::new(&sim, TrackParams::default());
    let fields = particle_fields(&sim);
    f(&sim, fields, tracker)
}

/// A hot band along `y = yc` from `x0` to `x1` (up to `peak` K), a few eroded cells at its
/// end, the tracker's tip there.
fn band_fields(
    sim: &Sim<'_>,
    f: &mut ParticleFields,
    t: &mut BandTracker,
    yc: f64,
    x: [f64; 2],
    peak: f32,
) {
    let x0 = sim.reference_positions();
    let h = sim.scene().h_min();
    for i in 0..sim.particles() {
        let (px, py) = (x0[3 * i], x0[3 * i + 1]);
        let d = ((py - yc) / (1.5 * h)).powi(2) as f32;
        if px >= x[0] && px <= x[1] {
            f.dtemp[i] = peak * (-d).exp();
        }
        if (px - x[1]).abs() < 1.1 * h && (py - yc).abs() < 1.1 * h {
            f.state[i] = 2;
        }
    }
    t.initiation = Some(10e-6);
    t.tip = [x[1], yc];
    t.cells = 10;
}

#[test]
fn a_2d_map_has_axes_scale_cracks_and_a_zoom() {
    let o = PresetOptions {
        spacing: Some(1e-3),
        ..Default::default()
    };
    let w = with_plate("zrr", o, |sim, mut f, mut t| {
        band_fields(sim, &mut f, &mut t, 50e-3, [50e-3, 62e-3], 420.0);
        plot::temperature_map(sim.scene(), &f, &t)
            .png(&label())
            .unwrap()
    });
    // the band is small against the 100 mm plate: the zoom panel is drawn beside it
    assert!(check_map(&w, "map-2d-zrr.png", true) >= 1800);
}

#[test]
fn a_map_of_a_small_plate_has_no_zoom() {
    let w = with_plate("smoke", PresetOptions::default(), |sim, mut f, mut t| {
        band_fields(sim, &mut f, &mut t, 5e-3, [5e-3, 8e-3], 120.0);
        plot::temperature_map(sim.scene(), &f, &t)
            .png(&label())
            .unwrap()
    });
    assert!(check_map(&w, "map-2d-smoke.png", true) < 1800);
}

#[test]
fn a_3d_plate_has_mid_plane_and_surface_maps() {
    let o = PresetOptions {
        dim: 3,
        spacing: Some(1e-3),
        ..Default::default()
    };
    let (mid, surface) = with_plate("smoke", o, |sim, mut f, mut t| {
        band_fields(sim, &mut f, &mut t, 5e-3, [5e-3, 8e-3], 200.0);
        (
            plot::temperature_map_at(sim.scene(), &f, &t, Layer::Mid)
                .png(&label())
                .unwrap(),
            plot::temperature_map_at(sim.scene(), &f, &t, Layer::Surface)
                .png(&label())
                .unwrap(),
        )
    });
    check_map(&mid, "map-3d-mid.png", true);
    check_map(&surface, "map-3d-surface.png", true);
}

#[test]
fn every_preset_has_a_readable_map() {
    for name in shearband_core::presets::NAMES {
        let o = PresetOptions {
            spacing: Some(1e-3),
            ..Default::default()
        };
        let png = with_plate(name, o, |sim, f, t| {
            plot::temperature_map(sim.scene(), &f, &t)
                .png(&label())
                .unwrap()
        });
        keep(&format!("map-preset-{name}.png"), &png);
        let (px, w, h) = decode(&png);
        assert!(w >= 1000 && h >= 400, "{name}: {w} × {h}");
        let distinct: HashSet<&[u8]> = px.chunks(3).collect();
        assert!(distinct.len() > 100, "{name}: {} colours", distinct.len());
    }
}

/// The text of every `<text>` of an SVG, which must parse, with its size.
fn svg_text(svg: &str, name: &str) -> (Vec<String>, f64, f64) {
    keep(name, svg.as_bytes());
    let doc = roxmltree::Document::parse(svg).unwrap_or_else(|e| panic!("{name}: {e}"));
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "svg");
    let dim = |a: &str| root.attribute(a).unwrap().parse::<f64>().unwrap();
    let texts = doc
        .descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| n.text().unwrap_or("").trim().to_string())
        .collect();
    (texts, dim("width"), dim("height"))
}

fn has(texts: &[String], want: &[&str], name: &str) {
    for w in want {
        assert!(
            texts.iter().any(|t| t == w),
            "{name}: no text {w:?} in {texts:?}"
        );
    }
}

/// `[t, length, speed, peak T]` rows of a band that runs from 20 µs and stops at 60 µs.
fn band_series(v: f64) -> Vec<[f64; 4]> {
    (0..=100)
        .map(|k| {
            let t = k as f64 * 1e-6;
            let run = (t - 20e-6).clamp(0.0, 40e-6);
            let speed = if (20e-6..60e-6).contains(&t) {
                v * 10.0
            } else {
                0.0
            };
            [t, run * v * 10.0, speed, 300.0]
        })
        .collect()
}

#[test]
fn band_charts_have_titles_axes_and_the_tracker_events() {
    let mut t = with_plate("smoke", PresetOptions::default(), |_, _, t| t);
    t.initiation = Some(20e-6);
    t.arrest = Some((60e-6, 12e-3));
    t.first_cleavage = Some((70e-6, [62e-3, 50e-3, 0.0]));
    t.deciding_crack = Some((72e-6, [62e-3, 48e-3, 0.0]));
    let title = label().title(None);
    let svg = plot::band_svg(&title, &[(String::new(), band_series(30.0))], Some(&t));
    let (texts, w, h) = svg_text(&svg, "band.svg");
    assert!(w >= 1000.0 && h >= 700.0);
    has(
        &texts,
        &[
            "zrr, v₀ = 33 m/s: mode switch",
            "time t (µs)",
            "band length (mm)",
            "band tip speed (m/s)",
            "band initiation, 20.0 µs",
            "band arrest, 60.0 µs at 12.0 mm",
            "first cleavage, 70.0 µs at (62.0, 50.0) mm",
            "deciding crack, 72.0 µs at (62.0, 48.0) mm",
        ],
        "band.svg",
    );
    assert!(svg.matches("<polyline").count() >= 2, "both panels' lines");
    // a sweep: one legend entry and one line per panel per run
    let runs: Vec<(String, Vec<[f64; 4]>)> = [25.0, 30.0, 35.0]
        .iter()
        .map(|v| (format!("{v} m/s: penetrates"), band_series(*v)))
        .collect();
    let svg = plot::band_svg("sweep of zrr: 3 runs", &runs, None);
    let (texts, ..) = svg_text(&svg, "sweep.svg");
    has(
        &texts,
        &["sweep of zrr: 3 runs", "30 m/s: penetrates"],
        "sweep.svg",
    );
    assert!(svg.matches("<polyline").count() >= 6);
}

#[test]
fn layers_profile_and_work_precision_charts_parse_with_their_labels() {
    let mid: Vec<[f64; 4]> = (0..50)
        .map(|k| {
            let t = k as f64 * 2e-6;
            let x = if k < 10 {
                f64::NAN
            } else {
                50e-3 + 0.2e-3 * k as f64
            };
            [t, x, 10.0 * k as f64, 0.0]
        })
        .collect();
    let surface: Vec<[f64; 4]> = mid
        .iter()
        .map(|r| [r[0], r[1] - 1e-3, 0.5 * r[2], 0.0])
        .collect();
    let svg = plot::layers_svg("zrr 3D", mid, surface);
    let (texts, ..) = svg_text(&svg, "layers.svg");
    has(
        &texts,
        &[
            "zrr 3D",
            "mid-plane",
            "free surface",
            "band front x (mm)",
            "time t (µs)",
        ],
        "layers.svg",
    );

    let xi: Vec<f64> = (0..64).map(|k| (k as f64 - 32.0) * 0.25e-3).collect();
    let profiles = Profiles {
        profiles: [80e-6, 90e-6]
            .iter()
            .map(|&time| Profile {
                time,
                tip: [60e-3, 50e-3],
                speed: 800.0,
                rate: xi
                    .iter()
                    .map(|x| (x.abs() < 6e-3).then(|| 4e5 * (-(x / 2e-3).powi(2)).exp()))
                    .collect(),
            })
            .collect(),
        xi,
        spread: 0.1,
        spread_ahead: 0.05,
    };
    let svg =
        shearband_cli::studies::profile::svg(&profiles, "strain rate ahead of the band tip: zrr");
    let (texts, ..) = svg_text(&svg, "profile.svg");
    has(
        &texts,
        &[
            "strain rate ahead of the band tip: zrr",
            "ξ = x − x_tip (mm)",
            "plastic strain rate (10^5 1/s)",
            "t = 90.0 µs, tip x = 60.0 mm, 800 m/s",
        ],
        "profile.svg",
    );

    let series = vec![
        (
            "2D, 1 thread(s)".to_string(),
            vec![(0.1, 3e-2), (0.8, 1e-2), (6.0, 4e-3)],
        ),
        (
            "3D, 2 thread(s)".to_string(),
            vec![(2.0, 2e-2), (30.0, 6e-3)],
        ),
    ];
    let svg = plot::work_precision_svg("plane wave: plateau error", "|plateau error|", &series);
    let (texts, ..) = svg_text(&svg, "work-precision.svg");
    has(
        &texts,
        &[
            "plane wave: plateau error",
            "|plateau error|",
            "wall time of the step loop (s)",
            "3D, 2 thread(s)",
        ],
        "work-precision.svg",
    );
}

/// The figures of a real (smoke) run: names unchanged, the maps readable, the charts titled
/// with the case, velocity and outcome.
#[test]
fn a_run_writes_its_figures() {
    let d = std::env::temp_dir().join(format!("shearband-figures-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    let out = Command::new(env!("CARGO_BIN_EXE_shearband"))
        .args([
            "run",
            "smoke",
            "--dim",
            "3",
            "--quiet",
            "--no-mcap",
            "--vtu-every",
            "0",
            "--out-dir",
        ])
        .arg(&d)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for name in ["temperature.png", "temperature_surface.png"] {
        let (_, w, h) = decode(&std::fs::read(d.join(name)).unwrap());
        assert!(w >= 1000 && h >= 700, "{name}: {w} × {h}");
    }
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap();
    let title = format!("smoke, v₀ = 60 m/s: {}", s["outcome"].as_str().unwrap());
    for name in ["band.svg", "layers.svg"] {
        let svg = std::fs::read_to_string(d.join(name)).unwrap();
        let (texts, ..) = svg_text(&svg, &format!("run-{name}"));
        has(&texts, &[title.as_str(), "time t (µs)"], name);
    }
    // `layers` redraws layers.svg under the title read back from summary.json
    std::fs::remove_file(d.join("layers.svg")).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_shearband"))
        .arg("layers")
        .arg(&d)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let svg = std::fs::read_to_string(d.join("layers.svg")).unwrap();
    let (texts, ..) = svg_text(&svg, "run-layers-redrawn.svg");
    assert!(
        texts.iter().any(|t| t.starts_with(&format!("{title} ["))),
        "{texts:?}"
    );
    std::fs::remove_dir_all(&d).unwrap();
}
