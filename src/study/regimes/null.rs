//! The whole-window null model of the ordered claims (issue 28, item 5): with five
//! realizations per point (the paper's Fig. 2c) on layouts whose structure is destroyed, how
//! many sign changes of `<V_x^CM>` across the zoom grid `0.8 <= Gamma <= 1.05` (Fig. 2d), and
//! how large a `|<V_x^CM>|`, does noise alone produce?
//!
//! Computed from the committed whole-window runs of the ordered sweeps (`runs.csv` of
//! `claim_symmetry`, which `claim_mirror` shares; one per reading), for every layout that has
//! no intact point anywhere in the zoom (the sweep's `intact_points`: the structure it names
//! does not exist there).
//!
//! * A **curve** is one mean per zoom `Gamma` over `k` realizations, with the claims' point
//!   error (the larger of the spread over realizations / `sqrt(k)` and the pooled block errors).
//!   Its statistics ([`CurveStats`]): the sign changes between neighbouring points, the sign
//!   changes among the points that are significant (`|mean| > 3 se`, the others skipped), and
//!   the largest `|mean|`.
//! * **Observed**: the curve of the first `k` seeds (1..k) of the stored runs at every point;
//!   **resampled**: `k` of the stored seeds drawn at each point without replacement, many
//!   times (the spread of what five realizations of this model show).
//! * **Null** (noise alone): at each point `k` runs drawn with replacement from the layout's
//!   runs pooled over the zoom, each with an independent random sign: the same per-run noise
//!   (magnitudes and block errors), no dependence on `Gamma` and no preferred direction.
//!
//! The p-values are the null's probabilities of a statistic at least the observed one. The
//! random streams are fixed ([`NULL_SEED`]), so the tables are reproducible bit for bit.

use rand::Rng;
use rand::SeedableRng;
use serde::Serialize;

/// Realizations per point (the paper's Fig. 2c: "each point is mediated over five
/// independent realizations").
pub const NULL_REALIZATIONS: usize = 5;

/// Bootstrap and null replicates.
pub const NULL_REPLICATES: usize = 20_000;

/// Seed of the random streams.
pub const NULL_SEED: u64 = 2028;

/// A point is significant beyond this many standard errors (the claims' 3).
pub const NULL_SIGNIFICANCE_K: f64 = 3.0;

/// The paper's zoom, `0.8 <= Gamma <= 1.05` (Fig. 2d).
pub const ZOOM: (f64, f64) = (0.8, 1.05);

/// One stored whole-window run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StoredRun {
    pub gamma: f64,
    pub seed: u64,
    /// `<V_x^CM>` over the whole window, m/s.
    pub vx_mean: f64,
    /// Its block error, m/s.
    pub vx_se: f64,
}

/// The runs of `runs.csv` (columns `family, gamma, seed, vx_mean_m_per_s, vx_se_blocks, ...`)
/// grouped by family, in order of appearance. Errors name the file, the line and the field.
pub fn parse_runs_csv(text: &str, file: &str) -> Result<Vec<(String, Vec<StoredRun>)>, String> {
    let mut lines = text.lines();
    let header: Vec<&str> = lines
        .next()
        .ok_or_else(|| format!("{file}: empty file"))?
        .split(',')
        .collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or_else(|| format!("{file}: no column `{name}` in the header"))
    };
    let (cf, cg, cs, cm, ce) = (
        col("family")?,
        col("gamma")?,
        col("seed")?,
        col("vx_mean_m_per_s")?,
        col("vx_se_blocks")?,
    );
    let mut out: Vec<(String, Vec<StoredRun>)> = Vec::new();
    for (i, line) in lines.enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').collect();
        let get = |c: usize, name: &str| -> Result<&str, String> {
            f.get(c)
                .copied()
                .ok_or_else(|| format!("{file}: line {}: no field `{name}`", i + 2))
        };
        let num = |c: usize, name: &str| -> Result<f64, String> {
            let s = get(c, name)?;
            s.parse::<f64>()
                .map_err(|_| format!("{file}: line {}: `{name}` = {s:?} is not a number", i + 2))
        };
        let family = get(cf, "family")?.to_string();
        let seed_s = get(cs, "seed")?;
        let run = StoredRun {
            gamma: num(cg, "gamma")?,
            seed: seed_s.parse().map_err(|_| {
                format!(
                    "{file}: line {}: `seed` = {seed_s:?} is not an integer",
                    i + 2
                )
            })?,
            vx_mean: num(cm, "vx_mean_m_per_s")?,
            vx_se: num(ce, "vx_se_blocks")?,
        };
        match out.iter_mut().find(|(f, _)| *f == family) {
            Some((_, v)) => v.push(run),
            None => out.push((family, vec![run])),
        }
    }
    Ok(out)
}

/// The `(label, gamma)` of the points a sweep's `summary.json` lists under
/// `metrics.intact_points` (the points whose structure held in enough runs).
pub fn intact_points(
    summary: &serde_json::Value,
    file: &str,
) -> Result<Vec<(String, f64)>, String> {
    let arr = summary
        .pointer("/metrics/intact_points")
        .and_then(|v| v.as_array())
        .ok_or_else(|| format!("{file}: no array metrics.intact_points"))?;
    arr.iter()
        .enumerate()
        .map(|(i, p)| {
            let label = p.get("label").and_then(|v| v.as_str());
            let gamma = p.get("gamma").and_then(|v| v.as_f64());
            match (label, gamma) {
                (Some(l), Some(g)) => Ok((l.to_string(), g)),
                _ => Err(format!(
                    "{file}: metrics.intact_points[{i}] needs a string `label` and a number `gamma`"
                )),
            }
        })
        .collect()
}

/// The mean of `k` runs with the claims' point error: `(mean, max(std/sqrt(k), sqrt(sum
/// se^2)/k))` (for `k = 1` the block error alone).
pub fn point(runs: &[(f64, f64)]) -> (f64, f64) {
    let n = runs.len();
    let means: Vec<f64> = runs.iter().map(|r| r.0).collect();
    let m = crate::util::stats::mean(&means);
    let blocks = runs.iter().map(|r| r.1 * r.1).sum::<f64>().sqrt() / n.max(1) as f64;
    let se = if n > 1 {
        crate::util::stats::std_error(&means).max(blocks)
    } else {
        blocks
    };
    (m, se)
}

/// What one curve shows (module doc).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CurveStats {
    /// Sign changes between neighbouring points.
    pub sign_changes: usize,
    /// Sign changes among the significant points.
    pub significant_sign_changes: usize,
    /// Significant points.
    pub significant: usize,
    /// The largest `|mean|`, m/s.
    pub max_abs: f64,
}

/// The statistics of a curve of `(mean, se)` points in `Gamma` order.
pub fn curve_stats(points: &[(f64, f64)]) -> CurveStats {
    let changes = |s: &[f64]| s.windows(2).filter(|w| w[0] * w[1] < 0.0).count();
    let all: Vec<f64> = points.iter().map(|p| p.0).collect();
    let sig: Vec<f64> = points
        .iter()
        .filter(|p| p.0.abs() > NULL_SIGNIFICANCE_K * p.1)
        .map(|p| p.0)
        .collect();
    CurveStats {
        sign_changes: changes(&all),
        significant_sign_changes: changes(&sig),
        significant: sig.len(),
        max_abs: all.iter().fold(0.0, |a, b| a.max(b.abs())),
    }
}

/// Quantiles of a statistic over replicates.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Spread {
    pub mean: f64,
    pub q05: f64,
    pub q50: f64,
    pub q95: f64,
}

impl Spread {
    fn of(mut x: Vec<f64>) -> Spread {
        x.sort_by(f64::total_cmp);
        let q = |p: f64| x[((p * (x.len() - 1) as f64).round() as usize).min(x.len() - 1)];
        Spread {
            mean: crate::util::stats::mean(&x),
            q05: q(0.05),
            q50: q(0.5),
            q95: q(0.95),
        }
    }
}

/// A distribution of [`CurveStats`] over replicates.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CurveDistribution {
    pub sign_changes: Spread,
    pub significant_sign_changes: Spread,
    pub significant: Spread,
    /// m/s.
    pub max_abs: Spread,
    /// Fraction of the replicates with at least two sign changes ("multiple inversions").
    pub multiple_inversions: f64,
    /// The same among significant points.
    pub multiple_significant_inversions: f64,
}

fn distribution(stats: &[CurveStats]) -> CurveDistribution {
    let col = |f: fn(&CurveStats) -> f64| Spread::of(stats.iter().map(f).collect());
    let frac = |f: fn(&CurveStats) -> bool| {
        stats.iter().filter(|s| f(s)).count() as f64 / stats.len().max(1) as f64
    };
    CurveDistribution {
        sign_changes: col(|s| s.sign_changes as f64),
        significant_sign_changes: col(|s| s.significant_sign_changes as f64),
        significant: col(|s| s.significant as f64),
        max_abs: col(|s| s.max_abs),
        multiple_inversions: frac(|s| s.sign_changes >= 2),
        multiple_significant_inversions: frac(|s| s.significant_sign_changes >= 2),
    }
}

/// The null model of one layout.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LayoutNull {
    pub layout: String,
    /// The zoom's grid points.
    pub gammas: Vec<f64>,
    /// Stored runs per point (the fewest over the points).
    pub runs_per_point: usize,
    /// Realizations per curve.
    pub realizations: usize,
    /// The curve of seeds `1..k` at every point.
    pub observed: CurveStats,
    /// `k` stored seeds resampled at each point.
    pub resampled: CurveDistribution,
    /// Noise alone (module doc).
    pub null: CurveDistribution,
    /// `P_null(sign changes >= observed)`.
    pub p_sign_changes: f64,
    /// `P_null(significant sign changes >= observed)`.
    pub p_significant_sign_changes: f64,
    /// `P_null(max |mean| >= observed)`.
    pub p_max_abs: f64,
}

/// The null model of one layout's zoom runs (`runs` of that layout with `Gamma` in the zoom;
/// at least `k` per point). `None` with fewer than two points or `k` runs at some point.
pub fn layout_null(
    layout: &str,
    runs: &[StoredRun],
    k: usize,
    replicates: usize,
    seed: u64,
) -> Option<LayoutNull> {
    let mut gammas: Vec<f64> = runs.iter().map(|r| r.gamma).collect();
    gammas.sort_by(f64::total_cmp);
    gammas.dedup();
    let mut at: Vec<Vec<StoredRun>> = gammas
        .iter()
        .map(|&g| runs.iter().filter(|r| r.gamma == g).copied().collect())
        .collect();
    for v in &mut at {
        v.sort_by_key(|r| r.seed);
    }
    let per_point = at.iter().map(|v| v.len()).min().unwrap_or(0);
    if gammas.len() < 2 || per_point < k || k == 0 {
        return None;
    }
    let obs = curve_stats(
        &at.iter()
            .map(|v| {
                point(
                    &v[..k]
                        .iter()
                        .map(|r| (r.vx_mean, r.vx_se))
                        .collect::<Vec<_>>(),
                )
            })
            .collect::<Vec<_>>(),
    );
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let mut resampled = Vec::with_capacity(replicates);
    for _ in 0..replicates {
        let pts: Vec<(f64, f64)> = at
            .iter()
            .map(|v| {
                // k distinct seeds of the point (partial Fisher-Yates on indices)
                let mut idx: Vec<usize> = (0..v.len()).collect();
                for j in 0..k {
                    let s = rng.gen_range(j..idx.len());
                    idx.swap(j, s);
                }
                point(
                    &idx[..k]
                        .iter()
                        .map(|&i| (v[i].vx_mean, v[i].vx_se))
                        .collect::<Vec<_>>(),
                )
            })
            .collect();
        resampled.push(curve_stats(&pts));
    }
    let pool: Vec<StoredRun> = at.iter().flatten().copied().collect();
    let mut null = Vec::with_capacity(replicates);
    for _ in 0..replicates {
        let pts: Vec<(f64, f64)> = (0..gammas.len())
            .map(|_| {
                let draws: Vec<(f64, f64)> = (0..k)
                    .map(|_| {
                        let r = pool[rng.gen_range(0..pool.len())];
                        let s = if rng.gen::<bool>() { 1.0 } else { -1.0 };
                        (s * r.vx_mean, r.vx_se)
                    })
                    .collect();
                point(&draws)
            })
            .collect();
        null.push(curve_stats(&pts));
    }
    let p = |f: &dyn Fn(&CurveStats) -> bool| {
        null.iter().filter(|s| f(s)).count() as f64 / null.len() as f64
    };
    Some(LayoutNull {
        layout: layout.to_string(),
        runs_per_point: per_point,
        realizations: k,
        observed: obs,
        p_sign_changes: p(&|s| s.sign_changes >= obs.sign_changes),
        p_significant_sign_changes: p(&|s| {
            s.significant_sign_changes >= obs.significant_sign_changes
        }),
        p_max_abs: p(&|s| s.max_abs >= obs.max_abs),
        resampled: distribution(&resampled),
        null: distribution(&null),
        gammas,
    })
}

/// The null model of one reading: every layout of its `runs.csv` with no intact point in the
/// zoom, from the runs inside the zoom. `intact` is the summary's list of intact points.
pub fn reading_null(
    runs: &[(String, Vec<StoredRun>)],
    intact: &[(String, f64)],
) -> Vec<LayoutNull> {
    let inside = |g: f64| g >= ZOOM.0 - 1e-9 && g <= ZOOM.1 + 1e-9;
    runs.iter()
        .filter(|(l, _)| !intact.iter().any(|(il, g)| il == l && inside(*g)))
        .enumerate()
        .filter_map(|(i, (l, rs))| {
            let zoom: Vec<StoredRun> = rs.iter().filter(|r| inside(r.gamma)).copied().collect();
            layout_null(
                l,
                &zoom,
                NULL_REALIZATIONS,
                NULL_REPLICATES,
                NULL_SEED + i as u64,
            )
        })
        .collect()
}

/// Where the ordered sweeps' whole-window runs are committed, per reading: `(reading, the
/// directory under the report root holding runs.csv and summary.json)`.
pub const SOURCES: [(&str, &str); 2] = [
    ("eight_columns-settle", "claim_symmetry"),
    (
        "plate_mirror-settle",
        "readings/plate_mirror-settle/claim_symmetry",
    ),
];

/// The null model of every reading of [`SOURCES`] under `report_root`. Errors name the file.
pub fn committed(report_root: &std::path::Path) -> Result<Vec<(String, Vec<LayoutNull>)>, String> {
    SOURCES
        .iter()
        .map(|(reading, dir)| {
            let d = report_root.join(dir);
            let read = |name: &str| {
                let p = d.join(name);
                std::fs::read_to_string(&p)
                    .map_err(|e| format!("{}: {e}", p.display()))
                    .map(|t| (t, p.display().to_string()))
            };
            let (csv, csv_name) = read("runs.csv")?;
            let (json, json_name) = read("summary.json")?;
            let runs = parse_runs_csv(&csv, &csv_name)?;
            let summary: serde_json::Value =
                serde_json::from_str(&json).map_err(|e| format!("{json_name}: {e}"))?;
            let intact = intact_points(&summary, &json_name)?;
            Ok((reading.to_string(), reading_null(&runs, &intact)))
        })
        .collect()
}
