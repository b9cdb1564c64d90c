//! `shearband bench`: throughput and error tables (a benchmark, not a test).

use crate::{studies::analysis, Buffers, Team};
use shearband_core::material::{update, Material, Phase, PointState};
use shearband_core::presets::{preset, PresetOptions};
use shearband_core::{Cadence, Scene, SceneSpec, Shape, Sim};
use std::time::Instant;

/// One row of the plane-wave table.
pub struct WaveRow {
    /// 2 or 3.
    pub dim: u8,
    /// Spacing (m).
    pub dx: f64,
    /// Particles.
    pub particles: usize,
    /// Steps.
    pub steps: u64,
    /// Threads.
    pub threads: usize,
    /// Wall time of the step loop (s).
    pub wall: f64,
    /// Storage bytes per particle.
    pub bytes_per_particle: f64,
    /// Plateau τ_xx error (relative, against the exact finite-strain plateau).
    pub plateau_err: f64,
    /// The same against the linear `−ρ c_d V` (what the peer script measures for both codes).
    pub plateau_lin_err: f64,
    /// Front position error (m) at 12 µs.
    pub front_err: f64,
    /// Ringing: standard deviation along X of the y-averaged τ_xx over 10-50 mm, relative
    /// to its mean (the LAMMPS peer's "plateau std", docs/benchmarks.md).
    pub ringing: f64,
    /// L1 error of the y-averaged τ_xx profile over the whole strip (0-100 mm) against the
    /// exact ramped wave (`analysis::ramped_wave`, finite strain), relative to the plateau.
    pub profile_l1: f64,
    /// The same against the linear ramped wave (`−ρ c_d V`, speed `c_d`; what the peer script
    /// measures for both codes).
    pub profile_l1_lin: f64,
    /// Fraction of the particles whose forces are gathered, not fused into the point stage
    /// (those on the borders of the threads' fusion groups, and any without points).
    pub gathered: f64,
}

/// `(wall s, steps, particles, bytes per particle, plane-wave errors, gathered fraction)`.
type RunStats = (f64, u64, usize, f64, WaveErrors, f64);

/// The plane wave's errors at the end of a run (meaningless for other cases).
#[derive(Clone, Copy, Debug)]
pub struct WaveErrors {
    /// Plateau (10-50 mm) against the finite-strain exact value, relative.
    pub plateau: f64,
    /// Plateau against the linear `−ρ c_d V`, relative.
    pub plateau_lin: f64,
    /// Half-level front against `c_d (t − rise/2)` (m).
    pub front: f64,
    /// Standard deviation along X over 10-50 mm over the mean.
    pub ringing: f64,
    /// L1 profile error over the strip against the finite-strain ramped wave.
    pub l1: f64,
    /// L1 profile error against the linear ramped wave.
    pub l1_lin: f64,
}

/// Run `spec` (to its end, or for `steps` steps) `repeat` times: the shortest wall, steps,
/// particles, bytes per particle, and the plane-wave errors (plateau relative, front in m),
/// which every repetition gives with the same bits.
fn build_and_run(
    spec: SceneSpec,
    threads: usize,
    steps: Option<u64>,
    repeat: usize,
) -> Result<RunStats, String> {
    let mut best = build_and_run_with(spec.clone(), threads, steps, true)?.0;
    for _ in 1..repeat {
        let r = build_and_run_with(spec.clone(), threads, steps, true)?.0;
        best.0 = best.0.min(r.0);
    }
    Ok(best)
}

/// As `build_and_run`, with the quiescent skip on or off; also returns the fraction of
/// Gauss-point updates skipped.
fn build_and_run_with(
    spec: SceneSpec,
    threads: usize,
    steps: Option<u64>,
    skip: bool,
) -> Result<(RunStats, f64), String> {
    let scene = Scene::new_checked(spec).map_err(|e| format!("bench case: {e}"))?;
    let mut b = Buffers::for_scene(&scene);
    let bytes = b.plan.bytes() as f64;
    let mut sim = Sim::with_plan(scene, b.plan, &mut b.f64s, &mut b.u32s)
        .map_err(|e| format!("bench set-up: {e}"))?;
    sim.set_quiescent_skip(skip);
    let ex = Team::new(threads);
    let t0 = Instant::now();
    let mut n = 0u64;
    let (mut skipped, mut all) = (0u64, 0u64);
    let cadence = Cadence {
        step_budget: steps.unwrap_or(u64::MAX),
        ..Cadence::default()
    };
    shearband_core::drive::run_steps(&mut sim, &ex, cadence, |sim| {
        n += 1;
        let pc = sim.path_counts();
        skipped += pc.quiescent;
        all += pc.elastic + pc.viscoplastic + pc.fluid + pc.eroded + pc.quiescent;
    })
    .map_err(|e| format!("bench run stopped: {e}"))?;
    let wall = t0.elapsed().as_secs_f64();
    let (_, gathered) = sim.fusion();
    let m = *sim.material();
    // the piston's speed and rise (the plane-wave preset: 10 m/s over 0.5 µs)
    let spec = sim.scene().spec();
    let (v, rise) = spec
        .boundaries
        .iter()
        .find(|b| b.amplitude != 0.0)
        .map_or((0.0, 0.0), |b| match b.shape {
            Shape::RampHold { ramp } => (b.amplitude, ramp),
            Shape::SinSquared { .. } | Shape::Contact => (b.amplitude, 0.0),
        });
    // the plateau against the model's exact finite-strain value (0.043 % below the linear
    // −ρ c_d V in magnitude at 10 m/s), the front against the linear front c_d (t − rise/2),
    // as the peer script measures it (the shock runs 0.09 mm ahead of it by 12 µs)
    let shock = analysis::plane_wave_shock(&m, v);
    let lin = analysis::Shock {
        tau_xx: -m.density * m.dilatational_speed() * v,
        speed: m.dilatational_speed(),
        ..shock
    };
    let (exact, linear) = (shock.tau_xx, lin.tau_xx);
    let (sx, _) = analysis::plateau(&sim, 0.010, 0.050);
    let prof = analysis::profile_xx(&sim);
    let front = analysis::front(&prof, 0.5 * exact).unwrap_or(f64::NAN);
    let ringing = analysis::ringing(&prof, 0.010, 0.050);
    let t = sim.time();
    let want = m.dilatational_speed() * (t - 0.5 * rise);
    // the whole strip against the exact ramped wave, in the model's finite strain and in the
    // linear limit
    let (x0, x1) = (spec.origin[0], spec.origin[0] + spec.size[0]);
    let [l1, l1_lin] = [shock, lin].map(|w| {
        analysis::profile_l1(
            &prof,
            |x| analysis::ramped_wave(&w, rise, t, x),
            x0,
            x1,
            w.tau_xx,
        )
    });
    let parts = sim.particles();
    Ok((
        (
            wall,
            n,
            parts,
            bytes / parts as f64,
            WaveErrors {
                plateau: sx / exact - 1.0,
                plateau_lin: sx / linear - 1.0,
                front: front - want,
                ringing,
                l1,
                l1_lin,
            },
            gathered as f64 / parts as f64,
        ),
        skipped as f64 / all.max(1) as f64,
    ))
}

/// The quiescent-point skip: wall time of the same run with the skip on and off (the
/// shortest of `repeat` runs each, alternated), and the fraction of point updates skipped
/// (preset `name` to `end` at spacing `dx`, one thread).
pub fn skip_saving(
    name: &str,
    dx: f64,
    end: f64,
    repeat: usize,
) -> Result<(f64, f64, f64), String> {
    let spec = preset(
        name,
        PresetOptions {
            spacing: Some(dx),
            end_time: Some(end),
            ..Default::default()
        },
    )
    .unwrap();
    let (mut on, mut off, mut frac) = (f64::INFINITY, f64::INFINITY, 0.0);
    for _ in 0..repeat.max(1) {
        let ((w, ..), f) = build_and_run_with(spec.clone(), 1, None, true)?;
        on = on.min(w);
        frac = f;
        let ((w, ..), _) = build_and_run_with(spec.clone(), 1, None, false)?;
        off = off.min(w);
    }
    Ok((on, off, frac))
}

/// Solver settings other than a case's own (`run`'s and `bench`'s `--bulk-viscosity`,
/// `--dilation`, `--dt-safety`); `None` keeps the case's value.
#[derive(Clone, Copy, Debug, Default)]
pub struct SolverOverrides {
    /// `SceneSpec::bulk_viscosity`.
    pub bulk_viscosity: Option<f64>,
    /// `KernelParams::dilation`.
    pub dilation: Option<f64>,
    /// `SceneSpec::dt_safety`.
    pub dt_safety: Option<f64>,
}

impl SolverOverrides {
    /// Apply to a spec.
    pub fn apply(&self, spec: &mut SceneSpec) {
        if let Some(b) = self.bulk_viscosity {
            spec.bulk_viscosity = b;
        }
        if let Some(a) = self.dilation {
            spec.kernel.dilation = a;
        }
        if let Some(f) = self.dt_safety {
            spec.dt_safety = f;
        }
    }

    /// The scene check's message if these settings are out of range (on the 2D plane-wave
    /// strip at 1 mm), naming the options.
    pub fn check(&self) -> Result<(), String> {
        let mut spec = preset(
            "plane-wave",
            PresetOptions {
                spacing: Some(1e-3),
                ..Default::default()
            },
        )
        .expect("the plane-wave preset");
        self.apply(&mut spec);
        Scene::new_checked(spec)
            .map(|_| ())
            .map_err(|e| format!("--bulk-viscosity / --dilation / --dt-safety: {e}"))
    }

    /// `b1 = …, dilation …, dt_safety …` for table headings (the plane-wave preset's values
    /// where `None`).
    pub fn label(&self) -> String {
        let mut spec = preset("plane-wave", PresetOptions::default()).expect("preset");
        self.apply(&mut spec);
        let head = format!(
            "b1 = {}, dilation {}, dt_safety {}",
            spec.bulk_viscosity, spec.kernel.dilation, spec.dt_safety
        );
        // the step the scene takes (`Scene::dt`: dt_safety, shrunk by the bulk viscosity)
        match Scene::new_checked(spec) {
            Ok(s) => {
                let c = s.spec().material.dilatational_speed();
                format!("{head} (dt = {:.2} h/c_d)", s.dt() * c / s.h_min())
            }
            Err(_) => head,
        }
    }
}

/// The plane-wave table over spacings, dimensions and thread counts (the shortest wall time
/// of `repeat` runs each).
pub fn plane_wave(
    dxs: &[(u8, f64)],
    threads: &[usize],
    repeat: usize,
    variant: SolverOverrides,
) -> Result<Vec<WaveRow>, String> {
    let mut rows = Vec::new();
    for &(dim, dx) in dxs {
        for &t in threads {
            let mut spec = preset_at("plane-wave", dim, dx);
            variant.apply(&mut spec);
            let (wall, steps, particles, bpp, e, gathered) = build_and_run(spec, t, None, repeat)?;
            rows.push(WaveRow {
                dim,
                dx,
                particles,
                steps,
                threads: t,
                wall,
                bytes_per_particle: bpp,
                plateau_err: e.plateau,
                plateau_lin_err: e.plateau_lin,
                front_err: e.front,
                ringing: e.ringing,
                profile_l1: e.l1,
                profile_l1_lin: e.l1_lin,
                gathered,
            });
        }
    }
    Ok(rows)
}

/// Throughput of the full material on the `zrr` plate: `steps` steps from rest at 33 m/s;
/// `(particles, steps, wall s, gathered fraction)` of one run (the bench repeats it in
/// rounds).
pub fn zrr_throughput(
    dx: f64,
    steps: u64,
    threads: usize,
) -> Result<(usize, u64, f64, f64), String> {
    let spec = preset_at("zrr", 2, dx);
    let (wall, n, parts, _, _, gathered) = build_and_run(spec, threads, Some(steps), 1)?;
    Ok((parts, n, wall, gathered))
}

/// `(particles, steps, shortest wall s)` of `repeat` one-thread runs of the zrr plate at
/// `dx` for `steps` steps with the quiescent skip off, so that every point does a whole
/// point stage every step: the roofline's zrr row.
pub fn zrr_full_work(dx: f64, steps: u64, repeat: usize) -> Result<(usize, u64, f64), String> {
    let spec = preset_at("zrr", 2, dx);
    // (every repetition takes the same steps over the same particles)
    let ((mut wall, n, parts, ..), _) = build_and_run_with(spec.clone(), 1, Some(steps), false)?;
    for _ in 1..repeat {
        wall = wall.min(
            build_and_run_with(spec.clone(), 1, Some(steps), false)?
                .0
                 .0,
        );
    }
    Ok((parts, n, wall))
}

/// Nanoseconds per quadrature-point update on each path: elastic, one rate-tangent step,
/// sub-stepped and implicit (`implicit_above = 4`) at 1e5 and 1e6 /s, band fluid, eroded.
pub fn material_paths() -> [(&'static str, f64); 8] {
    let m = Material::c300();
    let n = 2_000_000u32;
    let d = [1e3, -5e2, 0.0, 2e3, 0.0, 0.0];
    let w = [[0.0, 1e3, 0.0], [-1e3, 0.0, 0.0], [0.0, 0.0, 0.0]];
    let time = |mut s: PointState, m: &Material, d: [f64; 6], dt: f64| {
        let t0 = Instant::now();
        let mut acc = 0.0;
        for _ in 0..n {
            let mut p = s;
            update(m, &mut p, &d, &w, 1.0, dt, 2);
            acc += p.tau[0];
            s.tau[0] += 1e-30 * acc.signum(); // keep the loop honest
        }
        std::hint::black_box(acc);
        t0.elapsed().as_secs_f64() * 1e9 / n as f64
    };
    let mut el = PointState::initial(&m);
    el.tau = [1e8, -5e7, 0.0, 2e8, 0.0, 0.0];
    let mut vp = PointState::initial(&m);
    vp.tau = [1.2e9, -1.2e9, 0.0, 1.0e9, 0.0, 0.0];
    vp.ebar = 0.05;
    vp.temp = 400.0;
    let mut fl = vp;
    fl.phase = Phase::Band;
    let mut er = vp;
    er.phase = Phase::Cleaved;
    let mut vp1 = m;
    vp1.substep_tol = 0.0;
    let mut imp = m;
    imp.implicit_above = 4;
    let fast = [1e5, -1e5, 0.0, 0.0, 0.0, 0.0];
    let faster = [1e6, -1e6, 0.0, 0.0, 0.0, 0.0];
    [
        ("elastic (sigma < 0.9 g)", time(el, &m, d, 4e-8)),
        ("viscoplastic, 1 step", time(vp, &vp1, d, 4e-8)),
        (
            "viscoplastic, sub-stepped at 1e5/s",
            time(vp, &m, fast, 4e-8),
        ),
        (
            "viscoplastic, implicit step (N = 4) at 1e5/s",
            time(vp, &imp, fast, 4e-8),
        ),
        (
            "viscoplastic, sub-stepped at 1e6/s",
            time(vp, &m, faster, 4e-8),
        ),
        (
            "viscoplastic, implicit step (N = 4) at 1e6/s",
            time(vp, &imp, faster, 4e-8),
        ),
        ("band fluid", time(fl, &m, d, 4e-8)),
        ("eroded", time(er, &m, d, 4e-8)),
    ]
}

/// Measured machine ceilings for the roofline (one thread).
#[derive(Clone, Copy, Debug)]
pub struct Ceilings {
    /// Sustained memory bandwidth (B/s): a triad `a = b + s·c` over arrays far larger than
    /// the caches.
    pub bandwidth: f64,
    /// Arithmetic rate of scalar code (flop/s): eight independent multiply-add chains, as
    /// the compiler emits for this code (no `mul_add`, no target-specific flags).
    pub scalar: f64,
    /// The same chains `lanes` f64 wide, in the widest vectors the CPU has (flop/s).
    pub vector: f64,
    /// Those vectors' f64 lanes: 8 with AVX-512F, 4 with AVX, 2 with SSE2 (every x86-64);
    /// 1 elsewhere (then `vector` is `scalar`).
    pub lanes: usize,
}

/// [`Ceilings`], measured now (best of three each).
pub fn machine_ceilings() -> Ceilings {
    let n = 1usize << 24; // 3 × 128 MiB
    let b = vec![1.0f64; n];
    let c = vec![2.0f64; n];
    let mut a = vec![0.0f64; n];
    let mut best_bw = 0.0f64;
    for _ in 0..3 {
        let t0 = Instant::now();
        let s = std::hint::black_box(0.5);
        for i in 0..n {
            a[i] = b[i] + s * c[i];
        }
        std::hint::black_box(&a);
        let dt = t0.elapsed().as_secs_f64();
        // 2 reads + 1 write (+ 1 write-allocate read, counted as the hardware moves it)
        best_bw = best_bw.max(4.0 * 8.0 * n as f64 / dt);
    }
    let best = |f: &dyn Fn() -> f64| (0..3).map(|_| f()).fold(0.0f64, f64::max);
    let scalar = best(&chains::<1>);
    let (vector, lanes) = vector_chains(&best).unwrap_or((scalar, 1));
    Ceilings {
        bandwidth: best_bw,
        scalar,
        vector,
        lanes,
    }
}

/// Eight independent chains `x = x·m + k`, each `N` lanes wide: their flop rate.
#[inline(always)]
fn chains<const N: usize>() -> f64 {
    let iters = 50_000_000u64 / N as u64;
    let mut x = [[0.0f64; N]; 8];
    for (c, row) in x.iter_mut().enumerate() {
        for (l, v) in row.iter_mut().enumerate() {
            *v = 1.0 + 0.1 * c as f64 + 0.01 * l as f64;
        }
    }
    let m = std::hint::black_box(0.999_999_9);
    let k = std::hint::black_box(1e-9);
    let t0 = Instant::now();
    for _ in 0..iters {
        for row in x.iter_mut() {
            for v in row.iter_mut() {
                *v = *v * m + k;
            }
        }
    }
    std::hint::black_box(&x);
    2.0 * 8.0 * N as f64 * iters as f64 / t0.elapsed().as_secs_f64()
}

/// [`chains`] in the widest vectors this x86-64 CPU has, and their lanes.
#[cfg(target_arch = "x86_64")]
fn vector_chains(best: &dyn Fn(&dyn Fn() -> f64) -> f64) -> Option<(f64, usize)> {
    #[target_feature(enable = "avx512f")]
    fn w8() -> f64 {
        chains::<8>()
    }
    #[target_feature(enable = "avx")]
    fn w4() -> f64 {
        chains::<4>()
    }
    if std::arch::is_x86_feature_detected!("avx512f") {
        // SAFETY: the CPU has AVX-512F (detected above)
        Some((best(&|| unsafe { w8() }), 8))
    } else if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU has AVX (detected above)
        Some((best(&|| unsafe { w4() }), 4))
    } else {
        Some((best(&chains::<2>), 2))
    }
}

/// No vector ceiling is measured off x86-64.
#[cfg(not(target_arch = "x86_64"))]
fn vector_chains(_: &dyn Fn(&dyn Fn() -> f64) -> f64) -> Option<(f64, usize)> {
    None
}

/// Flops and bytes one particle-step must execute and move, counted from the step's loops
/// (`n̄` neighbours per Gauss point on average, `g` Gauss points per particle, `dim`):
/// the point stage gathers F and Ḟ (2·dim² multiply-adds per neighbour) and updates the
/// material (~250 flops elastic in 2D, ~400 in 3D), the force stage adds dim² multiply-adds per
/// pair; the tables streamed per point are the gradients (read twice, 8·dim B per pair; in 3D
/// the second read is from the gather-ordered copy, `Plan::gather_copy`), the neighbour
/// indices and the pair's way back (4 + 4 + 4 B per pair: nbr, p2q or none in 3D, pair_q), the
/// point state (~30 f64 read and written) and P·w (dim² f64 written and read).
pub fn step_cost(dim: usize, nbar: f64) -> (f64, f64) {
    let g = if dim == 2 { 4.0 } else { 8.0 };
    let d2 = (dim * dim) as f64;
    let mat = if dim == 2 { 250.0 } else { 400.0 };
    let flops = g * (nbar * (2.0 * 2.0 * d2 + 2.0 * d2) + mat);
    let bytes = g * (nbar * (2.0 * 8.0 * dim as f64 + 12.0) + 2.0 * 30.0 * 8.0 + 2.0 * d2 * 8.0);
    (flops, bytes)
}

/// Preset `name` in `dim` dimensions at spacing `dx`, its other options the defaults.
fn preset_at(name: &str, dim: u8, dx: f64) -> SceneSpec {
    let o = PresetOptions {
        dim,
        spacing: Some(dx),
        ..Default::default()
    };
    preset(name, o).expect("a built-in preset at a bench spacing")
}

/// Average neighbours per Gauss point of a preset (from its storage plan).
pub fn mean_neighbours(name: &str, dim: u8, dx: f64) -> f64 {
    let spec = preset_at(name, dim, dx);
    let plan = shearband_core::Plan::new(&Scene::new_checked(spec).unwrap());
    plan.pairs as f64 / plan.qpoints as f64
}

/// One run of [`stepping_pair`].
#[derive(Clone, Copy, Debug)]
pub struct SteppingRun {
    /// Step-loop wall time (s).
    pub wall: f64,
    /// Steps taken.
    pub steps: u64,
    /// Gauss-point updates done (elastic, viscoplastic and fluid; not the skipped ones).
    pub updates: u64,
    /// Energy balance at the end over the external work.
    pub balance: f64,
    /// Band cells (the default tracker's) at the end.
    pub band_cells: u32,
}

/// `spec` to its end time under single-rate and then multi-rate stepping on `threads`
/// threads, the particle count and each run's figures (the multi-rate run steps on to its
/// next synchronised step).
pub fn stepping_pair(
    spec: &SceneSpec,
    threads: usize,
) -> Result<(usize, [SteppingRun; 2]), String> {
    let mut out = [SteppingRun {
        wall: 0.0,
        steps: 0,
        updates: 0,
        balance: 0.0,
        band_cells: 0,
    }; 2];
    let mut parts = 0;
    for (k, ts) in [
        shearband_core::TimeStepping::Single,
        shearband_core::TimeStepping::Multi,
    ]
    .into_iter()
    .enumerate()
    {
        let mut s = spec.clone();
        s.time_stepping = ts;
        let scene = Scene::new_checked(s).map_err(|e| format!("bench case: {e}"))?;
        let mut b = Buffers::for_scene(&scene);
        let mut sim = Sim::with_plan(scene, b.plan, &mut b.f64s, &mut b.u32s)
            .map_err(|e| format!("bench set-up: {e}"))?;
        let ex = Team::new(threads);
        let t0 = Instant::now();
        let (mut n, mut updates) = (0u64, 0u64);
        shearband_core::drive::run_steps(&mut sim, &ex, Cadence::default(), |sim| {
            n += 1;
            let pc = sim.path_counts();
            updates += pc.elastic + pc.viscoplastic + pc.fluid;
        })
        .map_err(|e| format!("bench run stopped: {e}"))?;
        let wall = t0.elapsed().as_secs_f64();
        let e = sim.energy();
        let mut tracker = shearband_core::band::BandTracker::for_scene(
            sim.scene(),
            sim.material().t0,
            shearband_core::band::TrackParams::default(),
        );
        sim.track_band(&mut tracker);
        parts = sim.particles();
        out[k] = SteppingRun {
            wall,
            steps: n,
            updates,
            balance: if e.external != 0.0 {
                e.balance() / e.external
            } else {
                0.0
            },
            band_cells: tracker.cells,
        };
    }
    Ok((parts, out))
}
