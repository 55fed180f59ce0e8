//! The threaded step: the grains split among the members of a [`Team`] by space, each member
//! stepping its own grains on a local copy, with the same bits as one thread.
//!
//! **The split.** At every list build the grains are cut by recursive coordinate bisection
//! (the longest extent of the set cut in proportion to the shares of the members on each side)
//! into one part per member. The shares follow the members' measured speed ([`Balance`]): each
//! member times its ghost copies, forces and kicks between two rebuilds, and a member that
//! stepped fewer grains a second (a slower core, a core shared with other work, a part with more
//! contacts) gets fewer grains at the next split. A member *owns* the grains of its part; its
//! local list holds every listed pair with at least one owned grain, in list order, and the
//! other grain of a pair across the cut is a *ghost* (a local copy of a grain another member
//! owns).
//!
//! **The same bits.** A grain's force is the sum of its pairs' terms in list order, then its
//! walls' in scene order, then its weight. A member's local list keeps list order, so each owned
//! grain sums exactly the terms of the single-thread pass ([`pair_pass`], the same code) in the
//! same order; ghosts' sums are thrown away. A pair across a cut is evaluated by both members
//! from the same inputs, so both get the same force and the same new history (the member owning
//! the pair's first grain writes the history back). The split changes where a term is computed,
//! never which terms a grain sums or in which order, so the result is the same for any number of
//! members and any split: `tests/threads.rs` checks the digests on 1, 2, 3 and 7 threads.
//!
//! **A step** (after the first half kick): every member
//! 1. copies its ghosts' positions and velocities from their owners (skipped after a list
//!    build, which loads everything after the kicks);
//! 2. forces: zeroes its local forces, runs the pair pass on its local list, the walls on the
//!    grains it owns that may touch them, the weight; notes the first overlap violation;
//! 3. barrier; if any member found a violation, the step stops there with the error a single
//!    thread reports (the first pair in list order, else the first wall and grain);
//! 4. kicks and drifts the grains it owns and checks how far they moved;
//! 5. barrier; if a grain moved more than half the skin, the list is rebuilt: the members write
//!    their grains back with their busy times, member 0 checks and wraps the state and bins the
//!    grains, the members search ranges of grains for pairs at the same time (claiming
//!    [`SEARCH_CHUNKS`] ranges each in turn), member 0 installs the list, finds the wall
//!    candidates, re-weighs the shares and splits the grains again, and every member builds its
//!    part.
//!
//! Two barriers a step, no lock, no allocation; the per-step traffic between members is the
//! ghosts' 72 bytes each. The steps that need records ([`super::Needs::records`]), and scenes with
//! curved walls, run on one thread (the same bits).
//!
//! A member that panics poisons the team ([`Team`]); the run then panics instead of hanging.

use super::pairs::{pair_consts, pair_pass, Found, PairCtx, PairList, PassCache};
use super::simd::kick_drift_dispatch;
use super::step::{add_weight, half_kick_grains, KickGrains};
use super::team::{Raw, Team};
use super::walls::{wall_pass, Grains, WallLaw};
use super::{Simd, Simulation, Violation};
use crate::model::neighbor::{Grid, Segment};
use crate::model::walls::Wall;
use crate::util::error::RunError;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// The neighbour search of a rebuild is cut into this many ranges of grains per member, which
/// the members claim one after the other: a member that is faster, or whose ranges hold fewer
/// pairs (the grains are numbered as they were poured, so the dense bottom comes first), takes
/// more of them. The ranges are installed in order, so the list is the same whoever searched
/// them.
const SEARCH_CHUNKS: usize = 8;

/// Fewest grains a thread of the threaded step must own for the threads to pay: below
/// `2 * MIN_GRAINS_PER_THREAD` grains a run uses one thread whatever it asks for. Measured
/// (`report/bench/THREADS.md`, "The threshold"): in three sittings of `bench_threads --scale 0.3`
/// on 2 cores (medians of 3, 5 and 5 pairs) exactly 2 threads gave 1.37x, 1.34x and 0.72x one
/// thread at 240 grains, 1.73x, 1.59x and 1.20x at 480, 1.76x, 1.70x and 1.84x at 960. The rule:
/// the smallest measured size at which 2 threads paid (at least 1.1x) in every sitting, 480
/// grains, 240 a thread. Below it the threads may pay or lose (the machine's noise decides), so
/// such runs stay on one thread.
pub const MIN_GRAINS_PER_THREAD: usize = 240;

/// How many threads a simulation uses and why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ThreadPlan {
    /// Threads asked for ([`super::SimConfig::threads`], at least 1).
    pub requested: usize,
    /// Threads used inside one step.
    pub used: usize,
    /// Why fewer are used than asked for.
    pub reason: Option<String>,
}

impl ThreadPlan {
    /// The plan for `requested` threads on `grains` grains (`curved`: the scene has curved
    /// walls): at most [`super::MAX_THREADS`], the machine's logical CPUs and one per
    /// [`MIN_GRAINS_PER_THREAD`] grains; one with curved walls.
    pub fn new(requested: usize, grains: usize, curved: bool) -> ThreadPlan {
        let requested = requested.max(1);
        let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
        let by_size = (grains / MIN_GRAINS_PER_THREAD).max(1);
        let (used, reason) = if requested == 1 {
            (1, None)
        } else if curved {
            (
                1,
                Some("scenes with curved walls (cylinder, cone) step on one thread".into()),
            )
        } else if by_size < requested.min(cpus) {
            (
                by_size,
                Some(format!(
                    "{grains} grains: a thread pays from {MIN_GRAINS_PER_THREAD} grains of its own"
                )),
            )
        } else if cpus < requested {
            (
                cpus.min(super::MAX_THREADS),
                Some(format!("the machine has {cpus} logical CPUs")),
            )
        } else if requested > super::MAX_THREADS {
            (
                super::MAX_THREADS,
                Some(format!("at most {} threads", super::MAX_THREADS)),
            )
        } else {
            (requested, None)
        };
        ThreadPlan {
            requested,
            used,
            reason,
        }
    }
}

impl std::fmt::Display for ThreadPlan {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let s = |n: usize| if n == 1 { "" } else { "s" };
        match &self.reason {
            None => write!(f, "{} thread{}", self.used, s(self.used)),
            Some(r) => write!(
                f,
                "{} thread{} asked for, {} used ({r}); the results are the same bits",
                self.requested,
                s(self.requested),
                self.used
            ),
        }
    }
}

/// One member's part of the grains: the grains it owns and its ghosts, local copies of their
/// arrays, its local pair list and wall candidates.
#[derive(Default)]
pub(super) struct Part {
    /// Global index of each owned grain (local index `l < own.len()`), increasing.
    own: Vec<u32>,
    /// Global index of each ghost (local index `own.len() + g`), and where its owner keeps it
    /// (member, local index).
    ghost: Vec<u32>,
    ghost_src: Vec<(u32, u32)>,
    /// Owned grains then ghosts. `pos`, `vel` and `omega` are read by other members (their
    /// ghosts) through the part's [`View`] and accessed through it during a job.
    pos: Vec<[f64; 3]>,
    vel: Vec<[f64; 3]>,
    omega: Vec<[f64; 3]>,
    force: Vec<[f64; 3]>,
    torque: Vec<[f64; 3]>,
    radius: Vec<f64>,
    mass: Vec<f64>,
    ids: Vec<u32>,
    /// Owned grains only: the kick factors, the weight and the list's reference positions.
    dtfm3: Vec<f64>,
    dtirot: Vec<f64>,
    weight: Vec<f64>,
    xref: Vec<[f64; 3]>,
    /// The local pair list (local grain indices), in list order.
    pairs: Vec<[u32; 2]>,
    shift: Vec<[f64; 3]>,
    code: Vec<u8>,
    table: [[f64; 3]; 32],
    cut: Vec<f64>,
    consts: Vec<[f64; 4]>,
    shear: Vec<[f64; 3]>,
    /// Index of each local pair in the list, and the local pairs whose history this member
    /// writes back (those whose first grain it owns).
    gp: Vec<u32>,
    writes: Vec<u32>,
    pass: PassCache,
    /// Per wall, the owned candidates (local indices, increasing), their `R^2`, the owned
    /// grains' histories (frictional walls), and a buffer.
    wall_cand: Vec<Vec<u32>>,
    wall_r2: Vec<Vec<f64>>,
    wall_hist: Vec<Vec<[f64; 3]>>,
    wall_touch: Vec<u32>,
    /// Global to local index while the part is built (`u32::MAX`: absent).
    lmap: Vec<u32>,
    /// The list build this part belongs to.
    key: u64,
    /// Seconds of ghost copies, forces and kicks since the last split (see
    /// [`Balance::Measured`]).
    busy: f64,
}

impl Part {
    fn bytes(&self) -> usize {
        let g = self.own.len() + self.ghost.len();
        g * (24 * 5 + 8 * 2 + 4 + 8)
            + self.own.len() * (8 * 3 + 8 + 8 * 3 + 24)
            + self.pairs.len() * (8 + 24 + 1 + 8 + 32 + 24 + 4)
            + self.writes.len() * 4
            + self.pass.bytes()
            + self.lmap.capacity() * 4
            + self
                .wall_cand
                .iter()
                .map(|c| c.capacity() * 12)
                .sum::<usize>()
            + self
                .wall_hist
                .iter()
                .map(|h| h.capacity() * 24)
                .sum::<usize>()
    }
}

/// Where a member's grain arrays are, for the other members (read only as their ghosts).
#[derive(Clone, Copy)]
struct View {
    pos: Raw<[f64; 3]>,
    vel: Raw<[f64; 3]>,
    omega: Raw<[f64; 3]>,
}

/// What a member tells the others at a barrier (one per member, on its own cache lines).
#[derive(Default)]
#[repr(align(128))]
struct Slot {
    /// Some owned grain moved more than half the skin.
    far: bool,
    /// Member 0: the step stops (an error, or a violation found while rebuilding).
    stop: bool,
    /// The first pair violation of the member's list (the pair's index in the list).
    pair: Option<(usize, Violation)>,
    /// The first wall violation of the member's grains ((wall, grain), the message).
    wall: Option<((usize, usize), Violation)>,
    /// Written at a rebuild: the seconds the member spent on its ghost copies, forces and kicks
    /// since the last split ([`Balance::Measured`]), and how many grains it owned.
    busy: f64,
    owned: usize,
}

/// How the members of the threaded step share the grains. Either way every grain sums the same
/// terms in the same order, so the results are the same bits (`tests/threads.rs` runs both).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Balance {
    /// In proportion to each member's measured speed (grains stepped per second of ghost
    /// copies, forces and kicks since the last split; LAMMPS's `fix balance ... weight time`
    /// idea): a member on a core that runs slower, or that other work shares, gets fewer grains,
    /// so that the members reach the barriers together. Each rebuild moves the shares halfway to the measured
    /// ones, within [`SHARE_RANGE`] of an equal share.
    #[default]
    Measured,
    /// The same number of grains to every member (to within one).
    Equal,
    /// These shares of the grains, member by member, whatever the speeds (tests: a split far
    /// from equal must give the same bits).
    Fixed(&'static [f64]),
}

/// A member's share of the grains under [`Balance::Measured`] stays within this factor of
/// an equal share (`1/P`), either way: a member whose core is briefly taken by other work is not
/// left without grains, and the parts keep enough grains to pay for the thread.
pub const SHARE_RANGE: f64 = 2.0;

/// A rebuild re-weighs the shares only when every member was busy at least this long since the
/// last split (s): shorter spans are dominated by the clock's and the scheduler's noise.
const MIN_MEASURED_BUSY: f64 = 200e-6;

/// The parts of every member and the split, kept by the simulation between runs.
#[derive(Default)]
pub(super) struct Parts {
    parts: Vec<Part>,
    /// Per grain, its member and its index in the member's part.
    owner: Vec<u32>,
    loc: Vec<u32>,
    /// The neighbour search's segments: [`SEARCH_CHUNKS`] per member, claimed in turn.
    segs: Vec<Segment>,
    slots: Vec<Slot>,
    /// Per member, its share of the grains at the next split (summing to 1).
    shares: Vec<f64>,
    /// How the shares are set.
    pub(super) balance: Balance,
    /// The list the parts were built for: (rebuilds, grains, pairs, pair friction).
    key: Option<(u64, usize, usize, bool)>,
}

impl Parts {
    /// Everything dropped but the balance (a new team).
    pub(super) fn reset(&mut self) {
        *self = Parts {
            balance: self.balance,
            ..Parts::default()
        };
    }

    /// Bytes held.
    pub(super) fn bytes(&self) -> usize {
        self.parts.iter().map(Part::bytes).sum::<usize>()
            + (self.owner.capacity() + self.loc.capacity()) * 4
    }
}

/// How the job ended.
#[derive(Default)]
struct End {
    step: u64,
    /// An error of member 0 (a non-finite state at a rebuild).
    error: Option<RunError>,
    /// The members found an overlap violation (in their slots or the simulation's).
    violation: bool,
}

/// The global arrays the members write back to (distinct grains and pairs each), re-derived by
/// member 0 whenever the list is rebuilt.
#[derive(Clone, Copy)]
struct Globals {
    pos: Raw<[f64; 3]>,
    vel: Raw<[f64; 3]>,
    omega: Raw<[f64; 3]>,
    force: Raw<[f64; 3]>,
    torque: Raw<[f64; 3]>,
    shear: Raw<[f64; 3]>,
}

impl Globals {
    fn of(sim: &mut Simulation) -> Globals {
        let s = &mut sim.state;
        Globals {
            pos: Raw::new(&mut s.pos),
            vel: Raw::new(&mut s.vel),
            omega: Raw::new(&mut s.omega),
            force: Raw::new(&mut s.force),
            torque: Raw::new(&mut s.torque),
            shear: Raw::new(&mut sim.nl.shear),
        }
    }
}

/// A pointer to the simulation for the members of a job (see the safety notes where it is
/// dereferenced).
#[derive(Clone, Copy)]
struct SimPtr(*mut Simulation);
// SAFETY: the members dereference it only as the phases allow (shared reads while no member
// writes; member 0 alone, between barriers, for the serial parts of a rebuild).
unsafe impl Send for SimPtr {}
unsafe impl Sync for SimPtr {}

/// What every member of a job reads.
struct Ctx<'a> {
    team: &'a Team,
    sim: SimPtr,
    parts: Raw<Part>,
    slots: Raw<Slot>,
    shares: Raw<f64>,
    balance: Balance,
    segs: Raw<Segment>,
    /// The next search chunk to claim (reset by member 0 before each search).
    next_chunk: &'a AtomicUsize,
    views: Raw<View>,
    owner: Raw<u32>,
    loc: Raw<u32>,
    globals: Raw<Globals>,
    wall_hist: Raw<Raw<[f64; 3]>>,
    grid: Raw<Option<Grid>>,
    end: Raw<End>,
    steps: u64,
    step0: u64,
    build: bool,
    simd: Simd,
}

// SAFETY: every shared field is a `Raw` or a pointer with the same rules; `team` is `Sync`.
unsafe impl Sync for Ctx<'_> {}

impl Simulation {
    /// [`Simulation::run`] on the team: see the module docs. Same bits as [`Self::advance`].
    pub(super) fn advance_team<const PF: bool, const RF: bool, const G: bool>(
        &mut self,
        n: u64,
    ) -> Result<(), RunError> {
        let Some(team) = self.exec.team.take() else {
            return self.advance::<PF, RF, G>(n);
        };
        let members = team.size();
        // the single-thread pass's memory of the touching pairs is stale after these steps
        self.pair_cache.pass.touch_prev_key = None;
        let mut parts = std::mem::take(&mut self.exec.parts);
        let ng = self.state.len();
        let key = Some((self.nl.rebuilds, ng, self.nl.pairs.len(), PF));
        let build = parts.key != key || parts.parts.len() != members;
        parts.parts.resize_with(members, Part::default);
        parts
            .segs
            .resize_with(members * SEARCH_CHUNKS, Segment::default);
        parts.slots.clear();
        parts.slots.resize_with(members, Slot::default);
        match parts.balance {
            Balance::Measured if parts.shares.len() == members => {}
            Balance::Measured | Balance::Equal => parts.shares = equal_shares(members),
            Balance::Fixed(f) => parts.shares = normalised(f, members),
        }
        let balance = parts.balance;
        parts.owner.resize(ng, 0);
        parts.loc.resize(ng, 0);
        let mut views = vec![
            View {
                pos: Raw::new(&mut []),
                vel: Raw::new(&mut []),
                omega: Raw::new(&mut []),
            };
            members
        ];
        let mut globals = [Globals::of(self)];
        let mut hist: Vec<Raw<[f64; 3]>> = self
            .walls
            .iter_mut()
            .map(|w| Raw::new(&mut w.history))
            .collect();
        let next_chunk = AtomicUsize::new(0);
        let mut grid = [None];
        let mut end = [End::default()];
        let simd = self.exec.simd;
        let step0 = self.step;
        let ctx = Ctx {
            team: &team,
            sim: SimPtr(self),
            parts: Raw::new(&mut parts.parts),
            slots: Raw::new(&mut parts.slots),
            shares: Raw::new(&mut parts.shares),
            balance,
            segs: Raw::new(&mut parts.segs),
            next_chunk: &next_chunk,
            views: Raw::new(&mut views),
            owner: Raw::new(&mut parts.owner),
            loc: Raw::new(&mut parts.loc),
            globals: Raw::new(&mut globals),
            wall_hist: Raw::new(&mut hist),
            grid: Raw::new(&mut grid),
            end: Raw::new(&mut end),
            steps: n,
            step0,
            build,
            simd,
        };
        team.run(&|m| member::<PF, RF, G>(&ctx, m));
        self.exec.team = Some(team);
        let [end] = end;
        self.step = end.step;
        // after a stop the parts may belong to the list before the last rebuild
        parts.key = if end.error.is_none() && !end.violation {
            Some((self.nl.rebuilds, ng, self.nl.pairs.len(), PF))
        } else {
            None
        };
        if let Some(e) = end.error {
            self.exec.parts = parts;
            return Err(e);
        }
        if end.violation {
            // the first in the single-thread order: found while rebuilding, else the first
            // pair in list order, else the first wall and grain
            let pair = parts
                .slots
                .iter_mut()
                .filter_map(|s| s.pair.take())
                .min_by_key(|(p, _)| *p);
            let wall = parts
                .slots
                .iter_mut()
                .filter_map(|s| s.wall.take())
                .min_by_key(|(k, _)| *k);
            if self.violation.is_none() {
                self.violation = pair.map(|(_, v)| v).or(wall.map(|(_, v)| v));
            }
            self.exec.parts = parts;
            return self.check_violation();
        }
        self.exec.parts = parts;
        Ok(())
    }
}

/// Whether any member's slot says `what`.
///
/// # Safety
/// Called between the barrier after the slots were written and the next writes.
unsafe fn any(x: &Ctx, what: impl Fn(&Slot) -> bool) -> bool {
    (0..x.slots.len()).any(|o| what(x.slots.at(o)))
}

/// One member's job: see the module docs.
fn member<const PF: bool, const RF: bool, const G: bool>(x: &Ctx, m: usize) {
    let team = x.team;
    // SAFETY: member `m` alone touches part `m` and slot `m` (other members read the slot
    // between barriers only, and the part's grain arrays only through its view, as ghosts).
    let me = unsafe { x.parts.at_mut(m) };
    unsafe { *x.slots.at_mut(m) = Slot::default() };
    if x.build {
        build_parts::<PF>(x, m, me);
    } else {
        load(x, m, me);
    }
    let (dt, skin) = {
        // SAFETY: shared reads; no member writes the simulation now.
        let sim = unsafe { &*x.sim.0 };
        (sim.dt, sim.nl.skin)
    };
    let mut step = x.step0 + 1;
    let timed = x.balance == Balance::Measured;
    let mut clock = timed.then(Instant::now);
    let far = kick(x, m, me, |g| {
        kick_drift_dispatch::<RF, false>(x.simd, g, dt, skin)
    });
    lap(&mut clock, &mut me.busy);
    unsafe { x.slots.at_mut(m).far = far };
    team.barrier(m);
    let mut far = unsafe { any(x, |s| s.far) };
    let mut left = x.steps;
    // the ghosts were loaded before the first kick
    let mut halo_due = true;
    let mut violation = false;
    loop {
        if timed {
            clock = Some(Instant::now());
        }
        if far {
            if !rebuild::<PF>(x, m, me, step) {
                // written back at the start of the rebuild, and the parts no longer match
                // the list: nothing more to write
                if m == 0 {
                    // SAFETY: member 0 alone writes the end.
                    let end = unsafe { x.end.at_mut(0) };
                    end.step = step;
                    end.violation = true;
                }
                return;
            }
            if timed {
                // the rebuild's time is not the member's speed
                clock = Some(Instant::now());
            }
        } else if halo_due {
            halo::<RF>(x, m, me);
        }
        forces::<PF, RF, G>(x, m, me, step);
        lap(&mut clock, &mut me.busy);
        team.barrier(m);
        // SAFETY: the slots were written before the barrier; the next writes come after the
        // next one.
        if unsafe { any(x, |s| s.pair.is_some() || s.wall.is_some()) } {
            violation = true;
            break;
        }
        left -= 1;
        if left == 0 {
            let n = me.own.len();
            // SAFETY: the owned grains of this member's view are this member's alone now.
            let v = unsafe { *x.views.at(m) };
            let (vel, omega) = unsafe { (v.vel.slice_mut(0..n), v.omega.slice_mut(0..n)) };
            half_kick_grains::<RF>(
                vel,
                omega,
                (&me.force[..n], &me.torque[..n]),
                (&me.dtfm3, &me.dtirot),
            );
            break;
        }
        step += 1;
        if timed {
            clock = Some(Instant::now());
        }
        let f = kick(x, m, me, |g| {
            kick_drift_dispatch::<RF, true>(x.simd, g, dt, skin)
        });
        lap(&mut clock, &mut me.busy);
        unsafe { x.slots.at_mut(m).far = f };
        team.barrier(m);
        far = unsafe { any(x, |s| s.far) };
        halo_due = true;
    }
    write_back(x, m, me);
    if m == 0 {
        // SAFETY: member 0 alone writes the end.
        let end = unsafe { x.end.at_mut(0) };
        end.step = step;
        end.violation = violation;
    }
}

/// Add the time since `clock` (when timing) to `busy`.
#[inline(always)]
fn lap(clock: &mut Option<Instant>, busy: &mut f64) {
    if let Some(c) = clock.take() {
        *busy += c.elapsed().as_secs_f64();
    }
}

/// `members` equal shares.
fn equal_shares(members: usize) -> Vec<f64> {
    vec![1.0 / members as f64; members]
}

/// `f`'s first `members` shares (a missing, non-finite or non-positive one taken as
/// `1/members`), scaled to sum to one.
fn normalised(f: &[f64], members: usize) -> Vec<f64> {
    unit_sum(
        (0..members)
            .map(|i| f.get(i).copied().filter(|s| s.is_finite() && *s > 0.0))
            .map(|s| s.unwrap_or(1.0 / members as f64))
            .collect(),
    )
}

/// `v` scaled to sum to one.
fn unit_sum(v: Vec<f64>) -> Vec<f64> {
    let t: f64 = v.iter().sum();
    v.iter().map(|s| s / t).collect()
}

/// The shares after a span in which member `m` owned `owned[m]` grains and was busy `busy[m]`
/// seconds ([`Balance::Measured`]): each member's speed is `owned / busy`; the shares move
/// halfway from `old` to the speeds' proportions, each kept within [`SHARE_RANGE`] of `1/P`.
/// Unchanged when a member was busy less than [`MIN_MEASURED_BUSY`] or owned nothing.
fn measured_shares(old: &[f64], owned: &[usize], busy: &[f64]) -> Vec<f64> {
    let p = old.len();
    if p < 2
        || owned.contains(&0)
        || busy
            .iter()
            .any(|&b| !(b.is_finite() && b >= MIN_MEASURED_BUSY))
    {
        return old.to_vec();
    }
    let speed: Vec<f64> = owned
        .iter()
        .zip(busy)
        .map(|(&n, &b)| n as f64 / b)
        .collect();
    let total: f64 = speed.iter().sum();
    let (lo, hi) = (1.0 / (SHARE_RANGE * p as f64), SHARE_RANGE / p as f64);
    unit_sum(
        old.iter()
            .zip(&speed)
            .map(|(&o, &v)| (0.5 * (o + v / total)).clamp(lo, hi))
            .collect(),
    )
}

/// Kick (and drift) the grains member `m` owns through `f`.
fn kick(x: &Ctx, m: usize, me: &mut Part, f: impl FnOnce(KickGrains) -> bool) -> bool {
    let n = me.own.len();
    // SAFETY: the owned grains of this member's view are its alone between the barrier after
    // the forces (the others read them as ghosts before it) and the next one.
    let v = unsafe { *x.views.at(m) };
    let g = unsafe {
        KickGrains {
            pos: v.pos.slice_mut(0..n),
            vel: v.vel.slice_mut(0..n),
            omega: v.omega.slice_mut(0..n),
            force: &me.force[..n],
            torque: &me.torque[..n],
            dtfm3: &me.dtfm3,
            dtirot: &me.dtirot,
            xref: &me.xref,
        }
    };
    f(g)
}

/// Copy the ghosts of member `m` from their owners.
fn halo<const RF: bool>(x: &Ctx, m: usize, me: &mut Part) {
    let n = me.own.len();
    // SAFETY: after the barrier that follows the kicks, the owners' grains are not written
    // until the next barrier; the ghost slots of this member's view are its own.
    unsafe {
        let v = *x.views.at(m);
        for (g, &(o, lo)) in me.ghost_src.iter().enumerate() {
            let src = *x.views.at(o as usize);
            let (lo, l) = (lo as usize, n + g);
            *v.pos.at_mut(l) = *src.pos.at(lo);
            *v.vel.at_mut(l) = *src.vel.at(lo);
            if RF {
                *v.omega.at_mut(l) = *src.omega.at(lo);
            }
        }
    }
}

/// The forces of step `step` on member `m`'s grains: pairs, walls, weight (the order of
/// [`Simulation::compute_forces`]); the first violations go to the member's slot.
fn forces<const PF: bool, const RF: bool, const G: bool>(
    x: &Ctx,
    m: usize,
    me: &mut Part,
    step: u64,
) {
    // SAFETY: shared reads of the simulation; no member writes it during this phase.
    let sim = unsafe { &*x.sim.0 };
    let nloc = me.pos.len();
    let v = unsafe { *x.views.at(m) };
    // SAFETY: this member's grains are read, not written, during this phase (the other members
    // read the owned ones too, for their ghosts, before the barrier that follows).
    let (pos, vel, omega) = unsafe {
        (
            v.pos.slice(0..nloc),
            v.vel.slice(0..nloc),
            v.omega.slice(0..nloc),
        )
    };
    me.force.fill([0.0; 3]);
    if RF {
        me.torque.fill([0.0; 3]);
    }
    let c = sim.grain_grain;
    let frac = sim.max_overlap_fraction;
    let ctx = PairCtx {
        c: &c,
        dt: sim.dt,
        frac,
        update: true,
        pos,
        vel,
        omega,
        radius: &me.radius,
        mass: &me.mass,
        pairs: &me.pairs,
        shifts: &me.shift,
    };
    let list = PairList {
        code: &me.code,
        table: &me.table,
        cut: &me.cut,
        consts: &me.consts,
        ids: &me.ids,
        key: me.key,
    };
    let mut found: Option<Found> = None;
    let mut max_ov = 0.0;
    pair_pass::<PF>(
        x.simd,
        &ctx,
        &list,
        false,
        &mut me.shear,
        (&mut me.force, &mut me.torque),
        &mut me.pass,
        &mut max_ov,
        &mut found,
    );
    let pair = found.map(|f| (me.gp[f.p] as usize, f.v));
    let mut wall_found = None;
    for (w, wall) in sim.walls.iter().enumerate() {
        if me.wall_cand[w].is_empty() {
            continue;
        }
        let (pw, vw) = wall.position(step, sim.dt);
        let law = WallLaw {
            c: wall.coeffs,
            pw,
            vw,
            sign: wall.sign,
            frac,
            dt: sim.dt,
            update: true,
        };
        let mut g = Grains {
            pos,
            vel,
            omega,
            radius: &me.radius,
            mass: &me.mass,
            force: &mut me.force,
            torque: &mut me.torque,
        };
        let (cand, r2, hist) = (&me.wall_cand[w], &me.wall_r2[w], &mut me.wall_hist[w]);
        let bad = part_wall(
            x.simd,
            wall,
            &law,
            &mut g,
            hist,
            cand,
            r2,
            &mut me.wall_touch,
        );
        if let Some((l, depth, rad)) = bad {
            if wall_found.is_none() {
                wall_found = Some((
                    (w, me.own[l] as usize),
                    Violation {
                        who: format!("grain {} and wall {}", me.ids[l], wall.name),
                        overlap: depth,
                        fraction: depth / rad,
                    },
                ));
            }
        }
    }
    if G {
        let n = me.own.len();
        add_weight(&mut me.force[..n], &me.weight);
    }
    // SAFETY: this member's slot; the others read it after the next barrier.
    let slot = unsafe { x.slots.at_mut(m) };
    slot.pair = pair;
    slot.wall = wall_found;
}

/// One wall on a member's candidates: [`wall_pass`] for the wall's friction and axis.
#[allow(clippy::too_many_arguments)]
fn part_wall(
    simd: Simd,
    wall: &Wall,
    law: &WallLaw,
    g: &mut Grains,
    hist: &mut [[f64; 3]],
    cand: &[u32],
    r2: &[f64],
    touch: &mut Vec<u32>,
) -> Option<(usize, f64, f64)> {
    match (wall.frictional, wall.axis) {
        (true, 0) => wall_pass::<true, 0>(simd, law, g, hist, cand, r2, touch, None),
        (true, 1) => wall_pass::<true, 1>(simd, law, g, hist, cand, r2, touch, None),
        (true, _) => wall_pass::<true, 2>(simd, law, g, hist, cand, r2, touch, None),
        (false, 0) => wall_pass::<false, 0>(simd, law, g, hist, cand, r2, touch, None),
        (false, 1) => wall_pass::<false, 1>(simd, law, g, hist, cand, r2, touch, None),
        (false, _) => wall_pass::<false, 2>(simd, law, g, hist, cand, r2, touch, None),
    }
}

/// The list rebuilt by the team at step `step` (see the module docs); false when the step
/// stops (an error or a violation, left for [`Simulation::advance_team`]).
fn rebuild<const PF: bool>(x: &Ctx, m: usize, me: &mut Part, step: u64) -> bool {
    let team = x.team;
    // forces and torques too: the finite-state check reads them, as it does on one thread
    write_back(x, m, me);
    {
        // SAFETY: this member's slot; member 0 reads it after the next barrier.
        let slot = unsafe { x.slots.at_mut(m) };
        slot.busy = std::mem::take(&mut me.busy);
        slot.owned = me.own.len();
    }
    team.barrier(m);
    if m == 0 {
        // SAFETY: the other members wait at the next barrier and hold no reference into the
        // simulation.
        let sim = unsafe { &mut *x.sim.0 };
        sim.step = step;
        let slot = unsafe { x.slots.at_mut(0) };
        match sim.check_finite() {
            Err(e) => {
                unsafe { x.end.at_mut(0).error = Some(e) };
                slot.stop = true;
            }
            Ok(()) => {
                sim.wrap();
                let geom = sim.geom;
                let g = sim.nl.bin(&sim.state.pos, &geom);
                unsafe { *x.grid.at_mut(0) = Some(g) };
                x.next_chunk.store(0, Ordering::Relaxed);
            }
        }
    }
    team.barrier(m);
    if unsafe { x.slots.at(0).stop } {
        return false;
    }
    {
        // SAFETY: shared reads of the list, the grid and the positions; each member writes
        // its own segment.
        let sim = unsafe { &*x.sim.0 };
        let grid = unsafe { x.grid.at(0) }.as_ref().expect("grid");
        let n = sim.state.len();
        let chunks = x.segs.len();
        loop {
            let c = x.next_chunk.fetch_add(1, Ordering::Relaxed);
            if c >= chunks {
                break;
            }
            // SAFETY: chunk `c` is this member's alone (claimed by the addition above)
            let seg = unsafe { x.segs.at_mut(c) };
            sim.nl.search(
                grid,
                &sim.state.pos,
                n * c / chunks..n * (c + 1) / chunks,
                seg,
            );
        }
    }
    team.barrier(m);
    if m == 0 {
        // SAFETY: as above: the others wait at the next barrier.
        let sim = unsafe { &mut *x.sim.0 };
        let segs = unsafe { x.segs.slice_mut(0..x.segs.len()) };
        sim.nl.install(&sim.state.pos, segs, true);
        sim.rebuild_wall_candidates();
        if sim.violation.is_some() {
            unsafe { x.slots.at_mut(0).stop = true };
        } else {
            if x.balance == Balance::Measured {
                // SAFETY: the slots were written before the first barrier of the rebuild;
                // member 0 alone writes the shares, the others waiting.
                let (owned, busy): (Vec<usize>, Vec<f64>) = (0..x.slots.len())
                    .map(|o| unsafe { (x.slots.at(o).owned, x.slots.at(o).busy) })
                    .unzip();
                let shares = unsafe { x.shares.slice_mut(0..x.shares.len()) };
                let new = measured_shares(shares, &owned, &busy);
                shares.copy_from_slice(&new);
            }
            split(x, sim);
        }
        unsafe { *x.globals.at_mut(0) = Globals::of(sim) };
    }
    team.barrier(m);
    if unsafe { x.slots.at(0).stop } {
        return false;
    }
    own(x, m, me);
    team.barrier(m);
    structure::<PF>(x, m, me);
    load(x, m, me);
    true
}

/// The parts built at the start of a job (the list changed since they were built).
fn build_parts<const PF: bool>(x: &Ctx, m: usize, me: &mut Part) {
    let team = x.team;
    if m == 0 {
        // SAFETY: the other members wait at the next barrier.
        let sim = unsafe { &mut *x.sim.0 };
        split(x, sim);
    }
    team.barrier(m);
    own(x, m, me);
    team.barrier(m);
    structure::<PF>(x, m, me);
    load(x, m, me);
}

/// Member 0: every grain's member, by recursive coordinate bisection of the positions.
fn split(x: &Ctx, sim: &Simulation) {
    let pos = &sim.state.pos;
    let mut idx: Vec<u32> = (0..pos.len() as u32).collect();
    // SAFETY: member 0 alone, the others waiting at a barrier.
    let owner = unsafe { x.owner.slice_mut(0..x.owner.len()) };
    let shares = unsafe { x.shares.slice(0..x.shares.len()) };
    bisect(pos, &mut idx, 0, shares, owner);
}

/// Grains `idx` to members `first..first + shares.len()`: cut across the longest extent, in
/// proportion to the shares of the members on each side (ties in grain order, so the split is
/// a function of the positions and the shares).
fn bisect(pos: &[[f64; 3]], idx: &mut [u32], first: usize, shares: &[f64], owner: &mut [u32]) {
    let count = shares.len();
    if count <= 1 || idx.len() <= 1 {
        for &k in idx.iter() {
            owner[k as usize] = first as u32;
        }
        return;
    }
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for &k in idx.iter() {
        let p = pos[k as usize];
        for a in 0..3 {
            if p[a].is_finite() {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
        }
    }
    let ext = |a: usize| if hi[a] >= lo[a] { hi[a] - lo[a] } else { 0.0 };
    let axis = (0..3)
        .max_by(|&a, &b| ext(a).total_cmp(&ext(b)).then(b.cmp(&a)))
        .unwrap_or(0);
    let left = count / 2;
    let (wl, wt) = (
        shares[..left].iter().sum::<f64>(),
        shares.iter().sum::<f64>(),
    );
    // the share of the left members (floored: equal shares give `len * left / count`)
    let cut = ((idx.len() as f64 * wl / wt + 1e-9).floor() as usize).clamp(1, idx.len() - 1);
    idx.select_nth_unstable_by(cut, |&a, &b| {
        pos[a as usize][axis]
            .total_cmp(&pos[b as usize][axis])
            .then(a.cmp(&b))
    });
    let (l, r) = idx.split_at_mut(cut);
    bisect(pos, l, first, &shares[..left], owner);
    bisect(pos, r, first + left, &shares[left..], owner);
}

/// Member `m`'s owned grains from the split, and their local indices for the others.
fn own(x: &Ctx, m: usize, me: &mut Part) {
    let n = x.owner.len();
    me.own.clear();
    if me.lmap.len() != n {
        me.lmap.clear();
        me.lmap.resize(n, u32::MAX);
    }
    for k in 0..n {
        // SAFETY: the split is read only now; each member writes the local index of its own
        // grains.
        if unsafe { *x.owner.at(k) } as usize == m {
            let l = me.own.len() as u32;
            unsafe { *x.loc.at_mut(k) = l };
            me.lmap[k] = l;
            me.own.push(k as u32);
        }
    }
}

/// Member `m`'s local list, ghosts and wall candidates from the list and the split.
fn structure<const PF: bool>(x: &Ctx, m: usize, me: &mut Part) {
    // SAFETY: shared reads; no member writes the simulation or the split now.
    let sim = unsafe { &*x.sim.0 };
    let nl = &sim.nl;
    let owner = unsafe { x.owner.slice(0..x.owner.len()) };
    let (radius, mass) = (&sim.state.radius, &sim.state.mass);
    let nown = me.own.len() as u32;
    me.ghost.clear();
    me.ghost_src.clear();
    me.pairs.clear();
    me.shift.clear();
    me.code.clear();
    me.cut.clear();
    me.consts.clear();
    me.gp.clear();
    me.writes.clear();
    let m32 = m as u32;
    for (p, &[i, j]) in nl.pairs.iter().enumerate() {
        let (oi, oj) = (owner[i as usize], owner[j as usize]);
        if oi != m32 && oj != m32 {
            continue;
        }
        let mut local = |k: u32| {
            let l = &mut me.lmap[k as usize];
            if *l == u32::MAX {
                *l = nown + me.ghost.len() as u32;
                me.ghost.push(k);
            }
            *l
        };
        let (li, lj) = (local(i), local(j));
        if oi == m32 {
            me.writes.push(me.pairs.len() as u32);
        }
        me.pairs.push([li, lj]);
        me.shift.push(nl.shift[p]);
        me.code.push(nl.shift_code[p]);
        me.gp.push(p as u32);
        let radsum = radius[i as usize] + radius[j as usize];
        me.cut.push(radsum * radsum);
        if PF {
            me.consts.push(pair_consts(radius, mass, [i, j]));
        }
    }
    for &k in &me.ghost {
        // SAFETY: every member wrote its local indices before the last barrier.
        let lo = unsafe { *x.loc.at(k as usize) };
        me.ghost_src.push((owner[k as usize], lo));
    }
    me.table = nl.shift_table;
    let nw = sim.walls.len();
    me.wall_cand.resize(nw, Vec::new());
    me.wall_r2.resize(nw, Vec::new());
    me.wall_hist.resize(nw, Vec::new());
    for w in 0..nw {
        let (cand, r2) = (&mut me.wall_cand[w], &mut me.wall_r2[w]);
        cand.clear();
        r2.clear();
        for (&k, &rr) in sim.wall_cache.cand[w]
            .iter()
            .zip(&sim.wall_cache.cand_r2[w])
        {
            if owner[k as usize] == m32 {
                cand.push(me.lmap[k as usize]);
                r2.push(rr);
            }
        }
    }
    for &k in me.own.iter().chain(&me.ghost) {
        me.lmap[k as usize] = u32::MAX;
    }
    me.key = nl.rebuilds;
}

/// Member `m`'s local copies from the simulation (at the start of a job and after a rebuild),
/// and its view for the others.
fn load(x: &Ctx, m: usize, me: &mut Part) {
    // SAFETY: shared reads; no member writes the simulation now.
    let sim = unsafe { &*x.sim.0 };
    let s = &sim.state;
    let nloc = me.own.len() + me.ghost.len();
    for v in [
        &mut me.pos,
        &mut me.vel,
        &mut me.omega,
        &mut me.force,
        &mut me.torque,
    ] {
        v.resize(nloc, [0.0; 3]);
    }
    me.radius.resize(nloc, 0.0);
    me.mass.resize(nloc, 0.0);
    me.ids.resize(nloc, 0);
    for (l, &k) in me.own.iter().chain(&me.ghost).enumerate() {
        let k = k as usize;
        me.pos[l] = s.pos[k];
        me.vel[l] = s.vel[k];
        me.omega[l] = s.omega[k];
        me.force[l] = s.force[k];
        me.torque[l] = s.torque[k];
        me.radius[l] = s.radius[k];
        me.mass[l] = s.mass[k];
        me.ids[l] = s.id[k];
    }
    let g = sim.gravity;
    me.dtfm3.clear();
    me.dtirot.clear();
    me.weight.clear();
    me.xref.clear();
    for &k in &me.own {
        let k = k as usize;
        me.dtfm3
            .extend_from_slice(&sim.kick.dtfm3[3 * k..3 * k + 3]);
        me.dtirot.push(sim.kick.dtirot[k]);
        let mk = s.mass[k];
        me.weight
            .extend_from_slice(&[mk * g[0], mk * g[1], mk * g[2]]);
        me.xref.push(sim.nl.xref[k]);
    }
    me.shear.clear();
    if sim.nl.history {
        me.shear
            .extend(me.gp.iter().map(|&p| sim.nl.shear[p as usize]));
    }
    for (w, wall) in sim.walls.iter().enumerate() {
        let h = &mut me.wall_hist[w];
        h.clear();
        if wall.frictional {
            h.extend(me.own.iter().map(|&k| wall.history[k as usize]));
        }
    }
    // the histories came from the simulation: the pairs touching before are unknown
    me.pass.touch_prev_key = None;
    // SAFETY: this member's view; the others read it after a later barrier.
    unsafe {
        *x.views.at_mut(m) = View {
            pos: Raw::new(&mut me.pos),
            vel: Raw::new(&mut me.vel),
            omega: Raw::new(&mut me.omega),
        }
    };
}

/// Member `m`'s owned grains (forces and torques included), the histories it writes and its
/// wall histories back into the simulation.
fn write_back(x: &Ctx, m: usize, me: &mut Part) {
    // SAFETY: each member writes its own grains and pairs (`writes`: those whose first grain it
    // owns, each pair once); nobody reads them during this phase.
    unsafe {
        let g = *x.globals.at(0);
        let v = *x.views.at(m);
        for (l, &k) in me.own.iter().enumerate() {
            let k = k as usize;
            *g.pos.at_mut(k) = *v.pos.at(l);
            *g.vel.at_mut(k) = *v.vel.at(l);
            *g.omega.at_mut(k) = *v.omega.at(l);
            *g.force.at_mut(k) = me.force[l];
            *g.torque.at_mut(k) = me.torque[l];
        }
        if !me.shear.is_empty() {
            for &q in &me.writes {
                *g.shear.at_mut(me.gp[q as usize] as usize) = me.shear[q as usize];
            }
        }
        for (w, h) in me.wall_hist.iter().enumerate() {
            if h.is_empty() {
                continue;
            }
            let dst = *x.wall_hist.at(w);
            for (l, &k) in me.own.iter().enumerate() {
                *dst.at_mut(k as usize) = h[l];
            }
        }
    }
    let _ = m;
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &[f64], b: &[f64]) -> bool {
        a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12)
    }

    #[test]
    fn equal_speeds_keep_equal_shares() {
        let s = measured_shares(&[0.5, 0.5], &[1300, 1300], &[0.01, 0.01]);
        assert!(close(&s, &[0.5, 0.5]), "{s:?}");
    }

    #[test]
    fn a_slower_member_gets_fewer_grains_halfway_at_each_rebuild() {
        // member 1 took twice as long for the same grains: speeds 2:1, target 2/3 and 1/3
        let s = measured_shares(&[0.5, 0.5], &[1000, 1000], &[0.01, 0.02]);
        assert!(
            close(&s, &[0.5 * (0.5 + 2.0 / 3.0), 0.5 * (0.5 + 1.0 / 3.0)]),
            "{s:?}"
        );
        // at the target already: unchanged
        let t = measured_shares(&[2.0 / 3.0, 1.0 / 3.0], &[2000, 1000], &[0.01, 0.01]);
        assert!(close(&t, &[2.0 / 3.0, 1.0 / 3.0]), "{t:?}");
    }

    #[test]
    fn shares_stay_within_the_range_and_sum_to_one() {
        // member 1 a hundred times slower, again and again
        let mut s = vec![0.5, 0.5];
        for _ in 0..50 {
            let owned: Vec<usize> = s.iter().map(|f| (f * 2600.0) as usize).collect();
            let busy: Vec<f64> = owned
                .iter()
                .zip([1.0, 100.0])
                .map(|(&n, k)| n as f64 * k * 1e-6)
                .collect();
            s = measured_shares(&s, &owned, &busy);
        }
        let sum: f64 = s.iter().sum();
        assert!((sum - 1.0).abs() < 1e-12, "{s:?}");
        // clamped at 1 / (SHARE_RANGE P) = 0.25, then renormalised with the other below 1
        assert!(s[1] >= 0.2 && s[1] <= 0.25, "{s:?}");
        assert!(s[0] > 0.75, "{s:?}");
    }

    #[test]
    fn short_or_empty_spans_leave_the_shares() {
        let old = [0.6, 0.4];
        assert_eq!(measured_shares(&old, &[10, 10], &[1e-6, 1e-2]), old);
        assert_eq!(measured_shares(&old, &[0, 10], &[1e-2, 1e-2]), old);
        assert_eq!(measured_shares(&old, &[10, 10], &[f64::NAN, 1e-2]), old);
    }

    #[test]
    fn fixed_shares_are_normalised_and_bad_ones_replaced() {
        assert!(close(&normalised(&[3.0, 1.0], 2), &[0.75, 0.25]));
        // too few, a negative and a NaN share: each taken as 1/P before the scaling
        assert!(close(&normalised(&[0.5], 2), &[0.5, 0.5]));
        assert!(close(&normalised(&[-1.0, 0.5], 2), &[0.5, 0.5]));
        let third = 1.0 / 3.0;
        let t = third + 2.0;
        assert!(close(
            &normalised(&[f64::NAN, 1.5, 0.5], 3),
            &[third / t, 1.5 / t, 0.5 / t]
        ));
    }

    #[test]
    fn bisection_follows_the_shares() {
        let pos: Vec<[f64; 3]> = (0..1000).map(|k| [k as f64, 0.0, 0.0]).collect();
        let count = |shares: &[f64]| {
            let mut idx: Vec<u32> = (0..1000).collect();
            let mut owner = vec![0u32; 1000];
            bisect(&pos, &mut idx, 0, shares, &mut owner);
            (0..shares.len())
                .map(|m| owner.iter().filter(|&&o| o as usize == m).count())
                .collect::<Vec<_>>()
        };
        assert_eq!(count(&equal_shares(2)), [500, 500]);
        assert_eq!(count(&equal_shares(3)), [333, 333, 334]);
        assert_eq!(count(&[0.8, 0.2]), [800, 200]);
        assert_eq!(count(&[0.1, 0.2, 0.3, 0.4]), [100, 200, 300, 400]);
        // the members' grains are contiguous along the longest extent
        let mut idx: Vec<u32> = (0..1000).collect();
        let mut owner = vec![0u32; 1000];
        bisect(&pos, &mut idx, 0, &[0.25, 0.75], &mut owner);
        assert!(owner[..250].iter().all(|&o| o == 0) && owner[250..].iter().all(|&o| o == 1));
    }
}
