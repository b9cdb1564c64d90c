//! Case files: TOML that mirrors [`SceneSpec`], in the units people write (mm, µs, m/s,
//! MPa/GPa as Pa numbers). Unknown keys are errors.

pub mod units;

use serde::{Deserialize, Serialize};
use shearband_core::material::Model;
use shearband_core::{
    After, Basis, Boundary, Collocation, Enforcement, Face, KernelParams, Material, Refine,
    SceneSpec, Shape, Slot,
};

/// A case file.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CaseFile {
    /// 2 (plane strain) or 3.
    pub dim: u8,
    /// Lower corner of the plate (mm).
    #[serde(default)]
    #[serde(deserialize_with = "exact")]
    pub origin_mm: [f64; 3],
    /// Length, height, thickness (mm).
    #[serde(deserialize_with = "exact")]
    pub size_mm: [f64; 3],
    /// Particle spacing (mm).
    pub spacing_mm: f64,
    /// Particle layers through the thickness (3D); 0 = thickness / spacing.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub layers: u32,
    /// Nested refinement levels, coarse to fine (`[[refine]]` tables).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub refine: Vec<RefineFile>,
    /// Random particle displacement, fraction of the spacing.
    #[serde(default)]
    pub jitter: f64,
    /// Jitter seed.
    #[serde(default = "one")]
    pub seed: u32,
    /// End time (µs).
    pub end_time_us: f64,
    /// Δt / (h / c_d).
    #[serde(default = "half")]
    pub dt_safety: f64,
    /// Linear bulk viscosity `b₁` (0 = off, the paper's model; LS-DYNA's default is 0.06).
    #[serde(default)]
    pub bulk_viscosity: f64,
    /// Output interval (µs).
    #[serde(default = "one_f")]
    pub output_interval_us: f64,
    /// `"single"` (default, not written) or `"multi"` (`TimeStepping`).
    #[serde(default, skip_serializing_if = "is_single")]
    pub time_stepping: TimeSteppingFile,
    /// Kernel.
    #[serde(default)]
    pub kernel: KernelFile,
    /// Notches (width > 0) and pre-cracks (width 0).
    #[serde(default)]
    pub slots: Vec<SlotFile>,
    /// Prescribed velocities.
    #[serde(default)]
    pub boundaries: Vec<BoundaryFile>,
    /// Material constants (SI).
    #[serde(default)]
    pub material: MaterialFile,
    /// A projectile hitting the boundary of shape `contact` (`[projectile]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub projectile: Option<ProjectileFile>,
}

/// The case file's `time_stepping`.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum TimeSteppingFile {
    /// Every point at the finest cells' step.
    #[default]
    Single,
    /// Each point at its neighbours' spacing's step.
    Multi,
}

fn is_single(t: &TimeSteppingFile) -> bool {
    *t == TimeSteppingFile::Single
}

/// A projectile: an elastic rod (docs/model.md#loadings). Its material defaults to the plate's
/// density and Young's modulus (the same steel).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ProjectileFile {
    /// Length (mm). Estimate: 119 mm (2 L / c₀ = 47 µs, docs/model.md#scene-constants).
    pub length_mm: f64,
    /// Diameter (mm). Estimate: 50 mm (docs/model.md#scene-constants).
    pub diameter_mm: f64,
    /// Impact velocity (m/s) toward the contact face.
    pub velocity_m_s: f64,
    /// Density (kg/m³); default the plate's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub density: Option<f64>,
    /// Young's modulus (Pa); default the plate's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub young: Option<f64>,
}

fn one() -> u32 {
    1
}
fn half() -> f64 {
    0.5
}
fn one_f() -> f64 {
    1.0
}

/// Kernel settings.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct KernelFile {
    /// Dilation / spacing.
    pub dilation: f64,
    /// `linear` or `multilinear`.
    pub basis: String,
    /// `face` or `particles`.
    pub collocation: String,
    /// `projection` (default) or `boundary-rows` (the constraint solve before 2026-12-16).
    #[serde(default = "default_enforcement")]
    pub enforcement: String,
}

fn default_enforcement() -> String {
    "projection".into()
}

impl Default for KernelFile {
    fn default() -> Self {
        KernelFile::from(&KernelParams::default())
    }
}

impl From<&KernelParams> for KernelFile {
    fn from(k: &KernelParams) -> Self {
        KernelFile {
            dilation: k.dilation,
            basis: match k.basis {
                Basis::Linear => "linear",
                Basis::Multilinear => "multilinear",
            }
            .into(),
            collocation: match k.collocation {
                Collocation::Face => "face",
                Collocation::Particles => "particles",
            }
            .into(),
            enforcement: match k.enforcement {
                Enforcement::Projection => "projection",
                Enforcement::BoundaryRows => "boundary-rows",
            }
            .into(),
        }
    }
}

/// A refined rectangle (`lo_mm`, `hi_mm`) or disc (`centre_mm`, `radius_mm`; a cylinder
/// through the thickness in 3D).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RefineFile {
    /// Lower corner (mm).
    #[serde(
        default,
        deserialize_with = "exact_opt",
        skip_serializing_if = "Option::is_none"
    )]
    pub lo_mm: Option<[f64; 2]>,
    /// Upper corner (mm).
    #[serde(
        default,
        deserialize_with = "exact_opt",
        skip_serializing_if = "Option::is_none"
    )]
    pub hi_mm: Option<[f64; 2]>,
    /// Centre of a disc (mm).
    #[serde(
        default,
        deserialize_with = "exact_opt",
        skip_serializing_if = "Option::is_none"
    )]
    pub centre_mm: Option<[f64; 2]>,
    /// Radius of a disc (mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius_mm: Option<f64>,
    /// Previous level's spacing / this level's, in-plane.
    pub factor: u32,
    /// Previous / this level's spacing through the thickness (3D); defaults to `factor`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub factor_z: Option<u32>,
}

/// A fixed-length array that must have exactly `N` numbers (TOML's arrays would otherwise
/// drop extra elements silently: `size_mm = [100, 100, 6, 7]`).
fn exact<'de, D: serde::Deserializer<'de>, const N: usize>(d: D) -> Result<[f64; N], D::Error> {
    let v: Vec<f64> = Deserialize::deserialize(d)?;
    let n = v.len();
    v.try_into()
        .map_err(|_| serde::de::Error::custom(format!("{n} numbers where {N} are expected")))
}

fn exact_opt<'de, D: serde::Deserializer<'de>, const N: usize>(
    d: D,
) -> Result<Option<[f64; N]>, D::Error> {
    exact(d).map(Some)
}

fn is_zero(v: &u32) -> bool {
    *v == 0
}

/// Whether a band width is off (not written, so case files and the case hashes of
/// checkpoints written before the field existed stay as they were).
fn is_off(v: &f64) -> bool {
    *v == 0.0
}

/// A slot.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SlotFile {
    /// Start (mm).
    #[serde(deserialize_with = "exact")]
    pub a_mm: [f64; 2],
    /// Tip (mm).
    #[serde(deserialize_with = "exact")]
    pub b_mm: [f64; 2],
    /// Width (mm).
    pub width_mm: f64,
}

/// A prescribed velocity.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BoundaryFile {
    /// `xmin`, `xmax`, `ymin`, `ymax`, `zmin`, `zmax`.
    pub face: String,
    /// Range along the face (mm).
    #[serde(deserialize_with = "exact")]
    pub range_mm: [f64; 2],
    /// `x`, `y` or `z`.
    pub component: String,
    /// Peak velocity (m/s).
    pub velocity_m_s: f64,
    /// `ramp` or `sin2`.
    #[serde(default = "ramp")]
    pub shape: String,
    /// Ramp time (µs) for `ramp`, pulse length for `sin2`.
    #[serde(default)]
    pub time_us: f64,
    /// End of loading (µs); `inf` for never.
    pub hold_until_us: f64,
    /// `release` or `clamp`.
    #[serde(default = "release")]
    pub after: String,
}

fn ramp() -> String {
    "ramp".into()
}
fn release() -> String {
    "release".into()
}

/// The material's fields, each once: the macro writes [`MaterialFile`] with them (their docs,
/// units and serde attributes) and its conversions from and to [`Material`], so a field added
/// to the material is added here alone (`model` is the one field the file writes as a word).
macro_rules! material_file {
    ($($(#[$m:meta])* $name:ident: $ty:ty,)*) => {
        /// Material constants, SI. Missing keys take the C-300 defaults.
        #[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
        #[serde(deny_unknown_fields, default)]
        pub struct MaterialFile {
            /// `viscoplastic` or `elastic`.
            pub model: String,
            $($(#[$m])* pub $name: $ty,)*
        }

        impl From<&Material> for MaterialFile {
            fn from(m: &Material) -> Self {
                MaterialFile {
                    model: match m.model {
                        Model::Elastic => "elastic",
                        Model::Viscoplastic => "viscoplastic",
                    }
                    .into(),
                    $($name: m.$name,)*
                }
            }
        }

        impl MaterialFile {
            /// The material.
            fn to_material(&self) -> Result<Material, String> {
                let model = pick(
                    "material.model",
                    &self.model,
                    &[
                        ("viscoplastic", Model::Viscoplastic),
                        ("elastic", Model::Elastic),
                    ],
                )?;
                Ok(Material {
                    model,
                    $($name: self.$name,)*
                })
            }
        }
    };
}

material_file! {
    /// Pa.
    young: f64,
    /// –.
    poisson: f64,
    /// kg/m³.
    density: f64,
    /// J/(kg K).
    specific_heat: f64,
    /// –.
    taylor_quinney: f64,
    /// 1/K.
    expansion: f64,
    /// Pa.
    sigma0: f64,
    /// –.
    eps0: f64,
    /// –.
    hardening: f64,
    /// –.
    rate_exponent: f64,
    /// 1/s.
    rate_ref: f64,
    /// –.
    softening: f64,
    /// K.
    softening_temp: f64,
    /// K.
    t0: f64,
    /// –.
    theta: f64,
    /// Pa.
    backstress: f64,
    /// –.
    elastic_ratio: f64,
    /// – (0: one step per Δt, the paper's scheme).
    substep_tol: f64,
    /// – (sub-steps above which one implicit step runs instead; 0, not written: never).
    #[serde(skip_serializing_if = "is_zero")]
    implicit_above: u32,
    /// Pa (`inf`: no cleavage).
    sigma_cr: f64,
    /// Band damage on.
    band_damage: bool,
    /// –.
    eps1: f64,
    /// –.
    eps2: f64,
    /// 1/s.
    rate_r: f64,
    /// –.
    gamma: f64,
    /// Pa s.
    viscosity: f64,
    /// – (largest band-fluid viscous step ratio; 0: no cap).
    fluid_ratio_cap: f64,
    /// m (the band width the damage constants describe; 0: the paper's local criterion,
    /// not written).
    #[serde(skip_serializing_if = "is_off")]
    band_width: f64,
    /// m (the regularised band's length ℓ; 0: the paper's local model, not written).
    #[serde(skip_serializing_if = "is_off")]
    band_length: f64,
    /// m (the regularised band's averaging cell; 0: each background cell its own, not
    /// written).
    #[serde(skip_serializing_if = "is_off")]
    band_cell: f64,
    /// – (the over-nonlocal factor of the regularised band; 1, not written: the plain
    /// average).
    #[serde(skip_serializing_if = "is_unit")]
    nonlocal_m: f64,
    /// Pa (the strength of cleavage with a length, over the regularised band's ℓ; 0: the
    /// paper's local test on sigma_cr, not written).
    #[serde(skip_serializing_if = "is_off")]
    sigma_cr_nl: f64,
}

fn is_unit(v: &f64) -> bool {
    *v == 1.0
}

impl Default for MaterialFile {
    fn default() -> Self {
        MaterialFile::from(&Material::c300())
    }
}

const MM: f64 = 1e-3;
const US: f64 = 1e-6;

fn face_name(f: Face) -> &'static str {
    match f {
        Face::XMin => "xmin",
        Face::XMax => "xmax",
        Face::YMin => "ymin",
        Face::YMax => "ymax",
        Face::ZMin => "zmin",
        Face::ZMax => "zmax",
    }
}

impl From<&SceneSpec> for CaseFile {
    fn from(s: &SceneSpec) -> Self {
        CaseFile {
            dim: s.dim,
            origin_mm: s.origin.map(|v| v / MM),
            size_mm: s.size.map(|v| v / MM),
            spacing_mm: s.spacing / MM,
            layers: s.layers,
            refine: s
                .refine
                .iter()
                .map(|r| {
                    let (rect, disc) = match r.disc {
                        Some(d) => (None, Some(d)),
                        None => (Some((r.lo, r.hi)), None),
                    };
                    RefineFile {
                        lo_mm: rect.map(|x| x.0.map(|v| v / MM)),
                        hi_mm: rect.map(|x| x.1.map(|v| v / MM)),
                        centre_mm: disc.map(|d| d.centre.map(|v| v / MM)),
                        radius_mm: disc.map(|d| d.radius / MM),
                        factor: r.factor,
                        factor_z: (r.factor_z != r.factor).then_some(r.factor_z),
                    }
                })
                .collect(),
            jitter: s.jitter,
            seed: s.seed,
            end_time_us: s.end_time / US,
            dt_safety: s.dt_safety,
            bulk_viscosity: s.bulk_viscosity,
            output_interval_us: s.output_interval / US,
            kernel: KernelFile::from(&s.kernel),
            slots: s
                .slots
                .iter()
                .map(|t| SlotFile {
                    a_mm: t.a.map(|v| v / MM),
                    b_mm: t.b.map(|v| v / MM),
                    width_mm: t.width / MM,
                })
                .collect(),
            boundaries: s
                .boundaries
                .iter()
                .map(|b| {
                    let (shape, time) = match b.shape {
                        Shape::RampHold { ramp } => ("ramp", ramp),
                        Shape::SinSquared { duration } => ("sin2", duration),
                        Shape::Contact => ("contact", 0.0),
                    };
                    BoundaryFile {
                        face: face_name(b.face).into(),
                        range_mm: b.range.map(|v| v / MM),
                        component: ["x", "y", "z"][b.component as usize % 3].into(),
                        velocity_m_s: b.amplitude,
                        shape: shape.into(),
                        time_us: time / US,
                        hold_until_us: b.hold_until / US,
                        after: match b.after {
                            After::Release => "release",
                            After::Clamp => "clamp",
                        }
                        .into(),
                    }
                })
                .collect(),
            material: MaterialFile::from(&s.material),
            projectile: s.projectile.map(|p| ProjectileFile {
                length_mm: p.length / MM,
                diameter_mm: p.diameter / MM,
                velocity_m_s: p.velocity,
                density: (p.density != s.material.density).then_some(p.density),
                young: (p.young != s.material.young).then_some(p.young),
            }),
            time_stepping: match s.time_stepping {
                shearband_core::TimeStepping::Single => TimeSteppingFile::Single,
                shearband_core::TimeStepping::Multi => TimeSteppingFile::Multi,
            },
        }
    }
}

fn pick<T: Copy>(field: &str, v: &str, opts: &[(&str, T)]) -> Result<T, String> {
    opts.iter().find(|o| o.0 == v).map(|o| o.1).ok_or_else(|| {
        let names: Vec<_> = opts.iter().map(|o| o.0).collect();
        format!("{field} = {v:?}: allowed values are {}", names.join(", "))
    })
}

impl BoundaryFile {
    /// The boundary in SI (`i`: its index, for the errors).
    fn to_boundary(&self, i: usize) -> Result<Boundary, String> {
        let face = pick(
            &format!("boundaries[{i}].face"),
            &self.face,
            &[
                ("xmin", Face::XMin),
                ("xmax", Face::XMax),
                ("ymin", Face::YMin),
                ("ymax", Face::YMax),
                ("zmin", Face::ZMin),
                ("zmax", Face::ZMax),
            ],
        )?;
        let component = pick(
            &format!("boundaries[{i}].component"),
            &self.component,
            &[("x", 0u8), ("y", 1), ("z", 2)],
        )?;
        let shape = match self.shape.as_str() {
            "ramp" => Shape::RampHold {
                ramp: self.time_us * US,
            },
            "sin2" => Shape::SinSquared {
                duration: self.time_us * US,
            },
            "contact" => Shape::Contact,
            other => {
                return Err(format!(
                    "boundaries[{i}].shape = {other:?}: allowed values are ramp, sin2, contact"
                ))
            }
        };
        let after = pick(
            &format!("boundaries[{i}].after"),
            &self.after,
            &[("release", After::Release), ("clamp", After::Clamp)],
        )?;
        Ok(Boundary {
            face,
            range: self.range_mm.map(|v| v * MM),
            component,
            amplitude: self.velocity_m_s,
            shape,
            hold_until: self.hold_until_us * US,
            after,
        })
    }
}

impl KernelFile {
    /// The kernel parameters.
    fn to_params(&self) -> Result<KernelParams, String> {
        Ok(KernelParams {
            dilation: self.dilation,
            basis: pick(
                "kernel.basis",
                &self.basis,
                &[
                    ("linear", Basis::Linear),
                    ("multilinear", Basis::Multilinear),
                ],
            )?,
            collocation: pick(
                "kernel.collocation",
                &self.collocation,
                &[
                    ("face", Collocation::Face),
                    ("particles", Collocation::Particles),
                ],
            )?,
            enforcement: pick(
                "kernel.enforcement",
                &self.enforcement,
                &[
                    ("projection", Enforcement::Projection),
                    ("boundary-rows", Enforcement::BoundaryRows),
                ],
            )?,
        })
    }
}

impl CaseFile {
    /// Convert to a spec (field-level errors; the physics checks come from
    /// [`shearband_core::Scene::new_checked`]).
    pub fn to_spec(&self) -> Result<SceneSpec, String> {
        // (in this order: the first error reported is the first of these)
        let refine = self.spec_refine()?;
        let slots = self.spec_slots()?;
        let boundaries = self.spec_boundaries()?;
        let material = self.material.to_material()?;
        let kernel = self.kernel.to_params()?;
        Ok(SceneSpec {
            dim: self.dim,
            origin: self.origin_mm.map(|v| v * MM),
            size: self.size_mm.map(|v| v * MM),
            spacing: self.spacing_mm * MM,
            layers: self.layers,
            refine,
            jitter: self.jitter,
            seed: self.seed,
            slots,
            boundaries,
            kernel,
            material,
            end_time: self.end_time_us * US,
            dt_safety: self.dt_safety,
            bulk_viscosity: self.bulk_viscosity,
            output_interval: self.output_interval_us * US,
            projectile: self
                .projectile
                .as_ref()
                .map(|p| shearband_core::Projectile {
                    length: p.length_mm * MM,
                    diameter: p.diameter_mm * MM,
                    velocity: p.velocity_m_s,
                    density: p.density.unwrap_or(material.density),
                    young: p.young.unwrap_or(material.young),
                }),
            time_stepping: match self.time_stepping {
                TimeSteppingFile::Single => shearband_core::TimeStepping::Single,
                TimeSteppingFile::Multi => shearband_core::TimeStepping::Multi,
            },
        })
    }

    /// The `[[refine]]` levels in SI.
    fn spec_refine(
        &self,
    ) -> Result<heapless::Vec<Refine, { shearband_core::scene::MAX_LEVELS }>, String> {
        let mut refine = heapless::Vec::new();
        for (i, r) in self.refine.iter().enumerate() {
            let mut level = match (r.lo_mm, r.hi_mm, r.centre_mm, r.radius_mm) {
                (Some(lo), Some(hi), None, None) => {
                    Refine::new(lo.map(|v| v * MM), hi.map(|v| v * MM), r.factor)
                }
                (None, None, Some(c), Some(rad)) => {
                    Refine::disc(c.map(|v| v * MM), rad * MM, r.factor)
                }
                _ => {
                    return Err(format!(
                        "refine[{i}]: give either lo_mm and hi_mm (a rectangle) or centre_mm and radius_mm (a disc)"
                    ))
                }
            };
            level.factor_z = r.factor_z.unwrap_or(r.factor);
            refine.push(level).map_err(|_| {
                format!(
                    "refine[{i}]: at most {} refinement levels",
                    shearband_core::scene::MAX_LEVELS
                )
            })?;
        }
        Ok(refine)
    }

    /// The `[[slots]]` in SI.
    fn spec_slots(
        &self,
    ) -> Result<heapless::Vec<Slot, { shearband_core::scene::MAX_SLOTS }>, String> {
        let mut slots = heapless::Vec::new();
        for (i, t) in self.slots.iter().enumerate() {
            slots
                .push(Slot {
                    a: t.a_mm.map(|v| v * MM),
                    b: t.b_mm.map(|v| v * MM),
                    width: t.width_mm * MM,
                })
                .map_err(|_| {
                    format!(
                        "slots[{i}]: at most {} slots",
                        shearband_core::scene::MAX_SLOTS
                    )
                })?;
        }
        Ok(slots)
    }

    /// The `[[boundaries]]` in SI.
    fn spec_boundaries(
        &self,
    ) -> Result<heapless::Vec<Boundary, { shearband_core::scene::MAX_BOUNDARIES }>, String> {
        let mut boundaries = heapless::Vec::new();
        for (i, b) in self.boundaries.iter().enumerate() {
            boundaries.push(b.to_boundary(i)?).map_err(|_| {
                format!(
                    "boundaries[{i}]: at most {} boundaries",
                    shearband_core::scene::MAX_BOUNDARIES
                )
            })?;
        }
        Ok(boundaries)
    }

    /// TOML text.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_default()
    }

    /// Parse TOML text; errors carry the line and column and the offending key.
    pub fn parse(text: &str) -> Result<CaseFile, String> {
        toml::from_str(text).map_err(|e| e.to_string())
    }
}
