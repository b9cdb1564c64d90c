//! The figures that runs and commands write, drawn with `plotters`.
//!
//! | file | written by | what it shows |
//! | --- | --- | --- |
//! | `temperature.png` | `run` | temperature rise over the plate (3D: the mid-plane layer) at the last output step |
//! | `temperature_surface.png` | `run --dim 3` | the same on the `z = z0` free-surface layer |
//! | `band.svg` | `run` | band length and tip speed against time, the tracker's events marked |
//! | `layers.svg` | `run --dim 3`, `layers` | band front x and the heating ahead of it, mid-plane vs free surface |
//! | `sweep.svg` | `sweep` | `band.svg` for every run of the sweep |
//! | `map.svg` | `sweep --heights/--loadings` | the outcome of every run over velocity and plate height, a panel per loading |
//! | `bands.svg` | `bands` | `band.svg` for several runs side by side |
//! | `profile.svg` | `profile` | strain rate against the distance to the band tip, one line per snapshot |
//! | `work-precision-*.svg` | `bench --svg-dir` | log-log error against wall time |
//!
//! Line charts are SVG: their text stays `<text>` (family `sans-serif`), so they need no
//! font to be written or read. Field maps are PNG bitmaps, whose text is rasterised from the
//! embedded DejaVu Sans (`host-cli/assets/`, Bitstream Vera licence) through `ab_glyph`: no
//! system font or font library is used, on any machine.

mod field;
mod lines;
mod map;

pub use field::{temperature_map, temperature_map_at, FieldMap};
pub use lines::{band_svg, layers_svg, work_precision_svg};
pub(crate) use lines::{span, stacked, Corner, Line, Panel};
pub use map::{outcome_map_svg, MapPoint};

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

/// The font family of every figure's text (the embedded font is registered under it).
const FONT: &str = "sans-serif";

/// DejaVu Sans 2.37 (Debian's fonts-dejavu-core), for the bitmap figures' text.
static DEJAVU_SANS: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

/// Line colours (matplotlib's tab10).
pub(crate) const COLORS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Register the embedded font with plotters (once per process; every figure calls this
/// before it draws text).
///
/// # Panics
///
/// If the embedded font does not parse (a broken checkout; the figure tests catch it).
fn font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let ok = plotters::style::register_font(FONT, FontStyle::Normal, DEJAVU_SANS).is_ok();
        assert!(ok, "the embedded DejaVu Sans does not parse");
    });
}

/// The value of a plotters call that draws into memory.
///
/// # Panics
///
/// If the drawing failed: into a `String` or a pixel buffer that happens only when a font is
/// missing, and [`font`] registers the embedded one before anything is drawn.
fn drawn<T, E: std::fmt::Debug>(r: Result<T, E>) -> T {
    r.expect("drawing into memory with the embedded font")
}

/// A title (and a grey subtitle under it) centred at the top of `root`, text sizes times
/// `scale`; returns the area below them.
fn header<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    subtitle: &str,
    scale: f64,
) -> DrawingArea<DB, Shift> {
    let (w, _) = root.dim_in_pixel();
    let centre = Pos::new(HPos::Center, VPos::Top);
    let at = |y: f64| ((w / 2) as i32, (y * scale) as i32);
    // a line too long for the figure is set smaller
    let fit = |text: &str, size: f64| {
        let room = w as f64 - 40.0;
        let wide = drawn((FONT, size).into_font().box_size(text)).0 as f64;
        (
            FONT,
            if wide > room {
                size * room / wide
            } else {
                size
            },
        )
            .into_font()
    };
    let big = fit(title, 28.0 * scale).color(&BLACK).pos(centre);
    drawn(root.draw_text(title, &big, at(12.0)));
    let small = fit(subtitle, 19.0 * scale)
        .color(&RGBColor(80, 80, 80))
        .pos(centre);
    drawn(root.draw_text(subtitle, &small, at(50.0)));
    root.split_vertically((80.0 * scale) as u32).1
}

/// What a figure's title says about its run.
#[derive(Clone, Copy, Debug)]
pub struct RunLabel<'a> {
    /// Case name.
    pub case: &'a str,
    /// Impact velocity (m/s).
    pub velocity: f64,
    /// The tracker's outcome (`Outcome::name`).
    pub outcome: &'a str,
    /// How the run stopped, when that is news (interrupted, a failed step, a full disk).
    pub stop: Option<&'a str>,
}

impl RunLabel<'_> {
    /// `zrr, v₀ = 33 m/s, t = 100.0 µs: mode switch (interrupted)`; `time` in s.
    pub fn title(&self, time: Option<f64>) -> String {
        let mut s = format!("{}, v₀ = {} m/s", self.case, self.velocity);
        if let Some(t) = time {
            s += &format!(", t = {:.1} µs", t * 1e6);
        }
        s += &format!(": {}", self.outcome);
        if let Some(stop) = self.stop {
            s += &format!(" ({stop})");
        }
        s
    }
}

/// The title of a finished run's figures from its `summary.json` (case, velocity, outcome)
/// and its directory; the directory alone where that cannot be read.
pub fn run_title(dir: &Path) -> String {
    let read = || -> Option<String> {
        let text = std::fs::read_to_string(dir.join("summary.json")).ok()?;
        let j: serde_json::Value = serde_json::from_str(&text).ok()?;
        let stop = j["stop"]
            .as_str()
            .filter(|s| *s != "finished" && *s != "decided");
        let label = RunLabel {
            case: j["case"].as_str()?,
            velocity: j["velocity_m_s"].as_f64()?,
            outcome: j["outcome"].as_str()?,
            stop,
        };
        Some(format!("{} [{}]", label.title(None), dir.display()))
    };
    read().unwrap_or_else(|| dir.display().to_string())
}

/// A linear axis tick without trailing zeros (`14`, `2.5`), rounded to a millionth.
fn tick(v: &f64) -> String {
    format!("{}", (v * 1e6).round() / 1e6 + 0.0)
}

/// PNG bytes of an RGB8 image.
fn encode_png(rgb: &[u8], w: u32, h: u32) -> std::io::Result<Vec<u8>> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut wr = enc.write_header().map_err(std::io::Error::other)?;
        wr.write_image_data(rgb).map_err(std::io::Error::other)?;
    }
    Ok(out)
}
