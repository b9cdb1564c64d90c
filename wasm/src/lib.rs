//! Browser build of shearband: the `no_std` core with its storage fixed at compile time
//! (two static arenas sized for the largest browser case), behind a small camelCase API.
//! Field data leaves as typed-array copies once per frame.
//!
//! The same functions are callable natively (this crate is also an `rlib`), which is how
//! the tests compare browser, node and native digests.
#![allow(non_snake_case)]

use shearband_core::presets::{preset, Loading, PresetOptions};
use shearband_core::{BandTracker, Cadence, Drive, Due, Scene, Sim, TrackParams};
use wasm_bindgen::prelude::*;

/// `f64` words of the static arena: `zrr` at 1 mm with the band path refined 4× under the
/// projectile, the page's largest case, needs 5.25 M (`kalthoff` at 0.75 mm 3.87 M;
/// `every_case_the_page_offers_fits_the_browser_arenas` checks every case of the page).
pub const F64_WORDS: usize = 5_500_000;
/// `u32` words of the static arena: `zrr` at 1 mm with the band path refined 4× needs 5.05 M
/// (this was 3 M, then 4 M, for the 0.75 mm cases since the CSR tables and the projection's
/// lists).
pub const U32_WORDS: usize = 5_300_000;

mod arena {
    //! The two static arenas. A [`super::Simulation`] borrows them for its lifetime; only
    //! one exists at a time, process-wide (a second constructor gets an error until the first
    //! is freed), which is what makes handing out `&'static mut` sound.
    use core::sync::atomic::{AtomicBool, Ordering};
    static mut F64S: [f64; super::F64_WORDS] = [0.0; super::F64_WORDS];
    static mut U32S: [u32; super::U32_WORDS] = [0; super::U32_WORDS];
    static TAKEN: AtomicBool = AtomicBool::new(false);

    /// Borrow the arenas; `None` while a simulation still holds them.
    pub fn take() -> Option<(&'static mut [f64], &'static mut [u32])> {
        if TAKEN.swap(true, Ordering::Acquire) {
            return None;
        }
        // SAFETY: guarded by TAKEN (process-wide): at most one live borrow of each static.
        #[allow(static_mut_refs)]
        unsafe {
            Some((&mut F64S[..], &mut U32S[..]))
        }
    }

    /// Give them back (the simulation borrowing them has been dropped).
    pub fn release() {
        TAKEN.store(false, Ordering::Release);
    }
}

/// A running case.
#[wasm_bindgen]
pub struct Simulation {
    sim: Option<Sim<'static>>,
    band: BandTracker,
    /// The run's schedule: the band is tracked at the output steps, as the command line's
    /// runs track it.
    drive: Drive,
    name: String,
    velocity: f64,
}

impl Drop for Simulation {
    fn drop(&mut self) {
        self.sim = None;
        arena::release();
    }
}

fn spec_for(
    name: &str,
    velocity: f64,
    spacing_mm: f64,
) -> Result<shearband_core::SceneSpec, String> {
    let o = PresetOptions {
        velocity: Some(velocity),
        spacing: Some(spacing_mm * 1e-3),
        ..Default::default()
    };
    preset(name, o).ok_or_else(|| format!("unknown preset `{name}`"))
}

#[wasm_bindgen]
impl Simulation {
    /// Build `preset` (`zrr`, `zrr-fatigue`, `kalthoff`, `plane-wave`, `smoke`) with the impact
    /// velocity in m/s and the particle spacing in mm. Throws a message on bad input or when
    /// the case does not fit the static storage.
    #[wasm_bindgen(constructor)]
    pub fn new(name: &str, velocity: f64, spacingMm: f64) -> Result<Simulation, String> {
        let spec = spec_for(name, velocity, spacingMm)?;
        Simulation::from_spec(name, velocity, spec)
    }
}

#[wasm_bindgen]
impl Simulation {
    /// Build a notched preset (`zrr`, `zrr-fatigue`, `kalthoff`) with its band-path strip
    /// refined `refine` times (graded; 0 or 1: none), the impact face's `loading` (`clamp`,
    /// `release`, `projectile`; empty: the preset's), the end time in µs (0: the preset's) and
    /// multi-rate stepping when `multi`: the cases the page runs side by side. The presets
    /// without a notch (`plane-wave`, `smoke`) ignore `refine` and `loading`.
    pub fn withOptions(
        name: &str,
        velocity: f64,
        spacingMm: f64,
        refine: u32,
        loading: &str,
        endUs: f64,
        multi: bool,
    ) -> Result<Simulation, String> {
        let loading = match loading {
            "" => None,
            "clamp" => Some(Loading::Clamp),
            "release" => Some(Loading::Release),
            "projectile" => Some(Loading::Projectile),
            other => {
                return Err(format!(
                    "unknown loading `{other}`: allowed are clamp, release and projectile"
                ))
            }
        };
        if !(0.0..=1e4).contains(&endUs) {
            return Err(format!(
                "end time {endUs} us: allowed is 0 (the preset's) to 10000 us"
            ));
        }
        let o = PresetOptions {
            velocity: Some(velocity),
            spacing: Some(spacingMm * 1e-3),
            refine: (refine > 1).then_some(refine),
            loading,
            end_time: (endUs > 0.0).then_some(endUs * 1e-6),
            ..Default::default()
        };
        let mut spec = preset(name, o).ok_or_else(|| format!("unknown preset `{name}`"))?;
        if multi {
            spec.time_stepping = shearband_core::TimeStepping::Multi;
        }
        Simulation::from_spec(name, velocity, spec)
    }
}

impl Simulation {
    fn from_spec(
        name: &str,
        velocity: f64,
        spec: shearband_core::SceneSpec,
    ) -> Result<Simulation, String> {
        let scene = Scene::new_checked(spec).map_err(|e| e.to_string())?;
        let plan = shearband_core::Plan::new(&scene);
        if plan.f64_words() > F64_WORDS || plan.u32_words() > U32_WORDS {
            return Err(format!(
                "case too large for the browser build: needs {} + {} words, has {} + {} (use a coarser spacing)",
                plan.f64_words(),
                plan.u32_words(),
                F64_WORDS,
                U32_WORDS
            ));
        }
        let (f, u) = arena::take().ok_or("another simulation is still alive: free() it first")?;
        let sim = match Sim::with_plan(scene, plan, f, u) {
            Ok(s) => s,
            Err(e) => {
                arena::release();
                return Err(e.to_string());
            }
        };
        let band = BandTracker::new(&sim, TrackParams::default());
        let drive = Drive::new(&sim, Cadence::default());
        Ok(Simulation {
            sim: Some(sim),
            band,
            drive,
            name: name.to_string(),
            velocity,
        })
    }

    fn s(&self) -> &Sim<'static> {
        self.sim.as_ref().expect("simulation alive")
    }
}

#[wasm_bindgen]
impl Simulation {
    /// Advance up to `n` steps (stops at the end time), tracking the band at every output
    /// step on the way, as a command-line run does (`n = 0` takes the output step at t = 0).
    /// Returns an error message if a step failed.
    pub fn step(&mut self, n: u32) -> Result<(), String> {
        let sim = self.sim.as_mut().ok_or("freed")?;
        let band = &mut self.band;
        let mut taken = 0;
        loop {
            match self.drive.next(sim, band.settled()) {
                Due::Output => shearband_core::drive::feed(sim, band, |_| {}),
                Due::Step if taken < n => {
                    sim.step().map_err(|e| e.to_string())?;
                    taken += 1;
                }
                Due::Finished => {
                    band.finish();
                    break;
                }
                // (no checkpoints, stop time or stop when decided here: the page stops a
                // decided run itself)
                Due::Checkpoint => {}
                Due::Step | Due::Decided | Due::Halt => break,
            }
        }
        Ok(())
    }

    /// Whether the end time is reached.
    pub fn finished(&self) -> bool {
        self.s().at_end()
    }
    /// Simulated time (µs).
    pub fn timeUs(&self) -> f64 {
        self.s().time() * 1e6
    }
    /// End time (µs).
    pub fn endUs(&self) -> f64 {
        self.s().scene().spec().end_time * 1e6
    }
    /// Steps taken.
    pub fn steps(&self) -> f64 {
        self.s().steps() as f64
    }
    /// Particles.
    pub fn particles(&self) -> u32 {
        self.s().particles() as u32
    }
    /// Plate size (mm): [length, height].
    pub fn plateMm(&self) -> Vec<f64> {
        let sp = self.s().scene().spec();
        vec![sp.size[0] * 1e3, sp.size[1] * 1e3]
    }
    /// Notch/crack segments (mm), 5 numbers each: ax, ay, bx, by, width.
    pub fn slotsMm(&self) -> Vec<f64> {
        self.s()
            .scene()
            .spec()
            .slots
            .iter()
            .flat_map(|s| {
                [
                    s.a[0] * 1e3,
                    s.a[1] * 1e3,
                    s.b[0] * 1e3,
                    s.b[1] * 1e3,
                    s.width * 1e3,
                ]
            })
            .collect()
    }
    /// Current particle positions (mm), x and y interleaved.
    pub fn positionsMm(&self) -> Vec<f32> {
        let s = self.s();
        (0..s.particles())
            .flat_map(|i| {
                let p = s.position(i);
                [(p[0] * 1e3) as f32, (p[1] * 1e3) as f32]
            })
            .collect()
    }
    /// Cell size (mm) of each particle (for drawing).
    pub fn cellSizesMm(&self) -> Vec<f32> {
        let s = self.s();
        (0..s.particles())
            .map(|i| (s.scene().cell_size(s.site_of_particle(i))[0] * 1e3) as f32)
            .collect()
    }
    /// A per-particle field (the mean over the particle's cell): `dT` (K), `ebar`, `rate`
    /// (1/s), `mises` (MPa), `state` (0 intact, 1 band, 2 cleaved).
    pub fn field(&self, name: &str) -> Result<Vec<f32>, String> {
        let s = self.s();
        let n = s.particles();
        let mut v = vec![0.0f32; n];
        let mut c = vec![0u32; n];
        let t0 = s.material().t0;
        for q in 0..s.qpoints() {
            let Some(p) = s.particle_of_site(s.qp_cells()[q]) else {
                continue;
            };
            let p = p as usize;
            let x = match name {
                "dT" => s.temperature()[q] - t0,
                "ebar" => s.eff_strain()[q],
                "rate" => s.strain_rate()[q],
                "mises" => s.von_mises(q) * 1e-6,
                "state" => {
                    v[p] = v[p].max(s.phases()[q] as f32);
                    continue;
                }
                other => return Err(format!("unknown field `{other}`")),
            };
            v[p] += x as f32;
            c[p] += 1;
        }
        if name != "state" {
            for i in 0..n {
                if c[i] > 0 {
                    v[i] /= c[i] as f32;
                }
            }
        }
        Ok(v)
    }
    /// Band tip (mm), [x, y].
    pub fn bandTipMm(&self) -> Vec<f64> {
        vec![self.band.tip[0] * 1e3, self.band.tip[1] * 1e3]
    }
    /// Band length (mm).
    pub fn bandLengthMm(&self) -> f64 {
        self.band.length * 1e3
    }
    /// Smoothed band-tip speed (m/s).
    pub fn bandSpeed(&self) -> f64 {
        self.band.speed
    }
    /// Peak temperature (K).
    pub fn peakTemperature(&self) -> f64 {
        self.band.peak_temperature
    }
    /// `penetrates`, `mode-switch`, `brittle` or `undecided`.
    pub fn outcome(&self) -> String {
        self.band.outcome.name().to_string()
    }
    /// Whether the outcome is decided (the page stops a run there, as `--stop-when-decided`).
    pub fn decided(&self) -> bool {
        self.band.settled()
    }
    /// When the outcome was decided (µs), or a negative number.
    pub fn decidedAtUs(&self) -> f64 {
        self.band.decided_at.map(|t| t * 1e6).unwrap_or(-1.0)
    }
    /// State digest as `"count hex"`.
    pub fn digest(&self) -> String {
        let (n, d) = self.s().digest();
        format!("{n} {d:016x}")
    }
    /// Case label.
    pub fn label(&self) -> String {
        format!("{} at {} m/s", self.name, self.velocity)
    }
}

/// Build a case, take `steps` steps and return the digest (`"count hex"`): the
/// cross-target check.
#[wasm_bindgen]
pub fn digestAfter(
    name: &str,
    velocity: f64,
    spacingMm: f64,
    steps: u32,
) -> Result<String, String> {
    digestAfterWith(name, velocity, spacingMm, steps, 0.0, 2)
}

/// [`digestAfter`] of a notched preset with its band-path strip refined `refine` times
/// (graded; 0 or 1: none), under multi-rate stepping when `multi`: the cross-target check of
/// the multi-rate step.
#[wasm_bindgen]
pub fn digestAfterStepping(
    name: &str,
    velocity: f64,
    spacingMm: f64,
    steps: u32,
    refine: u32,
    multi: bool,
) -> Result<String, String> {
    let mut spec = graded(name, velocity, spacingMm, refine)?;
    if multi {
        spec.time_stepping = shearband_core::TimeStepping::Multi;
    }
    digest_of(name, velocity, spec, steps)
}

/// [`digestAfterStepping`] (single-rate) under the regularised band of length
/// `bandLengthMm` (`Material::band_length`): the cross-target check of its averages.
#[wasm_bindgen]
pub fn digestAfterRegularised(
    name: &str,
    velocity: f64,
    spacingMm: f64,
    steps: u32,
    refine: u32,
    bandLengthMm: f64,
) -> Result<String, String> {
    let spec = regularised(name, velocity, spacingMm, refine, bandLengthMm)?;
    digest_of(name, velocity, spec, steps)
}

/// [`digestAfterStepping`] (single-rate) with the implicit step where the sub-steps would
/// be more than `implicitAbove` (`Material::implicit_above`): the cross-target check of its
/// Newton iterations.
#[wasm_bindgen]
pub fn digestAfterImplicit(
    name: &str,
    velocity: f64,
    spacingMm: f64,
    steps: u32,
    refine: u32,
    implicitAbove: u32,
) -> Result<String, String> {
    let mut spec = graded(name, velocity, spacingMm, refine)?;
    spec.material.implicit_above = implicitAbove;
    digest_of(name, velocity, spec, steps)
}

/// [`digestAfterRegularised`] with cleavage with a length: the point test at `sigmaCrGpa`
/// (`Material::sigma_cr`) and the averaged one at `sigmaNlGpa` (`Material::sigma_cr_nl`).
#[wasm_bindgen]
#[allow(clippy::too_many_arguments)]
pub fn digestAfterCleavingRegularised(
    name: &str,
    velocity: f64,
    spacingMm: f64,
    steps: u32,
    refine: u32,
    bandLengthMm: f64,
    sigmaCrGpa: f64,
    sigmaNlGpa: f64,
) -> Result<String, String> {
    let mut spec = regularised(name, velocity, spacingMm, refine, bandLengthMm)?;
    spec.material.sigma_cr = sigmaCrGpa * 1e9;
    spec.material.sigma_cr_nl = sigmaNlGpa * 1e9;
    digest_of(name, velocity, spec, steps)
}

/// [`graded`] under the regularised band of length `band_length_mm`.
fn regularised(
    name: &str,
    velocity: f64,
    spacing_mm: f64,
    refine: u32,
    band_length_mm: f64,
) -> Result<shearband_core::SceneSpec, String> {
    let mut spec = graded(name, velocity, spacing_mm, refine)?;
    spec.material.band_length = band_length_mm * 1e-3;
    Ok(spec)
}

/// A preset with its band-path strip refined `refine` times (graded; 0 or 1: none).
fn graded(
    name: &str,
    velocity: f64,
    spacing_mm: f64,
    refine: u32,
) -> Result<shearband_core::SceneSpec, String> {
    let o = PresetOptions {
        velocity: Some(velocity),
        spacing: Some(spacing_mm * 1e-3),
        refine: (refine > 1).then_some(refine),
        ..Default::default()
    };
    preset(name, o).ok_or_else(|| format!("unknown preset `{name}`"))
}

/// The digest after `steps` steps of `spec`.
fn digest_of(
    name: &str,
    velocity: f64,
    spec: shearband_core::SceneSpec,
    steps: u32,
) -> Result<String, String> {
    let mut s = Simulation::from_spec(name, velocity, spec)?;
    let sim = s.sim.as_mut().ok_or("freed")?;
    shearband_core::drive::step_count(sim, steps as u64).map_err(|e| e.to_string())?;
    Ok(s.digest())
}

/// [`digestAfter`] with a cleavage stress override (Pa; 0 keeps the preset's) and the
/// dimension (2 or 3), for the canonical determinism cases.
#[wasm_bindgen]
pub fn digestAfterWith(
    name: &str,
    velocity: f64,
    spacingMm: f64,
    steps: u32,
    sigmaCr: f64,
    dim: u8,
) -> Result<String, String> {
    let o = PresetOptions {
        velocity: Some(velocity),
        spacing: Some(spacingMm * 1e-3),
        dim,
        ..Default::default()
    };
    let mut spec = preset(name, o).ok_or_else(|| format!("unknown preset `{name}`"))?;
    if sigmaCr > 0.0 {
        spec.material.sigma_cr = sigmaCr;
    }
    digest_of(name, velocity, spec, steps)
}
