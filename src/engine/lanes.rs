//! The grain-grain contact law on four touching pairs at once, and the frictionless flat-wall
//! law on four touching grains ([`wall_frictionless_x4`]).
//!
//! [`crate::model::contact::hertz_history`] (friction on, grain-grain) written lane by lane on
//! `[f64; 4]`: every lane goes through exactly the operations of the scalar law in the same
//! order (IEEE 754 addition, multiplication, division and square root are correctly rounded
//! lane by lane, and no operation is fused), so each lane's result is bit-identical to the
//! scalar one. The compiler maps the lane arithmetic onto SIMD registers; four independent
//! dependency chains then share one instruction stream, which is what a contact law bound by
//! the latency of its sqrt/div chain gains from. The caller adds the forces to the grains in
//! list order, as the scalar path does.

use crate::model::contact::Coeffs;

/// Contacts per batch.
pub const LANES: usize = 4;

type L = [f64; LANES];

/// `[f(0), f(1), f(2), f(3)]`, written out so that the compiler sees straight-line lane code.
macro_rules! lanes {
    (|$l:ident| $e:expr) => {
        [
            {
                let $l = 0;
                $e
            },
            {
                let $l = 1;
                $e
            },
            {
                let $l = 2;
                $e
            },
            {
                let $l = 3;
                $e
            },
        ]
    };
}

/// The normal part of [`crate::model::contact::hertz_history`] lane by lane, for the pair
/// kernel: `1 / r`, `1 / rsq`, the normal relative velocity times `r`
/// (`vnnr = vr . del`) and `ccel = (kn overlap / r - meff gamma_n vnnr / rsq) polyhertz`, the
/// normal force being `del ccel` (N). Same operations in the same order as the scalar law.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn normal_x4(
    c: &Coeffs,
    del: &[L; 3],
    rsq: &L,
    r: &L,
    overlap: &L,
    polyhertz: &L,
    meff: &L,
    vr: &[L; 3],
) -> (L, L, L, L) {
    let rinv: L = lanes!(|l| 1.0 / r[l]);
    let rsqinv: L = lanes!(|l| 1.0 / rsq[l]);
    let vnnr: L = lanes!(|l| vr[0][l] * del[0][l] + vr[1][l] * del[1][l] + vr[2][l] * del[2][l]);
    let damp: L = lanes!(|l| meff[l] * c.gamma_n * vnnr[l] * rsqinv[l]);
    let ccel: L = lanes!(|l| (c.kn * overlap[l] * rinv[l] - damp[l]) * polyhertz[l]);
    (rinv, rsqinv, vnnr, ccel)
}

/// [`crate::model::contact::hertz_history`]`::<true, false>` (friction, grain-grain) lane by
/// lane, from the same inputs (`del`, `rsq`, `r`, `overlap`, `polyhertz`, `meff`, `vr`,
/// `wsum`, the history): returns the force on grain i, `(del / r) x F_t` and the updated
/// history. Same operations in the same order as the scalar law. (A frictional flat-wall
/// variant was measured and gained nothing: few grains touch the plates in one step; the
/// frictionless side walls, which most grains touch, have [`wall_frictionless_x4`].)
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn law_x4(
    c: &Coeffs,
    del: &[L; 3],
    rsq: &L,
    r: &L,
    overlap: &L,
    polyhertz: &L,
    meff: &L,
    vr: &[L; 3],
    wsum: &[L; 3],
    shear_in: &[L; 3],
    dt: f64,
    update: bool,
) -> ([L; 3], [L; 3], [L; 3]) {
    let (rinv, rsqinv, vnnr, ccel) = normal_x4(c, del, rsq, r, overlap, polyhertz, meff, vr);
    let vn: [L; 3] = [
        lanes!(|l| del[0][l] * vnnr[l] * rsqinv[l]),
        lanes!(|l| del[1][l] * vnnr[l] * rsqinv[l]),
        lanes!(|l| del[2][l] * vnnr[l] * rsqinv[l]),
    ];
    let vt: [L; 3] = [
        lanes!(|l| vr[0][l] - vn[0][l]),
        lanes!(|l| vr[1][l] - vn[1][l]),
        lanes!(|l| vr[2][l] - vn[2][l]),
    ];
    let wr: [L; 3] = [
        lanes!(|l| wsum[0][l] * rinv[l]),
        lanes!(|l| wsum[1][l] * rinv[l]),
        lanes!(|l| wsum[2][l] * rinv[l]),
    ];
    let vtr: [L; 3] = [
        lanes!(|l| vt[0][l] - (del[2][l] * wr[1][l] - del[1][l] * wr[2][l])),
        lanes!(|l| vt[1][l] - (del[0][l] * wr[2][l] - del[2][l] * wr[0][l])),
        lanes!(|l| vt[2][l] - (del[1][l] * wr[0][l] - del[0][l] * wr[1][l])),
    ];
    let mut shear: [L; 3] = *shear_in;
    if update {
        for k in 0..3 {
            shear[k] = lanes!(|l| shear[k][l] + vtr[k][l] * dt);
        }
    }
    let shear_nonzero: [bool; LANES] =
        lanes!(|l| shear[0][l] != 0.0 || shear[1][l] != 0.0 || shear[2][l] != 0.0);
    let rsht: L = lanes!(|l| (shear[0][l] * del[0][l]
        + shear[1][l] * del[1][l]
        + shear[2][l] * del[2][l])
        * rsqinv[l]);
    if update {
        for k in 0..3 {
            shear[k] = lanes!(|l| shear[k][l] - rsht[l] * del[k][l]);
        }
    }
    let mgt: L = lanes!(|l| meff[l] * c.gamma_t);
    let mut fs: [L; 3] = [
        lanes!(|l| -polyhertz[l] * (c.kt * shear[0][l] + mgt[l] * vtr[0][l])),
        lanes!(|l| -polyhertz[l] * (c.kt * shear[1][l] + mgt[l] * vtr[1][l])),
        lanes!(|l| -polyhertz[l] * (c.kt * shear[2][l] + mgt[l] * vtr[2][l])),
    ];
    let fsmag: L =
        lanes!(|l| (fs[0][l] * fs[0][l] + fs[1][l] * fs[1][l] + fs[2][l] * fs[2][l]).sqrt());
    let fcap: L = lanes!(|l| c.mu * (ccel[l] * r[l]).abs());
    let slide: [bool; LANES] = lanes!(|l| fsmag[l] > fcap[l]);
    let ratio: L = lanes!(|l| fcap[l] / fsmag[l]);
    let d: [L; 3] = if c.kt > 0.0 {
        [
            lanes!(|l| mgt[l] * vtr[0][l] / c.kt),
            lanes!(|l| mgt[l] * vtr[1][l] / c.kt),
            lanes!(|l| mgt[l] * vtr[2][l] / c.kt),
        ]
    } else {
        [[0.0; LANES]; 3]
    };
    let rescale: [bool; LANES] = lanes!(|l| slide[l] && shear_nonzero[l]);
    for k in 0..3 {
        let back: L = lanes!(|l| ratio[l] * (shear[k][l] + d[k][l]) - d[k][l]);
        shear[k] = lanes!(|l| if rescale[l] { back[l] } else { shear[k][l] });
        let capped: L = lanes!(|l| fs[k][l] * ratio[l]);
        fs[k] = lanes!(|l| if slide[l] {
            if rescale[l] {
                capped[l]
            } else {
                0.0
            }
        } else {
            fs[k][l]
        });
    }
    let f: [L; 3] = [
        lanes!(|l| del[0][l] * ccel[l] + fs[0][l]),
        lanes!(|l| del[1][l] * ccel[l] + fs[1][l]),
        lanes!(|l| del[2][l] * ccel[l] + fs[2][l]),
    ];
    let tcross: [L; 3] = [
        lanes!(|l| rinv[l] * (del[1][l] * fs[2][l] - del[2][l] * fs[1][l])),
        lanes!(|l| rinv[l] * (del[2][l] * fs[0][l] - del[0][l] * fs[2][l])),
        lanes!(|l| rinv[l] * (del[0][l] * fs[1][l] - del[1][l] * fs[0][l])),
    ];
    (f, tcross, shear)
}

/// What the batch reads of four touching pairs, lane `l` being pair `l`: per component
/// `del = x_i - (x_j + shift)` (m), `v_i`, `v_j` (m/s), `w_i`, `w_j` (1/s) and the pair's
/// tangential history (m); `R_i`, `R_j` (m), `m_eff = m_i m_j / (m_i + m_j)` (kg) and
/// `min(R_i, R_j)` (m), the last two computed once per neighbour-list build with the same
/// operations as the scalar path.
pub struct PairsIn {
    pub del: [L; 3],
    pub vi: [L; 3],
    pub vj: [L; 3],
    pub wi: [L; 3],
    pub wj: [L; 3],
    pub shear: [L; 3],
    pub radi: L,
    pub radj: L,
    pub meff: L,
    pub rmin: L,
}

/// What the batch gives back for the four pairs (lane `l` is pair `l`).
pub struct PairsOut {
    /// Force on grain i (N), per component.
    pub f: [L; 3],
    /// `(del / r) x F_t` (N), per component.
    pub tcross: [L; 3],
    /// The updated tangential history (m), per component.
    pub shear: [L; 3],
    /// The overlap `R_i + R_j - r` (m).
    pub overlap: L,
}

/// The contact law of [`crate::model::contact::hertz_history`]`::<true, false>` as called by
/// the engine's pair path (`del = x_i - (x_j + shift)`, `R_eff = R_i R_j / (R_i + R_j)`,
/// `m_eff = m_i m_j / (m_i + m_j)`, `wsum = R_i w_i + R_j w_j`), on four touching pairs.
/// Same operations, same order, lane by lane; see that function for the formulas and units.
#[inline(always)]
pub fn hertz_history_x4(c: &Coeffs, p: &PairsIn, dt: f64, update: bool) -> PairsOut {
    let del = &p.del;
    let rsq: L = lanes!(|l| del[0][l] * del[0][l] + del[1][l] * del[1][l] + del[2][l] * del[2][l]);
    let (radi, radj) = (&p.radi, &p.radj);
    let radsum: L = lanes!(|l| radi[l] + radj[l]);
    let r: L = lanes!(|l| rsq[l].sqrt());
    let overlap: L = lanes!(|l| radsum[l] - r[l]);
    let polyhertz: L = lanes!(|l| (overlap[l] * radi[l] * radj[l] / radsum[l]).sqrt());
    let vr: [L; 3] = [
        lanes!(|l| p.vi[0][l] - p.vj[0][l]),
        lanes!(|l| p.vi[1][l] - p.vj[1][l]),
        lanes!(|l| p.vi[2][l] - p.vj[2][l]),
    ];
    let wsum: [L; 3] = [
        lanes!(|l| radi[l] * p.wi[0][l] + radj[l] * p.wj[0][l]),
        lanes!(|l| radi[l] * p.wi[1][l] + radj[l] * p.wj[1][l]),
        lanes!(|l| radi[l] * p.wi[2][l] + radj[l] * p.wj[2][l]),
    ];
    let (f, tcross, shear) = law_x4(
        c, del, &rsq, &r, &overlap, &polyhertz, &p.meff, &vr, &wsum, &p.shear, dt, update,
    );
    PairsOut {
        f,
        tcross,
        shear,
        overlap,
    }
}

/// [`crate::model::contact::hertz_history`]`::<false, true>` (frictionless flat wall normal to
/// axis `A`, as called by the engine's wall loop) on four touching grains: `del` is zero but
/// for `del[A] = d` (grain minus wall along the axis, m), `R_eff = R` (m), `m_eff = m` (kg),
/// the relative velocity along the axis is the grain's `va` (m/s) minus the wall's `vw`.
/// Returns the force on each grain along `A` (N; the other two components of the scalar law
/// are `0 * ccel`, a signed zero) and the overlap `R - |d|` (m).
///
/// Same operations in the same order as the scalar law, lane by lane, but for the products
/// with the zero components of `del`, which are left out: in the scalar
/// `vnnr = (vr_0 del_0 + vr_1 del_1) + vr_2 del_2` they add a signed zero to `(va - vw) d`,
/// which leaves it unchanged unless it is itself zero, when only the sign of that zero can
/// differ; through `damp` that sign reaches `ccel` only when `ccel` is zero, and then only the
/// sign of a zero force. A zero force, of either sign, added to a force sum leaves its bits
/// unchanged: the sums start at +0 and are only ever added to or subtracted from, so they are
/// never -0 (in round-to-nearest `a + b` is -0 only when both are -0). The velocities read are
/// finite: a non-finite one makes its grain's position non-finite in the same drift, which
/// stops the run at the rebuild check before any force is computed. `r` is
/// [`wall_distance`], the scalar law's `sqrt(d^2)` without its square root.
#[inline(always)]
pub fn wall_frictionless_x4(c: &Coeffs, d: &L, rad: &L, meff: &L, va: &L, vw: f64) -> (L, L) {
    let rsq: L = lanes!(|l| d[l] * d[l]);
    let r: L = lanes!(|l| wall_distance(d[l]));
    let overlap: L = lanes!(|l| rad[l] - r[l]);
    let polyhertz: L = lanes!(|l| (overlap[l] * rad[l]).sqrt());
    let rinv: L = lanes!(|l| 1.0 / r[l]);
    let rsqinv: L = lanes!(|l| 1.0 / rsq[l]);
    let vnnr: L = lanes!(|l| (va[l] - vw) * d[l]);
    let damp: L = lanes!(|l| meff[l] * c.gamma_n * vnnr[l] * rsqinv[l]);
    let ccel: L = lanes!(|l| (c.kn * overlap[l] * rinv[l] - damp[l]) * polyhertz[l]);
    let f: L = lanes!(|l| d[l] * ccel[l]);
    (f, overlap)
}

/// [`wall_frictionless_x4`] written with AVX2 intrinsics, one register a quantity: the same
/// IEEE operations in the same order on each lane (`|d|` by clearing the sign bit, as
/// `f64::abs` does; no FMA), so the same bits. Left to itself the compiler turned the lane code
/// of [`wall_frictionless_x4`] into scalar code (four scalar square roots and eight scalar
/// divisions a batch, `perf annotate`).
///
/// # Safety
/// The processor must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
pub unsafe fn wall_frictionless_avx2(
    c: &Coeffs,
    d: &L,
    rad: &L,
    meff: &L,
    va: &L,
    vw: f64,
) -> (L, L) {
    use std::arch::x86_64::*;
    let ld = |a: &L| _mm256_loadu_pd(a.as_ptr());
    let (d, rad, meff, va) = (ld(d), ld(rad), ld(meff), ld(va));
    let rsq = _mm256_mul_pd(d, d);
    let sign_off = _mm256_castsi256_pd(_mm256_set1_epi64x(i64::MAX));
    let r = _mm256_and_pd(d, sign_off);
    let overlap = _mm256_sub_pd(rad, r);
    let polyhertz = _mm256_sqrt_pd(_mm256_mul_pd(overlap, rad));
    let one = _mm256_set1_pd(1.0);
    let rinv = _mm256_div_pd(one, r);
    let rsqinv = _mm256_div_pd(one, rsq);
    let vnnr = _mm256_mul_pd(_mm256_sub_pd(va, _mm256_set1_pd(vw)), d);
    let damp = _mm256_mul_pd(
        _mm256_mul_pd(_mm256_mul_pd(meff, _mm256_set1_pd(c.gamma_n)), vnnr),
        rsqinv,
    );
    let spring = _mm256_mul_pd(_mm256_mul_pd(_mm256_set1_pd(c.kn), overlap), rinv);
    let ccel = _mm256_mul_pd(_mm256_sub_pd(spring, damp), polyhertz);
    let f = _mm256_mul_pd(d, ccel);
    let mut out = ([0.0; LANES], [0.0; LANES]);
    _mm256_storeu_pd(out.0.as_mut_ptr(), f);
    _mm256_storeu_pd(out.1.as_mut_ptr(), overlap);
    out
}

/// The distance `r = sqrt(d^2)` (m) of a grain's centre from a flat wall, `d` being the grain
/// minus the wall along the wall's axis, as `|d|`: in binary floating point with
/// round-to-nearest, `sqrt(d * d)`, both operations rounded, is exactly `|d|` whenever `d * d`
/// neither overflows nor underflows (S. Boldo, "Stupid is as stupid does: taking the square
/// root of the square of a floating-point number", Electron. Notes Theor. Comput. Sci. 317,
/// 2015), so this is the scalar law's distance bit for bit without a square root. For a grain
/// touching a wall `|d| <= R`, far from overflow; `|d|` below `2^-511` (about 1.5e-154 m,
/// where `d * d` stops being a normal number) would mean an overlap of all but the whole
/// radius, beyond every allowed `run.max_overlap_fraction` (at most 0.5), so the run stops at
/// that very step.
#[inline(always)]
pub fn wall_distance(d: f64) -> f64 {
    d.abs()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// Smallest `|d|` (m) whose square is a normal binary64 number, `2^-511`.
    const WALL_DISTANCE_EXACT_FROM: f64 = f64::from_bits((1023 - 511) << 52);

    /// `sqrt(d * d) == |d|` on random distances over the engine's scales and on the mantissas
    /// next to 1, sqrt(2) and 2 (where a rounding would first show), down to the exactness
    /// bound; below it the identity fails, so the test can tell the bound is needed.
    #[test]
    fn the_wall_distance_is_the_square_root_of_the_square() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
        let check = |d: f64| {
            assert_eq!(
                (d * d).sqrt().to_bits(),
                wall_distance(d).to_bits(),
                "d = {d:e}"
            );
        };
        for _ in 0..1_000_000 {
            let d: f64 = rng.gen_range(1e-9..1.0) * if rng.gen::<bool>() { 1.0 } else { -1.0 };
            check(d);
        }
        for base in [1.0, std::f64::consts::SQRT_2, 2.0 - f64::EPSILON] {
            let mut x = base;
            for _ in 0..100_000 {
                check(x * 1e-3);
                check(x);
                check(-x);
                x = f64::from_bits(x.to_bits() + 1);
            }
        }
        check(WALL_DISTANCE_EXACT_FROM);
        check(0.0);
        assert_eq!(WALL_DISTANCE_EXACT_FROM, 2f64.powi(-511));
        let tiny = WALL_DISTANCE_EXACT_FROM / 3e10;
        assert_ne!((tiny * tiny).sqrt(), wall_distance(tiny));
    }

    /// The AVX2 wall kernel gives the lane code's bits, on random contacts of the engine's
    /// scales (both signs of `d`, grains moving either way) and on contacts just touching.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_avx2_wall_kernel_matches_the_lane_code_bit_for_bit() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            return;
        }
        let c = Coeffs {
            kn: 61.7e6,
            kt: 0.0,
            gamma_n: 1.2e7,
            gamma_t: 0.0,
            mu: 0.0,
        };
        let mut rng = rand_pcg::Pcg64::seed_from_u64(11);
        let lanes4 = |f: &mut dyn FnMut() -> f64| [f(), f(), f(), f()];
        for case in 0..200_000 {
            let rad = lanes4(&mut || rng.gen_range(1.0e-3..3.0e-3));
            let frac = lanes4(&mut || rng.gen_range(0.0..1.0));
            let sign = lanes4(&mut || if rng.gen::<bool>() { 1.0 } else { -1.0 });
            let d: L = lanes!(|l| sign[l] * rad[l] * (1.0 - 1e-3 * frac[l]));
            let d = if case % 7 == 0 {
                lanes!(|l| sign[l] * rad[l])
            } else {
                d
            };
            let meff = lanes4(&mut || rng.gen_range(1e-4..5e-4));
            let va = lanes4(&mut || rng.gen_range(-0.5..0.5));
            let vw = rng.gen_range(-0.5..0.5);
            let want = wall_frictionless_x4(&c, &d, &rad, &meff, &va, vw);
            // SAFETY: AVX2 was detected above.
            let got = unsafe { wall_frictionless_avx2(&c, &d, &rad, &meff, &va, vw) };
            for l in 0..LANES {
                assert_eq!(
                    got.0[l].to_bits(),
                    want.0[l].to_bits(),
                    "force, case {case}"
                );
                assert_eq!(
                    got.1[l].to_bits(),
                    want.1[l].to_bits(),
                    "overlap, case {case}"
                );
            }
        }
    }
}
