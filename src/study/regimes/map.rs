//! One variant's regime map: the runs' [`Row`]s grouped into points (one family at one
//! `Gamma`), each point's votes and regime labels, and the boundaries of [`super::rules`]
//! (`Gamma_s` per reading and per ordered family, `Gamma_f` and `Gamma_d` of the random
//! packings), with the validity boundary of each family (runs stopped on the overlap guard).
//! Pure: built from rows, so `--merge` and the report re-decide from the committed CSV.

use super::rules::{upper_edge, validity, votes, Boundary, Question, Row, Validity, Vote};
use crate::util::stats;
use serde::Serialize;

/// The regime labels of one point, as the later verdicts read them: each is the majority of
/// the point's completed runs (`None` where the question does not apply or no run completed).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Labels {
    /// The layout held over >= 80 % of the window (ordered families).
    pub intact: Option<bool>,
    /// Most grains changed neighbours within a lag.
    pub fluid: Option<bool>,
    /// The drift is significant and above the floor.
    pub drift_significant: Option<bool>,
}

/// One family at one `Gamma`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MapPoint {
    /// `random` or `<reading>/<layout>`.
    pub family: String,
    pub reading: Option<String>,
    pub packing: String,
    pub gamma: f64,
    pub runs: usize,
    /// Runs stopped on the overlap guard.
    pub stopped: usize,
    pub intact: Option<Vote>,
    pub fluid: Vote,
    pub fluid_msd: Vote,
    pub drift: Vote,
    pub labels: Labels,
    /// Medians over the completed runs.
    pub median_changed_fraction: f64,
    pub median_msd_rel: f64,
    pub median_intact_fraction: f64,
    pub median_abs_vx: f64,
    /// The smallest drift the point's runs can call significant: median of `3 se'`, m/s.
    pub detectable_vx: f64,
    pub median_flight_fraction: f64,
    pub median_sliding_fraction: f64,
    pub median_lid_fraction: f64,
    pub median_lid_force_over_weight: f64,
    pub median_vx_var: f64,
}

/// A boundary of one family or group of families.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NamedBoundary {
    /// What it is the boundary of: a reading (its asymmetric layouts pooled) or a family.
    pub of: String,
    /// The layouts whose runs vote together.
    pub pooled: Vec<String>,
    /// The votes along the grid.
    pub votes: Vec<Vote>,
    pub boundary: Boundary,
}

/// One variant's map.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VariantMap {
    pub variant: String,
    pub points: Vec<MapPoint>,
    /// `Gamma_s` per reading: its asymmetric layouts (BL, BR) pooled, "most runs" (the
    /// paper's `Gamma ~ 3` is where "moderate vibrations destroy the asymmetric configuration
    /// of defects"; the defect-free FC has its own row in `gamma_s_family`).
    pub gamma_s: Vec<NamedBoundary>,
    /// `Gamma_s` per ordered family.
    pub gamma_s_family: Vec<NamedBoundary>,
    /// `Gamma_f` of the random packings (upper edge of "not fluid").
    pub gamma_f: Option<Boundary>,
    /// The same by the mean square displacement (shown beside).
    pub gamma_f_msd: Option<Boundary>,
    /// `Gamma_d` of the random packings (upper edge of "drift significant").
    pub gamma_d: Option<Boundary>,
    /// Per family, where runs stopped on the overlap guard.
    pub validity: Vec<(String, Validity)>,
}

fn median_of(rows: &[&Row], f: impl Fn(&Row) -> f64) -> f64 {
    let v: Vec<f64> = rows
        .iter()
        .filter(|r| r.completed())
        .map(|r| f(r))
        .filter(|x| x.is_finite())
        .collect();
    if v.is_empty() {
        f64::NAN
    } else {
        stats::median(&v)
    }
}

/// The paper's asymmetric layouts (those whose defects break the mirror symmetry; the list
/// claim_symmetry tests, kept here because an exploration imports no claim module).
pub const ASYMMETRIC: [&str; 4] = ["bl", "br", "tl", "tr"];

/// Whether a layout breaks the symmetry ([`ASYMMETRIC`]).
pub fn asymmetric(packing: &str) -> bool {
    ASYMMETRIC.contains(&packing)
}

/// The names in order of first appearance.
fn ordered_unique(it: impl Iterator<Item = String>) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for s in it {
        if !out.contains(&s) {
            out.push(s);
        }
    }
    out
}

/// The map of `rows` (all of one variant).
pub fn build_map(variant: &str, rows: &[Row]) -> VariantMap {
    let families = ordered_unique(rows.iter().map(Row::family));
    let mut points = Vec::new();
    let mut validity_of = Vec::new();
    let mut gamma_s_family = Vec::new();
    for fam in &families {
        let fr: Vec<&Row> = rows.iter().filter(|r| r.family() == *fam).collect();
        let ordered = fr[0].reading.is_some();
        let mut gs: Vec<f64> = fr.iter().map(|r| r.gamma).collect();
        gs.sort_by(f64::total_cmp);
        gs.dedup();
        for g in gs {
            let at: Vec<&Row> = fr.iter().copied().filter(|r| r.gamma == g).collect();
            let vote = |q: Question| Vote::of(g, at.iter().map(|r| q.ask(r)));
            let intact = ordered.then(|| vote(Question::Intact));
            let fluid = vote(Question::Fluid);
            let drift = vote(Question::DriftSignificant);
            let label = |v: &Vote| (v.n > 0).then(|| v.majority());
            points.push(MapPoint {
                family: fam.clone(),
                reading: at[0].reading.clone(),
                packing: at[0].packing.clone(),
                gamma: g,
                runs: at.len(),
                stopped: at.iter().filter(|r| !r.completed()).count(),
                labels: Labels {
                    intact: intact.as_ref().and_then(label),
                    fluid: label(&fluid),
                    drift_significant: label(&drift),
                },
                intact,
                fluid,
                fluid_msd: vote(Question::FluidMsd),
                drift,
                median_changed_fraction: median_of(&at, |r| r.changed_fraction),
                median_msd_rel: median_of(&at, |r| r.msd_rel),
                median_intact_fraction: median_of(&at, |r| r.intact_fraction),
                median_abs_vx: median_of(&at, |r| r.vx_mean.abs()),
                detectable_vx: median_of(&at, |r| super::rules::DRIFT_K * r.corrected_se()),
                median_flight_fraction: median_of(&at, |r| r.flight_fraction),
                median_sliding_fraction: median_of(&at, |r| r.sliding_fraction),
                median_lid_fraction: median_of(&at, |r| r.lid_fraction),
                median_lid_force_over_weight: median_of(&at, |r| r.lid_force_over_weight),
                median_vx_var: median_of(&at, |r| r.vx_var),
            });
        }
        validity_of.push((fam.clone(), validity(&fr)));
        if ordered {
            let v = votes(&fr, Question::Intact);
            gamma_s_family.push(NamedBoundary {
                of: fam.clone(),
                pooled: vec![fr[0].packing.clone()],
                boundary: upper_edge(&v),
                votes: v,
            });
        }
    }
    let readings = ordered_unique(rows.iter().filter_map(|r| r.reading.clone()));
    let gamma_s = readings
        .iter()
        .filter_map(|rd| {
            let rr: Vec<&Row> = rows
                .iter()
                .filter(|r| r.reading.as_deref() == Some(rd.as_str()) && asymmetric(&r.packing))
                .collect();
            if rr.is_empty() {
                return None;
            }
            let v = votes(&rr, Question::Intact);
            Some(NamedBoundary {
                of: rd.clone(),
                pooled: ordered_unique(rr.iter().map(|r| r.packing.clone())),
                boundary: upper_edge(&v),
                votes: v,
            })
        })
        .collect();
    let random: Vec<&Row> = rows.iter().filter(|r| r.reading.is_none()).collect();
    let edge = |q: Question| (!random.is_empty()).then(|| upper_edge(&votes(&random, q)));
    VariantMap {
        variant: variant.to_string(),
        points,
        gamma_s,
        gamma_s_family,
        gamma_f: edge(Question::NotFluid),
        gamma_f_msd: edge(Question::NotFluidMsd),
        gamma_d: edge(Question::DriftSignificant),
        validity: validity_of,
    }
}
