//! The high strain-rate zone ahead of the band tip (issue 5, docs/model.md#what-the-paper-reports): strain-rate
//! profiles along the band path at several times, in a frame moving with the tip, read back
//! from a run's ParaView snapshots and its band history.
//!
//! For each chosen snapshot the band tip `(x_tip, y_tip)` is found in the snapshot itself, in
//! the current configuration the snapshot holds: the particle heated by at least 50 K (the
//! band criterion) that lies farthest along +x (the bands of the notched presets run in +x;
//! the history's tip is in reference coordinates, which can differ by a millimetre after the
//! plate has moved). Particles within `half_width` of the line `y = y_tip` are binned by
//! `ξ = x − x_tip` and the mean plastic strain rate per bin is the profile; the tip speed is
//! interpolated from `history.csv`. How well the
//! profiles collapse is measured over the bins every profile covers by the relative spread
//! `S = ‖p_i − p̄‖₂ / ‖p̄‖₂`, the largest over the profiles (0 for a perfect collapse; two
//! profiles of the same shape shifted by one bin width give about the bin's share of the
//! gradient). A steadily running band has a tip zone of fixed shape, so `S` is small while the
//! band runs and grows when it arrests or accelerates.

use crate::plot::{span, stacked, Corner, Line, Panel, COLORS};
use plotters::style::RGBColor;
use std::fmt::Write as _;
use std::path::Path;

/// One profile: its time, the tip it was measured from and the binned rates.
#[derive(Clone, Debug)]
pub struct Profile {
    /// Snapshot time (s).
    pub time: f64,
    /// Tip position (m).
    pub tip: [f64; 2],
    /// Tip speed from the history (m/s).
    pub speed: f64,
    /// Mean strain rate per bin (1/s), `None` for an empty bin.
    pub rate: Vec<Option<f64>>,
}

/// The profiles of a run and their collapse.
#[derive(Clone, Debug)]
pub struct Profiles {
    /// Bin centres ξ (m).
    pub xi: Vec<f64>,
    /// One per chosen snapshot.
    pub profiles: Vec<Profile>,
    /// Collapse spread over the common bins, the whole window.
    pub spread: f64,
    /// The same, ahead of the tip only (ξ > 0).
    pub spread_ahead: f64,
}

fn between<'a>(s: &'a str, a: &str, b: &str) -> Option<&'a str> {
    let i = s.find(a)? + a.len();
    let j = s[i..].find(b)? + i;
    Some(&s[i..j])
}

/// Positions (3 per point) and the named point-data array of an ASCII `.vtu` written by
/// `shearband run`.
pub fn read_vtu(text: &str, field: &str) -> Result<(Vec<f64>, Vec<f64>), String> {
    let pts = between(
        text,
        "NumberOfComponents=\"3\" format=\"ascii\">",
        "</DataArray>",
    )
    .ok_or("no Points array")?;
    let p = parse_floats(pts)?;
    let v = read_vtu_field(text, field)?;
    if p.len() != 3 * v.len() {
        return Err(format!("{} positions for {} values", p.len() / 3, v.len()));
    }
    Ok((p, v))
}

/// Positions and the named array of snapshot `file` of run `dir`: a `.vtu`, or a split run's
/// `.pvtu` index, whose pieces (one per rank, each its own particles) are read in the
/// index's order and joined.
pub fn read_snapshot(dir: &Path, file: &str, field: &str) -> Result<(Vec<f64>, Vec<f64>), String> {
    let rd = |n: &str| {
        std::fs::read_to_string(dir.join(n)).map_err(|e| format!("{}: {e}", dir.join(n).display()))
    };
    let text = rd(file)?;
    if !file.ends_with(".pvtu") {
        return read_vtu(&text, field).map_err(|e| format!("{}/{file}: {e}", dir.display()));
    }
    let (mut p, mut v) = (Vec::new(), Vec::new());
    let mut rest = text.as_str();
    let mut pieces = 0;
    while let Some(src) = between(rest, "<Piece Source=\"", "\"") {
        let (pp, vv) =
            read_vtu(&rd(src)?, field).map_err(|e| format!("{}/{src}: {e}", dir.display()))?;
        p.extend(pp);
        v.extend(vv);
        pieces += 1;
        let at = rest.find(src).unwrap_or(0) + src.len();
        rest = &rest[at..];
    }
    if pieces == 0 {
        return Err(format!("{}/{file}: no pieces", dir.display()));
    }
    Ok((p, v))
}

/// One named point-data array of such a `.vtu`.
pub fn read_vtu_field(text: &str, field: &str) -> Result<Vec<f64>, String> {
    let tag = format!("Name=\"{field}\" format=\"ascii\">");
    parse_floats(between(text, &tag, "</DataArray>").ok_or(format!("no {field} array"))?)
}

fn parse_floats(s: &str) -> Result<Vec<f64>, String> {
    s.split_whitespace()
        .map(|v| v.parse::<f64>().map_err(|e| format!("{v}: {e}")))
        .collect()
}

/// `(time, tip x, tip y, speed)` rows of a run's `history.csv` (SI).
pub fn read_history(text: &str) -> Result<Vec<[f64; 4]>, String> {
    let file = "history.csv";
    let want = ["time_us", "tip_x_mm", "tip_y_mm", "tip_speed_m_s"];
    crate::studies::table::columns(file, text, &want)?
        .into_iter()
        .map(|(line, f)| {
            let n = |k: usize| crate::studies::table::number(file, line, f[k]);
            Ok([n(0)? * 1e-6, n(1)? * 1e-3, n(2)? * 1e-3, n(3)?])
        })
        .collect()
}

/// `(time, file)` entries of a `.pvd` collection.
pub fn read_pvd(text: &str) -> Vec<(f64, String)> {
    text.split("<DataSet ")
        .skip(1)
        .filter_map(|d| {
            let t = between(d, "timestep=\"", "\"")?.parse::<f64>().ok()? * 1e-6;
            Some((t, between(d, "file=\"", "\"")?.to_string()))
        })
        .collect()
}

fn interp(rows: &[[f64; 4]], t: f64) -> [f64; 4] {
    if t <= rows[0][0] {
        return rows[0];
    }
    let mut best = rows[0];
    for w in rows.windows(2) {
        if w[0][0] <= t && t <= w[1][0] {
            let f = if w[1][0] > w[0][0] {
                (t - w[0][0]) / (w[1][0] - w[0][0])
            } else {
                0.0
            };
            let mut r = [0.0; 4];
            for k in 0..4 {
                r[k] = w[0][k] + f * (w[1][k] - w[0][k]);
            }
            return r;
        }
        best = w[1];
    }
    best
}

/// Build the profiles of the snapshots nearest to `times` (s) or, when empty, of three
/// snapshots spread over those where the band runs at ≥ 200 m/s.
pub fn profiles(
    dir: &Path,
    times: &[f64],
    half_width: f64,
    window: f64,
    bin: f64,
) -> Result<Profiles, String> {
    let rd = |n: &str| {
        std::fs::read_to_string(dir.join(n)).map_err(|e| format!("{}: {e}", dir.join(n).display()))
    };
    let hist = read_history(&rd("history.csv")?)?;
    if hist.is_empty() {
        return Err("history.csv has no rows".into());
    }
    let snaps = read_pvd(&rd("snapshots.pvd")?);
    if snaps.is_empty() {
        return Err("snapshots.pvd lists no snapshot (run with --vtu-every)".into());
    }
    let chosen = choose(&snaps, &hist, times)?;
    let nbf = (2.0 * window / bin).round();
    if !(nbf.is_finite() && (2.0..=100_000.0).contains(&nbf)) {
        return Err(format!(
            "2 × window / bin = {nbf}: allowed 2 to 100000 bins (window and bin must be finite)"
        ));
    }
    let nb = nbf as usize;
    let xi: Vec<f64> = (0..nb).map(|i| -window + (i as f64 + 0.5) * bin).collect();
    let bins = Bins {
        half_width,
        window,
        bin,
        count: nb,
    };
    let mut out = Vec::new();
    for (t, file) in chosen {
        let text = rd(&file)?;
        out.push(profile(&text, &file, interp(&hist, t), t, &bins)?);
    }
    let spread = spread_over(&out, &xi, &|_| true);
    let spread_ahead = spread_over(&out, &xi, &|x| x > 0.0);
    Ok(Profiles {
        xi,
        profiles: out,
        spread,
        spread_ahead,
    })
}

/// The snapshots nearest to `times` or, when empty, three spread over those where the band
/// runs at ≥ 200 m/s (by the history `hist`).
fn choose(
    snaps: &[(f64, String)],
    hist: &[[f64; 4]],
    times: &[f64],
) -> Result<Vec<(f64, String)>, String> {
    if !times.is_empty() {
        return Ok(times
            .iter()
            .map(|&t| {
                snaps
                    .iter()
                    .min_by(|a, b| (a.0 - t).abs().total_cmp(&(b.0 - t).abs()))
                    .cloned()
                    .unwrap()
            })
            .collect());
    }
    let running: Vec<&(f64, String)> = snaps
        .iter()
        .filter(|(t, _)| interp(hist, *t)[3] >= 200.0)
        .collect();
    if running.len() < 2 {
        return Err(format!(
            "the band runs (tip speed >= 200 m/s) in only {} snapshot(s); give --times or write snapshots more often",
            running.len()
        ));
    }
    let k = running.len();
    let mut pick = vec![running[0], running[k / 2], running[k - 1]];
    pick.dedup_by(|a, b| a.1 == b.1);
    Ok(pick.into_iter().cloned().collect())
}

/// The strip and bins a profile is measured over (m).
struct Bins {
    half_width: f64,
    window: f64,
    bin: f64,
    count: usize,
}

/// The profile of the snapshot `text` (file `file`, time `t`, history row `h` there).
fn profile(text: &str, file: &str, h: [f64; 4], t: f64, bins: &Bins) -> Result<Profile, String> {
    let (pos, rate) = read_vtu(text, "strain_rate")?;
    let dtemp = read_vtu_field(text, "temperature_rise")?;
    if dtemp.len() != rate.len() {
        return Err(format!(
            "{file}: temperature_rise and strain_rate differ in length"
        ));
    }
    let Some(tip) = (0..dtemp.len())
        .filter(|&i| dtemp[i] >= 50.0)
        .max_by(|&a, &b| pos[3 * a].total_cmp(&pos[3 * b]))
    else {
        return Err(format!("{file}: no particle is 50 K hotter: no band yet"));
    };
    let (tx, ty) = (pos[3 * tip], pos[3 * tip + 1]);
    let nb = bins.count;
    let mut sum = vec![0.0; nb];
    let mut cnt = vec![0u32; nb];
    for (i, r) in rate.iter().enumerate() {
        let (x, y) = (pos[3 * i], pos[3 * i + 1]);
        if (y - ty).abs() > bins.half_width {
            continue;
        }
        // (a point on a bin edge goes up, whatever the rounding of x − x_tip)
        let b = ((x - tx + bins.window) / bins.bin + 1e-6).floor();
        if b >= 0.0 && (b as usize) < nb {
            sum[b as usize] += r;
            cnt[b as usize] += 1;
        }
    }
    Ok(Profile {
        time: t,
        tip: [tx, ty],
        speed: h[3],
        rate: (0..nb)
            .map(|b| (cnt[b] > 0).then(|| sum[b] / cnt[b] as f64))
            .collect(),
    })
}

/// The collapse spread `S` of the profiles `out` over the bins (centres `xi`) that `keep`
/// keeps and every profile covers (NaN with fewer than two profiles or no common bin).
fn spread_over(out: &[Profile], xi: &[f64], keep: &dyn Fn(f64) -> bool) -> f64 {
    let common: Vec<usize> = (0..xi.len())
        .filter(|&b| keep(xi[b]) && out.iter().all(|p| p.rate[b].is_some()))
        .collect();
    if common.is_empty() || out.len() < 2 {
        return f64::NAN;
    }
    let mean: Vec<f64> = common
        .iter()
        .map(|&b| out.iter().map(|p| p.rate[b].unwrap()).sum::<f64>() / out.len() as f64)
        .collect();
    let norm = mean.iter().map(|v| v * v).sum::<f64>().sqrt();
    out.iter()
        .map(|p| {
            common
                .iter()
                .zip(&mean)
                .map(|(&b, m)| (p.rate[b].unwrap() - m).powi(2))
                .sum::<f64>()
                .sqrt()
                / norm
        })
        // NaN (a non-finite rate) propagates: it must not read as a perfect collapse
        .fold(0.0, |a: f64, b: f64| {
            if a.is_nan() || b.is_nan() {
                f64::NAN
            } else {
                a.max(b)
            }
        })
}

/// The profiles as CSV: `xi_mm` then one strain-rate column per snapshot.
pub fn csv(p: &Profiles) -> String {
    let mut s = String::from("xi_mm");
    for q in &p.profiles {
        let _ = write!(s, ",rate_at_{:.1}us_per_s", q.time * 1e6);
    }
    s.push('\n');
    for (b, x) in p.xi.iter().enumerate() {
        let _ = write!(s, "{:.4}", x * 1e3);
        for q in &p.profiles {
            match q.rate[b] {
                Some(v) => {
                    let _ = write!(s, ",{v:.4e}");
                }
                None => s.push(','),
            }
        }
        s.push('\n');
    }
    s
}

/// Strain-rate profiles against ξ = x − x_tip (mm), one line (and a dot per bin) per
/// snapshot, the tip marked (one SVG chart).
pub fn svg(p: &Profiles, title: &str) -> String {
    let xmin = p.xi.first().copied().unwrap_or(0.0) * 1e3;
    let xmax = p.xi.last().copied().unwrap_or(1.0) * 1e3;
    let peak = p
        .profiles
        .iter()
        .flat_map(|q| q.rate.iter().flatten())
        .fold(0.0f64, |a, &b| a.max(b));
    // the rate in units of 10^k /s, so the tick labels stay short
    let k = if peak > 0.0 {
        peak.log10().floor()
    } else {
        0.0
    };
    let unit = 10f64.powf(k);
    let mut lines: Vec<Line> = p
        .profiles
        .iter()
        .enumerate()
        .map(|(i, q)| Line {
            label: format!(
                "t = {:.1} µs, tip x = {:.1} mm, {:.0} m/s",
                q.time * 1e6,
                q.tip[0] * 1e3,
                q.speed
            ),
            color: COLORS[i % COLORS.len()],
            points: p
                .xi
                .iter()
                .zip(&q.rate)
                .map(|(x, r)| (x * 1e3, r.map_or(f64::NAN, |v| v / unit)))
                .collect(),
            mark: false,
            // dots: a bin of its own between empty ones still shows
            dots: true,
        })
        .collect();
    lines.push(Line {
        label: "band tip (ξ = 0)".into(),
        color: RGBColor(120, 120, 120),
        points: vec![(0.0, 0.0)],
        mark: true,
        dots: false,
    });
    let (x0, x1) = span(xmin, xmax);
    stacked(
        title,
        &format!(
            "mean over a strip about the tip's y, frame moving with the tip; collapse spread S = {:.2} (ahead of the tip {:.2})",
            p.spread, p.spread_ahead
        ),
        "ξ = x − x_tip (mm)",
        (x0, x1),
        &[Panel {
            ylabel: format!("plastic strain rate (10^{k:.0} 1/s)"),
            from_zero: true,
            lines,
            legend: Some(Corner::UpperRight),
        }],
    )
}

/// How close two snapshots' fields are: for every particle of `b` (e.g. the 2D run) inside
/// the window, the nearest particle of `a` (e.g. the 3D run's mid-plane: particles within
/// `z_band` of `z_mid`) in x-y, within `tol`. Returns (points compared, RMS of the
/// difference, largest |difference|, largest |value of b|).
pub fn compare_fields(
    a: (&[f64], &[f64]),
    b: (&[f64], &[f64]),
    z_mid: Option<(f64, f64)>,
    window: ([f64; 2], [f64; 2]),
    tol: f64,
) -> (usize, f64, f64, f64) {
    let (pa, va) = a;
    let (pb, vb) = b;
    // bucket `a` on a grid of cell `tol`
    let key = |x: f64, y: f64| ((x / tol).floor() as i64, (y / tol).floor() as i64);
    let mut grid: std::collections::BTreeMap<(i64, i64), Vec<usize>> = Default::default();
    for i in 0..va.len() {
        if let Some((zm, zb)) = z_mid {
            if (pa[3 * i + 2] - zm).abs() > zb {
                continue;
            }
        }
        grid.entry(key(pa[3 * i], pa[3 * i + 1]))
            .or_default()
            .push(i);
    }
    let (lo, hi) = window;
    let (mut n, mut s2, mut dmax, mut bmax) = (0usize, 0.0f64, 0.0f64, 0.0f64);
    for j in 0..vb.len() {
        let (x, y) = (pb[3 * j], pb[3 * j + 1]);
        if x < lo[0] || x > hi[0] || y < lo[1] || y > hi[1] {
            continue;
        }
        let (kx, ky) = key(x, y);
        let mut best: Option<(f64, usize)> = None;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for &i in grid
                    .get(&(kx + dx, ky + dy))
                    .map(|v| v.as_slice())
                    .unwrap_or(&[])
                {
                    let d = (pa[3 * i] - x).hypot(pa[3 * i + 1] - y);
                    if d <= tol && best.is_none_or(|(bd, _)| d < bd) {
                        best = Some((d, i));
                    }
                }
            }
        }
        if let Some((_, i)) = best {
            let d = va[i] - vb[j];
            n += 1;
            s2 += d * d;
            dmax = dmax.max(d.abs());
            bmax = bmax.max(vb[j].abs());
        }
    }
    (
        n,
        if n > 0 {
            (s2 / n as f64).sqrt()
        } else {
            f64::NAN
        },
        dmax,
        bmax,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A synthetic run: points on a line at y = 0 (and a decoy row 5 mm off), a heated band
    /// up to `tip` and a strain-rate bump `shape(x − tip)` travelling with it.
    fn write_run(dir: &Path, tips: &[f64], shape: &dyn Fn(f64, usize) -> f64) {
        std::fs::create_dir_all(dir).unwrap();
        let mut pvd = String::from("<VTKFile type=\"Collection\">\n<Collection>\n");
        let mut hist = String::from("time_us,tip_x_mm,tip_y_mm,tip_speed_m_s\n");
        for (k, tip) in tips.iter().enumerate() {
            let (mut pos, mut rate, mut dt) = (String::new(), String::new(), String::new());
            for row in [0.0, 5e-3] {
                for i in 0..400 {
                    let x = (i as f64 + 0.5) * 1e-4; // off the bin edges
                    pos.push_str(&format!("{x:e} {row:e} 0 "));
                    let on = row == 0.0;
                    rate.push_str(&format!("{} ", if on { shape(x - tip, k) } else { 9e9 }));
                    dt.push_str(&format!("{} ", if on && x <= *tip { 100.0 } else { 0.0 }));
                }
            }
            let vtu = format!(
                "<DataArray type=\"Float32\" Name=\"temperature_rise\" format=\"ascii\">{dt}</DataArray>\n<DataArray type=\"Float32\" Name=\"strain_rate\" format=\"ascii\">{rate}</DataArray>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">{pos}</DataArray>"
            );
            std::fs::write(dir.join(format!("s{k}.vtu")), vtu).unwrap();
            let t = 10.0 * (k + 1) as f64;
            pvd.push_str(&format!("<DataSet timestep=\"{t}\" file=\"s{k}.vtu\"/>\n"));
            hist.push_str(&format!("{t},{},0,1000\n", tip * 1e3));
        }
        std::fs::write(dir.join("snapshots.pvd"), pvd).unwrap();
        std::fs::write(dir.join("history.csv"), hist).unwrap();
    }

    #[test]
    fn a_travelling_profile_collapses_and_a_changing_one_does_not() {
        let d = std::env::temp_dir().join(format!("shearband-profile-{}", std::process::id()));
        let bump = |xi: f64| 1e5 * (-(xi / 2e-3).powi(2)).exp();
        // the tips sit on bin edges of the moving frame: a pure translation
        write_run(&d, &[0.0100, 0.0200, 0.0300], &|xi, _| bump(xi));
        let p = profiles(&d, &[], 0.5e-3, 5e-3, 0.5e-3).unwrap();
        assert_eq!(p.profiles.len(), 3);
        assert!((p.profiles[1].tip[0] - 0.01995).abs() < 1e-9);
        assert!(p.spread < 1e-6, "translation: S = {}", p.spread);
        // the decoy row (5 mm off the path) is never averaged in
        assert!(p.profiles[0].rate.iter().flatten().all(|v| *v < 2e5));
        // a profile that grows by half between snapshots does not collapse
        write_run(&d, &[0.0100, 0.0200, 0.0300], &|xi, k| {
            bump(xi) * (1.0 + 0.5 * k as f64)
        });
        let p = profiles(&d, &[], 0.5e-3, 5e-3, 0.5e-3).unwrap();
        // profiles 1, 1.5, 2 times the bump: the largest deviation from the mean (1.5) is 1/3
        assert!((p.spread - 1.0 / 3.0).abs() < 1e-6, "S = {}", p.spread);
        let _ = std::fs::remove_dir_all(&d);
    }
}
