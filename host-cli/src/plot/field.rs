//! Field maps as PNG: the temperature rise over one layer of the plate at an output step,
//! with axes in mm, a colour bar in K, the notch outline, the cracks (eroded cells), the band
//! tip and the impacted edge; next to the whole plate a zoom on the notch tip and the band
//! when they are small against the plate.

use super::{drawn, encode_png, font, header, tick, RunLabel, FONT};
use crate::records::fields::{Layer, ParticleFields};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use shearband_core::{BandTracker, Scene, Slot};

/// The colour scale runs from 0 to the field's peak rounded up to 1, 2, 2.5 or 5 times a
/// power of ten, and at least to this (K).
const SCALE_MIN: f64 = 10.0;
/// The long side of a panel's plot area (px); a long, thin plate's is stretched to give the
/// short side at least `PANEL_SHORT`, up to `PANEL_LONG`.
const PANEL: f64 = 800.0;
const PANEL_SHORT: f64 = 300.0;
const PANEL_LONG: f64 = 1600.0;
/// Pixels per axis tick label (about).
const PX_PER_TICK: u32 = 55;
/// Eroded cells are drawn at least this many pixels wide (a fine cell is under a pixel of
/// the whole-plate panel).
const CRACK_PX: i64 = 3;
/// Cells at least this hot (K, and 20 % of the peak) are in the zoom window.
const HOT: f64 = 50.0;
/// Margin of the zoom window around what it shows (m), and its smallest side.
const ZOOM_PAD: f64 = 3e-3;
const ZOOM_MIN: f64 = 10e-3;
/// No zoom when its window would span more than this share of the plate's shorter side.
const ZOOM_MAX: f64 = 0.6;

/// Label areas and gaps (px).
const Y_LABELS: u32 = 110;
const X_LABELS: u32 = 75;
const GAP: u32 = 60;
const BAR: u32 = 40;
const BAR_LABELS: u32 = 120;
const LEGEND_ROW: u32 = 44;
/// Text sizes (px) and the header's scale.
const LABEL: f64 = 24.0;
const DESC: f64 = 28.0;
const HEADER: f64 = 1.45;

const CRACK: RGBColor = RGBColor(230, 20, 60);
const IMPACT: RGBColor = RGBColor(255, 140, 0);
const NOTCH: RGBColor = RGBColor(0, 0, 0);

/// One particle's background cell: `[x0, x1, y0, y1]` (m), its value, whether it is eroded.
#[derive(Clone, Copy, Debug)]
struct Cell {
    rect: [f64; 4],
    value: f32,
    eroded: bool,
}

/// A loaded stretch of a plate edge: `[x0, y0, x1, y1]` (m), the inward normal, the
/// prescribed speed (m/s).
#[derive(Clone, Copy, Debug)]
struct Load {
    seg: [f64; 4],
    inward: [f64; 2],
    speed: f64,
    /// The face of a projectile's contact (the speed is the rod's impact speed, not the
    /// face's: the face moves at what the contact gives it).
    contact: bool,
}

/// The temperature rise over one layer of the plate at one output step, in the reference
/// configuration, kept until the end of the run (when the title's outcome is known) and
/// drawn by [`FieldMap::png`].
#[derive(Clone, Debug)]
pub struct FieldMap {
    /// The plate in x-y: `[x0, x1, y0, y1]` (m).
    plate: [f64; 4],
    cells: Vec<Cell>,
    slots: Vec<Slot>,
    loads: Vec<Load>,
    /// The tracked band tip (m), once a band has started.
    tip: Option<[f64; 2]>,
    /// Simulated time (s).
    time: f64,
    /// Which layer, for the subtitle.
    layer: String,
    /// The largest value (K).
    peak: f64,
}

/// The map of the temperature rise over the plate (3D: the mid-plane layer).
pub fn temperature_map(sc: &Scene, f: &ParticleFields, band: &BandTracker) -> FieldMap {
    temperature_map_at(sc, f, band, Layer::Mid)
}

/// The map of the temperature rise over one layer of particles (3D: the mid-plane or the
/// z-min free surface; 2D: the plate). Each particle fills its own background cell.
pub fn temperature_map_at(
    sc: &Scene,
    f: &ParticleFields,
    band: &BandTracker,
    layer: Layer,
) -> FieldMap {
    let sp = sc.spec();
    let (o, size) = (sp.origin, sp.size);
    let mut cells = Vec::new();
    for (i, &s) in f.sites.iter().enumerate() {
        if !layer.contains(sc, s) {
            continue;
        }
        let (c, h) = (sc.cell_centre(s), sc.cell_size(s));
        cells.push(Cell {
            rect: [
                c[0] - 0.5 * h[0],
                c[0] + 0.5 * h[0],
                c[1] - 0.5 * h[1],
                c[1] + 0.5 * h[1],
            ],
            value: f.dtemp[i],
            eroded: f.state[i] == 2,
        });
    }
    let loads = sp
        .boundaries
        .iter()
        .filter(|b| {
            (b.amplitude != 0.0 || b.shape == shearband_core::Shape::Contact)
                && b.face.normal_axis() < 2
        })
        .map(|b| {
            let (n, t) = (b.face.normal_axis(), b.face.tangent_axis());
            let at = if b.face.is_max() {
                o[n] + size[n]
            } else {
                o[n]
            };
            let lo = b.range[0].max(o[t]);
            let hi = b.range[1].min(o[t] + size[t]);
            let mut inward = [0.0; 2];
            inward[n] = if b.face.is_max() { -1.0 } else { 1.0 };
            let seg = if n == 0 {
                [at, lo, at, hi]
            } else {
                [lo, at, hi, at]
            };
            let contact = b.shape == shearband_core::Shape::Contact;
            Load {
                seg,
                inward,
                speed: match (contact, sp.projectile) {
                    (true, Some(p)) => p.velocity.abs(),
                    _ => b.amplitude.abs(),
                },
                contact,
            }
        })
        .collect();
    let layer = match (sc.dim(), layer) {
        (3, Layer::Mid) => format!(
            "mid-plane layer (z = {:.2} mm) of the 3D plate",
            (o[2] + 0.5 * size[2]) * 1e3
        ),
        (3, Layer::Surface) => format!(
            "free-surface layer (the z = {:.2} mm face) of the 3D plate",
            o[2] * 1e3
        ),
        _ => "2D plate (plane strain)".to_string(),
    };
    let peak = cells
        .iter()
        .map(|c| c.value as f64)
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    FieldMap {
        plate: [o[0], o[0] + size[0], o[1], o[1] + size[1]],
        cells,
        slots: sp.slots.iter().copied().collect(),
        loads,
        tip: band.initiation.map(|_| band.tip),
        time: f.time,
        layer,
        peak,
    }
}

/// The colour of `v` on a 0..`top` scale (viridis).
fn colour(v: f64, top: f64) -> RGBColor {
    let f = if v.is_finite() {
        (v / top).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ViridisRGB::get_color(f)
}

/// What one segment `p`-`q` keeps inside `w` (`[x0, x1, y0, y1]`), Liang–Barsky.
fn clip(p: (f64, f64), q: (f64, f64), w: [f64; 4]) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (q.0 - p.0, q.1 - p.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (den, num) in [
        (-dx, p.0 - w[0]),
        (dx, w[1] - p.0),
        (-dy, p.1 - w[2]),
        (dy, w[3] - p.1),
    ] {
        if den == 0.0 {
            if num < 0.0 {
                return None;
            }
        } else {
            let t = num / den;
            if den < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    (t0 <= t1).then_some((
        (p.0 + t0 * dx, p.1 + t0 * dy),
        (p.0 + t1 * dx, p.1 + t1 * dy),
    ))
}

/// The pieces of the polyline `pts` inside `w`.
fn clip_path(pts: &[(f64, f64)], w: [f64; 4]) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut open = false;
    for s in pts.windows(2) {
        match clip(s[0], s[1], w) {
            Some((a, b)) => {
                if !open || a != s[0] {
                    out.push(vec![a]);
                }
                if let Some(run) = out.last_mut() {
                    run.push(b);
                }
                open = b == s[1];
            }
            None => open = false,
        }
    }
    out
}

/// The outline of a slot (m): a capsule of its width about the segment, or the segment
/// itself for a sharp pre-crack.
fn outline(s: &Slot) -> Vec<(f64, f64)> {
    let (a, b) = (s.a, s.b);
    let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
    if s.width <= 0.0 || len == 0.0 {
        return vec![(a[0], a[1]), (b[0], b[1])];
    }
    let r = 0.5 * s.width;
    let ang = (b[1] - a[1]).atan2(b[0] - a[0]);
    let half = std::f64::consts::FRAC_PI_2;
    let arc = |c: [f64; 2], from: f64| {
        (0..=16).map(move |k| {
            let t = from + std::f64::consts::PI * k as f64 / 16.0;
            (c[0] + r * t.cos(), c[1] + r * t.sin())
        })
    };
    let mut p: Vec<(f64, f64)> = arc(b, ang - half).collect();
    p.extend(arc(a, ang + half));
    p.push(p[0]);
    p
}

/// The zoom window (m, square), or `None` when there is nothing to zoom on (no band, no hot
/// or eroded cell) or the zoom would show most of the plate anyway.
fn zoom_window(m: &FieldMap) -> Option<[f64; 4]> {
    let mut bb = [
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    let mut add = |x: f64, y: f64| {
        bb = [bb[0].min(x), bb[1].max(x), bb[2].min(y), bb[3].max(y)];
    };
    m.slots.iter().for_each(|s| add(s.b[0], s.b[1]));
    if let Some(t) = m.tip {
        add(t[0], t[1]);
    }
    let hot = HOT.max(0.2 * m.peak);
    let mut seen = m.tip.is_some();
    for c in m.cells.iter().filter(|c| c.eroded || c.value as f64 >= hot) {
        add(0.5 * (c.rect[0] + c.rect[1]), 0.5 * (c.rect[2] + c.rect[3]));
        seen = true;
    }
    if !seen {
        return None;
    }
    let [x0, x1, y0, y1] = m.plate;
    let side = ((bb[1] - bb[0]).max(bb[3] - bb[2]) + 2.0 * ZOOM_PAD).max(ZOOM_MIN);
    if side > ZOOM_MAX * (x1 - x0).min(y1 - y0) {
        return None;
    }
    // centred on what it shows, moved inside the plate
    let place = |lo: f64, hi: f64, a: f64, b: f64| {
        let c = (0.5 * (lo + hi)).clamp(a + 0.5 * side, b - 0.5 * side);
        (c - 0.5 * side, c + 0.5 * side)
    };
    let (wx0, wx1) = place(bb[0], bb[1], x0, x1);
    let (wy0, wy1) = place(bb[2], bb[3], y0, y1);
    Some([wx0, wx1, wy0, wy1])
}

impl FieldMap {
    /// RGB pixels of the window `w` (m) at `pw` × `ph`: each cell filled with its colour,
    /// eroded cells on top (at least [`CRACK_PX`] wide), no material white.
    fn raster(&self, w: [f64; 4], pw: u32, ph: u32, top: f64) -> Vec<u8> {
        let mut img = vec![255u8; (pw * ph * 3) as usize];
        let fx = pw as f64 / (w[1] - w[0]);
        let fy = ph as f64 / (w[3] - w[2]);
        let px = |v: f64, o: f64, f: f64| ((v - o) * f).round() as i64;
        for pass in [false, true] {
            for c in self.cells.iter().filter(|c| c.eroded == pass) {
                let (mut i0, mut i1) = (px(c.rect[0], w[0], fx), px(c.rect[1], w[0], fx));
                let (mut j0, mut j1) = (px(c.rect[2], w[2], fy), px(c.rect[3], w[2], fy));
                if pass {
                    let grow = |a: &mut i64, b: &mut i64| {
                        if *b - *a < CRACK_PX {
                            let m = (*a + *b) / 2;
                            (*a, *b) = (m - CRACK_PX / 2, m - CRACK_PX / 2 + CRACK_PX);
                        }
                    };
                    grow(&mut i0, &mut i1);
                    grow(&mut j0, &mut j1);
                }
                let (i0, i1) = (i0.max(0), i1.min(pw as i64));
                let (j0, j1) = (j0.max(0), j1.min(ph as i64));
                let col = if c.eroded {
                    CRACK
                } else {
                    colour(c.value as f64, top)
                };
                for j in j0..j1 {
                    let row = (ph as i64 - 1 - j) as usize; // y up
                    for i in i0..i1 {
                        let k = (row * pw as usize + i as usize) * 3;
                        img[k..k + 3].copy_from_slice(&[col.0, col.1, col.2]);
                    }
                }
            }
        }
        img
    }

    /// The top of the colour scale (K).
    fn scale_top(&self) -> f64 {
        let v = self.peak.max(SCALE_MIN);
        let p = 10f64.powf(v.log10().floor());
        [1.0, 2.0, 2.5, 5.0, 10.0]
            .iter()
            .map(|m| m * p)
            .find(|t| *t >= v)
            .unwrap_or(10.0 * p)
    }

    /// PNG bytes of the map under the title of `run` (at least 1000 px wide).
    pub fn png(&self, run: &RunLabel<'_>) -> std::io::Result<Vec<u8>> {
        font();
        let top = self.scale_top();
        let [x0, x1, y0, y1] = self.plate;
        let (long, short) = ((x1 - x0).max(y1 - y0), (x1 - x0).min(y1 - y0));
        let s = (PANEL / long)
            .max(PANEL_SHORT / short)
            .min(PANEL_LONG / long);
        let a = (
            ((x1 - x0) * s).round().max(1.0) as u32,
            ((y1 - y0) * s).round().max(1.0) as u32,
        );
        let zoom = zoom_window(self);
        let b = (PANEL as u32, PANEL as u32);
        // (the colour bar needs some height even beside a thin plate)
        let ph = if zoom.is_some() { a.1.max(b.1) } else { a.1 }.max(PANEL_SHORT as u32);
        let head = (80.0 * HEADER) as u32;
        let caption = 44;
        let mut w = 30 + Y_LABELS + a.0 + GAP + BAR_LABELS + BAR + 40;
        if zoom.is_some() {
            w += Y_LABELS + b.0 + GAP;
        }
        let w = w.max(1000);
        let items = self.legend_items(zoom.is_some());
        let left = 30 + Y_LABELS as i32;
        let places = legend_places(&items, left, w as i32 - 30);
        let rows = places.last().map_or(1, |p| p.1 + 1) as u32;
        let h = head + caption + ph + X_LABELS + 30 + rows * LEGEND_ROW;
        let mut buf = vec![255u8; (w * h * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
            drawn(root.fill(&WHITE));
            let subtitle = format!(
                "temperature rise ΔT at t = {:.1} µs; {}; reference (undeformed) coordinates",
                self.time * 1e6,
                self.layer
            );
            header(&root, &run.title(Some(self.time)), &subtitle, HEADER);
            let y = (head + caption) as i32;
            let mut x = 30;
            let whole = if zoom.is_some() { "whole plate" } else { "" };
            self.panel(&root, (x, y), a, self.plate, top, zoom, whole);
            x += (Y_LABELS + a.0 + GAP) as i32;
            if let Some(win) = zoom {
                let cap = format!(
                    "zoom: {:.1} × {:.1} mm about the notch tip and the band",
                    (win[1] - win[0]) * 1e3,
                    (win[3] - win[2]) * 1e3
                );
                self.panel(&root, (x, y), b, win, top, None, &cap);
                x += (Y_LABELS + b.0 + GAP) as i32;
            }
            colour_bar(&root, (x, y), ph, top);
            let y = y + (ph + X_LABELS) as i32 + 30 + LEGEND_ROW as i32 / 2;
            for ((sw, text), (x, row)) in items.iter().zip(&places) {
                legend_item(&root, (*x, y + row * LEGEND_ROW as i32), sw, text);
            }
            drawn(root.present());
        }
        encode_png(&buf, w, h)
    }

    /// One map panel: its plot area (`size` px) at `at` (+ the label areas), showing the
    /// window `win` (m); on the whole plate, `zoom` outlines the zoom window.
    #[allow(clippy::too_many_arguments)]
    fn panel<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        at: (i32, i32),
        size: (u32, u32),
        win: [f64; 4],
        top: f64,
        zoom: Option<[f64; 4]>,
        caption: &str,
    ) {
        let area = root
            .clone()
            .shrink((at.0, at.1), (Y_LABELS + size.0, size.1 + X_LABELS));
        let mm = |v: f64| v * 1e3;
        let mut chart = drawn(
            ChartBuilder::on(&area)
                .x_label_area_size(X_LABELS)
                .y_label_area_size(Y_LABELS)
                .build_cartesian_2d(mm(win[0])..mm(win[1]), mm(win[2])..mm(win[3])),
        );
        let (xr, yr) = chart.plotting_area().get_pixel_range();
        let (pw, ph) = ((xr.end - xr.start) as u32, (yr.end - yr.start) as u32);
        let img = self.raster(win, pw, ph, top);
        let bitmap = BitMapElement::with_owned_buffer((xr.start, yr.start), (pw, ph), img)
            .expect("the raster has the plot area's size");
        drawn(root.draw(&bitmap));
        drawn(
            chart
                .configure_mesh()
                .disable_mesh()
                .x_labels((size.0 / PX_PER_TICK).clamp(2, 11) as usize)
                .y_labels((size.1 / PX_PER_TICK).clamp(2, 11) as usize)
                .x_desc("x (mm)")
                .y_desc("y (mm)")
                .x_label_formatter(&tick)
                .y_label_formatter(&tick)
                .label_style((FONT, LABEL))
                .axis_desc_style((FONT, DESC))
                .draw(),
        );
        let inside = [mm(win[0]), mm(win[1]), mm(win[2]), mm(win[3])];
        let path = |pts: &[(f64, f64)]| -> Vec<Vec<(f64, f64)>> {
            let pts: Vec<(f64, f64)> = pts.iter().map(|p| (mm(p.0), mm(p.1))).collect();
            clip_path(&pts, inside)
        };
        let px_mm = pw as f64 / (inside[1] - inside[0]);
        for l in &self.loads {
            // the bar lies inside the plate, along the loaded edge
            let off = 4.0 / px_mm * 1e-3;
            let sh = [l.inward[0] * off, l.inward[1] * off];
            let seg = [
                (l.seg[0] + sh[0], l.seg[1] + sh[1]),
                (l.seg[2] + sh[0], l.seg[3] + sh[1]),
            ];
            for r in path(&seg) {
                drawn(
                    chart.draw_series(std::iter::once(PathElement::new(r, IMPACT.stroke_width(8)))),
                );
            }
        }
        for s in &self.slots {
            for r in path(&outline(s)) {
                drawn(
                    chart.draw_series(std::iter::once(PathElement::new(r, NOTCH.stroke_width(2)))),
                );
            }
        }
        if let Some(z) = zoom {
            let rect = [
                (z[0], z[2]),
                (z[1], z[2]),
                (z[1], z[3]),
                (z[0], z[3]),
                (z[0], z[2]),
            ];
            for r in path(&rect) {
                drawn(
                    chart.draw_series(std::iter::once(PathElement::new(r, WHITE.stroke_width(3)))),
                );
            }
        }
        if let Some(t) = self
            .tip
            .filter(|t| (win[0]..=win[1]).contains(&t[0]) && (win[2]..=win[3]).contains(&t[1]))
        {
            drawn(chart.draw_series(tip_marker((mm(t[0]), mm(t[1])))));
        }
        // a frame round the plot area
        let frame = [
            (inside[0], inside[2]),
            (inside[1], inside[2]),
            (inside[1], inside[3]),
            (inside[0], inside[3]),
            (inside[0], inside[2]),
        ];
        drawn(chart.draw_series(std::iter::once(PathElement::new(
            frame,
            BLACK.stroke_width(2),
        ))));
        if !caption.is_empty() {
            let style = (FONT, DESC)
                .into_font()
                .color(&BLACK)
                .pos(Pos::new(HPos::Left, VPos::Bottom));
            drawn(root.draw_text(caption, &style, (xr.start, yr.start - 10)));
        }
    }

    /// The legend entries: cracks, notch, band tip, impact, zoom window.
    fn legend_items(&self, zoom: bool) -> Vec<(Swatch, String)> {
        let eroded = self.cells.iter().filter(|c| c.eroded).count();
        let mut items: Vec<(Swatch, String)> = vec![(
            Swatch::Fill(CRACK),
            format!("cleaved (eroded) cells: {eroded}"),
        )];
        if !self.slots.is_empty() {
            let sharp = self.slots.iter().any(|s| s.width <= 0.0);
            let what = if sharp {
                "notch outline, pre-crack"
            } else {
                "notch outline"
            };
            items.push((Swatch::Line(NOTCH, 2), what.into()));
        }
        if let Some(t) = self.tip {
            items.push((
                Swatch::Tip,
                format!("band tip ({:.1}, {:.1}) mm", t[0] * 1e3, t[1] * 1e3),
            ));
        }
        if let Some(l) = self.loads.first() {
            items.push((
                Swatch::Line(IMPACT, 8),
                if l.contact {
                    format!("edge hit by the projectile, {} m/s", l.speed)
                } else {
                    format!("impacted edge, {} m/s", l.speed)
                },
            ));
        }
        if zoom {
            items.push((Swatch::Frame, "zoom window".into()));
        }
        items
    }
}

/// The legend's text style.
fn legend_style() -> TextStyle<'static> {
    (FONT, LABEL)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center))
}

/// Where each legend entry goes, `(x, row)`: left to right from `left`, a new row before an
/// entry that would pass `right`.
fn legend_places(items: &[(Swatch, String)], left: i32, right: i32) -> Vec<(i32, i32)> {
    let style = legend_style();
    let (mut x, mut row) = (left, 0);
    let mut out = Vec::new();
    for (_, text) in items {
        let wd = 44 + drawn(style.font.box_size(text)).0 as i32;
        if x > left && x + wd > right {
            (x, row) = (left, row + 1);
        }
        out.push((x, row));
        x += wd + 44;
    }
    out
}

/// One legend entry: its sample at `at` (left, vertical centre), the text after it.
fn legend_item<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    at: (i32, i32),
    sw: &Swatch,
    text: &str,
) {
    let (x, y) = at;
    let r = [(x, y - 11), (x + 34, y + 11)];
    match sw {
        Swatch::Fill(c) => drawn(root.draw(&Rectangle::new(r, c.filled()))),
        Swatch::Line(c, wd) => drawn(root.draw(&PathElement::new(
            [(x, y), (x + 34, y)],
            c.stroke_width(*wd),
        ))),
        Swatch::Frame => {
            drawn(root.draw(&Rectangle::new(r, RGBColor(68, 1, 84).filled())));
            let inner = [(r[0].0 + 5, r[0].1 + 5), (r[1].0 - 5, r[1].1 - 5)];
            drawn(root.draw(&Rectangle::new(inner, WHITE.stroke_width(2))));
        }
        Swatch::Tip => {
            for e in tip_marker((x + 17, y)) {
                drawn(root.draw(&e));
            }
        }
    }
    drawn(root.draw_text(text, &legend_style(), (x + 44, y)));
}

/// A legend sample.
enum Swatch {
    Fill(RGBColor),
    Line(RGBColor, u32),
    Frame,
    Tip,
}

/// The band-tip marker at `p`: a white disc with a black ring and centre.
fn tip_marker<C: Copy>(p: C) -> [Circle<C, i32>; 3] {
    [
        Circle::new(p, 10, WHITE.filled()),
        Circle::new(p, 10, BLACK.stroke_width(3)),
        Circle::new(p, 3, BLACK.filled()),
    ]
}

/// The colour bar of the scale 0..`top` (K): `height` px tall at `at`, labels on its left.
fn colour_bar<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    at: (i32, i32),
    height: u32,
    top: f64,
) {
    let area = root
        .clone()
        .shrink((at.0, at.1), (BAR_LABELS + BAR, height));
    let mut chart = drawn(
        ChartBuilder::on(&area)
            .y_label_area_size(BAR_LABELS)
            .build_cartesian_2d(0.0..1.0, 0.0..top),
    );
    let n = 256;
    drawn(chart.draw_series((0..n).map(|i| {
        let (v0, v1) = (top * i as f64 / n as f64, top * (i + 1) as f64 / n as f64);
        Rectangle::new(
            [(0.0, v0), (1.0, v1)],
            colour(0.5 * (v0 + v1), top).filled(),
        )
    })));
    drawn(
        chart
            .configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .x_labels(0)
            .y_labels((height / PX_PER_TICK).clamp(2, 11) as usize)
            .y_desc("temperature rise ΔT (K)")
            .y_label_formatter(&tick)
            .label_style((FONT, LABEL))
            .axis_desc_style((FONT, DESC))
            .draw(),
    );
    drawn(chart.draw_series(std::iter::once(Rectangle::new(
        [(0.0, 0.0), (1.0, top)],
        BLACK.stroke_width(2),
    ))));
}
