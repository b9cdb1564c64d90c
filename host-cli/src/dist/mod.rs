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
//! With the regularised band each part also keeps the averaging cells within two lists of the
//! cells it computes; their owners send it those cells' sums once or twice per step, inside
//! the step ([`cell_halo`], [`Sim::step_split`]), so every computed point reads the
//! single-process averages.
//!
//! Energies are reduced from per-chunk sums in chunk order ([`Energy::from_parts`]), the band
//! is tracked from every part's band cells, events are merged in (time, point) order (the
//! single-process order), and the digest hashes the parts' slices in rank order: all give
//! the same answer for any number of ranks.

use crate::outputs::OutputSpec;
use crate::records::Summary;
use crate::run::RunOptions;
use shearband_core::{
    BandTracker, Energy, Event, EventKind, Part, Plan, Quantity, Scene, SceneSpec, Sim, StepError,
};

pub use crate::records::DistInfo;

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

/// Send each owner what this rank asks of it (`want[o]`: indices, in any numbering both sides
/// share) and receive what every rank asks of this one: `(rank, indices)` for each rank that
/// asks anything, in rank order (collective).
fn ask_owners(want: &[Vec<u32>], comm: &dyn Comm) -> Vec<(usize, Vec<u32>)> {
    let (n, me) = (comm.size(), comm.rank());
    // counts matrix: counts[r][o] = how many rank r asks of o
    let counts = comm.allgather(&want.iter().map(|w| w.len() as f64).collect::<Vec<_>>());
    let sends: Vec<(usize, Vec<f64>)> = (0..n)
        .filter(|&o| !want[o].is_empty())
        .map(|o| (o, want[o].iter().map(|&g| g as f64).collect()))
        .collect();
    let mut recvs: Vec<(usize, Vec<f64>)> = (0..n)
        .filter(|&r| counts[r][me] > 0.0)
        .map(|r| (r, vec![0.0; counts[r][me] as usize]))
        .collect();
    {
        let s: Vec<(usize, &[f64])> = sends.iter().map(|(o, v)| (*o, &v[..])).collect();
        let mut r: Vec<(usize, &mut [f64])> =
            recvs.iter_mut().map(|(o, v)| (*o, &mut v[..])).collect();
        comm.exchange(&s, &mut r);
    }
    recvs
        .into_iter()
        .map(|(r, v)| (r, v.into_iter().map(|x| x as u32).collect()))
        .collect()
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
    let asked = ask_owners(&want, comm);
    let base = sh.particles.0;
    let sends = asked
        .into_iter()
        .map(|(r, gs)| {
            let l: Vec<u32> = gs.iter().map(|&g| (g - base) + own.start as u32).collect();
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

/// Work out who sends which averaging cells' sums to whom (once, after set-up): each part asks
/// the owner of every cell it keeps but does not compute ([`Sim::nonlocal_sites`]; the owner is
/// the part whose lattice sites hold the cell, [`shearband_core::Share::sites`]). Empty
/// without the regularised band. An error if an owner does not compute a cell asked of it
/// (a part's cell marking and its owner's disagree: a bug, reported rather than run).
pub fn cell_halo(sim: &Sim<'_>, comm: &dyn Comm) -> Result<Halo, String> {
    let n = comm.size();
    let sh = *sim.share();
    let all = comm.allgather(&[sh.sites.0 as f64, sh.sites.1 as f64]);
    let ranges: Vec<(u32, u32)> = all.iter().map(|v| (v[0] as u32, v[1] as u32)).collect();
    let cells: Vec<(u32, bool)> = sim.nonlocal_sites().collect();
    let mut want: Vec<Vec<u32>> = vec![Vec::new(); n];
    let mut lids: Vec<Vec<u32>> = vec![Vec::new(); n];
    for (i, &(site, computed)) in cells.iter().enumerate() {
        if !computed {
            let o = owner(&ranges, site);
            want[o].push(site);
            lids[o].push(i as u32);
        }
    }
    let asked = ask_owners(&want, comm);
    let me = comm.rank();
    // (the cells are in site order: a binary search finds each asked site)
    let mut sends = Vec::new();
    let mut missing = None;
    for (r, sites) in asked {
        let mut l = Vec::with_capacity(sites.len());
        for site in sites {
            match cells.binary_search_by_key(&site, |c| c.0) {
                Ok(i) if cells[i].1 => l.push(i as u32),
                _ => missing = missing.or(Some((r, site))),
            }
        }
        sends.push((r, l));
    }
    let recvs = lids
        .into_iter()
        .enumerate()
        .filter(|(_, l)| !l.is_empty())
        .collect();
    let h = Halo {
        sends,
        recvs,
        ..Halo::default()
    };
    all_ok(
        match missing {
            None => Ok(h),
            Some((r, site)) => Err(format!(
                "set-up failed: rank {r} asked rank {me} for the averages' cell at site {site}, which rank {me} does not compute"
            )),
        },
        comm,
    )
}

/// Send the owners' values of `width` words per particle to the ghosts (`field` is
/// `width` words per local particle; or per averaging cell, with a [`cell_halo`]). The message buffers live in `h` (no allocation per step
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
    let mut e = Energy::from_parts(sim.external_work(), kin, w);
    // every part holds the same rod
    (e.projectile, e.projectile0, e.contact_work) = sim.projectile_energies();
    e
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
                    kind: EventKind::from_code(c[2] as u32).unwrap_or(EventKind::BandOnset),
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
    // every part holds the same rod (it solves the whole contact face): rank 0's is hashed
    sim.digest_rod(&mut h);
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

pub mod local;
#[cfg(feature = "mpi")]
pub mod mpi_comm;
mod split;

pub use split::{resume, run};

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
    scene: Scene,
    opts: &RunOptions,
    n: usize,
    out: Option<&OutputSpec>,
) -> Result<Summary, String> {
    let mut opts = opts.clone();
    opts.threads = 1;
    first_error(on_local_ranks(n, |c| {
        run(case, scene.clone(), &opts, c, out)
    }))
}

/// Continue a split run of `n` parts on `n` threads of this process from its checkpoints in
/// `dir` (see [`split::resume`]): rank 0's summary.
pub fn resume_local(
    case: &str,
    scene: Scene,
    opts: &RunOptions,
    n: usize,
    out: &OutputSpec,
) -> Result<Summary, String> {
    let mut opts = opts.clone();
    opts.threads = 1;
    first_error(on_local_ranks(n, |c| {
        split::resume(case, scene.clone(), &opts, c, out)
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
    let mut cells = cell_halo(&sim, comm)?;
    let dim = sim.dim();
    for _ in 0..steps {
        sim.step_split(
            &shearband_core::Serial,
            &mut |e| agree(e, comm),
            &mut |sums, w| exchange_field(sums, w, &mut cells, comm),
        )
        .map_err(|e| e.to_string())?;
        exchange_field(sim.accelerations_mut(), dim, &mut h, comm);
    }
    let pending = events(&mut sim, comm);
    Ok(digest(&sim, &pending, comm))
}
