//! Building a solver: the capacity checks, the arrays carved out of the caller's two arenas
//! in the order [`Plan`] counts them, and then the set-up (`setup.rs`).

use super::constraints::IN_GROUP;
use super::{PathCounts, Sim, ENERGY_TOL, MAX_WIDTH, T_LIMIT};
use crate::arena::Carver;
use crate::error::{BuildError, Storage};
use crate::plan::Plan;
use crate::scene::{Scene, MAX_BOUNDARIES};

/// `Err(Capacity)` unless `needed` words of `what` fit in `available`.
fn check(what: Storage, needed: usize, available: usize) -> Result<(), BuildError> {
    if needed > available {
        Err(BuildError::Capacity {
            what,
            needed: needed as u64,
            available: available as u64,
        })
    } else {
        Ok(())
    }
}

impl<'a> Sim<'a> {
    /// Build the solver for `scene` in the caller's arenas, sized by [`Plan::new`].
    pub fn new(
        scene: Scene,
        f64s: &'a mut [f64],
        u32s: &'a mut [u32],
    ) -> Result<Sim<'a>, BuildError> {
        let plan = Plan::new(&scene);
        Self::with_plan(scene, plan, f64s, u32s)
    }

    /// Build the solver for one part of `scene` (a distributed run): `plan` comes from
    /// [`Plan::new_part`] (or [`Plan::new`] for the whole scene), the arenas are sized by it.
    pub fn with_plan(
        scene: Scene,
        plan: Plan,
        f64s: &'a mut [f64],
        u32s: &'a mut [u32],
    ) -> Result<Sim<'a>, BuildError> {
        check(Storage::F64Words, plan.f64_words(), f64s.len())?;
        check(Storage::U32Words, plan.u32_words(), u32s.len())?;
        // (the averages' list offsets are u32)
        if plan.nl_pairs > u32::MAX as u64 {
            return Err(BuildError::Capacity {
                what: Storage::SlotIndex,
                needed: plan.nl_pairs,
                available: u32::MAX as u64,
            });
        }
        if plan.pairs >= (IN_GROUP as u64) || plan.width as usize > MAX_WIDTH {
            return Err(BuildError::Capacity {
                what: Storage::SlotIndex,
                needed: plan.pairs,
                available: IN_GROUP as u64 - 1,
            });
        }
        let (mut sim, f64_used, u32_used) = Self::carve(scene, plan, f64s, u32s);
        // The plan's word counts and the carving above must agree exactly.
        if f64_used != plan.f64_words() || u32_used != plan.u32_words() {
            let (what, needed, got) = if f64_used != plan.f64_words() {
                (Storage::F64Words, f64_used, plan.f64_words())
            } else {
                (Storage::U32Words, u32_used, plan.u32_words())
            };
            return Err(BuildError::Capacity {
                what,
                needed: needed as u64,
                available: got as u64,
            });
        }
        sim.setup()?;
        Ok(sim)
    }

    /// Carve the solver's arrays out of the two arenas in the plan's order (they hold what the
    /// arenas held until the set-up fills them); also returns the words taken from each arena.
    fn carve(
        scene: Scene,
        plan: Plan,
        f64s: &'a mut [f64],
        u32s: &'a mut [u32],
    ) -> (Sim<'a>, usize, usize) {
        let dim = scene.dim();
        let n = plan.particles as usize;
        let q = plan.qpoints as usize;
        let pairs = plan.pairs as usize;
        let bt = plan.bc_total() as usize;
        let mat = scene.spec().material;
        let nlc = plan.nl_cells as usize;
        let mut cf = Carver::new(f64s);
        let mut cu = Carver::new(u32s);
        let sim = Sim {
            dt: scene.dt(),
            mat,
            dim,
            time: 0.0,
            step: 0,
            w_ext: 0.0,
            x0: cf.take(3 * n),
            mass: cf.take(n),
            dv: cf.take(n),
            disp: cf.take(dim * n),
            vel: cf.take(dim * n),
            acc: cf.take(dim * n),
            fsum: cf.take(dim * n),
            xq: cf.take(3 * q),
            wq: cf.take(q),
            grad: cf.take(dim * pairs),
            grad_p: cf.take(if plan.gather_copy() { dim * pairs } else { 0 }),
            tau: cf.take(6 * q),
            alpha: cf.take(if plan.backstress { 6 * q } else { 0 }),
            ebar: cf.take(q),
            temp: cf.take(q),
            rate: cf.take(q),
            work: cf.take(q),
            dissip: cf.take(q),
            pw: cf.take(dim * dim * q),
            gflow: cf.take(q),
            bc_phi: cf.take(plan.bc_entries as usize),
            bc_lu: cf.take(plan.bc_dense as usize),
            bc_rhs: cf.take(plan.bc_max() as usize),
            site_particle: cu.take(plan.sites as usize),
            particle_site: cu.take(n),
            nbr: cu.take(pairs),
            qoff: cu.take(q + 1),
            pair_q: cu.take(pairs),
            qp_cell: cu.take(q),
            phase: cu.take(q),
            scratch: cu.take(2 * plan.sites as usize),
            p2q_off: cu.take(n + 1),
            p2q: cu.take(if plan.gather_copy() { 0 } else { pairs }),
            f_slot: cu.take(if plan.has_maps() { 0 } else { n }),
            fuse_chunk: heapless::Vec::new(),
            chunk_cost: heapless::Vec::new(),
            fuse_base: heapless::Vec::new(),
            bc_list: cu.take(bt),
            bc_nbr: cu.take(plan.bc_entries as usize),
            bc_row_off: cu.take(bt + 1),
            p_global: cu.take(if plan.has_maps() { n } else { 0 }),
            q_global: cu.take(if plan.has_maps() { q } else { 0 }),
            still: cu.take(n),
            own_p: (0, n as u32),
            own_q: (0, q as u32),
            qp_own_chunks: (0, 0),
            bc_group_row: [0; MAX_BOUNDARIES + 1],
            bc_group_lu: [0; MAX_BOUNDARIES + 1],
            bc_shared: false,
            bc_factored: false,
            qp_chunks: heapless::Vec::new(),
            p_chunks: heapless::Vec::new(),
            events: heapless::Deque::new(),
            events_dropped: 0,
            paths: PathCounts::default(),
            fluid_ratio: 0.0,
            v_limit: 0.5 * mat.dilatational_speed(),
            energy_tol: ENERGY_TOL,
            ext_peak: 0.0,
            bal0: 0.0,
            scale0: 0.0,
            skip_quiescent: true,
            t_limit: T_LIMIT,
            mass_fallbacks: 0,
            rod: scene.rod(),
            rod_u: cf.take(plan.rod_nodes as usize),
            rod_v: cf.take(plan.rod_nodes as usize),
            contact_a: cf.take(plan.contact_rows as usize),
            h_last: cf.take(if plan.multi_rate { dim * dim * q } else { 0 }),
            q_ratio: cu.take(if plan.multi_rate { q } else { 0 }),
            nl_centre: cf.take(3 * nlc),
            nl_sum: cf.take(super::nonlocal::NL_SUMS * nlc),
            nl_avg: cf.take(super::nonlocal::NL_AVG * nlc),
            q_ncell: cu.take(if nlc > 0 { q } else { 0 }),
            nl_q0: cu.take(if nlc > 0 { nlc + 1 } else { 0 }),
            nl_off: cu.take(if nlc > 0 { nlc + 1 } else { 0 }),
            nl_idx: cu.take(plan.nl_pairs as usize),
            nl_need: cu.take(nlc),
            nl_cleave: cu.take(nlc),
            nl_site: cu.take(plan.nonlocal_site_words()),
            nl_skip: true,
            nl_marking: super::NeedMarking::Auto,
            contact: Default::default(),
            plan,
            scene,
        };
        (sim, cf.used(), cu.used())
    }
}
