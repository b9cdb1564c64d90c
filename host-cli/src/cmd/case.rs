//! The case options shared by `run`, `sweep`, `preset` and `check`, and the scene they load.

use crate::exit::Fail;
use shearband_cli::case::units::{parse, Unit};
use shearband_cli::case::CaseFile;
use shearband_core::presets::{self, Loading, PresetOptions};
use shearband_core::SceneSpec;

impl CaseArgs {
    /// The same case with another plate height and loading (a cell of a grid sweep); `None`
    /// keeps this one's.
    pub fn with_cell(&self, height: Option<&str>, loading: Option<&str>) -> CaseArgs {
        let mut c = self.clone();
        if let Some(h) = height {
            c.height = Some(h.to_string());
        }
        if let Some(l) = loading {
            c.loading = Some(l.to_string());
            c.clamp = false;
            c.release = false;
        }
        c
    }
}

/// The case of `run`, `sweep`, `preset` and `check`: a preset or a case file, and the
/// options that override its values.
#[derive(clap::Args, Clone)]
pub struct CaseArgs {
    /// A preset (zrr, zrr-fatigue, kalthoff, plane-wave, smoke) or a case file (.toml).
    pub case: String,
    /// Impact velocity, e.g. 33 or 33m/s.
    #[arg(long)]
    velocity: Option<String>,
    /// Particle spacing, e.g. 0.5mm (a bare number is mm).
    #[arg(long)]
    spacing: Option<String>,
    /// End time, e.g. 100us (a bare number is µs).
    #[arg(long)]
    end: Option<String>,
    /// 2 (plane strain) or 3 [default: 2; a case file sets its own]
    #[arg(long)]
    dim: Option<u8>,
    /// Refine the band-path strip of the notched presets by this total factor; a power of
    /// two is graded (nested levels of 2), any other factor is one jump.
    #[arg(long)]
    refine: Option<u32>,
    /// Refine a 2 mm disc about the notch tip of the zrr presets by this factor beyond the
    /// finest strip level (2, 4, 8 graded), e.g. `--refine 4 --refine-tip 4`: 0.031 mm at
    /// the notch root inside the 0.125 mm strip. A band tip that reaches the disc's edge (a
    /// 1:2 spacing jump) was seen to stall there, under either time stepping
    /// (docs/validation.md, "Multi-rate stepping").
    #[arg(long)]
    refine_tip: Option<u32>,
    /// Particle layers through the thickness of the coarse plate (3D presets).
    #[arg(long)]
    layers: Option<u32>,
    /// Plate height along the impacted edge of the zrr presets, e.g. 200mm (default 100 mm;
    /// the notch stays at mid-height, the impact on the 50 mm below it).
    #[arg(long)]
    height: Option<String>,
    /// Plate width across the impacted edge of the zrr presets (the ligament is width − 50
    /// mm), e.g. 150mm (default 100 mm, an estimate; docs/model.md#the-zrr-plate).
    #[arg(long)]
    width: Option<String>,
    /// The loading of the notched presets' impact face: `clamp` (V to 47 µs, then held at
    /// zero velocity: the paper's code, the zrr default), `release` (V to 47 µs, then
    /// traction-free) or `projectile` (a steel rod hits the face at V and stays in unilateral
    /// contact while its own waves reverberate).
    #[arg(long, value_parser = ["clamp", "release", "projectile"], conflicts_with_all = ["clamp", "release"])]
    loading: Option<String>,
    /// Length of the projectile, e.g. 119mm (default 119 mm, an estimate: 2 L / c0 = 47 µs).
    #[arg(long)]
    projectile_length: Option<String>,
    /// Diameter of the projectile, e.g. 50mm (default 50 mm, an estimate).
    #[arg(long)]
    projectile_diameter: Option<String>,
    /// Prescribe V/2 on the impact face (the elastic equal-impedance estimate, docs/model.md#loadings)
    /// instead of V.
    #[arg(long)]
    half_velocity: bool,
    /// Hold the impact face at zero velocity after the contact time (the notched presets'
    /// default: the paper's loading).
    #[arg(long, conflicts_with = "release")]
    clamp: bool,
    /// Release the impact face (traction-free) after the contact time instead of clamping it:
    /// the projectile separating, docs/model.md#loadings.
    #[arg(long)]
    release: bool,
    /// How the velocity constraints correct the velocities: `projection` (the default, a
    /// lumped-mass Lagrange multiplier) or `boundary-rows` (only the first particle layer is
    /// corrected: the solve before 2026-12-16, for reproducing older runs).
    #[arg(long, value_parser = ["projection", "boundary-rows"])]
    enforcement: Option<String>,
    /// Linear bulk viscosity coefficient b1, 0 to 1 (default 0: off, as in the paper's model;
    /// 0.06 is LS-DYNA's default): damps the ringing behind steep fronts, shortens the step.
    #[arg(long)]
    bulk_viscosity: Option<f64>,
    /// Kernel dilation a / spacing, 0.8 to 2 (the support radius is 2a; default 1.1, Li's
    /// inputs used 1.0-1.12).
    #[arg(long)]
    dilation: Option<f64>,
    /// Time step as a fraction of h_min / c_d, above 0 and at most 2 (default 0.5).
    #[arg(long)]
    dt_safety: Option<f64>,
    /// The band width the damage model's critical strain describes, e.g. 0.1mm (default 0:
    /// the paper's local criterion). Points in wider cells (h > w) turn fluid at
    /// (w / h) ε_cr(rate h / w) with viscosity μ h / w (crack-band scaling), and the tracker
    /// counts fluid as band. Experimental: it does not make the outcomes spacing-independent
    /// (docs/validation.md).
    #[arg(long)]
    band_width: Option<String>,
    /// The regularised band's length, e.g. 1mm (default 0: the paper's local model). A solid
    /// point's thermal softening reads the temperature averaged over the intact material
    /// within this distance, and its band-damage test the strain and strain rate averaged the
    /// same way (docs/model.md, "The regularised band"), so the band's width is set by this
    /// length, not by the spacing. Resolve it: at least 4 cells on the band path (a run
    /// with fewer warns). 10 µm to 10 mm; not with --band-width.
    #[arg(long)]
    band_length: Option<String>,
    /// The regularised band's averaging cell, e.g. 0.125mm (default 0: each background cell
    /// averages on its own). Cells finer than this pool their points in boxes of this side
    /// and read the box's averages, so the averaged field is resolved at this size however
    /// fine the particles: a diagnostic that separates the averages' resolution from the
    /// particles' (docs/model.md, "The regularised band"). At most the band length; every
    /// finer cell size must divide it.
    #[arg(long)]
    band_cell: Option<String>,
    /// The regularised band's over-nonlocal factor m, 1 to 4 (default 1: the plain
    /// average): a point reads (1 − m) x + m x̃ of each averaged variable.
    #[arg(long)]
    nonlocal_m: Option<f64>,
    /// Cleavage with a length: its averaged strength, e.g. 1.7GPa (default 0: the paper's
    /// test alone). A cell cleaves when a point's largest principal stress reaches the
    /// material's sigma_cr and that stress averaged over the band length reaches this, one
    /// cell of a neighbourhood at a time, the most stressed (docs/model.md, "Cleavage with a
    /// length"): 0.6333 K_c / √ℓ asks a crack tip for the toughness K_c (1.7GPa: 85 MPa√m at
    /// ℓ = 1 mm). Needs --band-length (or band_length in the case file).
    #[arg(long)]
    sigma_cr_nl: Option<String>,
    /// The regularised model of the convergence study (docs/validation.md, "First
    /// convergence pairs of the candidate model"): band length 1 mm, over-nonlocal factor 2,
    /// the band damage's critical strains 0.0136 and 0.102 (the paper's 0.04 and 0.30 times
    /// 0.34, the band tied to the steel's fracture energy), cleavage with a length at
    /// 1.702 GPa (K_c 85 MPa√m). --band-length, --nonlocal-m, --critical-strains and
    /// --sigma-cr-nl given beside it win.
    #[arg(long)]
    regularised: bool,
    /// The band damage's critical strains at very high and at low rate, `EPS1,EPS2` (the
    /// paper's: 0.04,0.30), each above 0 and at most 1.
    #[arg(long, value_name = "EPS1,EPS2")]
    critical_strains: Option<String>,
    /// Where the viscoplastic update's sub-step rule asks for more than N sub-steps (a step
    /// many relaxation times long), one implicit step instead: backward Euler on the plastic
    /// rate after the onset of flow (docs/model.md, "The implicit step"). 0 (default): never.
    /// Changes the bits; 4 is where it starts to cost less (docs/validation.md, "Material").
    #[arg(long, value_name = "N")]
    implicit_above: Option<u32>,
    /// `single` (every point at the finest cells' step, the default) or `multi` (each
    /// Gauss point at the step of its neighbours' spacing, in powers of two: a graded plate
    /// updates its coarse levels 2, 4, ... times less often). Changes the bits, not the
    /// physics; where outcomes sit on a knife's edge they can differ (docs/validation.md,
    /// "Multi-rate stepping"). `shearband resume DIR --time-stepping single` goes on
    /// single-rate.
    #[arg(long, value_parser = ["single", "multi"])]
    time_stepping: Option<String>,
}

/// Largest case file read (bytes): the presets' files are ~3 kB.
const CASE_FILE_MAX: u64 = 16 << 20;

/// The quantity options, parsed in their units.
struct Quantities {
    velocity: Option<f64>,
    spacing: Option<f64>,
    end: Option<f64>,
    height: Option<f64>,
    width: Option<f64>,
    projectile_length: Option<f64>,
    projectile_diameter: Option<f64>,
    band_width: Option<f64>,
    band_length: Option<f64>,
    band_cell: Option<f64>,
    sigma_cr_nl: Option<f64>,
}

/// The case `c` names with its options applied, and its name (the preset's, or the case
/// file's stem), checked once: the scene is what `run`, `check` and the others go on with.
pub fn load(c: &CaseArgs) -> Result<(String, shearband_core::Scene), Fail> {
    let (name, spec) = load_spec(c)?;
    Ok((name, checked(c, spec)?))
}

/// The case `c` names with its options applied, not yet checked: for a caller that changes it
/// further (`resume`) and then checks it with [`checked`].
pub fn load_spec(c: &CaseArgs) -> Result<(String, SceneSpec), Fail> {
    let q = quantities(c)?;
    let (name, mut spec) = if c.case.ends_with(".toml") || std::path::Path::new(&c.case).is_file() {
        from_file(c)?
    } else {
        (c.case.clone(), from_preset(c, &q)?)
    };
    apply(c, &q, &mut spec)?;
    Ok((name, spec))
}

/// `spec` checked as `run` would build it, the error naming the case `c`.
pub fn checked(c: &CaseArgs, spec: SceneSpec) -> Result<shearband_core::Scene, Fail> {
    shearband_core::Scene::new_checked(spec).map_err(|e| Fail::input(format!("{}: {e}", c.case)))
}

/// Parse the quantity options and check the options that do not need the case.
fn quantities(c: &CaseArgs) -> Result<Quantities, Fail> {
    // an optional quantity option: parsed in its unit, the error naming the option
    let num = |v: &Option<String>, unit, name: &str| {
        v.as_deref()
            .map(|v| parse(v, unit))
            .transpose()
            .map_err(|e| Fail::input(format!("--{name} {e}")))
    };
    let q = Quantities {
        velocity: num(&c.velocity, Unit::Velocity, "velocity")?,
        spacing: num(&c.spacing, Unit::Length, "spacing")?,
        end: num(&c.end, Unit::Time, "end")?,
        height: num(&c.height, Unit::Length, "height")?,
        width: num(&c.width, Unit::Length, "width")?,
        projectile_length: num(&c.projectile_length, Unit::Length, "projectile-length")?,
        projectile_diameter: num(&c.projectile_diameter, Unit::Length, "projectile-diameter")?,
        band_width: num(&c.band_width, Unit::Length, "band-width")?,
        band_length: num(&c.band_length, Unit::Length, "band-length")?,
        band_cell: num(&c.band_cell, Unit::Length, "band-cell")?,
        sigma_cr_nl: num(&c.sigma_cr_nl, Unit::Stress, "sigma-cr-nl")?,
    };
    if let Some(l) = q.band_length {
        if !(l == 0.0 || shearband_core::material::BAND_LENGTH_RANGE.contains(&l)) {
            return Err(Fail::input(format!(
                "--band-length {}: {}",
                c.band_length.as_deref().unwrap_or_default(),
                shearband_core::Material::rule("band_length")
            )));
        }
        if l > 0.0 && q.band_width.is_some_and(|w| w > 0.0) {
            return Err(Fail::input(
                "--band-length and --band-width are two ways of giving the band a width: use one (the band length is the regularised model; the band width the crack-band scaling)".to_string(),
            ));
        }
    }
    if let Some(m) = c.nonlocal_m {
        if !(1.0..=4.0).contains(&m) {
            return Err(Fail::input(format!(
                "--nonlocal-m {m}: {}",
                shearband_core::Material::rule("nonlocal_m")
            )));
        }
    }
    if let Some(w) = q.band_width {
        if !(w == 0.0 || shearband_core::material::BAND_WIDTH_RANGE.contains(&w)) {
            return Err(Fail::input(format!(
                "--band-width {}: {}",
                c.band_width.as_deref().unwrap_or_default(),
                shearband_core::Material::rule("band_width")
            )));
        }
    }
    if let Some(w) = q.width {
        if !(60e-3..=1.0).contains(&w) {
            return Err(Fail::input(format!(
                "--width {}: allowed are 60 mm to 1 m (the 50 mm notch must leave a ligament)",
                c.width.as_deref().unwrap_or_default()
            )));
        }
    }
    let notched = matches!(c.case.as_str(), "zrr" | "zrr-fatigue");
    if let Some(v) = q.velocity {
        if matches!(c.case.as_str(), "zrr" | "zrr-fatigue" | "kalthoff") && (v.is_nan() || v <= 0.0)
        {
            return Err(Fail::input(format!(
                "--velocity {}: the impact velocity of the notched presets must be above 0 m/s (a negative one would pull the face, not hit it; a case file's boundaries keep signed velocities)",
                c.velocity.as_deref().unwrap_or_default()
            )));
        }
    }
    if q.width.is_some() && !notched {
        return Err(Fail::input(format!(
            "--width is an option of the zrr and zrr-fatigue presets, not of `{}`",
            c.case
        )));
    }
    if c.loading.is_some() && !(notched || c.case == "kalthoff") {
        return Err(Fail::input(format!(
            "--loading is an option of the zrr, zrr-fatigue and kalthoff presets, not of `{}` (a case file sets its boundaries and [projectile] itself)",
            c.case
        )));
    }
    for (name, v) in [
        ("projectile-length", q.projectile_length),
        ("projectile-diameter", q.projectile_diameter),
    ] {
        if v.is_some_and(|v| !(v > 0.0 && v <= 10.0)) {
            return Err(Fail::input(format!(
                "--{name}: allowed is above 0 and at most 10 m"
            )));
        }
    }
    if let Some(h) = q.height {
        if !(60e-3..=1.0).contains(&h) {
            return Err(Fail::input(format!(
                "--height {}: allowed are 60 mm to 1 m (the notch at mid-height and the 50 mm impact below it must fit)",
                c.height.as_deref().unwrap_or_default()
            )));
        }
    }
    if c.refine_tip.is_some() && c.case != "zrr" && c.case != "zrr-fatigue" {
        return Err(Fail::input(format!(
            "--refine-tip is an option of the zrr and zrr-fatigue presets, not of `{}` (a case file adds a disc level as [[refine]] with centre_mm, radius_mm and factor)",
            c.case
        )));
    }
    if q.height.is_some() && c.case != "zrr" && c.case != "zrr-fatigue" {
        return Err(Fail::input(format!(
            "--height is an option of the zrr and zrr-fatigue presets, not of `{}` (a case file sets size_mm, slots, boundaries and refine itself)",
            c.case
        )));
    }
    if let Some(d) = c.dim.filter(|d| *d != 2 && *d != 3) {
        return Err(Fail::input(format!(
            "--dim {d}: allowed values are 2 and 3"
        )));
    }
    Ok(q)
}

/// Read the case file `c.case`: its stem and its spec.
fn from_file(c: &CaseArgs) -> Result<(String, SceneSpec), Fail> {
    let bad = |e: String| Fail::input(format!("{}: {e}", c.case));
    // a regular file of sane size (not a FIFO that blocks, not /dev/zero behind a link)
    let meta = std::fs::metadata(&c.case).map_err(|e| bad(e.to_string()))?;
    if !meta.is_file() {
        return Err(bad(
            "not a regular file (a case file is a .toml text file)".into()
        ));
    }
    if meta.len() > CASE_FILE_MAX {
        return Err(bad(format!(
            "{} bytes; a case file is at most {} MiB",
            meta.len(),
            CASE_FILE_MAX >> 20
        )));
    }
    let text = std::fs::read_to_string(&c.case).map_err(|e| bad(e.to_string()))?;
    let file = CaseFile::parse(&text).map_err(bad)?;
    let spec = file.to_spec().map_err(bad)?;
    // the preset-building options would be silently ignored here
    if c.dim.is_some_and(|d| d != spec.dim)
        || c.refine.is_some()
        || c.refine_tip.is_some()
        || c.layers.is_some()
    {
        return Err(bad(format!(
            "--dim, --refine, --refine-tip and --layers are options of the presets; a case file sets dim, refine and layers itself (this one has dim = {})",
            spec.dim
        )));
    }
    let stem = std::path::Path::new(&c.case)
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_default();
    Ok((stem, spec))
}

/// Build the preset `c.case` with the options that shape it.
fn from_preset(c: &CaseArgs, q: &Quantities) -> Result<SceneSpec, Fail> {
    presets::preset(
        &c.case,
        PresetOptions {
            velocity: q.velocity,
            spacing: q.spacing,
            dim: c.dim.unwrap_or(2),
            end_time: q.end,
            refine: c.refine,
            refine_tip: c.refine_tip,
            layers: c.layers,
            height: q.height,
            width: q.width,
            loading: c.loading.as_deref().map(|l| match l {
                "release" => Loading::Release,
                "projectile" => Loading::Projectile,
                _ => Loading::Clamp,
            }),
            projectile_length: q.projectile_length,
            projectile_diameter: q.projectile_diameter,
        },
    )
    .ok_or_else(|| {
        Fail::input(format!(
            "unknown case `{}`: not a file, and the presets are {}",
            c.case,
            presets::NAMES.join(", ")
        ))
    })
}

/// Apply the options that override a case's values (a case file's too).
fn apply(c: &CaseArgs, q: &Quantities, spec: &mut SceneSpec) -> Result<(), Fail> {
    if let Some(v) = q.velocity {
        spec.set_impact_velocity(v);
    }
    if let Some(p) = spec.projectile.as_mut() {
        if c.half_velocity || c.clamp || c.release {
            return Err(Fail::input(
                "--half-velocity, --clamp and --release shape a prescribed velocity; this case is loaded by a projectile (use --loading clamp or release instead)".to_string(),
            ));
        }
        if let Some(l) = q.projectile_length {
            p.length = l;
        }
        if let Some(d) = q.projectile_diameter {
            p.diameter = d;
        }
    } else if q.projectile_length.is_some() || q.projectile_diameter.is_some() {
        return Err(Fail::input(
            "--projectile-length and --projectile-diameter need a projectile (--loading projectile, or a [projectile] table in the case file)".to_string(),
        ));
    }
    if let Some(s) = q.spacing {
        spec.spacing = s;
    }
    if let Some(w) = q.band_width {
        spec.material.band_width = w;
    }
    if c.regularised {
        if spec.material.band_width > 0.0 {
            return Err(Fail::input(
                "--regularised gives the band a length; this case gives it a width (band_width): use one".to_string(),
            ));
        }
        shearband_core::presets::REGULARISED.apply(&mut spec.material);
    }
    if let Some(n) = c.implicit_above {
        spec.material.implicit_above = n;
    }
    if let Some(v) = c.critical_strains.as_deref() {
        let (e1, e2) = critical_strains(v)?;
        (spec.material.eps1, spec.material.eps2) = (e1, e2);
    }
    if let Some(l) = q.band_length {
        spec.material.band_length = l;
    }
    if let Some(m) = c.nonlocal_m {
        spec.material.nonlocal_m = m;
    }
    if let Some(hb) = q.band_cell {
        spec.material.band_cell = hb;
        if spec.material.validate() == Err("band_cell") {
            return Err(Fail::input(format!(
                "--band-cell {}: {}",
                c.band_cell.as_deref().unwrap_or_default(),
                shearband_core::Material::rule("band_cell")
            )));
        }
    }
    if let Some(s) = q.sigma_cr_nl {
        if !(s.is_finite() && s >= 0.0) {
            return Err(Fail::input(format!(
                "--sigma-cr-nl {}: {}",
                c.sigma_cr_nl.as_deref().unwrap_or_default(),
                shearband_core::Material::rule("sigma_cr_nl")
            )));
        }
        if s > 0.0 && spec.material.band_length == 0.0 {
            return Err(Fail::input(format!(
                "--sigma-cr-nl {}: cleavage with a length averages over the band length: give one (--band-length, or band_length in the case file)",
                c.sigma_cr_nl.as_deref().unwrap_or_default()
            )));
        }
        spec.material.sigma_cr_nl = s;
    }
    for b in spec.boundaries.iter_mut().filter(|b| b.amplitude != 0.0) {
        if c.half_velocity {
            b.amplitude *= 0.5;
        }
        if c.clamp {
            b.after = shearband_core::After::Clamp;
        }
        if c.release {
            b.after = shearband_core::After::Release;
        }
    }
    if let Some(e) = q.end {
        spec.end_time = e;
    }
    shearband_cli::studies::bench::SolverOverrides {
        bulk_viscosity: c.bulk_viscosity,
        dilation: c.dilation,
        dt_safety: c.dt_safety,
    }
    .apply(spec);
    match c.enforcement.as_deref() {
        Some("boundary-rows") => {
            spec.kernel.enforcement = shearband_core::Enforcement::BoundaryRows
        }
        Some(_) => spec.kernel.enforcement = shearband_core::Enforcement::Projection,
        None => {}
    }
    match c.time_stepping.as_deref() {
        Some("multi") => spec.time_stepping = shearband_core::TimeStepping::Multi,
        Some(_) => spec.time_stepping = shearband_core::TimeStepping::Single,
        None => {}
    }
    Ok(())
}

/// `EPS1,EPS2` of `--critical-strains`: two numbers above 0 and at most 1.
fn critical_strains(v: &str) -> Result<(f64, f64), Fail> {
    let bad = |why: &str| Fail::input(format!("--critical-strains {v:?}: {why}"));
    let (a, b) = v
        .split_once(',')
        .ok_or_else(|| bad("give two numbers, EPS1,EPS2 (e.g. 0.04,0.30)"))?;
    let num = |x: &str| {
        x.trim()
            .parse::<f64>()
            .ok()
            .filter(|e| *e > 0.0 && *e <= 1.0)
            .ok_or_else(|| bad("each must be a number above 0 and at most 1"))
    };
    Ok((num(a)?, num(b)?))
}
