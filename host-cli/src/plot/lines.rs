//! Line charts as SVG: band histories (`band.svg`, `sweep.svg`), the 3D layers
//! (`layers.svg`), strain-rate profiles (`profile.svg`) and the work-precision charts of
//! `bench --svg-dir`.

use super::{drawn, header, tick, COLORS, FONT};
use plotters::prelude::*;
use shearband_core::BandTracker;

/// Width and height of the line charts (px; SVG, so they scale).
const SIZE: (u32, u32) = (1100, 820);
/// Text sizes (plotters units; SVG `font-size` is 1/1.24 of this).
const LABEL: u32 = 18;
const DESC: u32 = 21;
const LEGEND: u32 = 17;

/// One line of a panel: `points` are `(x, y)`, a non-finite y breaks the line.
pub(crate) struct Line {
    pub(crate) label: String,
    pub(crate) color: RGBColor,
    pub(crate) points: Vec<(f64, f64)>,
    /// Vertical event mark (dashed, across the panel) instead of a data line.
    pub(crate) mark: bool,
    /// Dots at the data points.
    pub(crate) dots: bool,
}

/// Where a panel's legend goes.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Corner {
    UpperLeft,
    UpperRight,
}

impl Corner {
    fn at(self) -> SeriesLabelPosition {
        match self {
            Corner::UpperLeft => SeriesLabelPosition::UpperLeft,
            Corner::UpperRight => SeriesLabelPosition::UpperRight,
        }
    }
}

/// One chart panel: its y axis (from 0 or fitted to the data) and lines, and where its
/// legend goes (`None`: no legend).
pub(crate) struct Panel {
    pub(crate) ylabel: String,
    pub(crate) from_zero: bool,
    pub(crate) lines: Vec<Line>,
    pub(crate) legend: Option<Corner>,
}

/// The finite runs of `points` (a non-finite coordinate ends a run).
fn runs(points: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
    for &(x, y) in points {
        if x.is_finite() && y.is_finite() {
            if let Some(r) = out.last_mut() {
                r.push((x, y));
            }
        } else if out.last().is_some_and(|r| !r.is_empty()) {
            out.push(Vec::new());
        }
    }
    out.retain(|r| !r.is_empty());
    out
}

/// `lo..hi` widened to something plotters can draw: finite, non-empty.
pub(crate) fn span(lo: f64, hi: f64) -> (f64, f64) {
    match (lo.is_finite(), hi.is_finite()) {
        (true, true) if hi > lo => (lo, hi),
        (true, true) if lo == 0.0 => (0.0, 1.0),
        (true, true) => (lo - 0.5 * lo.abs(), lo + 0.5 * lo.abs()),
        _ => (0.0, 1.0),
    }
}

/// The y range of a panel: the data's with 5 % above (and below, unless it starts at 0).
fn y_span(p: &Panel) -> (f64, f64) {
    let ys = p
        .lines
        .iter()
        .filter(|l| !l.mark)
        .flat_map(|l| l.points.iter().map(|p| p.1))
        .filter(|y| y.is_finite());
    let start = if p.from_zero { 0.0 } else { f64::INFINITY };
    let (lo, hi) = ys.fold((start, f64::NEG_INFINITY), |(a, b), y| (a.min(y), b.max(y)));
    let (lo, hi) = span(lo, hi);
    let pad = 0.05 * (hi - lo);
    (if p.from_zero { lo } else { lo - pad }, hi + pad)
}

/// Draw `lines` on `chart` (event marks span `y`), with legend entries for labelled lines.
fn draw_lines<DB, X, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
    lines: &[Line],
    y: (f64, f64),
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    for l in lines {
        let style = l.color.stroke_width(if l.mark { 2 } else { 3 });
        if l.mark {
            let x = l.points.first().map_or(f64::NAN, |p| p.0);
            if !x.is_finite() {
                continue;
            }
            chart
                .draw_series(DashedLineSeries::new([(x, y.0), (x, y.1)], 8, 6, style))?
                .label(l.label.as_str())
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 24, y)], style));
            continue;
        }
        let mut pieces = runs(&l.points);
        if pieces.is_empty() {
            // no data yet (a front not formed): the legend still names the line
            pieces.push(Vec::new());
        }
        for (k, r) in pieces.into_iter().enumerate() {
            if l.dots {
                chart.draw_series(r.iter().map(|&p| Circle::new(p, 4, l.color.filled())))?;
            }
            let s = chart.draw_series(LineSeries::new(r, style))?;
            if k == 0 && !l.label.is_empty() {
                s.label(l.label.as_str())
                    .legend(move |(x, y)| PathElement::new([(x, y), (x + 24, y)], style));
            }
        }
    }
    Ok(())
}

/// The legend box of a chart's labelled lines.
fn legend<'a, DB: DrawingBackend + 'a, CT: plotters::coord::CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    at: Corner,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    chart
        .configure_series_labels()
        .position(at.at())
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK.mix(0.4))
        .label_font((FONT, LEGEND))
        .margin(12)
        .draw()
}

/// Panels stacked over one linear x axis (`xlabel`, range `x`), each with its own linear y
/// axis, under a title and subtitle.
pub(crate) fn stacked(
    title: &str,
    subtitle: &str,
    xlabel: &str,
    x: (f64, f64),
    panels: &[Panel],
) -> String {
    super::font();
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, SIZE).into_drawing_area();
        drawn(root.fill(&WHITE));
        let body = header(&root, title, subtitle, 1.0);
        let areas = body.split_evenly((panels.len().max(1), 1));
        for (p, area) in panels.iter().zip(&areas) {
            let y = y_span(p);
            let mut chart = drawn(
                ChartBuilder::on(area)
                    .margin_left(10)
                    .margin_right(30)
                    .margin_top(12)
                    .x_label_area_size(56)
                    .y_label_area_size(90)
                    .build_cartesian_2d(x.0..x.1, y.0..y.1),
            );
            drawn(
                chart
                    .configure_mesh()
                    .x_desc(xlabel)
                    .y_desc(p.ylabel.as_str())
                    .x_label_formatter(&tick)
                    .y_label_formatter(&tick)
                    .max_light_lines(4)
                    .label_style((FONT, LABEL))
                    .axis_desc_style((FONT, DESC))
                    .light_line_style(BLACK.mix(0.04))
                    .bold_line_style(BLACK.mix(0.12))
                    .draw(),
            );
            drawn(draw_lines(&mut chart, &p.lines, y));
            if let Some(at) = p
                .legend
                .filter(|_| p.lines.iter().any(|l| !l.label.is_empty()))
            {
                drawn(legend(&mut chart, at));
            }
        }
        drawn(root.present());
    }
    s
}

/// The largest time (µs) of `runs`' rows (`[t s, ...]`), at least 1 ns, rounded up to a
/// nanosecond (so that 100 µs, stored as 99.999…, keeps its tick).
fn t_max_us(runs: &[&[[f64; 4]]]) -> f64 {
    let t = runs
        .iter()
        .flat_map(|r| r.iter().map(|p| p[0]))
        .filter(|t| t.is_finite())
        .fold(1e-9, f64::max);
    (t * 1e9 - 1e-6).ceil() / 1e3
}

/// Dashed vertical marks at the tracker's event times (µs), for the band charts: band
/// initiation and arrest, first cleavage, the crack that decided, the decision.
fn band_marks(b: &BandTracker) -> Vec<Line> {
    let mut m = Vec::new();
    let mut mark = |label: String, t: f64, color: RGBColor| {
        m.push(Line {
            label,
            color,
            points: vec![(t * 1e6, 0.0)],
            mark: true,
            dots: false,
        })
    };
    if let Some(t) = b.initiation {
        mark(
            format!("band initiation, {:.1} µs", t * 1e6),
            t,
            RGBColor(44, 160, 44),
        );
    }
    if let Some((t, len)) = b.arrest {
        mark(
            format!("band arrest, {:.1} µs at {:.1} mm", t * 1e6, len * 1e3),
            t,
            RGBColor(148, 103, 189),
        );
    }
    if let Some((t, at)) = b.first_cleavage {
        mark(
            format!(
                "first cleavage, {:.1} µs at ({:.1}, {:.1}) mm",
                t * 1e6,
                at[0] * 1e3,
                at[1] * 1e3
            ),
            t,
            RGBColor(214, 39, 40),
        );
    }
    if let Some((t, at)) = b.deciding_crack {
        mark(
            format!(
                "deciding crack, {:.1} µs at ({:.1}, {:.1}) mm",
                t * 1e6,
                at[0] * 1e3,
                at[1] * 1e3
            ),
            t,
            RGBColor(255, 127, 14),
        );
    }
    if let Some(t) = b.decided_at {
        mark(
            format!("decided: {}, {:.1} µs", b.outcome.name(), t * 1e6),
            t,
            RGBColor(90, 90, 90),
        );
    }
    m
}

/// Band length (mm, top) and tip speed (m/s, bottom) against time (µs), one line per run
/// (`runs` rows are `[t, length, speed, peak T]` in SI, labelled by the legend text; an empty
/// label for a single run leaves it out). With `band` (a single run) the tracker's event
/// times are marked: initiation, arrest, first cleavage, the deciding crack, the decision.
pub fn band_svg(
    title: &str,
    runs: &[(String, Vec<[f64; 4]>)],
    band: Option<&BandTracker>,
) -> String {
    let rows: Vec<&[[f64; 4]]> = runs.iter().map(|r| r.1.as_slice()).collect();
    let tmax = t_max_us(&rows);
    let marks = band.map(band_marks).unwrap_or_default();
    let panel = |col: usize, scale: f64, ylabel: &str, legend: Option<Corner>| {
        let mut lines: Vec<Line> = runs
            .iter()
            .enumerate()
            .map(|(i, (name, pts))| Line {
                label: if legend.is_some() {
                    name.clone()
                } else {
                    String::new()
                },
                color: COLORS[i % COLORS.len()],
                points: pts.iter().map(|p| (p[0] * 1e6, p[col] * scale)).collect(),
                mark: false,
                dots: false,
            })
            .collect();
        lines.extend(marks.iter().map(|m| Line {
            label: if legend.is_some() {
                m.label.clone()
            } else {
                String::new()
            },
            color: m.color,
            points: m.points.clone(),
            mark: true,
            dots: false,
        }));
        Panel {
            ylabel: ylabel.to_string(),
            from_zero: true,
            lines,
            legend,
        }
    };
    let subtitle = format!(
        "band tracker: length along the band path and tip speed, 0–{tmax:.0} µs{}",
        if runs.len() > 1 {
            format!(", {} runs", runs.len())
        } else {
            String::new()
        }
    );
    stacked(
        title,
        &subtitle,
        "time t (µs)",
        (0.0, tmax),
        &[
            panel(1, 1e3, "band length (mm)", Some(Corner::UpperLeft)),
            panel(2, 1.0, "band tip speed (m/s)", None),
        ],
    )
}

/// 3D runs: the band front x on the mid-plane and on the free surface (top panel, mm) and
/// the temperature rise in the 3 mm ahead of the mid-plane front on each (bottom, K), against
/// time. `mid` and `surface` rows are `[t, front x, ΔT ahead, 0]` (SI; NaN before a front).
pub fn layers_svg(title: &str, mid: Vec<[f64; 4]>, surface: Vec<[f64; 4]>) -> String {
    let tmax = t_max_us(&[&mid, &surface]);
    let layers = [
        ("mid-plane", &mid, COLORS[0]),
        ("free surface", &surface, COLORS[1]),
    ];
    // the front's x is fitted (it runs from the notch tip on), the heating starts at 0
    let panel = |col: usize, scale: f64, ylabel: &str, legend: Option<Corner>| Panel {
        ylabel: ylabel.to_string(),
        from_zero: col == 2,
        lines: layers
            .iter()
            .map(|(name, pts, color)| Line {
                label: name.to_string(),
                color: *color,
                points: pts.iter().map(|p| (p[0] * 1e6, p[col] * scale)).collect(),
                mark: false,
                dots: false,
            })
            .collect(),
        legend,
    };
    stacked(
        title,
        &format!(
            "band front (farthest particle heated ≥ {:.0} K near the tip's y) on the mid-plane and the z = z₀ free surface, 0–{tmax:.0} µs",
            crate::records::fields::FRONT_DT
        ),
        "time t (µs)",
        (0.0, tmax),
        &[
            panel(1, 1e3, "band front x (mm)", Some(Corner::UpperLeft)),
            panel(2, 1.0, "ΔT 0–3 mm ahead of the mid-plane front (K)", None),
        ],
    )
}

/// A decade range `10^floor(log10 lo) .. 10^ceil(log10 hi)` of the positive values.
fn decades(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = v
        .filter(|x| x.is_finite() && *x > 0.0)
        .fold((f64::INFINITY, 0.0f64), |(a, b), x| (a.min(x), b.max(x)));
    if !(lo.is_finite() && hi > 0.0) {
        return (0.1, 1.0);
    }
    let (a, b) = (lo.log10().floor(), hi.log10().ceil());
    (10f64.powf(a), 10f64.powf(b.max(a + 1.0)))
}

/// A log axis tick: `0.01`..`1000` as decimals, other decades as `1e-5`.
fn log_tick(v: &f64) -> String {
    if (1e-2..=1e3).contains(v) {
        format!("{v}")
    } else {
        format!("{v:.0e}")
    }
}

/// A log-log work-precision chart: |error| against wall time per series
/// (`(label, [(wall s, |error|)])`); non-positive points are left out.
pub fn work_precision_svg(
    title: &str,
    ylabel: &str,
    series: &[(String, Vec<(f64, f64)>)],
) -> String {
    super::font();
    let pts = || series.iter().flat_map(|s| s.1.iter().copied());
    let x = decades(pts().filter(|p| p.1 > 0.0).map(|p| p.0));
    let y = decades(pts().filter(|p| p.0 > 0.0).map(|p| p.1));
    let lines: Vec<Line> = series
        .iter()
        .enumerate()
        .map(|(i, (label, p))| Line {
            label: label.clone(),
            color: COLORS[i % COLORS.len()],
            points: p
                .iter()
                .copied()
                .filter(|&(t, e)| t > 0.0 && e > 0.0)
                .collect(),
            mark: false,
            dots: true,
        })
        .collect();
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, (SIZE.0, 700)).into_drawing_area();
        drawn(root.fill(&WHITE));
        let body = header(
            &root,
            title,
            "log-log; each point one spacing of the plane-wave strip",
            1.0,
        );
        let mut chart = drawn(
            ChartBuilder::on(&body)
                .margin_left(10)
                .margin_right(30)
                .margin_top(12)
                .x_label_area_size(56)
                .y_label_area_size(90)
                .build_cartesian_2d((x.0..x.1).log_scale(), (y.0..y.1).log_scale()),
        );
        drawn(
            chart
                .configure_mesh()
                .x_desc("wall time of the step loop (s)")
                .y_desc(ylabel)
                .x_label_formatter(&log_tick)
                .y_label_formatter(&log_tick)
                .label_style((FONT, LABEL))
                .axis_desc_style((FONT, DESC))
                .light_line_style(BLACK.mix(0.04))
                .bold_line_style(BLACK.mix(0.12))
                .draw(),
        );
        drawn(draw_lines(&mut chart, &lines, y));
        drawn(legend(&mut chart, Corner::UpperRight));
        drawn(root.present());
    }
    s
}
