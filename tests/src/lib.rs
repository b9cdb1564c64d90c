//! Cross-target and physics tests of shearband; see `tests/tests/`.

/// The canonical cases of the determinism contract and their pinned digests (shared by the
/// determinism and partition tests).
pub mod cases {
    use shearband_core::presets::{preset, PresetOptions};
    use shearband_core::SceneSpec;

    /// `plane-wave` at 4 mm spacing, 20 steps: the bare-metal program's case.
    pub const TINY_PLANE_WAVE: (u64, u64) = (6753, 0x1d1c_cbfd_42c4_bd04);

    /// `zrr` at 2 mm, 33 m/s, 300 steps (51 µs): viscoplastic, past band initiation (~42 µs).
    pub const ZRR33: (u64, u64) = (135003, 0xfaa4_280c_8d2f_1960);
    /// `smoke` with σ_cr = 2.5 GPa, 35 steps: past cleavage (the erosion path).
    pub const CLEAVE: (u64, u64) = (5409, 0xba2e_160b_dcfb_c1bc);
    /// `plane-wave` in 3D at 4 mm (a 25 × 5 × 4 block with rollers), 10 steps.
    pub const BLOCK3D: (u64, u64) = (52503, 0x4a5d_5b30_8d14_ee7d);

    /// The zrr case of [`ZRR33`].
    pub fn zrr33() -> SceneSpec {
        preset(
            "zrr",
            PresetOptions {
                spacing: Some(2e-3),
                velocity: Some(33.0),
                ..Default::default()
            },
        )
        .unwrap()
    }

    /// The case of [`CLEAVE`].
    pub fn cleave() -> SceneSpec {
        let mut s = preset("smoke", PresetOptions::default()).unwrap();
        s.material.sigma_cr = 2.5e9;
        s
    }

    /// Steps of [`cleave_fine`] (past its first erosions).
    pub const CLEAVE_FINE_STEPS: u64 = 176;

    /// The cleavage case at 0.2 mm: the same low σ_cr, enough points for several chunks, so
    /// erosion meets chunk, part and fusion-group borders.
    pub fn cleave_fine() -> SceneSpec {
        let mut s = preset(
            "smoke",
            PresetOptions {
                spacing: Some(0.2e-3),
                ..Default::default()
            },
        )
        .unwrap();
        s.material.sigma_cr = 2.5e9;
        s
    }

    /// The case of [`BLOCK3D`].
    pub fn block3d() -> SceneSpec {
        preset(
            "plane-wave",
            PresetOptions {
                spacing: Some(4e-3),
                dim: 3,
                ..Default::default()
            },
        )
        .unwrap()
    }

    /// The case of [`TINY_PLANE_WAVE`].
    pub fn tiny() -> SceneSpec {
        preset(
            "plane-wave",
            PresetOptions {
                spacing: Some(4e-3),
                ..Default::default()
            },
        )
        .unwrap()
    }

    /// [`tiny`] with its middle row of cells from X = 48 mm on refined 2× (a level next to the
    /// roller faces leaves their collocation points too few visible particles at 4 mm), under
    /// multi-rate stepping (ratios 2 and 1): the bare-metal program's second case
    /// (`baremetal/src/main.rs` builds the same).
    pub fn tiny_multi() -> SceneSpec {
        let mut s = tiny();
        let _ = s.refine.push(shearband_core::Refine::new(
            [48e-3, 8e-3],
            [100e-3, 12e-3],
            2,
        ));
        s.time_stepping = shearband_core::TimeStepping::Multi;
        s
    }

    /// The graded zrr plate (2 mm, band path at 0.5 mm) at 37 m/s with the regularised band
    /// at ℓ = 2 mm, four cells of the band path: `tests/regularised.rs` and `tests/wasm.rs`
    /// (400 steps reach the band onset at the notch).
    pub fn regularised_zrr() -> SceneSpec {
        let o = PresetOptions {
            spacing: Some(2e-3),
            velocity: Some(37.0),
            refine: Some(4),
            ..Default::default()
        };
        let mut spec = preset("zrr", o).unwrap();
        spec.material.band_length = 2e-3;
        spec
    }

    /// [`regularised_zrr`] with cleavage with a length: the averaged strength `sc` and the
    /// point test's `local` (Pa) (`Material::sigma_cr_nl`, `Material::sigma_cr`):
    /// `tests/regularised.rs` and `tests/wasm.rs`.
    pub fn cleaving_zrr(sc: f64, local: f64) -> SceneSpec {
        let mut spec = regularised_zrr();
        spec.material.sigma_cr_nl = sc;
        spec.material.sigma_cr = local;
        spec
    }

    /// The digest after `steps` steps of `spec`: serially for `ex = None`, else on `ex`.
    pub fn digest_on<E: shearband_core::Executor>(
        spec: SceneSpec,
        steps: u64,
        ex: Option<&E>,
    ) -> (u64, u64) {
        let scene = shearband_core::Scene::new_checked(spec).unwrap();
        let mut b = shearband_cli::Buffers::for_scene(&scene);
        let mut sim = shearband_core::Sim::new(scene, &mut b.f64s, &mut b.u32s).unwrap();
        let cadence = shearband_core::Cadence {
            step_budget: steps,
            ..Default::default()
        };
        use shearband_core::drive::run_steps;
        match ex {
            None => run_steps(&mut sim, &shearband_core::Serial, cadence, |_| {}),
            Some(ex) => run_steps(&mut sim, ex, cadence, |_| {}),
        }
        .unwrap();
        sim.digest()
    }

    /// [`tiny`] in the viscoplastic steel with its flow stress lowered to 200 MPa, so the
    /// 10 m/s push (a 460 MPa plane wave) yields and heats it, under the regularised band with
    /// ℓ = 8 mm (2 cells): the bare-metal program's third case (`baremetal/src/main.rs`
    /// builds the same).
    pub fn tiny_regularised() -> SceneSpec {
        let mut s = tiny();
        s.material = shearband_core::Material::c300();
        s.material.sigma0 = 2e8;
        s.material.band_length = 8e-3;
        s
    }

    /// [`tiny_regularised`] pulled instead of pushed (a 460 MPa tensile wave) with cleavage
    /// with a length: `σ_cr` 300 MPa at a point and 200 MPa averaged over the 8 mm length
    /// (the pulled face's cells cleave, one of a neighbourhood a step: 10 events in 20 steps,
    /// against 30 for the point test alone): the bare-metal program's fourth case
    /// (`baremetal/src/main.rs` builds the same).
    pub fn tiny_cleaving() -> SceneSpec {
        let mut s = tiny_regularised();
        s.boundaries[0].amplitude = -s.boundaries[0].amplitude;
        s.material.sigma_cr = 3e8;
        s.material.sigma_cr_nl = 2e8;
        s
    }
}

pub mod layer1d;
pub mod layer2d;
pub mod material_ref;

#[path = "../../host-cli/tests/common/mod.rs"]
mod common;
pub use common::have;
