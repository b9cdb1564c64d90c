//! Distributed runs: the scene split into parts ([`shearband_core::part`]), one per rank,
//! over any [`Comm`] (MPI under `mpirun` with the `mpi` feature, or threads in one process
//! for `--ranks N` and the tests).
//!
//! Per step each part kicks, drifts and updates its own and halo points, gathers the forces
//! of its own particles (the single-process fixed-order gather, so the same bits), then:
//! 1. the ranks agree on the step's outcome (one small all-gather: the first error in the
//!    single-process order wins, so every rank stops with the same report);
//! 2. owners send their ghosts' accelerations (`dim` words per ghost, to the ranks that keep
//!    them); each part then kicks and drifts its ghosts itself, bit for bit as the owner.
//!
//! Energies are reduced from per-chunk sums in chunk order ([`Energy::from_parts`]), the band
//! is tracked from every part's band cells, events are merged in (time, point) order (the
//! single-process order), and the digest hashes the parts' slices in rank order: all give
//! the same answer for any number of ranks.

use crate::report::{FluidStats, Stop, Summary};
use crate::run::RunOptions;
use crate::Team;
use shearband_core::{
    BandTracker, Energy, Event, EventKind, Part, Plan, Quantity, Scene, SceneSpec, Sim, StepError,
};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::time::Instant;

pub use crate::report::DistInfo;

/// The message passing a distributed run needs: point-to-point exchange and two
/// collectives, all of `f64` words (bit-exact; indices travel as exact integers).
pub trait Comm {
    /// This rank.
    fn rank(&self) -> usize;
    /// Number of ranks.
    fn size(&self) -> usize;
    /// Send each `(to, data)` and receive each `(from, buffer)` (lengths agreed beforehand).
    fn exchange(&self, sends: &[(usize, &[f64])], recvs: &mut [(usize, &mut [f64])]);
    /// Every rank's `mine`, in rank order, on every rank.
    fn allgather(&self, mine: &[f64]) -> Vec<Vec<f64>>;
    /// Every rank's `mine`, in rank order, on rank 0 (empty elsewhere).
    fn gather(&self, mine: &[f64]) -> Vec<Vec<f64>>;
    /// Ranks sharing this machine's memory (for the memory check).
    fn local_ranks(&self) -> usize {
        1
    }
}

/// Halo traffic of one part.
#[derive(Clone, Debug, Default)]
pub struct Halo {
    /// (rank, local indices of own particles it keeps as ghosts).
    pub sends: Vec<(usize, Vec<u32>)>,
    /// (rank, local indices of ghosts it owns).
    pub recvs: Vec<(usize, Vec<u32>)>,
    /// Message buffers, one per entry of `sends` / `recvs`, reused every step.
    send_buf: Vec<Vec<f64>>,
    recv_buf: Vec<Vec<f64>>,
}

impl Halo {
    /// Words sent per step (`dim` per ghost served).
    pub fn words_sent(&self, dim: usize) -> usize {
        self.sends.iter().map(|(_, v)| v.len() * dim).sum()
    }

    /// Ghost particles kept.
    pub fn ghosts(&self) -> usize {
        self.recvs.iter().map(|(_, v)| v.len()).sum()
    }
}

/// Find the owner of global particle `g` from the ranks' own ranges.
fn owner(ranges: &[(u32, u32)], g: u32) -> usize {
    ranges.partition_point(|r| r.1 <= g)
}

/// Work out who sends which particles to whom (once, after set-up).
pub fn halo(sim: &Sim<'_>, comm: &dyn Comm) -> Halo {
    let n = comm.size();
    let own = sim.owned_particles();
    let sh = *sim.share();
    let all = comm.allgather(&[sh.particles.0 as f64, sh.particles.1 as f64]);
    let ranges: Vec<(u32, u32)> = all.iter().map(|v| (v[0] as u32, v[1] as u32)).collect();
    // my requests, per owner, in global (= local) order
    let mut want: Vec<Vec<u32>> = vec![Vec::new(); n];
    let mut lids: Vec<Vec<u32>> = vec![Vec::new(); n];
    for i in (0..sim.particles()).filter(|i| !own.contains(i)) {
        let g = sim.global_particle(i);
        let o = owner(&ranges, g);
        want[o].push(g);
        lids[o].push(i as u32);
    }
    // counts matrix: counts[r][o] = how many rank r asks of o
    let counts = comm.allgather(&want.iter().map(|w| w.len() as f64).collect::<Vec<_>>());
    let me = comm.rank();
    let sends_req: Vec<(usize, Vec<f64>)> = (0..n)
        .filter(|&o| !want[o].is_empty())
        .map(|o| (o, want[o].iter().map(|&g| g as f64).collect()))
        .collect();
    let mut recv_req: Vec<(usize, Vec<f64>)> = (0..n)
        .filter(|&r| counts[r][me] > 0.0)
        .map(|r| (r, vec![0.0; counts[r][me] as usize]))
        .collect();
    {
        let s: Vec<(usize, &[f64])> = sends_req.iter().map(|(o, v)| (*o, &v[..])).collect();
        let mut r: Vec<(usize, &mut [f64])> =
            recv_req.iter_mut().map(|(o, v)| (*o, &mut v[..])).collect();
        comm.exchange(&s, &mut r);
    }
    let base = sh.particles.0;
    let sends = recv_req
        .into_iter()
        .map(|(r, gs)| {
            let l: Vec<u32> = gs
                .iter()
                .map(|&g| (g as u32 - base) + own.start as u32)
                .collect();
            (r, l)
        })
        .collect();
    let recvs = lids
        .into_iter()
        .enumerate()
        .filter(|(_, l)| !l.is_empty())
        .collect();
    Halo {
        sends,
        recvs,
        ..Halo::default()
    }
}

/// Send the owners' values of `width` words per particle to the ghosts (`field` is
/// `width` words per local particle). The message buffers live in `h` (no allocation per step
/// once they have grown to the widest field).
pub fn exchange_field(field: &mut [f64], width: usize, h: &mut Halo, comm: &dyn Comm) {
    h.send_buf.resize(h.sends.len(), Vec::new());
    h.recv_buf.resize(h.recvs.len(), Vec::new());
    for ((_, l), v) in h.sends.iter().zip(h.send_buf.iter_mut()) {
        v.clear();
        for &i in l {
            v.extend_from_slice(&field[i as usize * width..(i as usize + 1) * width]);
        }
    }
    for ((_, l), v) in h.recvs.iter().zip(h.recv_buf.iter_mut()) {
        v.resize(l.len() * width, 0.0);
    }
    {
        let s: Vec<(usize, &[f64])> = h
            .sends
            .iter()
            .map(|x| x.0)
            .zip(h.send_buf.iter().map(|v| &v[..]))
            .collect();
        let mut r: Vec<(usize, &mut [f64])> = h
            .recvs
            .iter()
            .map(|x| x.0)
            .zip(h.recv_buf.iter_mut().map(|v| &mut v[..]))
            .collect();
        comm.exchange(&s, &mut r);
    }
    for ((_, l), v) in h.recvs.iter().zip(h.recv_buf.iter()) {
        for (k, &i) in l.iter().enumerate() {
            field[i as usize * width..(i as usize + 1) * width]
                .copy_from_slice(&v[k * width..(k + 1) * width]);
        }
    }
}

/// The whole scene's energy from every part's chunk sums.
pub fn energy(sim: &Sim<'_>, comm: &dyn Comm) -> Energy {
    let mut mine = Vec::new();
    let mut pts = Vec::new();
    sim.energy_parts(|k| mine.push(k), |w| pts.extend_from_slice(&w));
    // [n_kinetic, kinetic..., points...]
    let mut msg = vec![mine.len() as f64];
    msg.extend_from_slice(&mine);
    msg.extend_from_slice(&pts);
    let all = comm.allgather(&msg);
    let mut kin = Vec::new();
    let mut w = Vec::new();
    for v in &all {
        let nk = v[0] as usize;
        kin.extend_from_slice(&v[1..1 + nk]);
        for c in v[1 + nk..].chunks_exact(3) {
            w.push([c[0], c[1], c[2]]);
        }
    }
    Energy::from_parts(sim.external_work(), kin, w)
}

fn quantity_code(q: Quantity) -> f64 {
    match q {
        Quantity::Acceleration => 0.0,
        Quantity::Stress => 1.0,
        Quantity::Jacobian => 2.0,
        Quantity::Velocity => 3.0,
        Quantity::Energy => 4.0,
        Quantity::Temperature => 5.0,
        Quantity::Boundary => 6.0,
    }
}

fn quantity_of(c: f64) -> Quantity {
    match c as u32 {
        0 => Quantity::Acceleration,
        1 => Quantity::Stress,
        2 => Quantity::Jacobian,
        3 => Quantity::Velocity,
        4 => Quantity::Energy,
        5 => Quantity::Temperature,
        _ => Quantity::Boundary,
    }
}

/// Where in the step an error arises (the single-process step stops at the first).
fn stage(q: Quantity) -> f64 {
    match q {
        Quantity::Velocity | Quantity::Boundary => 0.0,
        Quantity::Acceleration => 2.0,
        Quantity::Energy => 3.0,
        _ => 1.0, // the Gauss-point stage
    }
}

/// Agree on a stage's outcome ([`Sim::step_agreed`]): the error at the lowest index (the one
/// the single-process step meets first), identical on every rank.
pub fn agree(local: Option<StepError>, comm: &dyn Comm) -> Option<StepError> {
    let msg = match &local {
        None => vec![0.0; 10],
        Some(e) => vec![
            1.0,
            stage(e.quantity),
            e.index as f64,
            e.step as f64,
            e.time,
            quantity_code(e.quantity),
            e.at[0],
            e.at[1],
            e.at[2],
            e.value,
        ],
    };
    let all = comm.allgather(&msg);
    let first = all.iter().filter(|v| v[0] == 1.0).min_by(|a, b| {
        (a[1], a[2])
            .partial_cmp(&(b[1], b[2]))
            .unwrap_or(std::cmp::Ordering::Equal)
    })?;
    Some(StepError {
        step: first[3] as u64,
        time: first[4],
        quantity: quantity_of(first[5]),
        index: first[2] as u32,
        at: [first[6], first[7], first[8]],
        value: first[9],
    })
}

/// Make a rank-local outcome collective: every rank learns whether every rank succeeded, and
/// all return an error if any failed (so no rank waits for one that left).
pub fn all_ok<T>(r: Result<T, String>, comm: &dyn Comm) -> Result<T, String> {
    let all = comm.allgather(&[if r.is_ok() { 1.0 } else { 0.0 }]);
    match r {
        Err(e) => Err(e),
        Ok(_) if all.iter().any(|v| v[0] == 0.0) => {
            let k = all.iter().position(|v| v[0] == 0.0).unwrap_or(0);
            Err(format!("rank {k} failed (its error is reported above)"))
        }
        Ok(v) => Ok(v),
    }
}

/// Every part's events since the last call, merged in the single-process order.
pub fn events(sim: &mut Sim<'_>, comm: &dyn Comm) -> Vec<Event> {
    let mut msg = Vec::new();
    sim.drain_events(|e| {
        msg.extend_from_slice(&[
            e.time,
            e.point as f64,
            e.kind as u32 as f64,
            e.at[0],
            e.at[1],
            e.at[2],
        ])
    });
    let mut all: Vec<Event> = comm
        .allgather(&msg)
        .iter()
        .flat_map(|v| {
            v.chunks_exact(6)
                .map(|c| Event {
                    time: c[0],
                    point: c[1] as u32,
                    kind: if c[2] as u32 == EventKind::Cleavage as u32 {
                        EventKind::Cleavage
                    } else {
                        EventKind::BandOnset
                    },
                    at: [c[3], c[4], c[5]],
                })
                .collect::<Vec<_>>()
        })
        .collect();
    // within a step the single-process log is in point order; steps in time order
    all.sort_by(|a, b| {
        (a.time, a.point)
            .partial_cmp(&(b.time, b.point))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    all
}

/// Track the band from every part's band cells.
pub fn track(sim: &mut Sim<'_>, tr: &mut BandTracker, comm: &dyn Comm) {
    let mut cells = Vec::new();
    let peak = sim.band_cells(tr, |s, _| cells.push(s as f64));
    cells.push(peak);
    let all = comm.allgather(&cells);
    let mut sites = Vec::new();
    let mut peak = f64::NEG_INFINITY;
    for v in &all {
        let (last, rest) = v.split_last().expect("peak");
        peak = peak.max(*last);
        sites.extend(rest.iter().map(|&s| s as u32));
    }
    sim.track_band_with(tr, &sites, peak);
}

/// The single-process digest of the split state (collective; the value is on rank 0). The
/// hash state travels from rank to rank for each array (no rank holds more than its own).
pub fn digest(sim: &Sim<'_>, pending: &[Event], comm: &dyn Comm) -> (u64, u64) {
    let (me, n) = (comm.rank(), comm.size());
    let mut slices: Vec<Vec<f64>> = Vec::new();
    let phase = sim.digest_slices(|v| slices.push(v.to_vec())).to_vec();
    let mut h = shearband_core::digest::Fnv::new();
    h.u64(sim.steps());
    h.f64(sim.time());
    h.f64(sim.external_work());
    let pass = |h: shearband_core::digest::Fnv, from: Option<usize>, to: Option<usize>| {
        let (a, b) = h.state();
        let out = [f64::from_bits(a), f64::from_bits(b)];
        let mut inp = [0.0f64; 2];
        let sends: Vec<(usize, &[f64])> = to.map(|t| (t, &out[..])).into_iter().collect();
        let mut recvs: Vec<(usize, &mut [f64])> =
            from.map(|f| (f, &mut inp[..])).into_iter().collect();
        comm.exchange(&sends, &mut recvs);
        match from {
            Some(_) => shearband_core::digest::Fnv::from_state(inp[0].to_bits(), inp[1].to_bits()),
            None => h,
        }
    };
    for k in 0..=slices.len() {
        if me > 0 {
            h = pass(h, Some(me - 1), None);
        }
        if k < slices.len() {
            h.f64s(&slices[k]);
        } else {
            h.u32s(&phase);
        }
        if n > 1 {
            h = pass(h, None, Some((me + 1) % n));
            if me == 0 {
                h = pass(h, Some(n - 1), None);
            }
        }
    }
    for e in pending {
        h.f64(e.time);
        h.u32(e.point);
        h.u32(e.kind as u32);
    }
    (h.count(), h.finish())
}

/// Write this part's own particles as `snap_<k>_r<rank>.vtu`; rank 0 also writes the
/// `snap_<k>.pvtu` index of all pieces (ParaView opens it as one data set).
fn write_pieces(sim: &Sim<'_>, dir: &Path, k: usize, comm: &dyn Comm) -> Result<String, String> {
    let all = crate::fields::particle_fields(sim);
    let own = sim.owned_particles();
    let f = crate::fields::ParticleFields {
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
    let g = crate::guard::DiskGuard::none();
    crate::output::write_vtu(&dir.join(&piece), &f, &g)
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

/// Run `spec` split over `comm`'s ranks. Rank 0 writes `summary.json`, `history.csv` and
/// `events.csv` into `dir` (when given) and returns the summary; the others return theirs
/// with the same values. With `vtu_every`, every rank writes its own particles as a VTU piece
/// at that interval and rank 0 the `.pvtu` indices and `snapshots.pvd`.
pub fn run(
    case: &str,
    spec: SceneSpec,
    opts: &RunOptions,
    comm: &dyn Comm,
    dir: Option<&Path>,
    vtu_every: Option<f64>,
) -> Result<Summary, String> {
    let velocity = crate::run::impact_velocity(&spec);
    let scene = Scene::new_checked(spec).map_err(|e| format!("invalid case: {e}"))?;
    let t_setup = Instant::now();
    let plan = plan_part(&scene, comm)?;
    let bytes = plan.bytes();
    let mut f64s = vec![0.0f64; plan.f64_words()];
    let mut u32s = vec![0u32; plan.u32_words()];
    let built = Sim::with_plan(scene, plan, &mut f64s, &mut u32s);
    let mut sim = all_ok(built.map_err(|e| format!("set-up failed: {e}")), comm)?;
    let mut h = halo(&sim, comm);
    exchange_field(sim.masses_mut(), 1, &mut h, comm);
    let setup_wall = t_setup.elapsed().as_secs_f64();
    let info = dist_info(&sim, bytes, &h, comm);
    let tracker = BandTracker::new(&sim, opts.track);
    let ex = Team::new(opts.threads);
    let out = SplitOutputs::open(dir, vtu_every, comm)?;
    let e0 = energy(&sim, comm);
    sim.start_energy_check(&e0);
    let mut rank = Rank {
        sim,
        tracker,
        halo: h,
        ex,
        out,
        comm,
        opts,
        info,
        setup_wall,
        fluid: FluidStats::default(),
        worst: 0.0,
    };
    let t0 = Instant::now();
    let stop = rank.step_loop(t0)?;
    rank.tracker.finish();
    let wall = t0.elapsed().as_secs_f64();
    rank.finish(case, velocity, stop, wall)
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

/// Every rank's sizes and halo traffic (collective).
fn dist_info(sim: &Sim<'_>, bytes: usize, h: &Halo, comm: &dyn Comm) -> DistInfo {
    let mine = [
        sim.particles() as f64,
        sim.owned_particles().len() as f64,
        sim.qpoints() as f64,
        bytes as f64,
        (h.words_sent(sim.dim()) * 8) as f64,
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

/// What a split run writes: rank 0 the histories (`history.csv`, `events.csv`), the summary
/// and `snapshots.pvd`, every rank its VTU pieces. Every rank-local I/O outcome is made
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
    /// Rank 0's `history.csv` and `events.csv`.
    files: Option<(BufWriter<File>, BufWriter<File>)>,
}

impl<'d> SplitOutputs<'d> {
    /// Create the directory and, on rank 0, the histories with their headers (collective).
    fn open(
        dir: Option<&'d Path>,
        vtu_every: Option<f64>,
        comm: &dyn Comm,
    ) -> Result<SplitOutputs<'d>, String> {
        let made = match dir {
            Some(d) => std::fs::create_dir_all(d).map_err(|e| format!("{}: {e}", d.display())),
            None => Ok(()),
        };
        all_ok(made, comm)?;
        let opened = (|| -> Result<_, String> {
            let (0, Some(d)) = (comm.rank(), dir) else {
                return Ok(None);
            };
            let open = |n: &str| {
                File::create(d.join(n))
                    .map(BufWriter::new)
                    .map_err(|e| format!("{}: {e}", d.join(n).display()))
            };
            let mut hist = open("history.csv")?;
            let mut ev = open("events.csv")?;
            writeln!(hist, "time_us,kinetic_J,internal_J,dissipated_J,eroded_J,external_J,band_length_mm,band_tip_x_mm,band_tip_y_mm,band_speed_m_s,outcome,fluid_capped_points,fluid_step_ratio").map_err(|e| e.to_string())?;
            writeln!(ev, "time_us,point,kind,x_mm,y_mm,z_mm").map_err(|e| e.to_string())?;
            Ok(Some((hist, ev)))
        })();
        Ok(SplitOutputs {
            dir,
            vtu_every,
            next_vtu: 0.0,
            snaps: Vec::new(),
            files: all_ok(opened, comm)?,
        })
    }

    /// One output step (rank-local; the caller makes the outcome collective): the VTU
    /// pieces when a snapshot is due, and on rank 0 the rows of the histories, flushed.
    /// `fluid` is the step's capped points (sum) and band-fluid ratio (max) over the ranks.
    fn write(
        &mut self,
        sim: &Sim<'_>,
        tracker: &BandTracker,
        evs: &[Event],
        e: &Energy,
        fluid: (u64, f64),
        comm: &dyn Comm,
    ) -> Result<(), String> {
        if let (Some(d), Some(every)) = (self.dir, self.vtu_every) {
            if sim.time() + 0.5 * sim.dt() >= self.next_vtu {
                let idx = write_pieces(sim, d, self.snaps.len(), comm)?;
                self.snaps.push((sim.time(), idx));
                self.next_vtu += every;
            }
        }
        let Some((hist, ev)) = self.files.as_mut() else {
            return Ok(());
        };
        let io = |r: std::io::Result<()>| r.map_err(|e| format!("output: {e}"));
        io(writeln!(
            hist,
            "{},{},{},{},{},{},{},{},{},{},{},{},{:.4e}",
            sim.time() * 1e6,
            e.kinetic,
            e.internal,
            e.dissipated,
            e.eroded,
            e.external,
            tracker.length * 1e3,
            tracker.tip[0] * 1e3,
            tracker.tip[1] * 1e3,
            tracker.speed,
            tracker.outcome.name(),
            fluid.0,
            fluid.1
        ))?;
        for x in evs {
            io(writeln!(
                ev,
                "{},{},{},{},{},{}",
                x.time * 1e6,
                x.point,
                match x.kind {
                    EventKind::Cleavage => "cleavage",
                    EventKind::BandOnset => "band-onset",
                },
                x.at[0] * 1e3,
                x.at[1] * 1e3,
                x.at[2] * 1e3
            ))?;
        }
        // complete rows at every output step (readable while the run goes on, and after an
        // interruption)
        io(hist.flush())?;
        io(ev.flush())
    }

    /// Flush and close the histories (collective).
    fn close(&mut self, comm: &dyn Comm) -> Result<(), String> {
        let flushed = match self.files.take() {
            Some((mut hist, mut ev)) => hist
                .flush()
                .and_then(|()| ev.flush())
                .map_err(|e| format!("output: {e}")),
            None => Ok(()),
        };
        all_ok(flushed, comm)
    }

    /// On rank 0 (`me`), write `summary.json` and the snapshots' `snapshots.pvd`.
    fn finish(&self, s: &Summary, me: usize) -> Result<(), String> {
        let (0, Some(d)) = (me, self.dir) else {
            return Ok(());
        };
        std::fs::write(d.join("summary.json"), crate::output::summary_json(s))
            .map_err(|e| format!("{}: {e}", d.join("summary.json").display()))?;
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

/// One rank's part of a split run while it steps. Every method is collective: all ranks
/// call them in the same order.
struct Rank<'r, 's> {
    sim: Sim<'s>,
    tracker: BandTracker,
    halo: Halo,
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
}

impl Rank<'_, '_> {
    /// Step to the end time, with an output step at t = 0, every output interval and at the
    /// end: how the run stopped. `t0` is when stepping started (for the progress line).
    fn step_loop(&mut self, t0: Instant) -> Result<Stop, String> {
        let me = self.comm.rank();
        let end = self.sim.scene().spec().end_time;
        let every = self.sim.scene().spec().output_interval;
        let mut next_out = 0.0;
        let mut last_print = Instant::now();
        let stop = loop {
            let (t, dt) = (self.sim.time(), self.sim.dt());
            if t + 0.5 * dt >= next_out || t >= end - 0.5 * dt {
                self.output_step()?;
                next_out += every;
                if self.opts.stop_when_decided && self.tracker.settled() {
                    break Stop::Decided;
                }
            }
            if self.sim.time() >= end - 0.5 * self.sim.dt() {
                break Stop::Finished;
            }
            if self.interrupted() {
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
                    self.sim.steps() as f64 / t0.elapsed().as_secs_f64(),
                    self.tracker.length * 1e3,
                    self.tracker.outcome.name()
                );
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

    /// One output step: every part's events into the tracker, the band tracked, the energy
    /// and band-fluid figures reduced, the outputs written; the worst balance updated.
    fn output_step(&mut self) -> Result<(), String> {
        let (sim, comm) = (&mut self.sim, self.comm);
        let evs = events(sim, comm);
        for e in &evs {
            self.tracker.on_event(e);
        }
        track(sim, &mut self.tracker, comm);
        let e = energy(sim, comm);
        // the last step's band-fluid ratio (max) and capped points (sum) over the ranks
        let fl = comm.allgather(&[sim.fluid_ratio(), sim.path_counts().fluid_capped as f64]);
        let fl_ratio = fl.iter().map(|v| v[0]).fold(0.0, f64::max);
        let fl_capped: u64 = fl.iter().map(|v| v[1] as u64).sum();
        let w = self
            .out
            .write(sim, &self.tracker, &evs, &e, (fl_capped, fl_ratio), comm);
        all_ok(w, comm)?;
        let balance = if e.external.abs() > 0.0 {
            e.balance().abs() / e.external.abs()
        } else {
            0.0
        };
        self.worst = self.worst.max(balance);
        Ok(())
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
        let comm = self.comm;
        let r = self
            .sim
            .step_agreed(&self.ex, &mut |e: Option<StepError>| agree(e, comm));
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
        self.out.close(comm)?;
        let sh = *sim.share();
        let s = Summary {
            case: case.to_string(),
            dim: sim.dim(),
            velocity,
            stop,
            particles: sh.global_particles as usize,
            qpoints: sh.global_qpoints as usize,
            steps: sim.steps(),
            dt: sim.dt(),
            time: sim.time(),
            wall,
            setup_wall: self.setup_wall,
            energy,
            worst_balance: self.worst,
            bytes: self.info.per_rank.iter().map(|r| r[3] as usize).sum(),
            events_dropped: comm
                .allgather(&[sim.events_dropped() as f64])
                .iter()
                .map(|v| v[0] as u64)
                .sum(),
            band: self.tracker,
            digest: if comm.rank() == 0 { Some(digest) } else { None },
            dist: Some(self.info),
            fluid: {
                let all =
                    comm.allgather(&[self.fluid.peak_ratio, self.fluid.capped_updates as f64]);
                FluidStats {
                    peak_ratio: all.iter().map(|v| v[0]).fold(0.0, f64::max),
                    capped_updates: all.iter().map(|v| v[1] as u64).sum(),
                }
            },
        };
        self.out.finish(&s, comm.rank())?;
        Ok(s)
    }
}

/// Ranks as threads of one process, talking over channels (`--ranks N`, and the tests).
pub mod local {
    use super::Comm;
    use std::cell::RefCell;
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::mpsc::{channel, Receiver, RecvTimeoutError, Sender};
    use std::sync::Arc;
    use std::time::Duration;

    /// One rank's end.
    pub struct LocalComm {
        rank: usize,
        size: usize,
        to: Vec<Sender<(usize, Vec<f64>)>>,
        from: Receiver<(usize, Vec<f64>)>,
        /// Messages that arrived ahead of the one awaited (per-sender order is kept).
        early: RefCell<Vec<(usize, Vec<f64>)>>,
        /// Per rank: set when its end is dropped (its thread returned or panicked), so a rank
        /// waiting for a message it will never get stops instead of waiting for ever.
        left: Arc<Vec<AtomicBool>>,
        /// The machine's cores (a wait spins only if every rank has one).
        cores: usize,
    }

    impl Drop for LocalComm {
        fn drop(&mut self) {
            self.left[self.rank].store(true, Ordering::SeqCst);
        }
    }

    /// `n` connected ranks.
    pub fn world(n: usize) -> Vec<LocalComm> {
        let (txs, rxs): (Vec<_>, Vec<_>) = (0..n).map(|_| channel()).unzip();
        let left = Arc::new((0..n).map(|_| AtomicBool::new(false)).collect::<Vec<_>>());
        let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
        rxs.into_iter()
            .enumerate()
            .map(|(rank, from)| LocalComm {
                rank,
                size: n,
                to: txs.clone(),
                from,
                early: RefCell::new(Vec::new()),
                left: left.clone(),
                cores,
            })
            .collect()
    }

    impl LocalComm {
        fn send(&self, to: usize, v: Vec<f64>) {
            // a closed receiver means that rank has already failed; its error is reported
            let _ = self.to[to].send((self.rank, v));
        }

        fn recv(&self, from: usize) -> Vec<f64> {
            let mut early = self.early.borrow_mut();
            if let Some(k) = early.iter().position(|(f, _)| *f == from) {
                return early.remove(k).1;
            }
            // spin first, as MPI does in its waits (and the step's team between stages): a
            // blocked thread's vCPU can take milliseconds to wake on a virtual machine
            // (not with more ranks than cores: the rank awaited may need this core)
            let t0 = std::time::Instant::now();
            while self.size <= self.cores && t0.elapsed() < crate::team::DEFAULT_SPIN {
                for _ in 0..256 {
                    match self.from.try_recv() {
                        Ok((f, v)) if f == from => return v,
                        Ok(m) => early.push(m),
                        Err(_) => std::hint::spin_loop(),
                    }
                }
                std::thread::yield_now();
            }
            // `from` may leave right after its last send: look once more after seeing it gone
            let mut gone = false;
            loop {
                match self.from.recv_timeout(Duration::from_millis(50)) {
                    Ok((f, v)) if f == from => return v,
                    Ok(m) => early.push(m),
                    Err(RecvTimeoutError::Timeout) if !gone => {
                        gone = self.left[from].load(Ordering::SeqCst);
                    }
                    // a rank has left while this one waits for it: the run cannot go on (the
                    // leaving rank's own error is what the caller reports)
                    Err(_) => panic!("rank {from} left the run while rank {} waited", self.rank),
                }
            }
        }
    }

    impl Comm for LocalComm {
        fn rank(&self) -> usize {
            self.rank
        }
        fn size(&self) -> usize {
            self.size
        }
        fn local_ranks(&self) -> usize {
            self.size
        }
        fn exchange(&self, sends: &[(usize, &[f64])], recvs: &mut [(usize, &mut [f64])]) {
            for (to, v) in sends {
                self.send(*to, v.to_vec());
            }
            for (from, buf) in recvs.iter_mut() {
                let v = self.recv(*from);
                let n = v.len().min(buf.len());
                buf[..n].copy_from_slice(&v[..n]);
            }
        }
        fn allgather(&self, mine: &[f64]) -> Vec<Vec<f64>> {
            for r in (0..self.size).filter(|&r| r != self.rank) {
                self.send(r, mine.to_vec());
            }
            (0..self.size)
                .map(|r| {
                    if r == self.rank {
                        mine.to_vec()
                    } else {
                        self.recv(r)
                    }
                })
                .collect()
        }
        fn gather(&self, mine: &[f64]) -> Vec<Vec<f64>> {
            if self.rank != 0 {
                self.send(0, mine.to_vec());
                return Vec::new();
            }
            (0..self.size)
                .map(|r| if r == 0 { mine.to_vec() } else { self.recv(r) })
                .collect()
        }
    }
}

/// MPI as the transport (`--features mpi`): point-to-point with immediate sends and
/// blocking receives (MPI keeps the order of messages between two ranks), collectives for
/// the rest.
#[cfg(feature = "mpi")]
pub mod mpi_comm {
    use super::Comm;
    use mpi::datatype::PartitionMut;
    use mpi::traits::*;
    use mpi::Count;

    /// The world communicator (MPI is finalised when this is dropped).
    pub struct MpiComm {
        world: mpi::topology::SimpleCommunicator,
        _universe: mpi::environment::Universe,
    }

    impl MpiComm {
        /// Initialise MPI (`None` if it was already initialised or failed).
        pub fn init() -> Option<MpiComm> {
            let u = mpi::initialize()?;
            Some(MpiComm {
                world: u.world(),
                _universe: u,
            })
        }
    }

    fn displs(counts: &[Count]) -> Vec<Count> {
        counts
            .iter()
            .scan(0, |a, &c| {
                let d = *a;
                *a += c;
                Some(d)
            })
            .collect()
    }

    fn split(buf: Vec<f64>, counts: &[Count]) -> Vec<Vec<f64>> {
        let mut out = Vec::with_capacity(counts.len());
        let mut at = 0usize;
        for &c in counts {
            out.push(buf[at..at + c as usize].to_vec());
            at += c as usize;
        }
        out
    }

    impl Comm for MpiComm {
        fn rank(&self) -> usize {
            self.world.rank() as usize
        }
        fn size(&self) -> usize {
            self.world.size() as usize
        }
        fn local_ranks(&self) -> usize {
            ["OMPI_COMM_WORLD_LOCAL_SIZE", "MPI_LOCALNRANKS"]
                .iter()
                .find_map(|v| std::env::var(v).ok()?.parse().ok())
                .unwrap_or(1)
        }
        fn exchange(&self, sends: &[(usize, &[f64])], recvs: &mut [(usize, &mut [f64])]) {
            mpi::request::scope(|sc| {
                let reqs: Vec<_> = sends
                    .iter()
                    .map(|(to, v)| {
                        self.world
                            .process_at_rank(*to as i32)
                            .immediate_send(sc, *v)
                    })
                    .collect();
                for (from, buf) in recvs.iter_mut() {
                    self.world
                        .process_at_rank(*from as i32)
                        .receive_into(&mut **buf);
                }
                for r in reqs {
                    r.wait();
                }
            });
        }
        fn allgather(&self, mine: &[f64]) -> Vec<Vec<f64>> {
            let n = mine.len() as Count;
            let mut counts = vec![0 as Count; self.size()];
            self.world.all_gather_into(&n, &mut counts[..]);
            let d = displs(&counts);
            let total: usize = counts.iter().map(|&c| c as usize).sum();
            let mut buf = vec![0.0f64; total];
            {
                let mut p = PartitionMut::new(&mut buf[..], &counts[..], &d[..]);
                self.world.all_gather_varcount_into(mine, &mut p);
            }
            split(buf, &counts)
        }
        fn gather(&self, mine: &[f64]) -> Vec<Vec<f64>> {
            let root = self.world.process_at_rank(0);
            let n = mine.len() as Count;
            if self.world.rank() != 0 {
                root.gather_into(&n);
                root.gather_varcount_into(mine);
                return Vec::new();
            }
            let mut counts = vec![0 as Count; self.size()];
            root.gather_into_root(&n, &mut counts[..]);
            let d = displs(&counts);
            let total: usize = counts.iter().map(|&c| c as usize).sum();
            let mut buf = vec![0.0f64; total];
            {
                let mut p = PartitionMut::new(&mut buf[..], &counts[..], &d[..]);
                root.gather_varcount_into_root(mine, &mut p);
            }
            split(buf, &counts)
        }
    }
}

/// Run `f(comm)` on `n` connected ranks, one thread each: every rank's result (`None` for a
/// rank that stopped because another left the run early).
pub fn on_local_ranks<T: Send>(n: usize, f: impl Fn(&dyn Comm) -> T + Sync) -> Vec<Option<T>> {
    let comms = local::world(n);
    std::thread::scope(|sc| {
        let f = &f;
        let hs: Vec<_> = comms.into_iter().map(|c| sc.spawn(move || f(&c))).collect();
        hs.into_iter().map(|h| h.join().ok()).collect()
    })
}

/// The outcome of a run on local ranks: the first rank's error if any failed, else rank 0's.
pub fn first_error<T>(results: Vec<Option<Result<T, String>>>) -> Result<T, String> {
    let mut first_ok = None;
    let mut first_err = None;
    for r in results {
        match r {
            Some(Ok(v)) if first_ok.is_none() => first_ok = Some(v),
            Some(Err(e)) if first_err.is_none() => first_err = Some(e),
            _ => {}
        }
    }
    match (first_err, first_ok) {
        (Some(e), _) => Err(e),
        (None, Some(v)) => Ok(v),
        (None, None) => Err("every rank stopped early".into()),
    }
}

/// Run `spec` split into `n` parts on `n` threads of this process (each part steps on one
/// thread): rank 0's summary.
pub fn run_local(
    case: &str,
    spec: SceneSpec,
    opts: &RunOptions,
    n: usize,
    dir: Option<&Path>,
    vtu_every: Option<f64>,
) -> Result<Summary, String> {
    let mut opts = opts.clone();
    opts.threads = 1;
    first_error(on_local_ranks(n, |c| {
        run(case, spec.clone(), &opts, c, dir, vtu_every)
    }))
}

/// Build `spec` split over `comm` and take `steps` steps (no outputs): the digest (on rank 0)
/// or the agreed error. The determinism tests' distributed counterpart of
/// `Sim::new` + `step` + `digest`.
pub fn digest_after(spec: SceneSpec, steps: u64, comm: &dyn Comm) -> Result<(u64, u64), String> {
    let scene = Scene::new_checked(spec).map_err(|e| e.to_string())?;
    let part = Part {
        rank: comm.rank() as u32,
        ranks: comm.size() as u32,
    };
    let mut scratch = vec![0u32; 2 * scene.sites() as usize];
    let plan = all_ok(
        Plan::new_part(&scene, part, &mut scratch).map_err(|e| e.to_string()),
        comm,
    )?;
    drop(scratch);
    let mut f64s = vec![0.0f64; plan.f64_words()];
    let mut u32s = vec![0u32; plan.u32_words()];
    let mut sim = all_ok(
        Sim::with_plan(scene, plan, &mut f64s, &mut u32s).map_err(|e| e.to_string()),
        comm,
    )?;
    let mut h = halo(&sim, comm);
    exchange_field(sim.masses_mut(), 1, &mut h, comm);
    let dim = sim.dim();
    for _ in 0..steps {
        sim.step_agreed(&shearband_core::Serial, &mut |e| agree(e, comm))
            .map_err(|e| e.to_string())?;
        exchange_field(sim.accelerations_mut(), dim, &mut h, comm);
    }
    let pending = events(&mut sim, comm);
    Ok(digest(&sim, &pending, comm))
}
