//! docs/model.md against the code: every constant its tables state, with its value and its
//! source, and every anchor of docs/model.md that the repository cites.
//!
//! A constants table is any table of the page whose header has a `code` column and a
//! `value (SI)` column (compared to a relative 1e-12, or exactly for words: enum variants,
//! `true`/`false`) or a `value (rounded)` column (compared to half a unit of the last digit
//! written). The `code` cell names the constant (`Material::young`, `sim::T_LIMIT`,
//! `zrr.boundaries[0].hold_until`, `zrr(height=0.2).slots[0].b[1]`, …); a key the test does not
//! know fails, so the page cannot state a constant that is not checked. The `source` cell
//! must be one or more of the four sources the page defines, separated by `;`.

use std::path::{Path, PathBuf};

use shearband_core::band::{Criterion, TrackParams};
use shearband_core::material::{self, Material};
use shearband_core::presets::{self, preset, PresetOptions};
use shearband_core::scene::{KernelParams, SceneSpec, Shape};
use shearband_core::sim;
use shearband_core::Projectile;

/// Every public field of [`Material`], in declaration order. The page must state each one
/// (`Material::<field>`); [`material_field`] reads each one.
const MATERIAL_FIELDS: [&str; 33] = [
    "model",
    "young",
    "poisson",
    "density",
    "specific_heat",
    "taylor_quinney",
    "expansion",
    "sigma0",
    "eps0",
    "hardening",
    "rate_exponent",
    "rate_ref",
    "softening",
    "softening_temp",
    "t0",
    "theta",
    "backstress",
    "elastic_ratio",
    "substep_tol",
    "implicit_above",
    "sigma_cr",
    "band_damage",
    "eps1",
    "eps2",
    "rate_r",
    "gamma",
    "viscosity",
    "fluid_ratio_cap",
    "band_width",
    "band_length",
    "band_cell",
    "nonlocal_m",
    "sigma_cr_nl",
];

/// The sources a constant may name.
const SOURCES: [&str; 4] = ["the paper", "DYME-2D", "a handbook", "an estimate"];

/// A value the page states or the code has.
#[derive(Clone, Debug, PartialEq)]
enum Value {
    Num(f64),
    Word(String),
}

fn num(v: f64) -> Option<Value> {
    Some(Value::Num(v))
}

fn word(w: impl std::fmt::Debug) -> Option<Value> {
    Some(Value::Word(format!("{w:?}")))
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

fn model_md() -> String {
    let p = root().join("docs/model.md");
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The cells of a table line (`| a | b |` → `["a", "b"]`).
fn cells(line: &str) -> Vec<String> {
    let t = line.trim();
    let t = t.strip_prefix('|').unwrap_or(t);
    let t = t.strip_suffix('|').unwrap_or(t);
    t.split('|').map(|c| c.trim().to_string()).collect()
}

/// One row of a constants table.
#[derive(Debug)]
struct Row {
    line: usize,
    key: String,
    value: String,
    /// The value is rounded to the digits written (a `value (rounded)` column).
    rounded: bool,
    source: Option<String>,
}

/// Every row of the page's constants tables.
fn rows(doc: &str) -> Vec<Row> {
    let lines: Vec<&str> = doc.lines().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i + 1 < lines.len() {
        let is_header =
            lines[i].trim_start().starts_with('|') && lines[i + 1].trim_start().starts_with("|---");
        if !is_header {
            i += 1;
            continue;
        }
        let head = cells(lines[i]);
        let col = |name: &str| head.iter().position(|h| h == name);
        let (code, exact, rounded) = (col("code"), col("value (SI)"), col("value (rounded)"));
        let source = col("source");
        i += 2;
        let Some(code) = code else { continue };
        let (value, is_rounded) = match (exact, rounded) {
            (Some(v), None) => (v, false),
            (None, Some(v)) => (v, true),
            _ => panic!(
                "model.md line {}: a table with a `code` column needs one `value (SI)` or \
                 `value (rounded)` column",
                i - 1
            ),
        };
        while i < lines.len() && lines[i].trim_start().starts_with('|') {
            let c = cells(lines[i]);
            assert_eq!(
                c.len(),
                head.len(),
                "model.md line {}: {} cells, the header has {} (a `|` inside a cell?)",
                i + 1,
                c.len(),
                head.len()
            );
            out.push(Row {
                line: i + 1,
                key: c[code].trim_matches('`').to_string(),
                value: c[value].trim_matches('`').to_string(),
                rounded: is_rounded,
                source: source.map(|s| c[s].clone()),
            });
            i += 1;
        }
    }
    out
}

/// The field `f` of `m`: the explicit list of what the page must state.
fn material_field(m: &Material, f: &str) -> Option<Value> {
    match f {
        "model" => word(m.model),
        "young" => num(m.young),
        "poisson" => num(m.poisson),
        "density" => num(m.density),
        "specific_heat" => num(m.specific_heat),
        "taylor_quinney" => num(m.taylor_quinney),
        "expansion" => num(m.expansion),
        "sigma0" => num(m.sigma0),
        "eps0" => num(m.eps0),
        "hardening" => num(m.hardening),
        "rate_exponent" => num(m.rate_exponent),
        "rate_ref" => num(m.rate_ref),
        "softening" => num(m.softening),
        "softening_temp" => num(m.softening_temp),
        "t0" => num(m.t0),
        "theta" => num(m.theta),
        "backstress" => num(m.backstress),
        "elastic_ratio" => num(m.elastic_ratio),
        "substep_tol" => num(m.substep_tol),
        "implicit_above" => num(f64::from(m.implicit_above)),
        "sigma_cr" => num(m.sigma_cr),
        "band_damage" => Some(Value::Word(m.band_damage.to_string())),
        "eps1" => num(m.eps1),
        "eps2" => num(m.eps2),
        "rate_r" => num(m.rate_r),
        "gamma" => num(m.gamma),
        "viscosity" => num(m.viscosity),
        "fluid_ratio_cap" => num(m.fluid_ratio_cap),
        "band_width" => num(m.band_width),
        "band_length" => num(m.band_length),
        "band_cell" => num(m.band_cell),
        "nonlocal_m" => num(m.nonlocal_m),
        "sigma_cr_nl" => num(m.sigma_cr_nl),
        _ => None,
    }
}

/// The derived quantities of [`Material`] the page states (`name()`, `name(arg)`).
fn material_method(m: &Material, call: &str) -> Option<Value> {
    let (name, arg) = call.strip_suffix(')')?.split_once('(')?;
    match (name, arg) {
        ("shear_modulus", "") => num(m.shear_modulus()),
        ("lame", "") => num(m.lame()),
        ("bulk_modulus", "") => num(m.bulk_modulus()),
        ("dilatational_speed", "") => num(m.dilatational_speed()),
        ("shear_speed", "") => num(m.shear_speed()),
        ("critical_strain", a) => num(m.critical_strain(a.parse().ok()?)),
        _ => None,
    }
}

/// `name[i]` → `("name", Some(i))`, `name` → `("name", None)`.
fn indexed(tok: &str) -> Option<(&str, Option<usize>)> {
    match tok.split_once('[') {
        Some((n, rest)) => Some((n, Some(rest.strip_suffix(']')?.parse().ok()?))),
        None => Some((tok, None)),
    }
}

/// The field at `path` of a preset's spec.
fn spec_field(s: &SceneSpec, path: &str) -> Option<Value> {
    if let Some(f) = path.strip_prefix("material.") {
        return material_field(&s.material, f);
    }
    let toks: Vec<&str> = path.split('.').collect();
    let mut t = Vec::new();
    for tok in &toks {
        t.push(indexed(tok)?);
    }
    match t.as_slice() {
        [("size", Some(i))] => num(*s.size.get(*i)?),
        [("spacing", None)] => num(s.spacing),
        [("end_time", None)] => num(s.end_time),
        [("dt_safety", None)] => num(s.dt_safety),
        [("output_interval", None)] => num(s.output_interval),
        [("kernel", None), ("dilation", None)] => num(s.kernel.dilation),
        [("slots", Some(i)), field] => {
            let sl = s.slots.get(*i)?;
            match field {
                ("a", Some(j)) => num(*sl.a.get(*j)?),
                ("b", Some(j)) => num(*sl.b.get(*j)?),
                ("width", None) => num(sl.width),
                _ => None,
            }
        }
        [("boundaries", Some(i)), field] => {
            let b = s.boundaries.get(*i)?;
            match field {
                ("range", Some(j)) => num(*b.range.get(*j)?),
                ("amplitude", None) => num(b.amplitude),
                ("component", None) => num(b.component as f64),
                ("hold_until", None) => num(b.hold_until),
                ("after", None) => word(b.after),
                ("face", None) => word(b.face),
                ("ramp", None) => match b.shape {
                    Shape::RampHold { ramp } => num(ramp),
                    _ => None,
                },
                _ => None,
            }
        }
        _ => None,
    }
}

/// A preset key: `name.path` or `name(opt=value,…).path` (options `height`, `width`,
/// `velocity`, `spacing`, in SI).
fn preset_field(key: &str) -> Option<Value> {
    let (head, path) = match key.find('(') {
        Some(open) => {
            let close = key[open..].find(')')? + open;
            (&key[..=close], key[close + 1..].strip_prefix('.')?)
        }
        None => key.split_once('.')?,
    };
    let (name, opts) = match head.split_once('(') {
        Some((n, o)) => (n, o.strip_suffix(')')?),
        None => (head, ""),
    };
    let mut o = PresetOptions::default();
    for kv in opts.split(',').filter(|kv| !kv.is_empty()) {
        let (k, v) = kv.split_once('=')?;
        let v: f64 = v.trim().parse().ok()?;
        match k.trim() {
            "height" => o.height = Some(v),
            "width" => o.width = Some(v),
            "velocity" => o.velocity = Some(v),
            "spacing" => o.spacing = Some(v),
            _ => return None,
        }
    }
    spec_field(&preset(name, o)?, path)
}

/// What the code says for a key of the page, or `None` for a key the test does not know.
fn lookup(key: &str) -> Option<Value> {
    let m = Material::c300();
    if let Some(f) = key.strip_prefix("Material::") {
        return if f.ends_with(')') {
            material_method(&m, f)
        } else {
            material_field(&m, f)
        };
    }
    let kp = KernelParams::default();
    let tp = TrackParams::default();
    match key {
        "material::RATE_CAP" => num(material::RATE_CAP),
        "material::MAX_SUBSTEPS" => num(material::MAX_SUBSTEPS as f64),
        "material::FLUID_KAPPA" => num(material::FLUID_KAPPA),
        "material::FLUID_KAPPA_3D" => num(material::FLUID_KAPPA_3D),
        "material::BAND_WIDTH_RANGE.start()" => num(*material::BAND_WIDTH_RANGE.start()),
        "material::BAND_WIDTH_RANGE.end()" => num(*material::BAND_WIDTH_RANGE.end()),
        "material::BAND_LENGTH_RANGE.start()" => num(*material::BAND_LENGTH_RANGE.start()),
        "material::BAND_LENGTH_RANGE.end()" => num(*material::BAND_LENGTH_RANGE.end()),
        "sim::T_LIMIT" => num(sim::T_LIMIT),
        "sim::MASS_FLOOR" => num(sim::MASS_FLOOR),
        "sim::ENERGY_TOL" => num(sim::ENERGY_TOL),
        "KernelParams::dilation" => num(kp.dilation),
        "KernelParams::basis" => word(kp.basis),
        "KernelParams::enforcement" => word(kp.enforcement),
        "KernelParams::collocation" => word(kp.collocation),
        "TrackParams::criterion" => match tp.criterion {
            Criterion::Temperature(dt) => num(dt),
            Criterion::Strain(_) => word(tp.criterion),
        },
        "TrackParams::fluid" => Some(Value::Word(tp.fluid.to_string())),
        "TrackParams::window" => num(tp.window),
        "TrackParams::near" => num(tp.near),
        "TrackParams::arrest_speed" => num(tp.arrest_speed),
        "TrackParams::grow" => num(tp.grow),
        "TrackParams::seed" => num(tp.seed),
        "TrackParams::edge" => num(tp.edge),
        "TrackParams::link" => num(tp.link),
        "TrackParams::kink_min_deg" => num(tp.kink_min_deg),
        "TrackParams::kink_max_deg" => num(tp.kink_max_deg),
        "Projectile::DEFAULT_LENGTH" => num(Projectile::DEFAULT_LENGTH),
        "Projectile::DEFAULT_DIAMETER" => num(Projectile::DEFAULT_DIAMETER),
        "Projectile::bar_speed()" => num(Projectile::of(&m, 0.0).bar_speed()),
        "presets::TIP_RADIUS" => num(presets::TIP_RADIUS),
        _ => preset_field(key),
    }
}

/// Half a unit of the last digit of a written number (`5864` → 0.5, `7.692e10` → 5e6).
fn half_unit(written: &str) -> f64 {
    let (mant, exp) = match written.split_once(['e', 'E']) {
        Some((m, e)) => (m, e.parse::<i32>().expect("exponent")),
        None => (written, 0),
    };
    let decimals = mant.split_once('.').map_or(0, |(_, d)| d.len() as i32);
    0.5 * 10f64.powi(exp - decimals)
}

/// Whether the page's `written` value agrees with the code's `code` value.
fn agrees(written: &str, rounded: bool, code: &Value) -> Result<(), String> {
    let doc = match written.parse::<f64>() {
        Ok(v) => Value::Num(v),
        Err(_) => Value::Word(written.to_string()),
    };
    match (&doc, code) {
        (Value::Num(d), Value::Num(c)) => {
            let ok = if rounded {
                (d - c).abs() <= half_unit(written) * (1.0 + 1e-9)
            } else {
                d == c || (d - c).abs() <= 1e-12 * d.abs().max(c.abs())
            };
            if ok {
                Ok(())
            } else {
                Err(format!("the page says {written}, the code has {c:e}"))
            }
        }
        (Value::Word(d), Value::Word(c)) if d == c => Ok(()),
        _ => Err(format!("the page says {written}, the code has {code:?}")),
    }
}

/// The field names of `Material`'s `Debug` form: every field, public or not, in order.
fn debug_fields(m: &Material) -> Vec<String> {
    let d = format!("{m:?}");
    let inner = d
        .strip_prefix("Material { ")
        .and_then(|r| r.strip_suffix(" }"))
        .unwrap_or_else(|| panic!("unexpected Debug form {d}"));
    inner
        .split(", ")
        .map(|kv| kv.split_once(": ").expect("field: value").0.to_string())
        .collect()
}

#[test]
fn the_field_list_is_every_field_of_material() {
    let m = Material::c300();
    assert_eq!(
        debug_fields(&m),
        MATERIAL_FIELDS,
        "Material's fields changed: update MATERIAL_FIELDS, material_field and docs/model.md"
    );
    for f in MATERIAL_FIELDS {
        assert!(material_field(&m, f).is_some(), "material_field misses {f}");
    }
}

#[test]
fn every_material_field_is_in_the_tables() {
    let rows = rows(&model_md());
    let missing: Vec<&str> = MATERIAL_FIELDS
        .iter()
        .copied()
        .filter(|f| {
            let key = format!("Material::{f}");
            !rows.iter().any(|r| r.key == key && !r.rounded)
        })
        .collect();
    assert!(
        missing.is_empty(),
        "docs/model.md states no value (SI) for Material::{missing:?}"
    );
}

#[test]
fn every_constant_in_the_tables_equals_the_code() {
    let rows = rows(&model_md());
    assert!(rows.len() > 100, "only {} table rows found", rows.len());
    let mut bad = Vec::new();
    for r in &rows {
        match lookup(&r.key) {
            None => bad.push(format!(
                "line {}: `{}` is not a constant this test knows",
                r.line, r.key
            )),
            Some(v) => {
                if let Err(e) = agrees(&r.value, r.rounded, &v) {
                    bad.push(format!("line {}: `{}`: {e}", r.line, r.key));
                }
            }
        }
    }
    assert!(
        bad.is_empty(),
        "docs/model.md disagrees with the code:\n{}",
        bad.join("\n")
    );
}

#[test]
fn every_constant_names_its_source() {
    let rows = rows(&model_md());
    let mut bad = Vec::new();
    for r in rows.iter().filter(|r| !r.rounded) {
        let Some(src) = &r.source else {
            bad.push(format!("line {}: `{}` has no source column", r.line, r.key));
            continue;
        };
        for s in src.split(';').map(str::trim) {
            if !SOURCES.contains(&s) {
                bad.push(format!(
                    "line {}: `{}`: source {s:?} is not one of {SOURCES:?}",
                    r.line, r.key
                ));
            }
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

#[test]
fn the_check_catches_a_changed_constant() {
    // (the comparison itself: a constant off in its 12th digit, or a word that differs, fails)
    let young = lookup("Material::young").unwrap();
    assert!(agrees("200e9", false, &young).is_ok());
    assert!(agrees("200.000000001e9", false, &young).is_err());
    assert!(agrees("Elastic", false, &lookup("Material::model").unwrap()).is_err());
    assert!(agrees(
        "5864",
        true,
        &lookup("Material::dilatational_speed()").unwrap()
    )
    .is_ok());
    assert!(agrees(
        "5865",
        true,
        &lookup("Material::dilatational_speed()").unwrap()
    )
    .is_err());
    assert!(lookup("Material::no_such_field").is_none());
    assert!(lookup("zrr.boundaries[0].no_such_field").is_none());
    assert_eq!(
        lookup("zrr(height=0.2).slots[0].b[1]"),
        Some(Value::Num(0.5 * 0.2))
    );
}

/// GitHub's anchor of a heading: lower case, punctuation but `-` and `_` dropped, spaces to
/// hyphens.
fn slug(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter(|c| c.is_alphanumeric() || *c == '-' || *c == '_' || *c == ' ')
        .map(|c| if c == ' ' { '-' } else { c })
        .collect()
}

fn files(dir: &Path, exts: &[&str], out: &mut Vec<PathBuf>) {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    for e in rd.flatten() {
        let p = e.path();
        if p.is_dir() {
            files(&p, exts, out);
        } else if p
            .extension()
            .and_then(|x| x.to_str())
            .is_some_and(|x| exts.contains(&x))
        {
            out.push(p);
        }
    }
}

/// The anchors cited after `marker` in `text`.
fn anchors_after<'t>(text: &'t str, marker: &str) -> Vec<&'t str> {
    text.match_indices(marker)
        .map(|(i, _)| {
            let rest = &text[i + marker.len()..];
            let end = rest
                .find(|c: char| !(c.is_alphanumeric() || c == '-' || c == '_'))
                .unwrap_or(rest.len());
            &rest[..end]
        })
        .collect()
}

#[test]
fn every_cited_anchor_of_model_md_exists() {
    let doc = model_md();
    let mut fence = false;
    let mut anchors = Vec::new();
    for line in doc.lines() {
        if line.trim_start().starts_with("```") {
            fence = !fence;
        }
        if !fence && line.starts_with('#') {
            anchors.push(slug(line.trim_start_matches('#')));
        }
    }
    let mut dupes = anchors.clone();
    dupes.sort();
    dupes.dedup();
    assert_eq!(dupes.len(), anchors.len(), "two headings share an anchor");
    let r = root();
    let mut paths = vec![r.join("README.md")];
    files(&r.join("docs"), &["md"], &mut paths);
    for d in [
        "core/src",
        "host-cli/src",
        "host-cli/tests",
        "tests/src",
        "tests/tests",
        "wasm/src",
    ] {
        files(&r.join(d), &["rs"], &mut paths);
    }
    let mut bad = Vec::new();
    for p in &paths {
        let text = std::fs::read_to_string(p).unwrap();
        let mut cited = anchors_after(&text, "model.md#");
        if p.ends_with("docs/model.md") {
            cited.extend(anchors_after(&text, "](#"));
        }
        for a in cited {
            // (`model.md#` with no anchor after it is not a citation: this file's own search
            // strings, the page's description of the check)
            if a.is_empty() {
                continue;
            }
            if !anchors.iter().any(|h| h == a) {
                bad.push(format!("{}: model.md#{a}", p.display()));
            }
        }
    }
    assert!(
        bad.is_empty(),
        "anchors not in docs/model.md:\n{}",
        bad.join("\n")
    );
}
