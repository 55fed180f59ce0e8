//! The grain-grain pair pass ([`pair_pass`]: a touch pass compacting the touching pairs, then
//! the contact law on them, four at a time through the lane kernels with friction) and its
//! kernels. The single-thread engine runs it on the whole state and list; each member of the
//! threaded engine (`threaded.rs`) on its part's local copy, whose list holds the same pairs in
//! the same order for every grain it owns, so every grain sums the same terms in the same order
//! and the results are the same bits whatever the thread count.

use super::simd::{from_fn4, lanes_phase2_dispatch, map4, touch_pass_dispatch};
use super::{lanes, Simd, Simulation, Violation};
use crate::model::contact::{hertz_history, Coeffs};

impl Simulation {
    /// `(R_i + R_j)^2` and [`pair_consts`] of every listed pair, recomputed after each
    /// rebuild of the list.
    pub(super) fn refresh_pair_cut(&mut self) {
        let nl = &self.nl;
        // the constants are kept only for frictional pairs; a friction switched on since the
        // last refresh (a public field) must not find them missing
        let consts_ok =
            !self.effects.pair_friction || self.pair_cache.consts.len() == nl.pairs.len();
        if self.pair_cache.rebuild == Some(nl.rebuilds)
            && self.pair_cache.cut.len() == nl.pairs.len()
            && consts_ok
        {
            return;
        }
        let r = &self.state.radius;
        self.pair_cache.cut.clear();
        self.pair_cache.cut.extend(nl.pairs.iter().map(|&[i, j]| {
            let radsum = r[i as usize] + r[j as usize];
            radsum * radsum
        }));
        self.pair_cache.consts.clear();
        if self.effects.pair_friction {
            let m = &self.state.mass;
            self.pair_cache
                .consts
                .extend(nl.pairs.iter().map(|&pr| pair_consts(r, m, pr)));
        }
        self.pair_cache.rebuild = Some(nl.rebuilds);
    }

    /// The grain-grain forces of every listed pair on the whole state ([`pair_pass`]).
    pub(super) fn pair_forces_direct<const PF: bool>(&mut self, update: bool) {
        self.refresh_pair_cut();
        let c = self.grain_grain;
        let record = self.records.needs.records();
        let s = &mut self.state;
        let nl = &mut self.nl;
        let ctx = PairCtx {
            c: &c,
            dt: self.dt,
            frac: self.max_overlap_fraction,
            update,
            pos: &s.pos,
            vel: &s.vel,
            omega: &s.omega,
            radius: &s.radius,
            mass: &s.mass,
            pairs: &nl.pairs,
            shifts: &nl.shift,
        };
        let list = PairList {
            code: &nl.shift_code,
            table: &nl.shift_table,
            cut: &self.pair_cache.cut,
            consts: &self.pair_cache.consts,
            ids: &s.id,
            key: nl.rebuilds,
        };
        let mut max_ov = self.records.max_overlap;
        let mut found = None;
        pair_pass::<PF>(
            self.exec.simd,
            &ctx,
            &list,
            record,
            &mut nl.shear,
            (&mut s.force, &mut s.torque),
            &mut self.pair_cache.pass,
            &mut max_ov,
            &mut found,
        );
        if let Some(f) = found {
            self.violation.get_or_insert(f.v);
        }
        self.records.max_overlap = max_ov;
    }
}

/// The first overlap violation a pair pass found, and the pair (its index in the pass's list).
pub(super) struct Found {
    pub(super) p: usize,
    pub(super) v: Violation,
}

/// What a pair pass reads besides [`PairCtx`]: the periodic shifts as codes into the list's
/// table, `(R_i + R_j)^2` and [`pair_consts`] per pair, the grains' ids (for messages) and the
/// key of the list (the rebuild count), which tells whether the touching pairs the pass
/// remembers belong to it.
pub(super) struct PairList<'a> {
    pub(super) code: &'a [u8],
    pub(super) table: &'a [[f64; 3]; 32],
    pub(super) cut: &'a [f64],
    pub(super) consts: &'a [[f64; 4]],
    pub(super) ids: &'a [u32],
    pub(super) key: u64,
}

/// What a pair pass keeps from one evaluation to the next.
#[derive(Default)]
pub(super) struct PassCache {
    /// Touching pairs of the current evaluation.
    pub(super) touch: Vec<u32>,
    /// Per grain, the force and the torque of the frictional pair lanes, `[x, y, z, 0]` (N,
    /// N m): one vector addition a grain and pair instead of three.
    pub(super) lane_sums: Vec<LaneSum>,
    /// Pairs touching in the last evaluation, and the list (key, length) they refer to.
    pub(super) touch_prev: Vec<u32>,
    pub(super) touch_prev_key: Option<(u64, usize)>,
}

impl PassCache {
    /// Bytes held.
    pub(super) fn bytes(&self) -> usize {
        (self.touch.capacity() + self.touch_prev.capacity()) * 4 + self.lane_sums.capacity() * 64
    }
}

/// The forces of every pair of a list on the grains of `ctx` (added to `force` and `torque`,
/// which hold zero or earlier terms), the histories in `shear` (one per pair) updated.
///
/// Phase 1: the touch test of every pair, the touching ones compacted in list order. Every
/// evaluation leaves a zero history on each pair not touching, so when the last evaluation ran
/// on the same list, only the pairs it found touching can hold a history to clear; otherwise
/// every pair's history is checked. Phase 2: the contact law on the touching pairs, in list
/// order (the pairs left out add nothing, so every grain sums the same terms in the same order
/// as a single pass); with friction, four pairs at a time through the lane kernel, the rest one
/// by one. The first overlap violation in list order goes to `found` (if empty), the largest
/// overlap over the smaller radius to `max_ov` (with `record`).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn pair_pass<const PF: bool>(
    simd: Simd,
    ctx: &PairCtx,
    list: &PairList,
    record: bool,
    shear: &mut [[f64; 3]],
    (force, torque): (&mut [[f64; 3]], &mut [[f64; 3]]),
    cache: &mut PassCache,
    max_ov: &mut f64,
    found: &mut Option<Found>,
) {
    let np = ctx.pairs.len();
    let tracked = PF && cache.touch_prev_key == Some((list.key, np));
    let geo = TouchGeom {
        pos: ctx.pos,
        pairs: ctx.pairs,
        cut: list.cut,
        code: list.code,
        table: list.table,
    };
    if cache.touch.len() < np {
        cache.touch.resize(np, 0);
    }
    let n = if PF && !tracked {
        touch_pass_dispatch::<true>(simd, &geo, shear, &mut cache.touch)
    } else {
        touch_pass_dispatch::<false>(simd, &geo, &mut [], &mut cache.touch)
    };
    let touching = &cache.touch[..n];
    if tracked {
        // the pairs touching in the last evaluation and not now (both lists sorted)
        let mut b = 0usize;
        for &p in &cache.touch_prev {
            while b < touching.len() && touching[b] < p {
                b += 1;
            }
            if b < touching.len() && touching[b] == p {
                continue;
            }
            let sh = &mut shear[p as usize];
            if *sh != [0.0; 3] {
                *sh = [0.0; 3];
            }
        }
    }
    let mut dummy = [0.0; 3];
    let shear_all = &mut shear[..];
    let rest = if PF {
        // the four-component sums when they pay (see `LANE_SUMS_MAX_GRAINS`), all zero
        // between evaluations (`lanes_phase2` leaves them so)
        let sums = if force.len() <= LANE_SUMS_MAX_GRAINS && touching.len() >= lanes::LANES {
            if cache.lane_sums.len() != force.len() {
                cache.lane_sums.clear();
                cache.lane_sums.resize(force.len(), LaneSum::default());
            }
            Some(&mut cache.lane_sums[..])
        } else {
            None
        };
        let done = lanes_phase2_dispatch(
            simd,
            ctx,
            list.consts,
            touching,
            shear_all,
            (force, torque, sums),
            record,
            max_ov,
            found,
            list.ids,
        );
        &touching[done..]
    } else {
        touching
    };
    for &p in rest {
        let p = p as usize;
        let (del, rsq, _) = pair_geometry(ctx, p);
        let shear = if PF { &mut shear_all[p] } else { &mut dummy };
        let (o, overlap, rmin) = pair_contact::<PF>(ctx, p, del, rsq, shear);
        add_pair::<PF>(
            ctx,
            p,
            o.f,
            o.tcross,
            (overlap, rmin),
            force,
            torque,
            (record, max_ov),
            found,
            list.ids,
        );
    }
    if PF {
        cache.touch_prev.clear();
        cache.touch_prev.extend_from_slice(touching);
        cache.touch_prev_key = Some((list.key, np));
    }
}

pub(super) struct PairCtx<'a> {
    pub(super) c: &'a Coeffs,
    pub(super) dt: f64,
    pub(super) frac: f64,
    pub(super) update: bool,
    pub(super) pos: &'a [[f64; 3]],
    pub(super) vel: &'a [[f64; 3]],
    pub(super) omega: &'a [[f64; 3]],
    pub(super) radius: &'a [f64],
    pub(super) mass: &'a [f64],
    pub(super) pairs: &'a [[u32; 2]],
    pub(super) shifts: &'a [[f64; 3]],
}

/// `del = x_i - (x_j + shift)`, `rsq = |del|^2` and `R_i + R_j` of listed pair `p`.
#[inline(always)]
pub(super) fn pair_geometry(x: &PairCtx, p: usize) -> ([f64; 3], f64, f64) {
    let [i, j] = x.pairs[p];
    let (i, j) = (i as usize, j as usize);
    let sh = x.shifts[p];
    let (xi, xj) = (x.pos[i], x.pos[j]);
    let del = [
        xi[0] - (xj[0] + sh[0]),
        xi[1] - (xj[1] + sh[1]),
        xi[2] - (xj[2] + sh[2]),
    ];
    let rsq = del[0] * del[0] + del[1] * del[1] + del[2] * del[2];
    (del, rsq, x.radius[i] + x.radius[j])
}

/// What the touch test reads: positions, pairs, `(R_i + R_j)^2` per pair and the periodic
/// shifts as codes into a table of the very shift vectors of the list.
pub(super) struct TouchGeom<'a> {
    pub(super) pos: &'a [[f64; 3]],
    pub(super) pairs: &'a [[u32; 2]],
    pub(super) cut: &'a [f64],
    pub(super) code: &'a [u8],
    pub(super) table: &'a [[f64; 3]; 32],
}

/// [`touch_pass_dispatch`] on the pairs from `first` on, the first `n` touching ones being
/// already in `buf`; returns the new count.
#[inline(never)]
pub(super) fn touch_pass<const CHECK: bool>(
    g: &TouchGeom,
    shear: &mut [[f64; 3]],
    buf: &mut [u32],
    first: usize,
    mut n: usize,
) -> usize {
    let np = g.pairs.len();
    let pos = g.pos;
    let out = &mut buf[..np];
    let geom = g
        .pairs
        .iter()
        .zip(g.code)
        .zip(g.cut)
        .enumerate()
        .skip(first);
    for (p, ((pr, &code), &cut)) in geom {
        let (xi, xj) = (pos[pr[0] as usize], pos[pr[1] as usize]);
        let sh = &g.table[code as usize & 31];
        let del = [
            xi[0] - (xj[0] + sh[0]),
            xi[1] - (xj[1] + sh[1]),
            xi[2] - (xj[2] + sh[2]),
        ];
        let rsq = del[0] * del[0] + del[1] * del[1] + del[2] * del[2];
        // the negated test keeps a NaN distance on the contact path, as a single pass would
        let touch = !(rsq >= cut);
        out[n] = p as u32;
        n += touch as usize;
        if CHECK {
            clear_if_apart(&mut shear[p], touch);
        }
    }
    n
}

/// Zero a pair's history when it does not touch: `s != [0.0; 3]` on the bits (some component
/// neither +0 nor -0, NaN included), masked out when touching: a single, rarely taken branch
/// (the opaque mask keeps the compiler from splitting it into an unpredictable branch on
/// `touch`).
#[inline(always)]
pub(super) fn clear_if_apart(s: &mut [f64; 3], touch: bool) {
    let bits = (s[0].to_bits() | s[1].to_bits() | s[2].to_bits()) << 1;
    let mask = std::hint::black_box((touch as u64).wrapping_sub(1));
    if bits & mask != 0 {
        *s = [0.0; 3];
    }
}

/// The contact law on touching pair `p` with its `del` and `rsq` from [`pair_geometry`]: the
/// contact output, the overlap and the smaller radius.
#[inline(always)]
pub(super) fn pair_contact<const PF: bool>(
    x: &PairCtx,
    p: usize,
    del: [f64; 3],
    rsq: f64,
    shear: &mut [f64; 3],
) -> (crate::model::contact::ContactOut, f64, f64) {
    let [i, j] = x.pairs[p];
    let (i, j) = (i as usize, j as usize);
    let (radi, radj) = (x.radius[i], x.radius[j]);
    let radsum = radi + radj;
    let r = rsq.sqrt();
    let overlap = radsum - r;
    let polyhertz = (overlap * radi * radj / radsum).sqrt();
    let (mi, mj) = (x.mass[i], x.mass[j]);
    let meff = mi * mj / (mi + mj);
    let (vi, vj) = (x.vel[i], x.vel[j]);
    let vr = [vi[0] - vj[0], vi[1] - vj[1], vi[2] - vj[2]];
    let wsum = if PF {
        let (wi, wj) = (x.omega[i], x.omega[j]);
        [
            radi * wi[0] + radj * wj[0],
            radi * wi[1] + radj * wj[1],
            radi * wi[2] + radj * wj[2],
        ]
    } else {
        [0.0; 3]
    };
    let o = hertz_history::<PF, false>(
        x.c, del, rsq, r, overlap, polyhertz, meff, vr, wsum, shear, x.dt, x.update,
    );
    (o, overlap, radi.min(radj))
}

/// One evaluated pair `p` of the single-thread path, scalar or lane: the overlap violation
/// (the first in list order is kept) and the largest overlap noted, then the force `f` added to
/// grain i and taken from grain j and, with friction, the torques `-R (del / r) x F_t` from
/// `tcross` -- the same operations in the same order whichever kernel evaluated the pair.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn add_pair<const PF: bool>(
    ctx: &PairCtx,
    p: usize,
    f: [f64; 3],
    tcross: [f64; 3],
    (overlap, rmin): (f64, f64),
    force: &mut [[f64; 3]],
    torque: &mut [[f64; 3]],
    (record, max_ov): (bool, &mut f64),
    found: &mut Option<Found>,
    ids: &[u32],
) {
    let [i, j] = ctx.pairs[p];
    let (i, j) = (i as usize, j as usize);
    if overlap > ctx.frac * rmin {
        note_violation(found, ids, p, [i, j], overlap, rmin);
    }
    if record {
        *max_ov = max_ov.max(overlap / rmin);
    }
    // the radii are read only for the torques (a frictionless run does not load them)
    let rad = if PF {
        (ctx.radius[i], ctx.radius[j])
    } else {
        (0.0, 0.0)
    };
    scatter_pair::<PF>(force, torque, [i, j], f, tcross, rad);
}

/// The force `f` added to grain i and taken from grain j and, with `PF` (friction), the
/// torques `-R_i tcross` and `-R_j tcross` (`tcross = (del / r) x F_t`): where a pair's
/// result reaches the grains on the scalar paths; the single-thread lanes do the same
/// operations on four-component sums ([`lanes_phase2`]).
#[inline(always)]
pub(super) fn scatter_pair<const PF: bool>(
    force: &mut [[f64; 3]],
    torque: &mut [[f64; 3]],
    [i, j]: [usize; 2],
    f: [f64; 3],
    tcross: [f64; 3],
    (radi, radj): (f64, f64),
) {
    let fi = &mut force[i];
    fi[0] += f[0];
    fi[1] += f[1];
    fi[2] += f[2];
    let fj = &mut force[j];
    fj[0] -= f[0];
    fj[1] -= f[1];
    fj[2] -= f[2];
    if PF {
        let ti = &mut torque[i];
        ti[0] -= radi * tcross[0];
        ti[1] -= radi * tcross[1];
        ti[2] -= radi * tcross[2];
        let tj = &mut torque[j];
        tj[0] -= radj * tcross[0];
        tj[1] -= radj * tcross[1];
        tj[2] -= radj * tcross[2];
    }
}

/// What the frictional pair lanes add to: the grains' forces and torques, both zero on entry
/// when there are four-component sums (one of each per grain, zero on entry and on return).
pub(super) type Sums<'a> = (
    &'a mut [[f64; 3]],
    &'a mut [[f64; 3]],
    Option<&'a mut [LaneSum]>,
);

/// The pair lanes sum into [`LaneSum`]s up to this many grains (their sums, 64 bytes a grain,
/// then fit in 128 KiB) and straight into the grains' forces and torques above it: a
/// performance choice, the bits being the same either way. Measured on 2026-12-24
/// (`bench_engine --child SCENE,no_observables,T`, alternating runs, medians): with the sums,
/// the 60-grain quasi2d_random 1.01-1.04x and the 60-grain ordered BL packing 1.09x faster, the
/// 1440-grain 24-module packing 1.06x faster, the 2600-grain cubic3d 1.03x slower (the pass
/// that hands the sums to the grains costs more there than the vector additions save).
pub(super) const LANE_SUMS_MAX_GRAINS: usize = 2048;

/// One grain's `[force, torque]` sums of the pair lanes, `[x, y, z, 0]` each (N, N m), on one
/// 64-byte cache line.
#[derive(Debug, Clone, Copy, Default)]
#[repr(C, align(64))]
pub(super) struct LaneSum([[f64; 4]; 2]);

/// Phase 2 of the single-thread frictional pair path on the touching pairs in groups of
/// [`lanes::LANES`] ([`lanes_batches`]): histories written back, overlap violations and the
/// largest overlap noted, and the forces and torques added pair by pair in list order, exactly
/// as the scalar loop ([`add_pair`]) does; with four-component sums ([`Sums`]) to one
/// `[x, y, z, 0]` sum of each per grain (one vector addition instead of three scalar ones),
/// which then becomes the grain's force and torque: those are zero on entry and the lanes'
/// terms come first, so each grain sums the same terms in the same order (`0 + a = a` for
/// every sum `a`, a force sum never being -0). The four-component sums are zero again on
/// return. `consts` holds per listed pair
/// `[R_i, R_j, m_eff, min(R_i, R_j)]` ([`pair_consts`]). Returns how many leading pairs it
/// handled (a multiple of [`lanes::LANES`]); the caller does the rest.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn lanes_phase2(
    ctx: &PairCtx,
    consts: &[[f64; 4]],
    touching: &[u32],
    shear_all: &mut [[f64; 3]],
    sums: Sums,
    record: bool,
    max_ov: &mut f64,
    found: &mut Option<Found>,
    ids: &[u32],
) -> usize {
    let n = ctx.pos.len();
    let (force, torque, acc) = sums;
    let (force, torque) = (&mut force[..n], &mut torque[..n]);
    let note = Note {
        frac: ctx.frac,
        record,
        max_ov,
        found,
        ids,
    };
    let Some(acc) = acc else {
        let mut to = ToGrains {
            note,
            force,
            torque,
        };
        return lanes_batches(ctx, consts, touching, shear_all, 0, &mut to);
    };
    let acc = &mut acc[..n];
    let done = lanes_batches(
        ctx,
        consts,
        touching,
        shear_all,
        0,
        &mut ToSums {
            note,
            acc: &mut *acc,
        },
    );
    // the sums to the grains (every grain's force and torque are still zero here: the lanes
    // come first), and back to zero for the next evaluation
    for ((f, t), a) in force.iter_mut().zip(torque.iter_mut()).zip(acc.iter_mut()) {
        let s = &a.0;
        *f = [s[0][0], s[0][1], s[0][2]];
        *t = [s[1][0], s[1][1], s[1][2]];
        *a = LaneSum::default();
    }
    done
}

/// Where [`lanes_batches`] hands each evaluated pair, pair by pair in list order. A trait
/// with an `#[inline(always)]` method rather than a closure: a closure's body is a function of
/// its own that the compiler may leave as a call (it did on the path without four-component
/// sums once [`pair_pass`] was shared with the threaded members: 14 % of a cubic3d run in
/// that call), while this is inlined into each caller, the AVX2 entry point included.
pub(super) trait Emit {
    fn emit(&mut self, p: usize, ij: [usize; 2], o: &LaneOut);
}

/// The violation and overlap bookkeeping of [`add_pair`] on a lane result, shared by
/// [`ToGrains`] and [`ToSums`] (inlined into both: a shared closure for it was measured 1.035x
/// slower on the ordered BL packing, 9 alternating
/// `bench_engine --child quasi2d_ordered_bl,no_observables,2` runs).
struct Note<'a> {
    frac: f64,
    record: bool,
    max_ov: &'a mut f64,
    found: &'a mut Option<Found>,
    ids: &'a [u32],
}

impl Note<'_> {
    #[inline(always)]
    fn note(&mut self, p: usize, [i, j]: [usize; 2], o: &LaneOut) {
        if o.overlap > self.frac * o.rmin {
            note_violation(self.found, self.ids, p, [i, j], o.overlap, o.rmin);
        }
        if self.record {
            *self.max_ov = self.max_ov.max(o.overlap / o.rmin);
        }
    }
}

/// Lane results straight into the grains' forces and torques ([`scatter_pair`]).
struct ToGrains<'a> {
    note: Note<'a>,
    force: &'a mut [[f64; 3]],
    torque: &'a mut [[f64; 3]],
}

impl Emit for ToGrains<'_> {
    #[inline(always)]
    fn emit(&mut self, p: usize, [i, j]: [usize; 2], o: &LaneOut) {
        self.note.note(p, [i, j], o);
        scatter_pair::<true>(
            self.force,
            self.torque,
            [i, j],
            o.f,
            o.tcross,
            (o.radi, o.radj),
        );
    }
}

/// Lane results into the four-component sums ([`LaneSum`]): the operations of
/// [`scatter_pair`] on x, y, z and a fourth component that stays zero.
struct ToSums<'a> {
    note: Note<'a>,
    acc: &'a mut [LaneSum],
}

impl Emit for ToSums<'_> {
    #[inline(always)]
    fn emit(&mut self, p: usize, [i, j]: [usize; 2], o: &LaneOut) {
        self.note.note(p, [i, j], o);
        let f = [o.f[0], o.f[1], o.f[2], 0.0];
        let tc = [o.tcross[0], o.tcross[1], o.tcross[2], 0.0];
        let ai = &mut self.acc[i].0;
        for c in 0..4 {
            ai[0][c] += f[c];
        }
        for c in 0..4 {
            ai[1][c] -= o.radi * tc[c];
        }
        let aj = &mut self.acc[j].0;
        for c in 0..4 {
            aj[0][c] -= f[c];
        }
        for c in 0..4 {
            aj[1][c] -= o.radj * tc[c];
        }
    }
}

/// One pair's result out of [`lanes_batches`].
pub(super) struct LaneOut {
    /// Force on grain i, N, and `(del / r) x F_t`, N.
    pub(super) f: [f64; 3],
    pub(super) tcross: [f64; 3],
    /// Overlap, m, and `min(R_i, R_j)`, `R_i`, `R_j`, m.
    pub(super) overlap: f64,
    pub(super) rmin: f64,
    pub(super) radi: f64,
    pub(super) radj: f64,
}

/// The frictional contact law ([`lanes::hertz_history_x4`]) on the touching pairs in groups of
/// [`lanes::LANES`]: the updated histories written back (`shear[p - base]` is pair `p`'s), then
/// `emit.emit(p, [i, j], result)` called pair by pair in list order. Returns how many leading pairs
/// it handled (a multiple of [`lanes::LANES`]).
#[inline(always)]
pub(super) fn lanes_batches(
    ctx: &PairCtx,
    consts: &[[f64; 4]],
    touching: &[u32],
    shear: &mut [[f64; 3]],
    base: usize,
    emit: &mut impl Emit,
) -> usize {
    use lanes::{hertz_history_x4, PairsIn, LANES};
    // every per-grain array cut to the grain count and every per-pair one to the pair count,
    // so that one bounds test per index covers all of them
    let n = ctx.pos.len();
    let (pos, vel, omega) = (&ctx.pos[..n], &ctx.vel[..n], &ctx.omega[..n]);
    let np = ctx.pairs.len();
    let (pairs, shifts, consts) = (&ctx.pairs[..np], &ctx.shifts[..np], &consts[..np]);
    let chunks = touching.chunks_exact(LANES);
    let done = touching.len() - chunks.remainder().len();
    for q in chunks {
        let p: [usize; LANES] = [q[0] as usize, q[1] as usize, q[2] as usize, q[3] as usize];
        let ij: [[usize; 2]; LANES] = map4(p, |p| {
            let [i, j] = pairs[p];
            [i as usize, j as usize]
        });
        // `x_i - (x_j + shift)`, as in `pair_geometry`
        let del3: [[f64; 3]; LANES] = from_fn4(|l| {
            let (xi, xj, sh) = (pos[ij[l][0]], pos[ij[l][1]], shifts[p[l]]);
            [
                xi[0] - (xj[0] + sh[0]),
                xi[1] - (xj[1] + sh[1]),
                xi[2] - (xj[2] + sh[2]),
            ]
        });
        let k: [[f64; 4]; LANES] = map4(p, |p| consts[p]);
        let comp = |a: &[[f64; 3]; LANES], c: usize| [a[0][c], a[1][c], a[2][c], a[3][c]];
        let per3 = |a: [[f64; 3]; LANES]| [comp(&a, 0), comp(&a, 1), comp(&a, 2)];
        let kc = |c: usize| [k[0][c], k[1][c], k[2][c], k[3][c]];
        let inp = PairsIn {
            del: per3(del3),
            vi: per3(map4(ij, |ij| vel[ij[0]])),
            vj: per3(map4(ij, |ij| vel[ij[1]])),
            wi: per3(map4(ij, |ij| omega[ij[0]])),
            wj: per3(map4(ij, |ij| omega[ij[1]])),
            shear: per3(map4(p, |p| shear[p - base])),
            radi: kc(0),
            radj: kc(1),
            meff: kc(2),
            rmin: kc(3),
        };
        let o = hertz_history_x4(ctx.c, &inp, ctx.dt, ctx.update);
        for l in 0..LANES {
            shear[p[l] - base] = [o.shear[0][l], o.shear[1][l], o.shear[2][l]];
        }
        for l in 0..LANES {
            let out = LaneOut {
                f: [o.f[0][l], o.f[1][l], o.f[2][l]],
                tcross: [o.tcross[0][l], o.tcross[1][l], o.tcross[2][l]],
                overlap: o.overlap[l],
                rmin: inp.rmin[l],
                radi: inp.radi[l],
                radj: inp.radj[l],
            };
            emit.emit(p[l], ij[l], &out);
        }
    }
    done
}

/// The first overlap violation of a pair pass, pair `p` of grains `i` and `j` (later ones
/// are ignored).
#[cold]
#[inline(never)]
pub(super) fn note_violation(
    found: &mut Option<Found>,
    ids: &[u32],
    p: usize,
    [i, j]: [usize; 2],
    overlap: f64,
    rmin: f64,
) {
    found.get_or_insert_with(|| Found {
        p,
        v: Violation {
            who: format!("grains {} and {}", ids[i], ids[j]),
            overlap,
            fraction: overlap / rmin,
        },
    });
}

/// Per listed pair `[R_i, R_j, m_eff, min(R_i, R_j)]` with `m_eff = m_i m_j / (m_i + m_j)`:
/// the operations of [`pair_contact`], done once per list build.
pub(super) fn pair_consts(radius: &[f64], mass: &[f64], [i, j]: [u32; 2]) -> [f64; 4] {
    let (i, j) = (i as usize, j as usize);
    let (radi, radj) = (radius[i], radius[j]);
    let (mi, mj) = (mass[i], mass[j]);
    [radi, radj, mi * mj / (mi + mj), radi.min(radj)]
}
