//! The vector unit and the AVX2 entry points: each kernel of the engine is written once (in
//! `pairs.rs`, `walls.rs`, `step.rs`; the lane arithmetic in `lanes.rs`) and compiled twice,
//! for the target's baseline and with AVX2 enabled, picked at run time by a `*_dispatch`
//! function. Both perform the same IEEE operations in the same order (no FMA), so the results
//! are the same bits on any processor; the two hand-written intrinsic kernels here (the pair
//! and wall touch tests) keep that too.

use super::pairs::{clear_if_apart, lanes_phase2, touch_pass, Found, PairCtx, Sums, TouchGeom};
use super::step::{kick_drift_grains, KickGrains};
use super::walls::{wall_lanes, wall_touch, WallLanes};
use super::{lanes, Simulation};

impl Simulation {
    /// [`Self::kick_drift_pass`] compiled with AVX2 (four coordinates per register; no FMA, so
    /// every value goes through the same operations).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn kick_drift_avx2<const RF: bool, const TWICE: bool>(&mut self) -> bool {
        self.kick_drift_pass::<RF, TWICE>()
    }
}

/// Phase 1 of a wall: the touch test (`rsq > R^2`: apart, `rsq = d^2` with `d` the grain
/// minus the wall along `AXIS`) of every candidate, the touching ones compacted in candidate
/// order into `out`; with `WF` the history of a grain not touching is zeroed (as in the pair
/// touch pass). Returns their number.
#[inline(always)]
pub(super) fn wall_touch_dispatch<const WF: bool, const AXIS: usize>(
    simd: Simd,
    pos: &[[f64; 3]],
    pw: f64,
    cand: &[u32],
    cand_r2: &[f64],
    history: &mut [[f64; 3]],
    out: &mut [u32],
) -> usize {
    #[cfg(target_arch = "x86_64")]
    if simd == Simd::Avx2 {
        // SAFETY: `Simd::Avx2` is only ever set when the processor reports AVX2.
        return unsafe { wall_touch_avx2::<WF, AXIS>(pos, pw, cand, cand_r2, history, out) };
    }
    let _ = simd;
    wall_touch::<WF, AXIS>(pos, pw, cand, cand_r2, history, out, 0, 0)
}

/// [`wall_touch`] four candidates at a time with AVX2 (the same subtraction, square and
/// comparison lane by lane); the candidates left over go through [`wall_touch`].
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
pub(super) unsafe fn wall_touch_avx2<const WF: bool, const AXIS: usize>(
    pos: &[[f64; 3]],
    pw: f64,
    cand: &[u32],
    cand_r2: &[f64],
    history: &mut [[f64; 3]],
    out: &mut [u32],
) -> usize {
    use std::arch::x86_64::*;
    let nc = cand.len().min(cand_r2.len());
    let out = &mut out[..nc];
    let wall = _mm256_set1_pd(pw);
    let mut n = 0usize;
    let mut c = 0usize;
    while c + 4 <= nc {
        let k: &[u32; 4] = cand[c..c + 4].try_into().expect("four candidates");
        let x = map4(*k, |k| pos[k as usize][AXIS]);
        let d = _mm256_sub_pd(_mm256_set_pd(x[3], x[2], x[1], x[0]), wall);
        let rsq = _mm256_mul_pd(d, d);
        // `!(rsq > R^2)`: not greater, true when unordered
        let touch = _mm256_cmp_pd::<_CMP_NGT_UQ>(rsq, _mm256_loadu_pd(cand_r2[c..c + 4].as_ptr()));
        let bits = _mm256_movemask_pd(touch) as usize;
        // `n <= c`, so the four next slots are inside the buffer
        let o: &mut [u32; 4] = (&mut out[n..n + 4]).try_into().expect("four slots");
        let mut m = 0usize;
        for l in 0..4 {
            let t = (bits >> l) & 1;
            o[m & 3] = k[l];
            m += t;
            if WF {
                clear_if_apart(&mut history[k[l] as usize], t != 0);
            }
        }
        n += m;
        c += 4;
    }
    wall_touch::<WF, AXIS>(pos, pw, cand, cand_r2, history, out, c, n)
}

/// [`wall_lanes`] compiled for the vector unit found at run time (see
/// [`lanes_phase2_dispatch`]).
#[inline(always)]
pub(super) fn wall_lanes_dispatch<const AXIS: usize>(
    simd: Simd,
    x: &WallLanes,
    touching: &[u32],
    force: &mut [[f64; 3]],
) -> (usize, Option<(usize, f64, f64)>) {
    #[cfg(target_arch = "x86_64")]
    if simd == Simd::Avx2 {
        // SAFETY: `Simd::Avx2` is only ever set when the processor reports AVX2.
        return unsafe { wall_lanes_avx2::<AXIS>(x, touching, force) };
    }
    let _ = simd;
    wall_lanes::<AXIS>(x, touching, force, lanes::wall_frictionless_x4)
}

/// [`wall_lanes`] with AVX2 enabled (no FMA).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
pub(super) unsafe fn wall_lanes_avx2<const AXIS: usize>(
    x: &WallLanes,
    touching: &[u32],
    force: &mut [[f64; 3]],
) -> (usize, Option<(usize, f64, f64)>) {
    wall_lanes::<AXIS>(x, touching, force, |c, d, rad, meff, va, vw| {
        // SAFETY: this function is only called when the processor reports AVX2.
        unsafe { lanes::wall_frictionless_avx2(c, d, rad, meff, va, vw) }
    })
}

/// `a.map(f)` on four lanes, written out so that it always inlines into the lane kernels:
/// the standard library's array `map` and `from_fn` were left as calls inside them (about 5 %
/// of quasi2d_random's time under `perf`). The lanes are evaluated in order 0..4, as `map`
/// does.
#[inline(always)]
pub(super) fn map4<T: Copy, U>(a: [T; 4], mut f: impl FnMut(T) -> U) -> [U; 4] {
    [f(a[0]), f(a[1]), f(a[2]), f(a[3])]
}

/// `std::array::from_fn(f)` on four lanes, written out (see [`map4`]).
#[inline(always)]
pub(super) fn from_fn4<U>(mut f: impl FnMut(usize) -> U) -> [U; 4] {
    [f(0), f(1), f(2), f(3)]
}

const _: () = assert!(lanes::LANES == 4, "map4 and from_fn4 assume four lanes");

/// Touch test of every listed pair in list order: touching unless `rsq >= (R_i + R_j)^2`
/// (`del = x_i - (x_j + shift)`, as in [`pair_geometry`](super::pairs::pair_geometry)). The touching pairs are written, in
/// the same order, to the front of `buf` (branch-free: each pair is stored at the next free
/// slot, which advances only when it touches); returns their number. With `CHECK` the history
/// of every pair not touching is zeroed (`shear` then has one entry per pair).
#[inline(always)]
pub(super) fn touch_pass_dispatch<const CHECK: bool>(
    simd: Simd,
    g: &TouchGeom,
    shear: &mut [[f64; 3]],
    buf: &mut [u32],
) -> usize {
    #[cfg(target_arch = "x86_64")]
    if simd == Simd::Avx2 {
        // SAFETY: `Simd::Avx2` is only ever set when the processor reports AVX2.
        return unsafe { touch_pass_avx2::<CHECK>(g, shear, buf) };
    }
    let _ = simd;
    touch_pass::<CHECK>(g, shear, buf, 0, 0)
}

/// [`touch_pass`] four pairs at a time with AVX2: the same subtractions, additions,
/// multiplications and comparison lane by lane (no FMA), so the same pairs in the same order;
/// the pairs left over go through [`touch_pass`].
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
pub(super) unsafe fn touch_pass_avx2<const CHECK: bool>(
    g: &TouchGeom,
    shear: &mut [[f64; 3]],
    buf: &mut [u32],
) -> usize {
    use std::arch::x86_64::*;
    let np = g.pairs.len();
    let (pos, pairs, code, cut) = (g.pos, g.pairs, &g.code[..np], &g.cut[..np]);
    let out = &mut buf[..np];
    // the three components of four points as three vectors (x, y and z of points 0..4)
    #[inline(always)]
    pub(super) unsafe fn gather3(a: [&[f64; 3]; 4]) -> [__m256d; 3] {
        let xy: [__m128d; 4] = map4(a, |v| _mm_loadu_pd(v.as_ptr()));
        let x0y0x2y2 = _mm256_insertf128_pd(_mm256_castpd128_pd256(xy[0]), xy[2], 1);
        let x1y1x3y3 = _mm256_insertf128_pd(_mm256_castpd128_pd256(xy[1]), xy[3], 1);
        [
            _mm256_unpacklo_pd(x0y0x2y2, x1y1x3y3),
            _mm256_unpackhi_pd(x0y0x2y2, x1y1x3y3),
            _mm256_set_pd(a[3][2], a[2][2], a[1][2], a[0][2]),
        ]
    }
    let ng = pos.len();
    let mut n = 0usize;
    let mut p = 0usize;
    while p + 4 <= np {
        let pr: &[[u32; 2]; 4] = pairs[p..p + 4].try_into().expect("four pairs");
        // all eight grain indices below the grain count, in one test (`max(k, n - 1) = n - 1`)
        let idx = _mm256_loadu_si256(pr.as_ptr().cast());
        let last = _mm256_set1_epi32(ng.wrapping_sub(1).min(u32::MAX as usize) as u32 as i32);
        let ok = _mm256_cmpeq_epi32(_mm256_max_epu32(idx, last), last);
        assert!(
            ng > 0 && _mm256_movemask_epi8(ok) == -1,
            "pair index beyond the grains"
        );
        // SAFETY: every index was just checked to be below `pos.len()`.
        let at = |k: u32| unsafe { pos.get_unchecked(k as usize) };
        let xi = gather3(map4(*pr, |q| at(q[0])));
        let xj = gather3(map4(*pr, |q| at(q[1])));
        let codes: &[u8; 4] = code[p..p + 4].try_into().expect("four codes");
        let sh = gather3(map4(*codes, |c| &g.table[c as usize & 31]));
        let da = |a: usize| _mm256_sub_pd(xi[a], _mm256_add_pd(xj[a], sh[a]));
        let d: [__m256d; 3] = [da(0), da(1), da(2)];
        let rsq = _mm256_add_pd(
            _mm256_add_pd(_mm256_mul_pd(d[0], d[0]), _mm256_mul_pd(d[1], d[1])),
            _mm256_mul_pd(d[2], d[2]),
        );
        // `!(rsq >= cut)`: not greater or equal, true when unordered (a NaN distance)
        let touch = _mm256_cmp_pd::<_CMP_NGE_UQ>(rsq, _mm256_loadu_pd(cut[p..p + 4].as_ptr()));
        let bits = _mm256_movemask_pd(touch) as usize;
        // `n <= p`, so the four next slots are inside the buffer
        let o: &mut [u32; 4] = (&mut out[n..n + 4]).try_into().expect("four slots");
        let mut k = 0usize;
        for l in 0..4 {
            let t = (bits >> l) & 1;
            o[k & 3] = (p + l) as u32;
            k += t;
            if CHECK {
                clear_if_apart(&mut shear[p + l], t != 0);
            }
        }
        n += k;
        p += 4;
    }
    touch_pass::<CHECK>(g, shear, buf, p, n)
}

/// [`lanes_phase2`] compiled for the widest vector unit found at run time (`simd`, from
/// [`Simd::detect`]); every variant does the same IEEE operations, so the results are the same
/// bits on any processor.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn lanes_phase2_dispatch(
    simd: Simd,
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
    #[cfg(target_arch = "x86_64")]
    if simd == Simd::Avx2 {
        // SAFETY: `Simd::Avx2` is only ever set when the processor reports AVX2.
        return unsafe {
            lanes_phase2_avx2(
                ctx, consts, touching, shear_all, sums, record, max_ov, found, ids,
            )
        };
    }
    let _ = simd;
    lanes_phase2(
        ctx, consts, touching, shear_all, sums, record, max_ov, found, ids,
    )
}

/// [`lanes_phase2`] with AVX2 enabled (four lanes in one register; no FMA, so no operation is
/// fused).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments)]
pub(super) unsafe fn lanes_phase2_avx2(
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
    lanes_phase2(
        ctx, consts, touching, shear_all, sums, record, max_ov, found, ids,
    )
}

/// The vector unit the lane kernels are compiled for, found once per simulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Simd {
    /// The target's baseline (SSE2 on x86-64: two lanes per register).
    Baseline,
    /// AVX2 (four lanes per register).
    Avx2,
}

impl Simd {
    pub(super) fn detect() -> Simd {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            return Simd::Avx2;
        }
        Simd::Baseline
    }
}

/// [`kick_drift_grains`] compiled for the vector unit found at run time (the threaded engine's
/// kick; the single-thread one is [`Simulation::kick_drift`]).
#[inline(always)]
pub(super) fn kick_drift_dispatch<const RF: bool, const TWICE: bool>(
    simd: Simd,
    g: KickGrains,
    dt: f64,
    skin: f64,
) -> bool {
    #[cfg(target_arch = "x86_64")]
    if simd == Simd::Avx2 {
        // SAFETY: `Simd::Avx2` is only ever set when the processor reports AVX2.
        return unsafe { kick_drift_grains_avx2::<RF, TWICE>(g, dt, skin) };
    }
    let _ = simd;
    kick_drift_grains::<RF, TWICE>(g, dt, skin)
}

/// [`kick_drift_grains`] with AVX2 enabled (no FMA).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn kick_drift_grains_avx2<const RF: bool, const TWICE: bool>(
    g: KickGrains,
    dt: f64,
    skin: f64,
) -> bool {
    kick_drift_grains::<RF, TWICE>(g, dt, skin)
}
