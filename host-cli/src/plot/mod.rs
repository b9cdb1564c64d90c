//! Plots drawn by the CLI itself: SVG line charts and PNG field maps (no plotting library).

use crate::output::ParticleFields;
use shearband_core::Sim;
use std::fmt::Write as _;
use std::path::Path;

pub(crate) const COLORS: [&str; 10] = [
    "#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
    "#bcbd22", "#17becf",
];

/// A two-panel SVG: band length (mm) and tip speed (m/s) against time (µs), one line per
/// run (`series` rows are `[t, length, speed, peak T]` in SI).
pub fn band_svg(runs: &[(String, Vec<[f64; 4]>)]) -> String {
    two_panels(
        runs,
        [
            ("band length (mm)", 1usize, 1e3),
            ("tip speed (m/s)", 2, 1.0),
        ],
    )
}

/// 3D runs: the band front x on the mid-plane and on the free surface (top panel, mm) and
/// the temperature rise in the 3 mm ahead of the mid-plane front on each (bottom, K), against
/// time. `mid` and `surface` rows are `[t, front x, ΔT ahead, 0]` (SI; NaN before a front).
pub fn layers_svg(mid: Vec<[f64; 4]>, surface: Vec<[f64; 4]>) -> String {
    two_panels(
        &[
            ("mid-plane".to_string(), mid),
            ("free surface".to_string(), surface),
        ],
        [
            ("band front x (mm)", 1usize, 1e3),
            (
                "temperature rise 0-3 mm ahead of the mid-plane front (K)",
                2,
                1.0,
            ),
        ],
    )
}

/// Two stacked panels of `runs` (rows `[t, ...]`, t in s) against time in µs: panel `k`
/// plots column `col` times `scale`. NaN values break the line.
fn two_panels(runs: &[(String, Vec<[f64; 4]>)], panels: [(&str, usize, f64); 2]) -> String {
    let (w, h) = (760.0, 560.0);
    let mut s = svg_begin(w, h);
    let tmax = runs
        .iter()
        .flat_map(|r| r.1.iter().map(|p| p[0]))
        .fold(1e-9, f64::max)
        * 1e6;
    for (pi, (label, col, scale)) in panels.iter().enumerate() {
        let top = 30.0 + pi as f64 * 260.0;
        let (x0, x1, y0, y1) = (70.0, w - 170.0, top + 210.0, top);
        let vmax = runs
            .iter()
            .flat_map(|r| r.1.iter().map(|p| p[*col] * scale))
            .filter(|v| v.is_finite())
            .fold(1e-9, f64::max)
            * 1.05;
        let vmin = runs
            .iter()
            .flat_map(|r| r.1.iter().map(|p| p[*col] * scale))
            .filter(|v| v.is_finite())
            .fold(0.0, f64::min);
        frame(&mut s, x0, x1, y0, y1);
        let _ = writeln!(s, "<text x=\"{x0}\" y=\"{}\">{label}</text>", y1 - 8.0);
        for k in 0..=5 {
            let f = k as f64 / 5.0;
            let tx = x0 + f * (x1 - x0);
            let vy = y0 - f * (y0 - y1);
            let _ = writeln!(
                s,
                "<text x=\"{tx}\" y=\"{}\" text-anchor=\"middle\">{:.0}</text>",
                y0 + 15.0,
                f * tmax
            );
            let _ = writeln!(
                s,
                "<text x=\"{}\" y=\"{}\" text-anchor=\"end\">{:.0}</text>",
                x0 - 5.0,
                vy + 4.0,
                vmin + f * (vmax - vmin)
            );
            let _ = writeln!(
                s,
                "<line x1=\"{x0}\" x2=\"{x1}\" y1=\"{vy}\" y2=\"{vy}\" stroke=\"#eee\"/>"
            );
        }
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">time (us)</text>",
            0.5 * (x0 + x1),
            y0 + 32.0
        );
        for (ri, (name, pts)) in runs.iter().enumerate() {
            let c = COLORS[ri % COLORS.len()];
            let mut d = String::new();
            let mut pen = false;
            for p in pts.iter() {
                if !p[*col].is_finite() {
                    pen = false;
                    continue;
                }
                let px = x0 + p[0] * 1e6 / tmax * (x1 - x0);
                let py = y0 - (p[*col] * scale - vmin) / (vmax - vmin) * (y0 - y1);
                let _ = write!(d, "{}{px:.1},{py:.1} ", if pen { "L" } else { "M" });
                pen = true;
            }
            let _ = writeln!(
                s,
                "<path d=\"{d}\" fill=\"none\" stroke=\"{c}\" stroke-width=\"1.5\"/>"
            );
            if pi == 0 {
                let ly = 40.0 + ri as f64 * 16.0;
                let _ = writeln!(s, "<line x1=\"{}\" x2=\"{}\" y1=\"{ly}\" y2=\"{ly}\" stroke=\"{c}\" stroke-width=\"2\"/><text x=\"{}\" y=\"{}\">{}</text>", x1 + 10.0, x1 + 30.0, x1 + 35.0, ly + 4.0, xml(name));
            }
        }
    }
    s.push_str("</svg>\n");
    s
}

/// A log-log work-precision chart: |error| against wall time per series
/// (`(label, [(wall s, |error|)])`).
pub fn work_precision_svg(
    title: &str,
    ylabel: &str,
    series: &[(String, Vec<(f64, f64)>)],
) -> String {
    let (w, h) = (720.0, 460.0);
    let (x0, x1, y0, y1) = (80.0, w - 200.0, h - 60.0, 40.0);
    let pts = series.iter().flat_map(|s| s.1.iter());
    let (mut tmin, mut tmax, mut emin, mut emax) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(t, e) in pts {
        if t > 0.0 && e > 0.0 {
            tmin = tmin.min(t);
            tmax = tmax.max(t);
            emin = emin.min(e);
            emax = emax.max(e);
        }
    }
    let (lt0, lt1) = (
        tmin.log10().floor(),
        tmax.log10().ceil().max(tmin.log10().floor() + 1.0),
    );
    let (le0, le1) = (
        emin.log10().floor(),
        emax.log10().ceil().max(emin.log10().floor() + 1.0),
    );
    let px = |t: f64| x0 + (t.log10() - lt0) / (lt1 - lt0) * (x1 - x0);
    let py = |e: f64| y0 - (e.log10() - le0) / (le1 - le0) * (y0 - y1);
    let mut s = svg_begin(w, h);
    let _ = writeln!(s, "<text x=\"{x0}\" y=\"22\">{title}</text>");
    frame(&mut s, x0, x1, y0, y1);
    let mut d = lt0;
    while d <= lt1 + 1e-9 {
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">1e{d:.0}</text>",
            px(10f64.powf(d)),
            y0 + 16.0
        );
        d += 1.0;
    }
    let mut d = le0;
    while d <= le1 + 1e-9 {
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"{}\" text-anchor=\"end\">1e{d:.0}</text>",
            x0 - 6.0,
            py(10f64.powf(d)) + 4.0
        );
        d += 1.0;
    }
    let _ = writeln!(
        s,
        "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">wall time of the step loop (s)</text>",
        0.5 * (x0 + x1),
        y0 + 36.0
    );
    let _ = writeln!(s, "<text x=\"16\" y=\"{0}\" transform=\"rotate(-90 16 {0})\" text-anchor=\"middle\">{ylabel}</text>", 0.5 * (y0 + y1));
    for (i, (label, p)) in series.iter().enumerate() {
        let c = COLORS[i % COLORS.len()];
        let mut path = String::new();
        for (k, &(t, e)) in p.iter().filter(|(t, e)| *t > 0.0 && *e > 0.0).enumerate() {
            let _ = write!(
                path,
                "{}{:.1},{:.1} ",
                if k == 0 { "M" } else { "L" },
                px(t),
                py(e)
            );
            let _ = writeln!(
                s,
                "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"3\" fill=\"{c}\"/>",
                px(t),
                py(e)
            );
        }
        let _ = writeln!(s, "<path d=\"{path}\" fill=\"none\" stroke=\"{c}\"/>");
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"{}\" fill=\"{c}\">{label}</text>",
            x1 + 10.0,
            y1 + 16.0 + 18.0 * i as f64
        );
    }
    s.push_str("</svg>\n");
    s
}

/// The opening of a white `w` × `h` SVG chart.
pub(crate) fn svg_begin(w: f64, h: f64) -> String {
    format!("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n")
}

/// The plot frame `x0..x1` × `y1..y0` (SVG y grows downwards).
pub(crate) fn frame(s: &mut String, x0: f64, x1: f64, y0: f64, y1: f64) {
    let _ = writeln!(
        s,
        "<rect x=\"{x0}\" y=\"{y1}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#444\"/>",
        x1 - x0,
        y0 - y1
    );
}

fn xml(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// A colour map from blue (0) through yellow to red (1).
fn colour(f: f64) -> [u8; 3] {
    let f = f.clamp(0.0, 1.0);
    let stops = [
        [49.0, 54.0, 149.0],
        [116.0, 173.0, 209.0],
        [254.0, 224.0, 144.0],
        [244.0, 109.0, 67.0],
        [165.0, 0.0, 38.0],
    ];
    let x = f * 4.0;
    let i = (x.floor() as usize).min(3);
    let u = x - i as f64;
    let mut c = [0u8; 3];
    for k in 0..3 {
        c[k] = (stops[i][k] * (1.0 - u) + stops[i + 1][k] * u) as u8;
    }
    c
}

/// RGB raster of the temperature rise over the plate (mid-plane layer in 3D), 0-500 K:
/// each particle fills its own cell; eroded cells black, removed material (notch) white.
/// Pixels are the finest cell size, coarsened so the image is at most 1600 px wide.
pub fn temperature_map(sim: &Sim<'_>, f: &ParticleFields) -> (Vec<u8>, u32, u32) {
    temperature_map_at(sim, f, crate::output::Layer::Mid)
}

/// The temperature map of one layer of particles (3D: the mid-plane or the z-min free
/// surface; 2D: the plate).
pub fn temperature_map_at(
    sim: &Sim<'_>,
    f: &ParticleFields,
    layer: crate::output::Layer,
) -> (Vec<u8>, u32, u32) {
    let sc = sim.scene();
    let o = sc.spec().origin;
    let size = sc.spec().size;
    let mut px = sc.h_min();
    while size[0] / px > 1600.0 {
        px *= 2.0;
    }
    let px = px * 0.5; // two pixels per finest cell
    let (w, h) = ((size[0] / px).ceil() as u32, (size[1] / px).ceil() as u32);
    let mut img = vec![255u8; (w * h * 3) as usize];
    for i in 0..sim.particles() {
        let s = sim.site_of_particle(i);
        let c = sc.cell_centre(s);
        let hc = sc.cell_size(s);
        if !layer.contains(sim, i) {
            continue;
        }
        let col = if f.state[i] == 2 {
            [0, 0, 0]
        } else {
            colour(f.dtemp[i] as f64 / 500.0)
        };
        let x0 = ((c[0] - 0.5 * hc[0] - o[0]) / px).round().max(0.0) as u32;
        let x1 = (((c[0] + 0.5 * hc[0] - o[0]) / px).round() as u32).min(w);
        let y0 = ((c[1] - 0.5 * hc[1] - o[1]) / px).round().max(0.0) as u32;
        let y1 = (((c[1] + 0.5 * hc[1] - o[1]) / px).round() as u32).min(h);
        for y in y0..y1 {
            let row = h - 1 - y; // y up
            for x in x0..x1 {
                let k = ((row * w + x) * 3) as usize;
                img[k..k + 3].copy_from_slice(&col);
            }
        }
    }
    (img, w, h)
}

/// Write an RGB8 PNG.
pub fn write_png(p: &Path, rgb: &[u8], w: u32, h: u32) -> std::io::Result<()> {
    std::fs::write(p, encode_png(rgb, w, h)?)
}

/// PNG bytes of an RGB image.
pub fn encode_png(rgb: &[u8], w: u32, h: u32) -> std::io::Result<Vec<u8>> {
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
