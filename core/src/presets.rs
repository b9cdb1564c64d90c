//! Built-in cases shared by the CLI, the browser build and the tests.
//!
//! | name | what | source |
//! |---|---|---|
//! | `plane-wave` | 100 × 20 mm steel strip, left edge pushed at 10 m/s (0.5 µs ramp), rollers on the lateral faces: uniaxial strain, exact `σ_xx = −ρ c_d V` | docs/model.md#other-presets, docs/benchmarks.md (the LAMMPS peer) |
//! | `zrr` | Zhou-Rosakis-Ravichandran single-notch plate, 100 × 100 mm, 50 mm × 0.3 mm notch at y = 50 mm, impact on x = 0 below the notch | docs/model.md#the-zrr-plate |
//! | `zrr-fatigue` | `zrr` plus a 2 mm sharp crack ahead of the notch tip | docs/model.md#the-zrr-plate |
//! | `kalthoff` | Kalthoff-Winkler half plate 100 × 100 mm, notch at y = 25 mm, symmetry rollers on y = 0, 16.5 m/s with a 1 µs ramp | docs/model.md#other-presets |
//! | `smoke` | a 10 × 10 mm notched corner hit at 60 m/s for 3 µs: every code path, in well under a second | — |

use crate::material::Material;
use crate::projectile::Projectile;
use crate::scene::{
    After, Boundary, Face, KernelParams, Refine, SceneSpec, Shape, Slot, MAX_LEVELS,
};

/// Names of the presets, for help texts.
pub const NAMES: [&str; 5] = ["zrr", "zrr-fatigue", "kalthoff", "plane-wave", "smoke"];

/// Options that every preset accepts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PresetOptions {
    /// Impact velocity (m/s); `None` keeps the preset's.
    pub velocity: Option<f64>,
    /// Particle spacing (m); `None` keeps the preset's.
    pub spacing: Option<f64>,
    /// 2 or 3.
    pub dim: u8,
    /// End time (s); `None` keeps the preset's.
    pub end_time: Option<f64>,
    /// Refine the band-path strip of `zrr`/`zrr-fatigue`/`kalthoff` by this total factor
    /// (the innermost level of `zrr`: x from 5 mm behind the notch tip to the far edge, y from
    /// 8 mm below to 7 mm above the notch line, as the band curves toward the impacted side;
    /// `kalthoff`: ±6 mm). 2, 4 and 8 are graded, `log2(factor)` nested levels of factor 2,
    /// each outer level 3 mm wider on every side but the far edge; any other factor is one
    /// jump (a single jump of 8 makes a spurious crack at the interface, docs/validation.md).
    /// In 3D every level is refined through the thickness too.
    pub refine: Option<u32>,
    /// Refine a disc of [`TIP_RADIUS`] about the notch tip of `zrr`/`zrr-fatigue` by this
    /// total factor beyond the finest strip level (a cylinder through the thickness in 3D):
    /// 2, 4 and 8 graded (nested discs of factor 2, each outer one 0.5 mm wider), any other
    /// factor one jump. So `--refine 4 --refine-tip 4` puts 0.031 mm at the notch root
    /// (radius 0.15 mm: h ≈ ρ/5) inside the 0.125 mm strip.
    pub refine_tip: Option<u32>,
    /// Particle layers through the thickness of the coarse plate in 3D (`None`: the spacing).
    pub layers: Option<u32>,
    /// Plate height along the impacted edge of `zrr`/`zrr-fatigue` (m): the notch stays at
    /// mid-height, the impact on the 50 mm below it and the refined strip along it. `None`:
    /// 100 mm, docs/model.md#the-zrr-plate's estimate (the specimen is given as "≈ 200 × 100 mm", not
    /// confirmed). The top and bottom edges send the notch tip's shear wave back at
    /// 8.5 µs + height / c_s (docs/validation.md, "plate height").
    pub height: Option<f64>,
    /// How the impact face of `zrr`/`zrr-fatigue`/`kalthoff` is loaded after the contact
    /// time (or throughout, for a projectile). `None` keeps the preset's (the clamp for the
    /// zrr family, docs/model.md#loadings; kalthoff holds V to the end).
    pub loading: Option<Loading>,
    /// Plate width across the impacted edge of `zrr`/`zrr-fatigue` (m): the 50 mm notch and
    /// the impact stay, the ligament is `width − 50 mm` and the refined strip runs to the far
    /// edge. `None`: 100 mm, docs/model.md#the-zrr-plate's estimate (the specimen: "≈ 200 × 100 mm", not
    /// confirmed).
    pub width: Option<f64>,
    /// Length of the projectile (m) for [`Loading::Projectile`]; `None`:
    /// [`Projectile::DEFAULT_LENGTH`] (an estimate).
    pub projectile_length: Option<f64>,
    /// Diameter of the projectile (m); `None`: [`Projectile::DEFAULT_DIAMETER`] (an estimate).
    pub projectile_diameter: Option<f64>,
}

/// The loading of a notched preset's impact face.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Loading {
    /// V (0.5 µs ramp) to 47 µs, then held at zero velocity: Li's code (docs/model.md#loadings).
    Clamp,
    /// V (0.5 µs ramp) to 47 µs, then traction-free.
    Release,
    /// A steel rod of the plate's material hits the face at V and stays in unilateral
    /// contact while its own waves reverberate (docs/model.md#loadings).
    Projectile,
}

impl Default for PresetOptions {
    fn default() -> Self {
        Self {
            velocity: None,
            spacing: None,
            dim: 2,
            end_time: None,
            refine: None,
            refine_tip: None,
            layers: None,
            height: None,
            loading: None,
            width: None,
            projectile_length: None,
            projectile_diameter: None,
        }
    }
}

const MM: f64 = 1e-3;
const US: f64 = 1e-6;

/// The impact history of the paper's code (docs/model.md#loadings, Li's loading types 4/5): ramp
/// 0.5 µs, hold V to 47 µs, then hold the segment at zero velocity (clamp).
///
/// docs/model.md#loadings starts from releasing the segment instead (the projectile separates and
/// the face becomes traction-free, the physical choice). The clamp is the default because it
/// is what the paper's runs did and it decides the 25 m/s case as the paper does: the tensile
/// wave the clamped face sends after 47 µs is what cleaves the tip of the arrested band
/// (docs/validation.md, "release against clamp"); with a release no crack starts there.
pub fn zrr_impact(v: f64, y_top: f64) -> Boundary {
    Boundary {
        face: Face::XMin,
        range: [0.0, y_top],
        component: 0,
        amplitude: v,
        shape: Shape::RampHold { ramp: 0.5 * US },
        hold_until: 47.0 * US,
        after: After::Clamp,
    }
}

fn base(dim: u8, size: [f64; 3], spacing: f64, material: Material, end: f64) -> SceneSpec {
    SceneSpec {
        dim,
        origin: [0.0; 3],
        size,
        spacing,
        layers: 0,
        refine: heapless::Vec::new(),
        jitter: 0.0,
        seed: 1,
        slots: heapless::Vec::new(),
        boundaries: heapless::Vec::new(),
        kernel: KernelParams::default(),
        material,
        end_time: end,
        dt_safety: 0.5,
        bulk_viscosity: 0.0,
        output_interval: 1.0 * US,
        projectile: None,
        time_stepping: crate::scene::TimeStepping::Single,
    }
}

/// A preset by name, with options applied. `None` for an unknown name.
pub fn preset(name: &str, o: PresetOptions) -> Option<SceneSpec> {
    let mut s = match name {
        "plane-wave" => {
            let dx = o.spacing.unwrap_or(1.0 * MM);
            let t = 4.0 * dx;
            let mut s = base(
                o.dim,
                [100.0 * MM, 20.0 * MM, t],
                dx,
                Material::elastic_steel(),
                12.0 * US,
            );
            let v = o.velocity.unwrap_or(10.0);
            let _ = s.boundaries.push(Boundary {
                face: Face::XMin,
                range: [-1.0, 1.0],
                component: 0,
                amplitude: v,
                shape: Shape::RampHold { ramp: 0.5 * US },
                hold_until: f64::INFINITY,
                after: After::Clamp,
            });
            let roller = |face| Boundary {
                face,
                range: [-1.0, 1.0],
                component: 1,
                amplitude: 0.0,
                shape: Shape::RampHold { ramp: 0.0 },
                hold_until: f64::INFINITY,
                after: After::Clamp,
            };
            let _ = s.boundaries.push(roller(Face::YMin));
            let _ = s.boundaries.push(roller(Face::YMax));
            if o.dim == 3 {
                for f in [Face::ZMin, Face::ZMax] {
                    let mut r = roller(f);
                    r.component = 2;
                    let _ = s.boundaries.push(r);
                }
            }
            s.output_interval = 2.0 * US;
            s
        }
        "zrr" | "zrr-fatigue" => {
            let dx = o.spacing.unwrap_or(0.5 * MM);
            let mut s = base(
                o.dim,
                [
                    o.width.unwrap_or(100.0 * MM),
                    o.height.unwrap_or(100.0 * MM),
                    6.0 * MM,
                ],
                dx,
                Material::c300(),
                100.0 * US,
            );
            // the notch at mid-height; everything below is laid out from the 100 mm plate's
            // notch line (y = 50 mm) shifted by `up`
            let yc = 0.5 * s.size[1];
            let up = yc - 50.0 * MM;
            let _ = s.slots.push(Slot {
                a: [0.0, yc],
                b: [50.0 * MM, yc],
                width: 0.3 * MM,
            });
            if name == "zrr-fatigue" {
                let _ = s.slots.push(Slot {
                    a: [50.0 * MM, yc],
                    b: [52.0 * MM, yc],
                    width: 0.0,
                });
            }
            let mut imp = zrr_impact(o.velocity.unwrap_or(33.0), yc);
            imp.range[0] = if up > 0.0 { up } else { 0.0 };
            let _ = s.boundaries.push(imp);
            if let Some(f) = o.refine {
                s.refine =
                    strip_levels(f, [45.0 * MM, 42.0 * MM + up], [s.size[0], 57.0 * MM + up]);
            }
            if let Some(f) = o.refine_tip {
                // (at most 3 strip and 3 disc levels: MAX_LEVELS holds both)
                for r in tip_levels(f, [50.0 * MM, yc], TIP_RADIUS) {
                    let _ = s.refine.push(r);
                }
            }
            s
        }
        "kalthoff" => {
            let dx = o.spacing.unwrap_or(0.5 * MM);
            let mut s = base(
                o.dim,
                [100.0 * MM, 100.0 * MM, 9.0 * MM],
                dx,
                Material::c300(),
                90.0 * US,
            );
            let _ = s.slots.push(Slot {
                a: [0.0, 25.0 * MM],
                b: [50.0 * MM, 25.0 * MM],
                width: 0.3 * MM,
            });
            let mut imp = zrr_impact(o.velocity.unwrap_or(16.5), 25.0 * MM);
            imp.shape = Shape::RampHold { ramp: 1.0 * US };
            imp.hold_until = f64::INFINITY;
            let _ = s.boundaries.push(imp);
            if let Some(f) = o.refine {
                s.refine = strip_levels(f, [45.0 * MM, 19.0 * MM], [100.0 * MM, 31.0 * MM]);
            }
            let _ = s.boundaries.push(Boundary {
                face: Face::YMin,
                range: [-1.0, 1.0],
                component: 1,
                amplitude: 0.0,
                shape: Shape::RampHold { ramp: 0.0 },
                hold_until: f64::INFINITY,
                after: After::Clamp,
            });
            s
        }
        "smoke" => {
            let dx = o.spacing.unwrap_or(1.0 * MM);
            let mut s = base(
                o.dim,
                [10.0 * MM, 10.0 * MM, 3.0 * MM],
                dx,
                Material::c300(),
                3.0 * US,
            );
            let _ = s.slots.push(Slot {
                a: [0.0, 5.0 * MM],
                b: [5.0 * MM, 5.0 * MM],
                width: 0.3 * MM,
            });
            let mut imp = zrr_impact(o.velocity.unwrap_or(60.0), 5.0 * MM);
            imp.hold_until = 2.0 * US;
            // a short push, then free: the smoke plate keeps its release (the zrr family clamps)
            imp.after = After::Release;
            let _ = s.boundaries.push(imp);
            s.output_interval = 0.5 * US;
            s
        }
        _ => return None,
    };
    if let Some(l) = o.loading {
        if matches!(name, "zrr" | "zrr-fatigue" | "kalthoff") {
            apply_loading(&mut s, l, &o);
        }
    }
    if let Some(e) = o.end_time {
        s.end_time = e;
    }
    if let Some(l) = o.layers {
        s.layers = l;
    }
    Some(s)
}

/// Set the loading of a notched preset's impact face (its first boundary, on x = 0).
fn apply_loading(s: &mut SceneSpec, l: Loading, o: &PresetOptions) {
    let b = &mut s.boundaries[0];
    match l {
        Loading::Clamp | Loading::Release => {
            b.shape = Shape::RampHold { ramp: 0.5 * US };
            b.hold_until = 47.0 * US;
            b.after = if l == Loading::Clamp {
                After::Clamp
            } else {
                After::Release
            };
            s.projectile = None;
        }
        Loading::Projectile => {
            let mut p = Projectile::of(&s.material, b.amplitude);
            if let Some(len) = o.projectile_length {
                p.length = len;
            }
            if let Some(d) = o.projectile_diameter {
                p.diameter = d;
            }
            b.shape = Shape::Contact;
            b.hold_until = f64::INFINITY;
            s.projectile = Some(p);
        }
    }
}

/// How a total refinement factor `f` is laid out: `(levels, factor of each)`. 1 is none; a
/// power of two up to `2^MAX_LEVELS` is graded, `log2 f` levels of 2; any other factor one
/// level of `f` (which the scene accepts for 2..=8 and rejects otherwise).
fn grading(f: u32) -> (u32, u32) {
    if f == 1 {
        (0, 1)
    } else if f.is_power_of_two() && f.trailing_zeros() as usize <= MAX_LEVELS {
        (f.trailing_zeros(), 2)
    } else {
        (1, f)
    }
}

/// Radius of the notch-tip disc of [`PresetOptions::refine_tip`]: 2 mm, several band widths
/// and the region where the notch-root cleavage starts (docs/validation.md); an estimate.
pub const TIP_RADIUS: f64 = 2.0 * MM;

/// Nested disc levels of total factor `f` about `centre`, the innermost of radius `radius`
/// (see [`PresetOptions::refine_tip`]).
pub fn tip_levels(f: u32, centre: [f64; 2], radius: f64) -> heapless::Vec<Refine, MAX_LEVELS> {
    let mut v = heapless::Vec::new();
    let (levels, step) = grading(f);
    for i in 0..levels {
        let grow = 0.5 * MM * (levels - 1 - i) as f64;
        let _ = v.push(Refine::disc(centre, radius + grow, step));
    }
    v
}

/// Nested refinement levels of total factor `f` whose innermost rectangle is `lo`-`hi`
/// (see [`PresetOptions::refine`]). The far edge (`hi[0]`) is shared by all levels.
/// A factor of 1 gives no refinement; 2, 4 and 8 are graded (1-3 levels of 2); any other
/// factor (0, 3, 16, ...) is one level of that factor, which the scene accepts for 2..=8 and
/// rejects otherwise with a typed error.
pub fn strip_levels(f: u32, lo: [f64; 2], hi: [f64; 2]) -> heapless::Vec<Refine, MAX_LEVELS> {
    let mut v = heapless::Vec::new();
    let (levels, step) = grading(f);
    for i in 0..levels {
        let grow = 3.0 * MM * (levels - 1 - i) as f64;
        let _ = v.push(Refine::new(
            [lo[0] - grow, lo[1] - grow],
            [hi[0], hi[1] + grow],
            step,
        ));
    }
    v
}

/// The regularised model of the convergence study (docs/validation.md, "First convergence
/// pairs of the candidate model"), each value fixed before any outcome was seen:
///
/// * the band length `ℓ = 1 mm`, resolved by four cells at 0.25 mm, and the over-nonlocal
///   factor `m = 2` (docs/model.md, "The regularised band");
/// * the band damage's critical strains `ε₁ = 0.0136`, `ε₂ = 0.102`: the paper's 0.04 and
///   0.30 times `k = 0.34`, the factor at which the averaged band's fracture energy in the
///   2D shear layer equals the resolved 1D band's at 80 m/s ("zrr with the tied band");
/// * cleavage with a length at `σ_nl = 0.6333 K_c / √ℓ = 1.702 GPa`, the toughness
///   `K_c = 85 MPa√m` asked of a crack tip ("Cleavage with a length").
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Regularised {
    /// [`Material::band_length`] (m).
    pub band_length: f64,
    /// [`Material::nonlocal_m`].
    pub nonlocal_m: f64,
    /// [`Material::eps1`].
    pub eps1: f64,
    /// [`Material::eps2`].
    pub eps2: f64,
    /// [`Material::sigma_cr_nl`] (Pa).
    pub sigma_cr_nl: f64,
}

/// The regularised model of the convergence study ([`Regularised`]).
pub const REGULARISED: Regularised = Regularised {
    band_length: 1e-3,
    nonlocal_m: 2.0,
    eps1: 0.0136,
    eps2: 0.102,
    sigma_cr_nl: 1.702e9,
};

impl Regularised {
    /// Give `m` these values (the rest of it stays).
    pub fn apply(&self, m: &mut Material) {
        m.band_length = self.band_length;
        m.nonlocal_m = self.nonlocal_m;
        m.eps1 = self.eps1;
        m.eps2 = self.eps2;
        m.sigma_cr_nl = self.sigma_cr_nl;
    }
}
