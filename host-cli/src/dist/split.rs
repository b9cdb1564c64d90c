//! A split run: every rank steps its part of the scene, rank 0 writes every output a single
//! process writes (the histories, the MCAP log, the plots, the summary) from the parts'
//! reduced figures and gathered fields, every rank its VTU pieces of the snapshots.

use super::{
    agree, all_ok, cell_halo, digest, energy, events, exchange_field, halo, track, Comm, Halo,
};
use crate::outputs::state::OutputState;
use crate::outputs::{OutputSpec, Outputs};
use crate::records::fields::ParticleFields;
use crate::records::{DistInfo, FluidStats, Record, Stop, Summary};
use crate::run::checkpoint::{self, Checkpoint, LoopState};
use crate::run::{CheckpointOptions, RunOptions};
use crate::Team;
use shearband_core::{BandTracker, Drive, Due, Part, Plan, Quantity, Scene, Sim, StepError};
use std::path::Path;
use std::time::Instant;

/// Write this part's own particles as `snap_<k>_r<rank>.vtu`; rank 0 also writes the
/// `snap_<k>.pvtu` index of all pieces (ParaView opens it as one data set).
fn write_pieces(sim: &Sim<'_>, dir: &Path, k: usize, comm: &dyn Comm) -> Result<String, String> {
    let all = crate::records::fields::particle_fields(sim);
    let own = sim.owned_particles();
    let f = crate::records::fields::ParticleFields {
        time: all.time,
        sites: all.sites[own.clone()].to_vec(),
        x0: all.x0[3 * own.start..3 * own.end].to_vec(),
        pos: all.pos[3 * own.start..3 * own.end].to_vec(),
        dtemp: all.dtemp[own.clone()].to_vec(),
        ebar: all.ebar[own.clone()].to_vec(),
        rate: all.rate[own.clone()].to_vec(),
        mises: all.mises[own.clone()].to_vec(),
        sigma1: all.sigma1[own.clone()].to_vec(),
        state: all.state[own].to_vec(),
    };
    let me = comm.rank();
    let piece = format!("snap_{k:06}_r{me}.vtu");
    let g = crate::outputs::guard::DiskGuard::none();
    crate::outputs::write_vtu(&dir.join(&piece), &f, &g)
        .map_err(|e| format!("{}: {e}", dir.join(&piece).display()))?;
    let index = format!("snap_{k:06}.pvtu");
    if me == 0 {
        let mut x = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"PUnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <PUnstructuredGrid GhostLevel=\"0\">\n    <PPointData Scalars=\"temperature_rise\">\n");
        for n in [
            "temperature_rise",
            "eff_plastic_strain",
            "strain_rate",
            "von_mises",
            "max_principal_stress",
        ] {
            x += &format!("      <PDataArray type=\"Float32\" Name=\"{n}\"/>\n");
        }
        x += "      <PDataArray type=\"UInt8\" Name=\"state\"/>\n    </PPointData>\n    <PPoints>\n      <PDataArray type=\"Float64\" NumberOfComponents=\"3\"/>\n    </PPoints>\n";
        for r in 0..comm.size() {
            x += &format!("    <Piece Source=\"snap_{k:06}_r{r}.vtu\"/>\n");
        }
        x += "  </PUnstructuredGrid>\n</VTKFile>\n";
        std::fs::write(dir.join(&index), x)
            .map_err(|e| format!("{}: {e}", dir.join(&index).display()))?;
    }
    Ok(index)
}

/// Run `spec` split over `comm`'s ranks. Rank 0 writes the outputs `out` asks for (when
/// given) as a single process would, and returns the summary; the others return theirs with
/// the same values. With snapshots (`out.vtu_every`), every rank writes its own particles as a
/// VTU piece at that interval and rank 0 the `.pvtu` indices and `snapshots.pvd`. With checkpoints in
/// `opts`, every rank writes its part's (`checkpoint.sbc` on rank 0, `checkpoint_rK.sbc` on
/// rank K) at the same steps.
pub fn run(
    case: &str,
    scene: Scene,
    opts: &RunOptions,
    comm: &dyn Comm,
    out: Option<&OutputSpec>,
) -> Result<Summary, String> {
    run_from(case, scene, opts, comm, out, false)
}

/// Continue a split run from its parts' checkpoints in `dir` (each rank reads its own; they
/// must be of this case, of as many parts, and of one step), to the same bits as the run that
/// never stopped. A checkpoint that does not fit is refused on every rank before anything in
/// `dir` changes.
pub fn resume(
    case: &str,
    scene: Scene,
    opts: &RunOptions,
    comm: &dyn Comm,
    out: &OutputSpec,
) -> Result<Summary, String> {
    run_from(case, scene, opts, comm, Some(out), true)
}

/// This rank's checkpoint in `dir`, checked against the run (`case_hash`, the rank count).
/// With `previous`, its previous checkpoint ([`checkpoint::commit`]).
fn read_part(
    dir: Option<&Path>,
    comm: &dyn Comm,
    case_hash: u64,
    previous: bool,
) -> Result<Checkpoint, String> {
    let dir = dir.ok_or("invalid case: a resumed run needs its directory")?;
    let me = comm.rank() as u32;
    let p = dir.join(if previous {
        checkpoint::previous_name(me)
    } else {
        checkpoint::file_name(me)
    });
    let ck = checkpoint::read(&p).map_err(|e| format!("invalid case: {e}"))?;
    if (ck.part, ck.parts) != (comm.rank() as u32, comm.size() as u32) {
        return Err(format!(
            "invalid case: {}: the checkpoint of part {} of {}, not of part {} of {}",
            p.display(),
            ck.part,
            ck.parts,
            comm.rank(),
            comm.size()
        ));
    }
    if ck.ident.case_hash != case_hash {
        return Err(format!(
            "invalid case: {}: the checkpoint is not this run's (its case differs)",
            p.display()
        ));
    }
    Ok(ck)
}

#[allow(clippy::too_many_arguments)]
fn run_from(
    case: &str,
    scene: Scene,
    opts: &RunOptions,
    comm: &dyn Comm,
    out: Option<&OutputSpec>,
    resume: bool,
) -> Result<Summary, String> {
    let dir = out.map(|o| o.dir.as_path());
    let velocity = scene.spec().impact_velocity();
    let case_toml = crate::case::CaseFile::from(scene.spec()).to_toml();
    let case_hash = checkpoint::fnv(case_toml.as_bytes());
    let t_setup = Instant::now();
    let plan = plan_part(&scene, comm)?;
    let bytes = plan.bytes();
    let mut f64s = vec![0.0f64; plan.f64_words()];
    let mut u32s = vec![0u32; plan.u32_words()];
    let built = Sim::with_plan(scene, plan, &mut f64s, &mut u32s);
    let mut sim = all_ok(built.map_err(|e| format!("set-up failed: {e}")), comm)?;
    let mut h = halo(&sim, comm);
    exchange_field(sim.masses_mut(), 1, &mut h, comm);
    let cells = cell_halo(&sim, comm)?;
    let setup_wall = t_setup.elapsed().as_secs_f64();
    let info = dist_info(&sim, bytes, &h, &cells, comm);
    let mut tracker = BandTracker::new(&sim, opts.track);
    let ex = Team::new(opts.threads);
    let (out, start) = if resume {
        let cur = read_part(dir, comm, case_hash, false);
        let mine = cur.as_ref().map_or(-1.0, |c| c.step as f64);
        let steps = comm.allgather(&[mine]);
        let (ck, from_previous) = if steps.iter().all(|v| v[0] >= 0.0 && v[0] == steps[0][0]) {
            (all_ok(cur, comm)?, false)
        } else {
            // stopped while the parts put a new set in place: the newest step every part
            // has as its current or its previous checkpoint
            let prev = read_part(dir, comm, case_hash, true).ok();
            let offer = [mine, prev.as_ref().map_or(-1.0, |p| p.step as f64)];
            let offers: Vec<[Option<u64>; 2]> = comm
                .allgather(&offer)
                .iter()
                .map(|v| [0, 1].map(|k| (v[k] >= 0.0).then_some(v[k] as u64)))
                .collect();
            // (every branch makes one collective check, in the same place on every rank)
            match (checkpoint::choose_set(&offers), prev) {
                (Some((_, older)), Some(p)) if older[comm.rank()] => (all_ok(Ok(p), comm)?, true),
                (Some(_), _) => (all_ok(cur, comm)?, false),
                (None, _) => {
                    // (a part whose checkpoint cannot be read says why)
                    all_ok(cur, comm)?;
                    return Err(
                        "invalid case: the parts' checkpoints are of different steps (the run was stopped while it wrote them)"
                            .into(),
                    );
                }
            }
        };
        let restored = ck
            .restore(&mut sim, &mut tracker)
            .map_err(|e| format!("invalid case: the checkpoint cannot be restored: {e}"));
        all_ok(restored, comm)?;
        // a part that goes on from its previous checkpoint makes it its current one again,
        // so the set every part shares is the current one before the next commit (which
        // keeps the current one as the previous)
        if let (true, Some(d)) = (from_previous, dir) {
            let me = comm.rank() as u32;
            let back = std::fs::rename(
                d.join(checkpoint::previous_name(me)),
                d.join(checkpoint::file_name(me)),
            )
            .map_err(|e| {
                format!(
                    "output: {}: {e}",
                    d.join(checkpoint::file_name(me)).display()
                )
            });
            all_ok(back, comm)?;
        } else {
            all_ok(Ok(()), comm)?;
        }
        let out = SplitOutputs::resume(out, &ck.outputs, case, &sim, comm)?;
        (out, ck.looped.clone())
    } else {
        let out = SplitOutputs::open(out, case, &sim, comm)?;
        let e0 = energy(&sim, comm);
        sim.start_energy_check(&e0);
        (out, opts.first_loop_state())
    };
    let mut rank = Rank {
        sim,
        tracker,
        halo: h,
        cells,
        ex,
        out,
        comm,
        opts,
        info,
        setup_wall,
        fluid: start.fluid,
        worst: start.worst,
        steps_before: 0,
    };
    rank.steps_before = rank.sim.steps();
    let t0 = Instant::now();
    let stop = rank.step_loop(t0, &start)?;
    rank.tracker.finish();
    let wall = t0.elapsed().as_secs_f64();
    let s = rank.finish(case, velocity, stop, wall)?;
    // a run that ended has nothing left to resume
    if let (Some(c), Stop::Finished | Stop::Decided) = (&opts.checkpoint, &s.stop) {
        let _ = std::fs::remove_file(c.dir.join(checkpoint::file_name(comm.rank() as u32)));
        checkpoint::drop_previous(&c.dir, comm.rank() as u32);
    }
    Ok(s)
}

/// This rank's storage plan (collective: every rank learns whether every other could build
/// its part). The parts on this machine share its memory: more than 90 % of it is refused.
fn plan_part(scene: &Scene, comm: &dyn Comm) -> Result<Plan, String> {
    let part = Part {
        rank: comm.rank() as u32,
        ranks: comm.size() as u32,
    };
    let plan = {
        let mut scratch = vec![0u32; 2 * scene.sites() as usize];
        Plan::new_part(scene, part, &mut scratch).map_err(|e| format!("set-up failed: {e}"))
    };
    let plan = plan.and_then(|p| {
        let need = p.bytes() as u64 * comm.local_ranks() as u64;
        match crate::run::available_memory() {
            Some(avail) if need > avail / 10 * 9 => Err(format!(
                "invalid case: the spacing is too fine for this machine: {} parts need {:.2} GiB here, {:.2} GiB are available (use more machines or a coarser spacing)",
                comm.local_ranks(),
                need as f64 / (1u64 << 30) as f64,
                avail as f64 / (1u64 << 30) as f64
            )),
            _ => Ok(p),
        }
    });
    all_ok(plan, comm)
}

/// Every rank's sizes and halo traffic (collective): the ghosts' accelerations and the
/// averaging cells' sums (once a step, twice with cleavage with a length).
fn dist_info(sim: &Sim<'_>, bytes: usize, h: &Halo, cells: &Halo, comm: &dyn Comm) -> DistInfo {
    let sums = if sim.material().sigma_cr_nl > 0.0 {
        2
    } else {
        1
    };
    let cell_words = sums * cells.words_sent(shearband_core::NONLOCAL_SUMS);
    let mine = [
        sim.particles() as f64,
        sim.owned_particles().len() as f64,
        sim.qpoints() as f64,
        bytes as f64,
        ((h.words_sent(sim.dim()) + cell_words) * 8) as f64,
    ];
    DistInfo {
        ranks: comm.size(),
        per_rank: comm
            .allgather(&mine)
            .iter()
            .map(|v| {
                [
                    v[0] as u64,
                    v[1] as u64,
                    v[2] as u64,
                    v[3] as u64,
                    v[4] as u64,
                ]
            })
            .collect(),
    }
}

/// What a split run writes: rank 0 every output a single process writes but the snapshots
/// (histories, events, the MCAP log, the plots, the summary; from the parts' figures reduced
/// and their fields gathered), every rank its own VTU pieces of each snapshot, and rank 0
/// their `.pvtu` indices and `snapshots.pvd`. Every rank-local I/O outcome is made
/// collective (`all_ok`): a rank whose write fails must not leave the others waiting for it.
struct SplitOutputs<'d> {
    /// The output directory (`None`: nothing is written).
    dir: Option<&'d Path>,
    /// The snapshot interval (s).
    vtu_every: Option<f64>,
    /// The time of the next snapshot.
    next_vtu: f64,
    /// The snapshots written: time and `.pvtu` index.
    snaps: Vec<(f64, String)>,
    /// Rank 0's outputs (without snapshots: the pieces are the parts').
    main: Option<Outputs>,
    /// Whether output steps gather the particle fields to rank 0 ([`OutputSpec::needs_fields`],
    /// the same on every rank).
    fields: bool,
}

/// Rank 0's output settings: the run's, less the snapshots.
fn main_spec(spec: &OutputSpec) -> OutputSpec {
    OutputSpec {
        vtu_every: None,
        ..spec.clone()
    }
}

impl<'d> SplitOutputs<'d> {
    /// Create the directory and, on rank 0, open the outputs and write their headers
    /// (collective).
    fn open(
        spec: Option<&'d OutputSpec>,
        case: &str,
        sim: &Sim<'_>,
        comm: &dyn Comm,
    ) -> Result<SplitOutputs<'d>, String> {
        let made = match spec {
            Some(o) => {
                std::fs::create_dir_all(&o.dir).map_err(|e| format!("{}: {e}", o.dir.display()))
            }
            None => Ok(()),
        };
        all_ok(made, comm)?;
        let opened = (|| -> Result<_, String> {
            let (0, Some(o)) = (comm.rank(), spec) else {
                return Ok(None);
            };
            let mut out = Outputs::new(main_spec(o)).map_err(|e| format!("output: {e}"))?;
            out.begin(case, sim).map_err(|e| format!("output: {e}"))?;
            Ok(Some(out))
        })();
        Ok(SplitOutputs {
            dir: spec.map(|o| o.dir.as_path()),
            vtu_every: spec.and_then(|o| o.vtu_every),
            next_vtu: 0.0,
            snaps: Vec::new(),
            main: all_ok(opened, comm)?,
            fields: spec.is_some_and(|o| o.needs_fields()),
        })
    }

    /// Reopen the outputs of a resumed run (collective): rank 0's as a single process
    /// reopens its own ([`Outputs::resume`]), the snapshot series continued.
    fn resume(
        spec: Option<&'d OutputSpec>,
        st: &OutputState,
        case: &str,
        sim: &Sim<'_>,
        comm: &dyn Comm,
    ) -> Result<SplitOutputs<'d>, String> {
        let opened = (|| -> Result<_, String> {
            let (0, Some(o)) = (comm.rank(), spec) else {
                return Ok(None);
            };
            Outputs::resume(main_spec(o), st, case, sim)
                .map(Some)
                .map_err(|e| format!("output: {e}"))
        })();
        Ok(SplitOutputs {
            dir: spec.map(|o| o.dir.as_path()),
            vtu_every: spec.and_then(|o| o.vtu_every),
            next_vtu: st.next_vtu,
            snaps: st.snapshots.clone(),
            main: all_ok(opened, comm)?,
            fields: spec.is_some_and(|o| o.needs_fields()),
        })
    }

    /// Flush the outputs and say where they stand, for a checkpoint (rank-local).
    fn state(&mut self) -> Result<OutputState, String> {
        let mut st = match self.main.as_mut() {
            Some(o) => o.state().map_err(|e| format!("output: {e}"))?,
            None => OutputState::default(),
        };
        st.snapshots = self.snaps.clone();
        st.next_vtu = self.next_vtu;
        Ok(st)
    }

    /// One output step (rank-local; the caller makes the outcome collective): the VTU
    /// pieces when a snapshot is due, and on rank 0 the record (`fields` are the gathered
    /// particle fields there).
    fn write(&mut self, r: &Record<'_, '_>, comm: &dyn Comm) -> Result<(), String> {
        let sim = r.sim;
        if let (Some(d), Some(every)) = (self.dir, self.vtu_every) {
            if sim.due(self.next_vtu) {
                let idx = write_pieces(sim, d, self.snaps.len(), comm)?;
                self.snaps.push((sim.time(), idx));
                self.next_vtu += every;
            }
        }
        match self.main.as_mut() {
            Some(o) => o.record(r).map_err(|e| format!("output: {e}")),
            None => Ok(()),
        }
    }

    /// On rank 0 (`me`), close the outputs (the summary, plots and log) and write the
    /// snapshots' `snapshots.pvd`.
    fn finish(&mut self, s: &Summary, me: usize) -> Result<(), String> {
        let (0, Some(d)) = (me, self.dir) else {
            return Ok(());
        };
        if let Some(o) = self.main.as_mut() {
            o.finish(s).map_err(|e| format!("output: {e}"))?;
        }
        if !self.snaps.is_empty() {
            let mut x = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n");
            for (t, name) in &self.snaps {
                x += &format!(
                    "    <DataSet timestep=\"{:.6}\" group=\"\" part=\"0\" file=\"{name}\"/>\n",
                    t * 1e6
                );
            }
            x += "  </Collection>\n</VTKFile>\n";
            std::fs::write(d.join("snapshots.pvd"), x)
                .map_err(|e| format!("{}: {e}", d.join("snapshots.pvd").display()))?;
        }
        Ok(())
    }
}

/// The whole run's particles and Gauss points.
fn global_sizes(sim: &Sim<'_>) -> [usize; 2] {
    let sh = sim.share();
    [sh.global_particles as usize, sh.global_qpoints as usize]
}

/// Words per particle in [`gather_fields`]'s messages.
const FIELD_WORDS: usize = 14;

/// Every part's own particles' fields, on rank 0 in the single process's particle order
/// (collective; `None` elsewhere). Every value travels as an f64, which holds the f32 fields
/// and the u32 sites exactly, so rank 0's fields are the single process's bits.
fn gather_fields(sim: &Sim<'_>, comm: &dyn Comm) -> Option<ParticleFields> {
    let all = crate::records::fields::particle_fields(sim);
    let own = sim.owned_particles();
    let mut msg = Vec::with_capacity(FIELD_WORDS * own.len());
    for i in own {
        msg.push(sim.global_particle(i) as f64);
        msg.push(all.sites[i] as f64);
        msg.extend_from_slice(&all.x0[3 * i..3 * i + 3]);
        msg.extend_from_slice(&all.pos[3 * i..3 * i + 3]);
        for v in [
            all.dtemp[i],
            all.ebar[i],
            all.rate[i],
            all.mises[i],
            all.sigma1[i],
        ] {
            msg.push(v as f64);
        }
        msg.push(all.state[i] as f64);
    }
    let parts = comm.gather(&msg);
    if comm.rank() != 0 {
        return None;
    }
    let n = global_sizes(sim)[0];
    let mut f = ParticleFields {
        time: sim.time(),
        sites: vec![0; n],
        x0: vec![0.0; 3 * n],
        pos: vec![0.0; 3 * n],
        dtemp: vec![0.0; n],
        ebar: vec![0.0; n],
        rate: vec![0.0; n],
        mises: vec![0.0; n],
        sigma1: vec![0.0; n],
        state: vec![0; n],
    };
    for c in parts.iter().flat_map(|p| p.chunks_exact(FIELD_WORDS)) {
        let g = c[0] as usize;
        f.sites[g] = c[1] as u32;
        f.x0[3 * g..3 * g + 3].copy_from_slice(&c[2..5]);
        f.pos[3 * g..3 * g + 3].copy_from_slice(&c[5..8]);
        (f.dtemp[g], f.ebar[g], f.rate[g], f.mises[g], f.sigma1[g]) = (
            c[8] as f32,
            c[9] as f32,
            c[10] as f32,
            c[11] as f32,
            c[12] as f32,
        );
        f.state[g] = c[13] as u8;
    }
    Some(f)
}

/// One rank's part of a split run while it steps. Every method is collective: all ranks
/// call them in the same order.
struct Rank<'r, 's> {
    sim: Sim<'s>,
    tracker: BandTracker,
    halo: Halo,
    /// The averaging cells' sums (the regularised band; empty without).
    cells: Halo,
    ex: Team,
    out: SplitOutputs<'r>,
    comm: &'r dyn Comm,
    opts: &'r RunOptions,
    /// Every rank's sizes and halo traffic.
    info: DistInfo,
    /// Wall time of the set-up (s).
    setup_wall: f64,
    /// The band fluid's step ratio over the steps so far (this rank's).
    fluid: FluidStats,
    /// The largest |balance| / external work of the output steps so far.
    worst: f64,
    /// Steps taken before this process started stepping (a resumed run's).
    steps_before: u64,
}

impl Rank<'_, '_> {
    /// Step to the end time, with an output step at t = 0, every output interval and at the
    /// end: how the run stopped. `t0` is when stepping started (for the progress line).
    fn step_loop(&mut self, t0: Instant, start: &LoopState) -> Result<Stop, String> {
        let me = self.comm.rank();
        let end = self.sim.scene().spec().end_time;
        let ck = self.opts.checkpoint.as_ref();
        let steps0 = self.sim.steps();
        let mut last_print = Instant::now();
        // (multi-rate: the output steps at the steps where every point is up to date, the
        // same on every part)
        let mut drive = Drive::resume(
            &self.sim,
            self.opts.cadence(),
            start.next_out,
            start.next_checkpoint,
        );
        let stop = loop {
            match drive.next(&self.sim, self.tracker.settled()) {
                Due::Output => {
                    if self.output_step()? {
                        break Stop::DiskFull;
                    }
                }
                Due::Decided => break Stop::Decided,
                Due::Checkpoint => {
                    if let Some(c) = ck {
                        self.checkpoint(c, drive.next_out, drive.next_checkpoint)?;
                    }
                }
                Due::Finished => break Stop::Finished,
                Due::Halt => {
                    if let Some(c) = ck {
                        self.checkpoint(c, drive.next_out, drive.next_checkpoint)?;
                    }
                    break Stop::Interrupted;
                }
                Due::Step => {
                    if self.interrupted() {
                        if let Some(c) = ck {
                            self.checkpoint(c, drive.next_out, drive.next_checkpoint)?;
                        }
                        break Stop::Interrupted;
                    }
                    if let Err(e) = self.step() {
                        break Stop::Failed(e);
                    }
                    if self.opts.progress && me == 0 && last_print.elapsed().as_secs_f64() > 0.5 {
                        last_print = Instant::now();
                        eprint!(
                            "\r  t = {:7.2} us / {:.1} us  {:6.0} steps/s  band {:5.1} mm  {:11}",
                            self.sim.time() * 1e6,
                            end * 1e6,
                            (self.sim.steps() - steps0) as f64 / t0.elapsed().as_secs_f64(),
                            self.tracker.length * 1e3,
                            self.tracker.outcome.name()
                        );
                    }
                }
            }
        };
        if self.opts.progress && me == 0 {
            eprintln!();
        }
        // (not after a failed step: its state holds the non-finite values it failed on, and
        // the outputs end at the last output step before it; every part agrees on the stop)
        if matches!(stop, Stop::Interrupted) {
            self.output_step()?;
        }
        Ok(stop)
    }

    /// Every part's checkpoint at this step (collective; `next_out` and `next_ck` are the
    /// loop's next output and checkpoint times). One that cannot be written is reported and
    /// the run goes on: the previous ones stay.
    fn checkpoint(
        &mut self,
        c: &CheckpointOptions,
        next_out: f64,
        next_ck: f64,
    ) -> Result<(), String> {
        let st = LoopState {
            next_out,
            worst: self.worst,
            fluid: self.fluid,
            next_checkpoint: next_ck,
            ended: None,
        };
        let (me, n) = (self.comm.rank() as u32, self.comm.size() as u32);
        let r = self.out.state().and_then(|o| {
            checkpoint::write(&c.dir, (me, n), &c.ident, &st, &o, &self.sim, &self.tracker)
                .map_err(|e| e.to_string())
        });
        // every part's new checkpoint is whole before any replaces its current one, and the
        // previous set is dropped only once every part has committed: a kill at any point
        // leaves a set every part can resume from (`checkpoint::choose_set`)
        // (one part: `write` put it in place, as a single process's)
        let r = all_ok(r, self.comm).and_then(|w| {
            if n > 1 {
                let done = checkpoint::commit(&c.dir, me).map_err(|e| e.to_string());
                all_ok(done, self.comm)?;
                checkpoint::drop_previous(&c.dir, me);
            }
            Ok(w)
        });
        match r {
            Ok((bytes, secs)) if self.opts.progress && me == 0 => eprint!(
                "\r  checkpoint at t = {:.2} us: {:.1} MB (rank 0) in {:.2} s{:30}\n",
                self.sim.time() * 1e6,
                bytes as f64 / 1e6,
                secs,
                ""
            ),
            Ok(_) => {}
            Err(e) if me == 0 => eprintln!(
                "\nwarning: the checkpoint at t = {:.2} us was not written ({e}); the previous one stays",
                self.sim.time() * 1e6
            ),
            Err(_) => {}
        }
        Ok(())
    }

    /// One output step: every part's events into the tracker, the band tracked, the energy
    /// and band-fluid figures reduced, the outputs written; the worst balance updated.
    /// Whether rank 0's disk is full (every rank learns it).
    fn output_step(&mut self) -> Result<bool, String> {
        let (sim, comm) = (&mut self.sim, self.comm);
        let evs = events(sim, comm);
        for e in &evs {
            self.tracker.on_event(e);
        }
        track(sim, &mut self.tracker, comm);
        let e = energy(sim, comm);
        // the last step's path counts (sums) and band-fluid ratio (max) over the ranks
        let mut counts = sim.path_counts();
        let all = comm.allgather(&[
            sim.fluid_ratio(),
            counts.elastic as f64,
            counts.viscoplastic as f64,
            counts.fluid as f64,
            counts.eroded as f64,
            counts.quiescent as f64,
            counts.fluid_capped as f64,
            counts.waiting as f64,
            counts.substeps as f64,
            counts.flows as f64,
        ]);
        let sum = |k: usize| all.iter().map(|v| v[k] as u64).sum::<u64>();
        (
            counts.elastic,
            counts.viscoplastic,
            counts.fluid,
            counts.eroded,
            counts.quiescent,
            counts.fluid_capped,
            counts.waiting,
            counts.substeps,
            counts.flows,
        ) = (
            sum(1),
            sum(2),
            sum(3),
            sum(4),
            sum(5),
            sum(6),
            sum(7),
            sum(8),
            sum(9),
        );
        let fluid_ratio = all.iter().map(|v| v[0]).fold(0.0, f64::max);
        let fields = if self.out.fields {
            gather_fields(sim, comm)
        } else {
            None
        };
        let r = Record {
            sim,
            band: &self.tracker,
            events: &evs,
            energy: e,
            counts,
            fluid_ratio,
            fields: fields.as_ref(),
        };
        let w = self.out.write(&r, comm);
        // rank 0's disk filled up: every part stops, as a single process does, and the
        // outputs are closed with what the reserve holds (a write that failed for it is not
        // an error)
        let full = self.out.main.as_ref().is_some_and(|o| o.disk_full());
        let full = comm
            .allgather(&[if full { 1.0 } else { 0.0 }])
            .iter()
            .any(|v| v[0] != 0.0);
        if !full {
            all_ok(w, comm)?;
        }
        let balance = if e.external.abs() > 0.0 {
            e.balance().abs() / e.external.abs()
        } else {
            0.0
        };
        self.worst = self.worst.max(balance);
        Ok(full)
    }

    /// Whether any rank was interrupted: Ctrl-C reaches the ranks at different steps, so they
    /// agree every 16 steps.
    fn interrupted(&self) -> bool {
        if !self.sim.steps().is_multiple_of(16) {
            return false;
        }
        let mine = crate::run::INTERRUPTED.load(std::sync::atomic::Ordering::Relaxed);
        self.comm
            .allgather(&[if mine { 1.0 } else { 0.0 }])
            .iter()
            .any(|v| v[0] != 0.0)
    }

    /// One step of every part (the first error in the single-process order stops all), the
    /// ghosts' accelerations from their owners, and the energy check when it is due.
    fn step(&mut self) -> Result<(), StepError> {
        let (comm, cells) = (self.comm, &mut self.cells);
        let r = self.sim.step_split(
            &self.ex,
            &mut |e: Option<StepError>| agree(e, comm),
            &mut |sums, w| exchange_field(sums, w, cells, comm),
        );
        self.fluid.add(&self.sim);
        r?;
        let dim = self.sim.dim();
        exchange_field(self.sim.accelerations_mut(), dim, &mut self.halo, comm);
        if self.sim.energy_check_due() {
            self.check_energy()?;
        }
        Ok(())
    }

    /// The energy balance check over the whole scene: on failure, the error at the fastest
    /// own particle over all ranks (ties: the lowest index).
    fn check_energy(&mut self) -> Result<(), StepError> {
        let (sim, comm) = (&mut self.sim, self.comm);
        let e = energy(sim, comm);
        let Some(rel) = sim.check_energy_with(&e) else {
            return Ok(());
        };
        let (i, v2) = sim.fastest_particle();
        let x = sim.reference_positions();
        let all = comm.allgather(&[
            v2,
            sim.global_particle(i) as f64,
            x[3 * i],
            x[3 * i + 1],
            x[3 * i + 2],
        ]);
        let global = sim.share().global_particles as f64;
        let b = all
            .iter()
            .filter(|v| v[1] < global)
            .max_by(|a, b| {
                a[0].partial_cmp(&b[0])
                    .unwrap_or(std::cmp::Ordering::Equal)
                    .then(b[1].partial_cmp(&a[1]).unwrap_or(std::cmp::Ordering::Equal))
            })
            .cloned()
            .unwrap_or(vec![0.0; 5]);
        Err(StepError {
            step: sim.steps(),
            time: sim.time(),
            quantity: Quantity::Energy,
            index: b[1] as u32,
            at: [b[2], b[3], b[4]],
            value: rel,
        })
    }

    /// End the run that stopped with `stop` after `wall` seconds of stepping: the summary,
    /// the same on every rank (but the digest, on rank 0), from the events not yet drained,
    /// the digest, the energy and the counts reduced over the ranks. The histories are
    /// closed; rank 0 writes `summary.json` and `snapshots.pvd`.
    fn finish(
        mut self,
        case: &str,
        velocity: f64,
        stop: Stop,
        wall: f64,
    ) -> Result<Summary, String> {
        let (sim, comm) = (&mut self.sim, self.comm);
        let pending = events(sim, comm);
        let digest = digest(sim, &pending, comm);
        let energy = energy(sim, comm);
        let sh = *sim.share();
        let events_dropped = comm
            .allgather(&[sim.events_dropped() as f64])
            .iter()
            .map(|v| v[0] as u64)
            .sum();
        let all = comm.allgather(&[self.fluid.peak_ratio, self.fluid.capped_updates as f64]);
        let fluid = FluidStats {
            peak_ratio: all.iter().map(|v| v[0]).fold(0.0, f64::max),
            capped_updates: all.iter().map(|v| v[1] as u64).sum(),
        };
        // the single process's summary, with the whole run's sizes, sums and digest
        let mut s = crate::run::summary(case, velocity, sim, self.tracker, stop, self.worst, fluid);
        (s.particles, s.qpoints) = (sh.global_particles as usize, sh.global_qpoints as usize);
        (s.steps_before, s.wall, s.setup_wall) = (self.steps_before, wall, self.setup_wall);
        (s.energy, s.events_dropped) = (energy, events_dropped);
        s.bytes = self.info.per_rank.iter().map(|r| r[3] as usize).sum();
        s.digest = (comm.rank() == 0).then_some(digest);
        s.dist = Some(self.info);
        self.out.finish(&s, comm.rank())?;
        Ok(s)
    }
}
