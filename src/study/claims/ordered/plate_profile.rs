//! The plate profiles of Fig. 3e under the z-mirror (`report/RULES_V2.md` 4.3,
//! `plate_profile_inverted_by_z_mirror`): "The profiles, along x of the mean normal pressure
//! and the mean compenetration between the plate and the bottom particles ... Each profile is
//! asymmetric and properly inverted under a z-reflection".
//!
//! A run's profile is, per grain that touched the plate (ordered by its x at the window's
//! start), its time-averaged `|F^N|` over the run's mean `|F^N|` per such grain
//! (dimensionless), or its time-averaged overlap over the mean overlap: the normalisation
//! removes the weight, which is the same for both layouts. The z-mirror of the paper (BL <->
//! BR) maps a grain at `x` to `x_lo + x_hi - x` of the periodic cell (`run.mirror_x`).
//!
//! Distances (claim_rotations' mirror rule, `rotations::mirror_specular`, with the bars of
//! [`crate::study::claims::rules`], on profiles instead of rate distributions): `D(P, Q)` is the mean over the grains of `P` of
//! `|P_i - Q_j|`, `j` the grain of `Q` nearest to `i` along x (periodic distance); when some
//! nearest grain is farther than `R / 2` the sites do not map and the comparison is undefined.
//! Per seed (BL and BR runs of the same seed, both intact: independent realizations):
//! `D_m = D(P_BR, M P_BL)`, `D_i = D(P_BR, P_BL)`; `D_0` the median `D` between two seeds of one
//! layout (seed-to-seed noise), `D_a` the median `D(P, M P)` over the runs (the profile's own
//! asymmetry); `D_m`, `D_i` are medians over seeds.

use crate::study::claims::rules::{MIRROR_NOISE_FACTOR, MIRROR_PASS_RATIO};
use crate::util::stats;
use crate::verdict::Verdict;
use serde::Serialize;

/// One run's profile: grain positions along x (m) and the normalised values.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    /// x of each grain at the window's start, m, ascending.
    pub x: Vec<f64>,
    /// The grain's value over the run's mean value (dimensionless).
    pub v: Vec<f64>,
}

/// The two profiles of a run from its bottom grains `[x0, |F^N|, F^T_x, overlap, contact
/// fraction]` (the record's `plate.bottom`): `(normal force, overlap)`; `None` without grains
/// or with a mean that is not positive.
pub fn profiles(bottom: &[[f64; 5]]) -> Option<(Profile, Profile)> {
    let mut g: Vec<[f64; 5]> = bottom.to_vec();
    g.sort_by(|a, b| a[0].total_cmp(&b[0]));
    let one = |col: usize| -> Option<Profile> {
        let vals: Vec<f64> = g.iter().map(|r| r[col]).collect();
        let m = stats::mean(&vals);
        (m.is_finite() && m > 0.0).then(|| Profile {
            x: g.iter().map(|r| r[0]).collect(),
            v: vals.iter().map(|v| v / m).collect(),
        })
    };
    Some((one(1)?, one(3)?))
}

/// `p` under the z-mirror of the cell `[lo, hi]`: `x -> lo + hi - x`, wrapped into the cell,
/// re-ordered by x.
pub fn mirrored(p: &Profile, [lo, hi]: [f64; 2]) -> Profile {
    let period = hi - lo;
    let mut pairs: Vec<(f64, f64)> =
        p.x.iter()
            .zip(&p.v)
            .map(|(&x, &v)| ((lo + hi - x - lo).rem_euclid(period) + lo, v))
            .collect();
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    Profile {
        x: pairs.iter().map(|q| q.0).collect(),
        v: pairs.iter().map(|q| q.1).collect(),
    }
}

/// `D(P, Q)`: the mean over the grains of `p` of `|P_i - Q_j|`, `j` the grain of `q` nearest to
/// `i` (periodic distance in a cell of length `period`); `None` when some nearest grain is
/// farther than `tol` (the sites do not map) or either profile is empty.
pub fn distance(p: &Profile, q: &Profile, period: f64, tol: f64) -> Option<f64> {
    if p.x.is_empty() || q.x.is_empty() {
        return None;
    }
    let mut sum = 0.0;
    for (&x, &v) in p.x.iter().zip(&p.v) {
        let (d, j) =
            q.x.iter()
                .enumerate()
                .map(|(j, &y)| {
                    let d = (x - y).rem_euclid(period);
                    (d.min(period - d), j)
                })
                .min_by(|a, b| a.0.total_cmp(&b.0))?;
        if d > tol {
            return None;
        }
        sum += (v - q.v[j]).abs();
    }
    Some(sum / p.x.len() as f64)
}

/// The statistics of one profile kind.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ProfileStats {
    /// Median over seeds of `D(P_BR, M P_BL)`.
    pub d_mirror: f64,
    /// Median over seeds of `D(P_BR, P_BL)`.
    pub d_identity: f64,
    /// Median over the runs of `D(P, M P)`.
    pub d_asymmetry: f64,
    /// Median over pairs of seeds of one layout of their `D`.
    pub d_noise: f64,
    /// Seeds compared (both layouts intact).
    pub seeds: usize,
}

/// The comparison of one profile kind: `bl` and `br` are `(seed, profile)` of the intact runs;
/// `Err` says why it is undefined (sites that do not map, fewer than two runs of a layout, no
/// seed with both layouts).
pub fn compare(
    bl: &[(u64, Profile)],
    br: &[(u64, Profile)],
    cell: [f64; 2],
    tol: f64,
) -> Result<ProfileStats, String> {
    let period = cell[1] - cell[0];
    let undefined = || format!("sites do not map (a nearest grain farther than {tol} m)");
    let d = |a: &Profile, b: &Profile| distance(a, b, period, tol).ok_or_else(undefined);
    let (mut dm, mut di) = (Vec::new(), Vec::new());
    for (s, pl) in bl {
        if let Some((_, pr)) = br.iter().find(|(t, _)| t == s) {
            dm.push(d(pr, &mirrored(pl, cell))?);
            di.push(d(pr, pl)?);
        }
    }
    if dm.is_empty() {
        return Err("no seed with both layouts intact".into());
    }
    let mut da = Vec::new();
    for (_, p) in bl.iter().chain(br) {
        da.push(d(p, &mirrored(p, cell))?);
    }
    let mut noise = Vec::new();
    for l in [bl, br] {
        for a in 0..l.len() {
            for b in a + 1..l.len() {
                noise.push(d(&l[a].1, &l[b].1)?);
            }
        }
    }
    if noise.is_empty() {
        return Err("fewer than two intact runs of each layout: no seed-to-seed noise".into());
    }
    Ok(ProfileStats {
        d_mirror: stats::median(&dm),
        d_identity: stats::median(&di),
        d_asymmetry: stats::median(&da),
        d_noise: stats::median(&noise),
        seeds: dm.len(),
    })
}

/// The shape of a profile kind against the seed noise.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Shape {
    /// `D_a > MIRROR_NOISE_FACTOR D_0`.
    Asymmetric,
    /// `D_a <= D_0`.
    Symmetric,
    /// Between.
    Undetermined,
}

/// The shape of `st` and its verdict: reproduced when asymmetric and `D_m <= MIRROR_PASS_RATIO
/// D_i`; not reproduced when symmetric, or asymmetric and `D_m >= D_i`; otherwise
/// inconclusive.
pub fn decide(st: &ProfileStats) -> (Shape, Verdict) {
    let shape = if st.d_asymmetry > MIRROR_NOISE_FACTOR * st.d_noise {
        Shape::Asymmetric
    } else if st.d_asymmetry <= st.d_noise {
        Shape::Symmetric
    } else {
        Shape::Undetermined
    };
    let v = match shape {
        Shape::Symmetric => Verdict::NotReproduced,
        Shape::Asymmetric if st.d_mirror <= MIRROR_PASS_RATIO * st.d_identity => {
            Verdict::Reproduced
        }
        Shape::Asymmetric if st.d_mirror >= st.d_identity => Verdict::NotReproduced,
        _ => Verdict::Inconclusive,
    };
    (shape, v)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn prof(x: &[f64], v: &[f64]) -> Profile {
        Profile {
            x: x.to_vec(),
            v: v.to_vec(),
        }
    }

    #[test]
    fn the_mirror_of_the_mirror_is_the_profile() {
        let p = prof(&[0.5, 1.5, 3.0], &[1.2, 0.9, 0.9]);
        let m = mirrored(&mirrored(&p, [0.0, 4.0]), [0.0, 4.0]);
        for (a, b) in p.x.iter().zip(&m.x) {
            assert!((a - b).abs() < 1e-12);
        }
        assert_eq!(m.v, p.v);
    }

    #[test]
    fn a_mirrored_layout_is_decided_reproduced_and_a_copy_not() {
        // a ramp (asymmetric) in BL; BR is its exact mirror plus small seed noise
        let cell = [0.0, 8.0];
        let x: Vec<f64> = (0..8).map(|i| i as f64 + 0.5).collect();
        let ramp = |s: f64| -> Vec<f64> { (0..8).map(|i| 0.6 + 0.1 * i as f64 + s).collect() };
        let bl: Vec<(u64, Profile)> = (1..=4)
            .map(|s| (s, prof(&x, &ramp(0.002 * s as f64))))
            .collect();
        let br: Vec<(u64, Profile)> = bl.iter().map(|(s, p)| (*s, mirrored(p, cell))).collect();
        let st = compare(&bl, &br, cell, 0.25).unwrap();
        assert_eq!(decide(&st), (Shape::Asymmetric, Verdict::Reproduced));
        // BR a copy of BL: the identity maps closer than the mirror
        let st = compare(&bl, &bl, cell, 0.25).unwrap();
        assert_eq!(decide(&st), (Shape::Asymmetric, Verdict::NotReproduced));
        // a flat profile is its own mirror image: symmetric
        let flat: Vec<(u64, Profile)> = (1..=4)
            .map(|s| (s, prof(&x, &[1.0 + 0.01 * s as f64; 8])))
            .collect();
        let st = compare(&flat, &flat, cell, 0.25).unwrap();
        assert_eq!(decide(&st).0, Shape::Symmetric);
    }

    #[test]
    fn sites_that_do_not_map_make_it_undefined() {
        let cell = [0.0, 8.0];
        let a = vec![
            (1, prof(&[0.5, 4.0], &[1.0, 1.0])),
            (2, prof(&[0.5, 4.0], &[1.0, 1.0])),
        ];
        let b = vec![
            (1, prof(&[2.0, 6.0], &[1.0, 1.0])),
            (2, prof(&[2.0, 6.0], &[1.0, 1.0])),
        ];
        assert!(compare(&a, &b, cell, 0.25).is_err());
    }
}
