//! Shear-band tracking and the failure-mode classifier (docs/model.md#outcomes; paper §4, Fig. 15).
//!
//! A Gauss point is *in the band* when it is not eroded and `T − T₀ ≥ ΔT_band` (default
//! 50 K) or, with [`Criterion::Strain`], `ε̄ ≥ 12.5 %`; with [`TrackParams::fluid`] also
//! when it is band fluid. A background cell is in the band when
//! any of its points is. The band is the set of band cells connected (through the 8 or 26
//! lattice neighbours) to the cells within `seed` (1 mm) of the notch tip; its tip is the
//! band cell farthest from the notch tip, the band length that distance. The tip speed is the
//! slope of the length over a trailing window (default 2 µs).
//!
//! Classification, decided once and kept:
//! * `brittle`: a crack within `near` of the notch tip, before a band has grown longer than
//!   `near`, **that grows** `grow` from its first cell, and no band longer than `near` by the
//!   end (decided by [`BandTracker::finish`]: a notch-flank crack followed by a running band is
//!   not brittle, and a single notch-root cell is not a crack);
//! * `mode-switch`: a band longer than `near` has arrested (tip speed below `arrest_speed`
//!   after running), cleavage starts within `near` of its tip (and nearer to it than to the
//!   notch tip), **and that crack grows** `grow` (default 2 mm) from its first cell, **away from
//!   the band's line** (its growth direction 30-150° off the band's direction at its tip: not
//!   back along the band, not straight on), before the band has run on `near` past the tip it
//!   had when the crack started. A band whose tip is nearer than `near` to the far edge starts
//!   no tip crack (the ligament left is no longer than "at the tip"). Until then the crack
//!   is *pending* ([`BandTracker::pending_crack`]). A band that runs on `near` past it makes
//!   it *passed* ([`BandTracker::passed_crack`]): still followed, it is the mode switch only
//!   once it has also grown farther than the band has run since it started (the crack, not
//!   the band, is what runs: at 0.125 mm a 33 m/s crack ran 25 mm down from a tip the band
//!   had left, while the band ran 3 mm more and stopped). A crack that pauses and grows again
//!   is the same crack (its cells are connected). Cleavage at the tip of a band that is still
//!   running is recorded (`running_tip_cleavage`) and starts a crack that must outrun the band
//!   likewise ([`TipCrack::outrun`]); when the band arrests, those it has not run `near` past
//!   become pending cracks at the arrested tip;
//! * `penetrates`: the band tip comes within `edge` (1 mm) of the far edge;
//! * `undecided`: none of these by the end of the run (a pending crack that never grew, at a
//!   band that never ran on, leaves the run undecided).
//!
//! The growth condition is why the decision is not the first cell: at 0.0875 mm a two-cell
//! crack 1 mm behind an arrested 25 m/s tip stopped at once, 17 µs before the crack that ran,
//! and at 0.0875 mm, 37 m/s, σ_cr 7 GPa, a crack near a paused tip was passed by the band
//! 6 µs later (docs/validation.md).
//!
//! A crack is the cleavage events linked to its first one (each within `link` = 0.5 mm of one
//! already linked, and at least two finest spacings, so that eroded cells next to each other
//! link on any grid; up to [`CRACK_CAP`] events in all).
//!
//! Every reach and growth is a length, the same on every grid; the spacing enters only as a
//! floor where a length shorter than a cell could not be seen (`seed` and `edge` at least one
//! finest spacing, `link` two).
//! After the mode switch the tracker goes on linking events and reports the crack's reach from
//! the band tip and its direction (the farthest linked event).

use crate::event::{Event, EventKind};
use crate::material::Phase;
use crate::sim::Sim;

/// Which field marks band points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Criterion {
    /// `T − T₀ ≥` this many kelvin (default 50).
    Temperature(f64),
    /// `ε̄ ≥` this strain (the paper's alternative: 0.125).
    Strain(f64),
}

/// Tracker settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackParams {
    /// Band membership.
    pub criterion: Criterion,
    /// Window of the tip-speed slope (s). Default 2 µs.
    pub window: f64,
    /// Distance within which cleavage counts as "at" the notch or band tip (m), and how far a
    /// band must run past a pending crack to pass it (see [`TipCrack::outrun`]). Default 3 mm ("within a few mm",
    /// docs/model.md#tracker-constants).
    pub near: f64,
    /// Tip speed below which a grown band counts as arrested (m/s). Default 100.
    pub arrest_speed: f64,
    /// How far a crack at an arrested tip must grow from its first cell to be the mode switch
    /// (m). Default 2 mm: 16 spacings at 0.125 mm, several times the few-cell patches that
    /// erode in a tip's stress concentration and stop (docs/validation.md, where 1 and 3 mm
    /// are compared by `shearband classify`).
    pub grow: f64,
    /// Band cells within this distance of the notch tip (plus half a finest spacing, and at
    /// least one finest spacing) start the band (m). Default 1 mm.
    pub seed: f64,
    /// The band penetrates when its tip comes within this distance of the far edge (m; at
    /// least one finest spacing). Default 1 mm: the regularised band's width at its default
    /// length (docs/model.md#tracker-constants).
    pub edge: f64,
    /// Cleavage events within this distance of an event of a crack belong to it (m; at least
    /// two finest spacings). Default 0.5 mm.
    pub link: f64,
    /// A tip crack is the mode switch only if its growth (from its first event to its
    /// farthest) runs between `kink_min_deg` and `kink_max_deg` off the band's direction at
    /// its tip (degrees, 0 = straight on, 180 = back along the band). Defaults 30 and 150.
    pub kink_min_deg: f64,
    /// See [`TrackParams::kink_min_deg`].
    pub kink_max_deg: f64,
    /// Also count the band-fluid points (those the damage model has turned fluid) as band
    /// points, whatever their temperature. Default false: the band is the temperature (or
    /// strain) contour alone, as in the paper's Fig. 15. A regularised critical strain
    /// ([`crate::Material::band_width`]) turns points fluid before they are hot, so its runs
    /// are tracked with this on.
    pub fluid: bool,
}

impl Default for TrackParams {
    fn default() -> Self {
        Self {
            criterion: Criterion::Temperature(50.0),
            window: 2e-6,
            near: 3e-3,
            arrest_speed: 100.0,
            grow: 2e-3,
            seed: 1e-3,
            edge: 1e-3,
            link: 0.5e-3,
            kink_min_deg: 30.0,
            kink_max_deg: 150.0,
            fluid: false,
        }
    }
}

/// Failure mode.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// Not decided (yet).
    Undecided,
    /// The band runs through the ligament.
    Penetrates,
    /// The band arrests and a cleavage crack starts at its tip.
    ModeSwitch,
    /// Cleavage from the notch before any band.
    Brittle,
}

impl Outcome {
    /// The name used in tables and JSON.
    pub const fn name(self) -> &'static str {
        match self {
            Outcome::Undecided => "undecided",
            Outcome::Penetrates => "penetrates",
            Outcome::ModeSwitch => "mode-switch",
            Outcome::Brittle => "brittle",
        }
    }
}

/// Capacity of the length history used for the speed.
const HISTORY: usize = 64;

/// How many linked cleavage events of the tip cracks are kept (later ones are not linked, so
/// the reported reach stops growing; the 25 m/s crack at 0.125 mm had 134 events at 7.6 mm and
/// 319 at 12.5 mm, docs/validation.md).
pub const CRACK_CAP: usize = 256;

/// How many cracks can be pending at once at an arrested tip (later ones are ignored).
pub const PENDING_CAP: usize = 16;

/// How many cleavage events at a running tip are kept for the speed window (a crack that
/// starts as the band stops, seen before the arrest is; older ones are dropped first).
const TIP_EVENTS: usize = 64;

/// A crack that started at an arrested band tip (or at the notch tip before any band) and has
/// not yet grown `grow`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TipCrack {
    /// Time and position of its first cleavage event.
    pub start: (f64, [f64; 3]),
    /// The band tip and length when it started (m).
    pub tip: [f64; 2],
    /// Band length when it started (m).
    pub length: f64,
    /// Distance from its first event to the farthest linked one (m).
    pub growth: f64,
    /// Time of its latest event (s).
    pub last: f64,
    /// Its farthest linked event from the first (m).
    pub far: [f64; 2],
    /// The band's direction at its tip when the crack started (a unit vector; zero for a
    /// notch crack).
    pub line: [f64; 2],
    /// A crack at the notch tip before any band grew (a brittle candidate), not at a band tip.
    pub notch: bool,
    /// It must outrun the band: the band ran on `near` past the tip it started at before it
    /// had grown `grow` (a passed crack), or it started at the tip of a band still running.
    /// Still followed, it is the mode switch only once it has also grown farther than the
    /// band has run since it started.
    pub outrun: bool,
    id: u32,
}

impl TipCrack {
    /// The angle between the crack's growth (first event to farthest) and the band's line at
    /// the tip it started at, in degrees (0 straight on, 180 back along the band); `None`
    /// before it has grown or for a notch crack.
    pub fn kink_deg(&self) -> Option<f64> {
        let g = [self.far[0] - self.start.1[0], self.far[1] - self.start.1[1]];
        let n = libm::hypot(g[0], g[1]);
        let m = libm::hypot(self.line[0], self.line[1]);
        if n == 0.0 || m == 0.0 {
            return None;
        }
        let c = (g[0] * self.line[0] + g[1] * self.line[1]) / (n * m);
        Some(libm::acos(c.clamp(-1.0, 1.0)) * 180.0 / core::f64::consts::PI)
    }
}

/// How many (length, tip) samples of the band's path are kept for its direction at the tip.
const PATH: usize = 32;

/// The band state and what was decided, updated at output steps.
#[derive(Clone, Debug)]
pub struct BandTracker {
    /// Settings.
    pub params: TrackParams,
    /// Notch tip (m), the origin of the band length.
    pub origin: [f64; 2],
    /// Band cells now.
    pub cells: u32,
    /// Tip position (m), valid when `length > 0`.
    pub tip: [f64; 2],
    /// Band length (m).
    pub length: f64,
    /// Smoothed tip speed (m/s).
    pub speed: f64,
    /// Highest smoothed speed so far (m/s) while the tip was short of the penetration line by
    /// more than [`TrackParams::near`].
    pub peak_speed: f64,
    /// Time the band first appeared at the notch (s).
    pub initiation: Option<f64>,
    /// Time and length when the band was first seen arrested (s, m).
    pub arrest: Option<(f64, f64)>,
    /// First cleavage event: time and position.
    pub first_cleavage: Option<(f64, [f64; 3])>,
    /// Cleavage angle at the decision, relative to the notch direction (+x), in degrees: for a
    /// mode switch from the band tip to the farthest event of the crack that grew; for
    /// brittle from the notch tip to the first crack cell.
    pub cleavage_angle: Option<f64>,
    /// The crack that decided a `mode-switch` or `brittle` outcome: the time and position of
    /// its first event (a mode switch is decided later, when that crack has grown `grow`).
    pub deciding_crack: Option<(f64, [f64; 3])>,
    /// After a mode switch: the farthest linked cleavage event from the band tip the crack
    /// started at (distance in m, position); the crack's reach and direction.
    pub crack_far: Option<(f64, [f64; 2])>,
    /// Band tip when the deciding crack started (m).
    pub crack_from: [f64; 2],
    /// Outcome and when it was decided.
    pub outcome: Outcome,
    /// Decision time (s).
    pub decided_at: Option<f64>,
    /// Peak temperature over all intact and band points so far (K).
    pub peak_temperature: f64,
    /// First cleavage within `near` of the notch tip while no band had grown.
    pub notch_cleavage: Option<(f64, [f64; 3])>,
    /// First cleavage within `near` of the tip of a band that was still running (not the
    /// mode switch: the band went on; reported, and the band may still arrest or penetrate).
    pub running_tip_cleavage: Option<(f64, [f64; 3])>,
    /// The latest pending crack the band ran past ([`TipCrack::outrun`], still followed:
    /// with how far it has grown), and how many were passed in all.
    pub passed_crack: Option<TipCrack>,
    /// Number of pending cracks the band ran past.
    pub passed_cracks: u32,
    /// Number of pending cracks dropped to make room for another (the one grown least
    /// first) when [`PENDING_CAP`] cracks or [`CRACK_CAP`] events were already kept.
    pub evicted_cracks: u32,
    /// The latest tip crack that had grown `grow` but along the band's line (straight on or
    /// back along it, outside the kink range): not a mode switch, still pending.
    pub off_line_crack: Option<TipCrack>,
    /// The notch crack that grew `grow` before any band grew (`brittle` at the end if no band
    /// grows longer than `near`).
    pub notch_crack: Option<TipCrack>,
    /// First cleavage within `near` of the tip of a band whose tip was nearer than `near` to
    /// the far edge (starts nothing: the ligament left is no longer than "at the tip").
    pub edge_tip_cleavage: Option<(f64, [f64; 3])>,
    /// The deciding crack's angle off the band's line (degrees), for a mode switch.
    pub kink_deg: Option<f64>,
    /// (length, tip) samples along the band's path, one each `near`/4 of growth, for its
    /// direction at the tip.
    path: heapless::Deque<(f64, [f64; 2]), PATH>,
    /// The latest cleavage events at the tip of the running band, within the speed window:
    /// the arrest is seen only at output steps over that window, so a crack that starts as
    /// the band stops arrives first.
    tip_events: heapless::Deque<Event, TIP_EVENTS>,
    history: heapless::Deque<(f64, f64), HISTORY>,
    pending: heapless::Vec<TipCrack, PENDING_CAP>,
    /// Linked events: position and the id of the crack they belong to.
    crack: heapless::Vec<([f64; 2], u32), CRACK_CAP>,
    next_id: u32,
    link: f64,
    far_x: f64,
    edge_x: f64,
    reach: f64,
}

impl BandTracker {
    /// A tracker for `sim`'s scene; the origin is the tip of the scene's last slot (the notch
    /// tip, or the tip of a pre-crack ahead of it).
    pub fn new(sim: &Sim<'_>, params: TrackParams) -> Self {
        Self::for_scene(sim.scene(), sim.material().t0, params)
    }

    /// A tracker for a scene without a solver (replaying a recorded run); `t0` is the initial
    /// temperature (K). A scene whose material has a band width counts its fluid points as
    /// band ([`TrackParams::fluid`] set).
    pub fn for_scene(scene: &crate::scene::Scene, t0: f64, mut params: TrackParams) -> Self {
        let spec = scene.spec();
        if spec.material.band_width > 0.0 {
            params.fluid = true;
        }
        let origin = spec
            .slots
            .last()
            .map(|s| s.b)
            .unwrap_or([spec.origin[0], spec.origin[1] + 0.5 * spec.size[1]]);
        Self {
            params,
            origin,
            cells: 0,
            tip: origin,
            length: 0.0,
            speed: 0.0,
            peak_speed: 0.0,
            initiation: None,
            arrest: None,
            first_cleavage: None,
            cleavage_angle: None,
            deciding_crack: None,
            crack_far: None,
            crack_from: origin,
            outcome: Outcome::Undecided,
            decided_at: None,
            peak_temperature: t0,
            history: heapless::Deque::new(),
            pending: heapless::Vec::new(),
            crack: heapless::Vec::new(),
            next_id: 0,
            link: params.link.max(2.0 * scene.h_min_plane()),
            far_x: spec.origin[0] + spec.size[0] - params.edge.max(scene.h_min_plane()),
            edge_x: spec.origin[0] + spec.size[0],
            reach: params.seed.max(scene.h_min_plane()),
            notch_cleavage: None,
            running_tip_cleavage: None,
            passed_crack: None,
            passed_cracks: 0,
            evicted_cracks: 0,
            off_line_crack: None,
            notch_crack: None,
            edge_tip_cleavage: None,
            kink_deg: None,
            path: heapless::Deque::new(),
            tip_events: heapless::Deque::new(),
        }
    }

    /// Feed an event drained from the solver.
    pub fn on_event(&mut self, e: &Event) {
        if e.kind != EventKind::Cleavage {
            return;
        }
        if self.first_cleavage.is_none() {
            self.first_cleavage = Some((e.time, e.at));
        }
        let p = [e.at[0], e.at[1]];
        if self.outcome == Outcome::ModeSwitch {
            self.follow_crack(p);
            return;
        }
        if self.outcome != Outcome::Undecided {
            return;
        }
        // a pending crack growing (it may grow beyond `near` of the tip)
        if let Some(id) = self.linked(p) {
            self.grow_crack(id, p, e.time);
            return;
        }
        let d_notch = libm::hypot(e.at[0] - self.origin[0], e.at[1] - self.origin[1]);
        let d_tip = libm::hypot(e.at[0] - self.tip[0], e.at[1] - self.tip[1]);
        let grown = self.initiation.is_some() && self.length > self.params.near;
        if !grown && d_notch <= self.params.near {
            // A crack at the notch before a band has grown: brittle once it has grown, unless
            // a band grows after all (decided in `finish`).
            if self.notch_cleavage.is_none() {
                self.notch_cleavage = Some((e.time, e.at));
            }
            if self.notch_crack.is_none() {
                self.start_crack(e.time, e.at, true, false);
            }
            return;
        }
        if grown && d_tip <= self.params.near && d_tip < d_notch {
            if self.edge_x - self.tip[0] < self.params.near {
                // the band has all but run through: what is left of the ligament is no
                // longer than "at the tip"
                if self.edge_tip_cleavage.is_none() {
                    self.edge_tip_cleavage = Some((e.time, e.at));
                }
            } else if self.arrest.is_some() {
                // A crack at the tip of a grown band that has arrested: pending until it grows.
                self.start_crack(e.time, e.at, false, false);
            } else {
                // A crack at the tip of a band still running: cells erode in the tip's stress
                // concentration but the band goes on (seen at 0.125 mm, 37 m/s); recorded,
                // not a start — unless the arrest is detected within the speed window after it
                // (see `advance`).
                if self.running_tip_cleavage.is_none() {
                    self.running_tip_cleavage = Some((e.time, e.at));
                }
                // followed all the same: a crack that outruns the band is what runs
                self.start_crack(e.time, e.at, false, true);
                let w = self.params.window + 1e-12;
                while self.tip_events.front().is_some_and(|f| e.time - f.time > w) {
                    self.tip_events.pop_front();
                }
                if self.tip_events.is_full() {
                    self.tip_events.pop_front();
                }
                let _ = self.tip_events.push_back(*e);
            }
        }
    }

    /// The running-tip events of the speed window before an arrest seen at `t` (call once
    /// the arrest is set): they came at the tip as it stopped, so they are fed again, in their
    /// order, as events at the arrested tip.
    fn seed_from_tip_events(&mut self, t: f64) {
        let w = self.params.window + 1e-12;
        while let Some(e) = self.tip_events.pop_front() {
            if t - e.time <= w {
                self.on_event(&e);
            }
        }
    }

    /// Once the band has arrested, the cracks that started at its tip while it ran and that it
    /// has not run `near` past are cracks at the arrested tip (no longer to outrun it).
    fn settle_running(&mut self) {
        if self.arrest.is_none() {
            return;
        }
        let (length, near) = (self.length, self.params.near);
        for k in self.pending.iter_mut() {
            if k.outrun && !k.notch && length < k.length + near {
                k.outrun = false;
            }
        }
    }

    /// The crack a point links to: the first linked event within `link` of it.
    fn linked(&self, p: [f64; 2]) -> Option<u32> {
        let link = self.link;
        self.crack
            .iter()
            .find(|(c, _)| libm::hypot(p[0] - c[0], p[1] - c[1]) <= link)
            .map(|&(_, id)| id)
    }

    /// Make room in the stores: drop the pending crack (other than `keep`) that has grown
    /// least (of equal ones, the one that grew least recently), with its events. False when
    /// there is none to drop.
    fn evict(&mut self, keep: Option<u32>) -> bool {
        let mut worst: Option<TipCrack> = None;
        for k in self.pending.iter() {
            if Some(k.id) == keep {
                continue;
            }
            if worst
                .is_none_or(|o| k.growth < o.growth || (k.growth == o.growth && k.last < o.last))
            {
                worst = Some(*k);
            }
        }
        let Some(o) = worst else {
            return false;
        };
        self.pending.retain(|k| k.id != o.id);
        self.crack.retain(|&(_, id)| id != o.id);
        self.evicted_cracks += 1;
        true
    }

    /// A new pending crack at the current band tip (arrested, or running: `outrun`, see
    /// [`TipCrack::outrun`]), or at the notch tip (`notch`); when the stores are full, the
    /// pending crack that has grown least makes room.
    fn start_crack(&mut self, t: f64, at: [f64; 3], notch: bool, outrun: bool) {
        if self.pending.is_full() || self.crack.is_full() {
            self.evict(None);
        }
        let c = TipCrack {
            start: (t, at),
            tip: self.tip,
            length: self.length,
            growth: 0.0,
            last: t,
            far: [at[0], at[1]],
            line: if notch { [0.0, 0.0] } else { self.line() },
            notch,
            outrun,
            id: self.next_id,
        };
        if self.pending.push(c).is_err() || self.crack.push(([at[0], at[1]], c.id)).is_err() {
            self.pending.retain(|k| k.id != c.id);
            return;
        }
        self.next_id += 1;
        // a crack whose one cell already counts (only with `grow` = 0)
        self.grow_crack(c.id, [at[0], at[1]], t);
    }

    /// A pending crack gets the event at `p`: it grows, and is the mode switch once it has
    /// grown `grow`.
    fn grow_crack(&mut self, id: u32, p: [f64; 2], t: f64) {
        if !self.pending.iter().any(|k| k.id == id) {
            return;
        }
        // an event counts only once it is kept: a full store makes room from another crack
        if !self.crack.iter().any(|&(c, _)| c == p) {
            if self.crack.is_full() && !self.evict(Some(id)) {
                return;
            }
            if self.crack.push((p, id)).is_err() {
                return;
            }
        }
        let Some(k) = self.pending.iter_mut().find(|k| k.id == id) else {
            return;
        };
        k.last = t;
        let g = libm::hypot(p[0] - k.start.1[0], p[1] - k.start.1[1]);
        if g > k.growth {
            k.growth = g;
            k.far = p;
        }
        if k.outrun && self.passed_crack.is_some_and(|c| c.id == k.id) {
            self.passed_crack = Some(*k);
        }
        // (a crack the band ran past decides only once it has grown farther than the band
        // has run since it started: then the crack, not the band, is what runs)
        let outrun = self.length - k.length;
        if k.growth < self.params.grow || (k.outrun && k.growth < outrun) {
            return;
        }
        let k = *k;
        if k.notch {
            // a grown crack at the notch: brittle at the end unless a band grows
            self.notch_crack = Some(k);
            self.pending.retain(|c| c.id != id);
            self.crack.retain(|&(_, cid)| cid != id);
            return;
        }
        let kink = k.kink_deg();
        if !kink.is_some_and(|a| a >= self.params.kink_min_deg && a <= self.params.kink_max_deg) {
            // grown, but straight on or back along the band: not the mode switch (it stays
            // pending and may turn)
            self.off_line_crack = Some(k);
            return;
        }
        self.kink_deg = kink;
        self.outcome = Outcome::ModeSwitch;
        self.decided_at = Some(t);
        self.deciding_crack = Some(k.start);
        self.crack_from = k.tip;
        self.pending.clear();
        // only this crack's events are kept and followed; its reach over them
        self.crack.retain(|&(_, cid)| cid == id);
        self.crack_far = None;
        for i in 0..self.crack.len() {
            self.reach_to(self.crack[i].0);
        }
        self.cleavage_angle = self.crack_angle();
    }

    /// A cleavage event after the mode switch: linked to the crack when it lies within
    /// `link` of one of its events (and there is room), which may extend the crack's reach.
    fn follow_crack(&mut self, p: [f64; 2]) {
        if self.crack.is_full() {
            return;
        }
        let Some(id) = self.linked(p) else {
            return;
        };
        let _ = self.crack.push((p, id));
        self.reach_to(p);
    }

    /// The deciding crack's reach from the band tip it started at, extended to `p`.
    fn reach_to(&mut self, p: [f64; 2]) {
        let d = libm::hypot(p[0] - self.crack_from[0], p[1] - self.crack_from[1]);
        if self.crack_far.is_none_or(|(far, _)| d > far) {
            self.crack_far = Some((d, p));
        }
    }

    /// The far edge's x (m): the band penetrates within `edge` of it.
    pub fn far_edge(&self) -> f64 {
        self.edge_x
    }

    /// The crack's direction after a mode switch: degrees from +x (the notch direction) from
    /// the band tip the crack started at to the farthest linked cleavage event.
    pub fn crack_angle(&self) -> Option<f64> {
        let (_, p) = self.crack_far?;
        let from = self.crack_from;
        Some(libm::atan2(p[1] - from[1], p[0] - from[0]) * 180.0 / core::f64::consts::PI)
    }

    /// The pending crack that has grown farthest (a crack at an arrested tip that has not yet
    /// grown `grow`), if any, while the outcome is undecided.
    pub fn pending_crack(&self) -> Option<TipCrack> {
        if self.outcome != Outcome::Undecided {
            return None;
        }
        let mut best: Option<TipCrack> = None;
        for k in self.pending.iter().filter(|k| !k.notch && !k.outrun) {
            if best.is_none_or(|b| k.growth > b.growth) {
                best = Some(*k);
            }
        }
        best
    }

    /// Decided: nothing more to wait for (a mode switch is decided only once its crack has
    /// grown, so its direction is known).
    pub fn settled(&self) -> bool {
        self.decided_at.is_some()
    }

    /// Close the classification at the end of a run: a crack at the notch that has grown
    /// `grow`, with no band grown beyond `near`, is `brittle`, decided when it started; its
    /// angle is from the notch tip to its farthest event.
    pub fn finish(&mut self) {
        if self.outcome != Outcome::Undecided {
            return;
        }
        if let Some(k) = self.notch_crack {
            if self.length <= self.params.near {
                let (t, at) = k.start;
                self.outcome = Outcome::Brittle;
                self.decided_at = Some(t);
                self.deciding_crack = Some((t, at));
                let (dx, dy) = (k.far[0] - self.origin[0], k.far[1] - self.origin[1]);
                self.cleavage_angle = Some(libm::atan2(dy, dx) * 180.0 / core::f64::consts::PI);
            }
        }
    }

    /// The band's direction at its tip (a unit vector): from where the tip was when the band
    /// was `near` shorter (the notch tip if it never was) to the tip now.
    fn line(&self) -> [f64; 2] {
        let back = self.length - self.params.near;
        let mut from = self.origin;
        for &(l, p) in self.path.iter() {
            if l <= back {
                from = p;
            }
        }
        let d = [self.tip[0] - from[0], self.tip[1] - from[1]];
        let n = libm::hypot(d[0], d[1]);
        if n == 0.0 {
            [1.0, 0.0]
        } else {
            [d[0] / n, d[1] / n]
        }
    }

    /// Keep the band's path: drop samples beyond the current length (the band shrank), add one
    /// each `near`/4 of growth.
    fn record_path(&mut self, length: f64, tip: [f64; 2]) {
        while self.path.back().is_some_and(|&(l, _)| l > length) {
            self.path.pop_back();
        }
        let step = 0.25 * self.params.near;
        if self.path.back().is_none_or(|&(l, _)| length >= l + step) && length > 0.0 {
            if self.path.is_full() {
                self.path.pop_front();
            }
            let _ = self.path.push_back((length, tip));
        }
    }
}

impl BandTracker {
    /// Take one output step's band (cell count, length, tip) at time `t`: initiation, the
    /// smoothed speed, arrest, penetration, a crack that came just before the arrest was seen,
    /// and pending cracks the band has run past. Called by [`Sim::track_band`]; public for
    /// tests and other hosts (and for replaying a recorded history).
    pub fn advance(&mut self, t: f64, cells: u32, best: f64, tip: [f64; 2]) {
        self.cells = cells;
        if cells > 0 && self.initiation.is_none() {
            self.initiation = Some(t);
        }
        self.length = best;
        self.tip = tip;
        self.record_path(best, tip);
        if self.history.is_full() {
            self.history.pop_front();
        }
        let _ = self.history.push_back((t, best));
        // slope over the trailing window: oldest sample within it
        let mut speed = 0.0;
        for &(ts, ls) in self.history.iter() {
            if t - ts <= self.params.window + 1e-12 && t > ts {
                speed = (best - ls) / (t - ts);
                break;
            }
        }
        self.speed = speed;
        // (the peak is a running tip's: the last `near` of ligament fails as a whole within an
        // output step or two, and the length's slope over that is the collapse's, faster than
        // any wave; docs/model.md#outcomes)
        if speed > self.peak_speed && tip[0] < self.far_x - self.params.near {
            self.peak_speed = speed;
        }
        // pending cracks the band has run past go first, so that a cell seeded below cannot
        // grow one of them
        if self.outcome == Outcome::Undecided {
            self.drop_passed(best);
        }
        if self.initiation.is_some()
            && self.arrest.is_none()
            && best > self.params.near
            && self.peak_speed > self.params.arrest_speed
            && speed < self.params.arrest_speed
        {
            self.arrest = Some((t, best));
            self.settle_running();
            // cracks at the tip within the speed window before the arrest was seen: the band
            // was already stopping, so they start at the arrested tip
            self.seed_from_tip_events(t);
        }
        if self.arrest.is_some()
            && speed >= self.params.arrest_speed
            && self.outcome != Outcome::ModeSwitch
        {
            // it ran again: the arrest was a pause (after a mode switch the arrest it was
            // decided on is kept; the tip may still jump as cells next to it erode)
            self.arrest = None;
        }
        if self.outcome == Outcome::Undecided && tip[0] >= self.far_x {
            self.outcome = Outcome::Penetrates;
            self.decided_at = Some(t);
        }
    }

    /// Mark the pending cracks the band has run `near` past (longer by `near` than when they
    /// started) as passed ([`TipCrack::outrun`]; they are still followed), and drop a notch
    /// crack, with its events, once a band has grown (it can no longer be brittle).
    fn drop_passed(&mut self, length: f64) {
        let near = self.params.near;
        for k in self.pending.iter_mut() {
            if !k.notch && !k.outrun && length >= k.length + near {
                k.outrun = true;
                self.passed_crack = Some(*k);
                self.passed_cracks += 1;
            }
        }
        let gone = |k: &TipCrack| k.notch && length > near;
        if self.pending.iter().any(gone) {
            self.pending.retain(|k| !gone(k));
            let pending = &self.pending;
            self.crack
                .retain(|&(_, id)| pending.iter().any(|k| k.id == id));
        }
    }
}

impl Sim<'_> {
    /// Update `tr` from the current state (call at output steps; no allocation: the BFS uses
    /// the solver's scratch of two words per lattice site).
    pub fn track_band(&mut self, tr: &mut BandTracker) {
        let sites = self.scene.sites() as usize;
        self.scratch[..sites].fill(0);
        let peak = self.band_cells(tr, |s, flags| flags[s as usize] = 1);
        self.track_band_flagged(tr, peak);
    }

    /// The band cells of the own Gauss points: `f(site, flags)` for each (repeats possible),
    /// with the solver's site flags to write into; returns the largest own temperature
    /// (at least `tr.peak_temperature`).
    pub fn band_cells(&mut self, tr: &BandTracker, mut f: impl FnMut(u32, &mut [u32])) -> f64 {
        let sites = self.scene.sites() as usize;
        let flags = &mut self.scratch[..sites];
        let t0 = self.mat.t0;
        let mut peak_t = tr.peak_temperature;
        for q in self.own_q.0 as usize..self.own_q.1 as usize {
            if self.phase[q] == Phase::Cleaved as u32 {
                continue;
            }
            let tq = self.temp[q];
            if tq > peak_t {
                peak_t = tq;
            }
            let inb = match tr.params.criterion {
                Criterion::Temperature(dt) => tq - t0 >= dt,
                Criterion::Strain(e) => self.ebar[q] >= e,
            } || (tr.params.fluid && self.phase[q] == Phase::Band as u32);
            if inb {
                f(self.qp_cell[q], flags);
            }
        }
        peak_t
    }

    /// Update `tr` from band cells gathered elsewhere (a distributed run: every part's
    /// [`Sim::band_cells`]) and the largest temperature over all parts.
    pub fn track_band_with(&mut self, tr: &mut BandTracker, cells: &[u32], peak: f64) {
        let sites = self.scene.sites() as usize;
        let flags = &mut self.scratch[..sites];
        flags.fill(0);
        for &s in cells {
            if let Some(f) = flags.get_mut(s as usize) {
                *f = 1;
            }
        }
        self.track_band_flagged(tr, peak);
    }

    /// The band search from the flags in the first half of the scratch.
    fn track_band_flagged(&mut self, tr: &mut BandTracker, peak_t: f64) {
        let sites = self.scene.sites() as usize;
        let (flags, queue) = self.scratch.split_at_mut(sites);
        tr.peak_temperature = peak_t;
        // Seeds: band cells within `reach` of the origin.
        let scene = &self.scene;
        let mut head = 0usize;
        let mut tail = 0usize;
        for s in 0..sites {
            if flags[s] == 1 {
                let c = scene.cell_centre(s as u32);
                if libm::hypot(c[0] - tr.origin[0], c[1] - tr.origin[1])
                    <= tr.reach + 0.5 * scene.h_min_plane()
                {
                    flags[s] = 2;
                    queue[tail] = s as u32;
                    tail += 1;
                }
            }
        }
        let mut best = 0.0f64;
        let mut tip = tr.origin;
        while head < tail {
            let s = queue[head];
            head += 1;
            let c = scene.cell_centre(s);
            let d = libm::hypot(c[0] - tr.origin[0], c[1] - tr.origin[1]);
            if d > best {
                best = d;
                tip = [c[0], c[1]];
            }
            scene.for_adjacent(s, |ns| {
                let ns = ns as usize;
                if flags[ns] == 1 {
                    flags[ns] = 2;
                    queue[tail] = ns as u32;
                    tail += 1;
                }
            });
        }
        tr.advance(self.time, tail as u32, best, tip);
    }
}

impl crate::checkpoint::Field for TipCrack {
    fn put(&self, w: &mut crate::checkpoint::Writer<'_>) {
        w.put(&self.start);
        w.put(&self.tip);
        w.put(&self.length);
        w.put(&self.growth);
        w.put(&self.last);
        w.put(&self.far);
        w.put(&self.line);
        w.put(&self.notch);
        w.put(&self.outrun);
        w.put(&self.id);
    }
    fn get(
        r: &mut crate::checkpoint::Reader<'_>,
    ) -> Result<Self, crate::checkpoint::CheckpointError> {
        Ok(TipCrack {
            start: r.get()?,
            tip: r.get()?,
            length: r.get()?,
            growth: r.get()?,
            last: r.get()?,
            far: r.get()?,
            line: r.get()?,
            notch: r.get()?,
            outrun: r.get()?,
            id: r.get()?,
        })
    }
}

impl crate::checkpoint::Field for Outcome {
    fn put(&self, w: &mut crate::checkpoint::Writer<'_>) {
        let k: u32 = match self {
            Outcome::Undecided => 0,
            Outcome::Penetrates => 1,
            Outcome::ModeSwitch => 2,
            Outcome::Brittle => 3,
        };
        w.put(&k);
    }
    fn get(
        r: &mut crate::checkpoint::Reader<'_>,
    ) -> Result<Self, crate::checkpoint::CheckpointError> {
        Ok(match r.get::<u32>()? {
            0 => Outcome::Undecided,
            1 => Outcome::Penetrates,
            2 => Outcome::ModeSwitch,
            3 => Outcome::Brittle,
            _ => return r.bad(),
        })
    }
}

impl BandTracker {
    /// Write what the tracker has seen (everything but its settings and what
    /// [`BandTracker::for_scene`] derives from the scene) for a checkpoint.
    pub fn save_state(&self, w: &mut crate::checkpoint::Writer<'_>) {
        w.section(b"BAND");
        w.put(&self.cells);
        w.put(&self.tip);
        w.put(&self.length);
        w.put(&self.speed);
        w.put(&self.peak_speed);
        w.put(&self.initiation);
        w.put(&self.arrest);
        w.put(&self.first_cleavage);
        w.put(&self.cleavage_angle);
        w.put(&self.deciding_crack);
        w.put(&self.crack_far);
        w.put(&self.crack_from);
        w.put(&self.outcome);
        w.put(&self.decided_at);
        w.put(&self.peak_temperature);
        w.put(&self.notch_cleavage);
        w.put(&self.running_tip_cleavage);
        w.put(&self.passed_crack);
        w.put(&self.passed_cracks);
        w.put(&self.evicted_cracks);
        w.put(&self.off_line_crack);
        w.put(&self.notch_crack);
        w.put(&self.edge_tip_cleavage);
        w.put(&self.kink_deg);
        w.put(&self.path);
        w.put(&self.tip_events);
        w.put(&self.history);
        w.put(&self.pending);
        w.put(&self.crack);
        w.put(&self.next_id);
    }

    /// Read what [`BandTracker::save_state`] wrote into a tracker built for the same scene
    /// and settings (left unchanged on an error).
    pub fn restore_state(
        &mut self,
        r: &mut crate::checkpoint::Reader<'_>,
    ) -> Result<(), crate::checkpoint::CheckpointError> {
        r.section(b"BAND")?;
        let mut t = self.clone();
        t.cells = r.get()?;
        t.tip = r.get()?;
        t.length = r.get()?;
        t.speed = r.get()?;
        t.peak_speed = r.get()?;
        t.initiation = r.get()?;
        t.arrest = r.get()?;
        t.first_cleavage = r.get()?;
        t.cleavage_angle = r.get()?;
        t.deciding_crack = r.get()?;
        t.crack_far = r.get()?;
        t.crack_from = r.get()?;
        t.outcome = r.get()?;
        t.decided_at = r.get()?;
        t.peak_temperature = r.get()?;
        t.notch_cleavage = r.get()?;
        t.running_tip_cleavage = r.get()?;
        t.passed_crack = r.get()?;
        t.passed_cracks = r.get()?;
        t.evicted_cracks = r.get()?;
        t.off_line_crack = r.get()?;
        t.notch_crack = r.get()?;
        t.edge_tip_cleavage = r.get()?;
        t.kink_deg = r.get()?;
        t.path = r.get()?;
        t.tip_events = r.get()?;
        t.history = r.get()?;
        t.pending = r.get()?;
        t.crack = r.get()?;
        t.next_id = r.get()?;
        *self = t;
        Ok(())
    }
}
