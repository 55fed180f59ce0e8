//! What the claims' v2 rules read from the committed regime map
//! (`report/explore_regimes/summary.json`, issue 28), and the rules of RULES_V2 section 3 that
//! turn it into "the paper's regime is absent at this Gamma" or "decide here instead".
//!
//! Only the paper's variant (the paper's table, `name = "paper"`) is read: the other variants
//! are the map's sensitivity screen, never the claims' model. The boundaries are the map's
//! intervals `[lo, hi]` on its grid: `lo` the last grid point in the lower regime, `hi` the
//! first grid point in the upper one (RULES_V2 3 and `src/study/regimes/rules.rs`).

use crate::study::error::StudyError;
use serde_json::Value;
use std::path::Path;

/// Where the map lives, relative to the report root.
pub const MAP_SUMMARY: &str = "explore_regimes/summary.json";
/// The map's variant that stands for the model of the claims: the paper's table.
pub const PAPER_VARIANT: &str = "paper";
/// How many of the map's fluid grid Gammas the regime runs take (RULES_V2 4.1 and 6.4).
pub const REGIME_POINTS: usize = 2;
/// Pour seeds per regime Gamma (RULES_V2 6.4).
pub const REGIME_SEEDS: usize = 10;

/// A boundary's interval on the map's grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Interval {
    /// The last grid Gamma still in the lower regime.
    pub lo: f64,
    /// The first grid Gamma in the upper regime.
    pub hi: f64,
    /// The map's text, e.g. `19 [16, 32]`.
    pub text: String,
}

/// The paper variant's part of the map that the claims read.
#[derive(Debug, Clone, PartialEq)]
pub struct RegimeMap {
    /// `Gamma_f`: random packings fluid by the map's deciding measure (`None`: the map did not
    /// find the boundary on its grid, or ran no random packing).
    pub gamma_f: Option<Interval>,
    /// The map's grid Gammas of the random packings labelled fluid, ascending.
    pub fluid_gammas: Vec<f64>,
    /// `Gamma_s` per reading of the ordered layouts (pooled asymmetric layouts).
    pub gamma_s: Vec<(String, Interval)>,
    /// How many variants the screen ran besides the paper's table, and those that move a
    /// boundary to the paper's value (`variant: boundary interval`, the map's item-4 rule).
    pub other_variants: usize,
    pub reaching_paper: Vec<String>,
}

/// How the regime version of `drift_vanishes_when_fluidized` finds its runs (RULES_V2 4.1).
#[derive(Debug, Clone, PartialEq)]
pub enum FluidRuns {
    /// The claim's own runs at Gamma above `above` (the upper end of Gamma_f's interval).
    Claim { above: f64 },
    /// The claim's grid has no such Gamma: the regime runs at these map Gammas.
    Regime { gammas: Vec<f64> },
    /// The map names no fluid point: nothing to decide on.
    NoFluid,
}

fn interval(b: &Value) -> Option<Interval> {
    Some(Interval {
        lo: b["lo"].as_f64()?,
        hi: b["hi"].as_f64()?,
        text: b["text"].as_str().unwrap_or_default().to_string(),
    })
}

impl RegimeMap {
    /// Read `root/explore_regimes/summary.json`; `None` when the map is not committed.
    pub fn read(root: &Path) -> Result<Option<RegimeMap>, StudyError> {
        let p = root.join(MAP_SUMMARY);
        let Ok(text) = std::fs::read_to_string(&p) else {
            return Ok(None);
        };
        let v: Value = serde_json::from_str(&text).map_err(|e| {
            StudyError::Claim(format!("{}: not a regime map (JSON: {e})", p.display()))
        })?;
        RegimeMap::from_summary(&v)
            .map(Some)
            .map_err(|what| StudyError::Claim(format!("{}: {what}", p.display())))
    }

    /// The paper variant's boundaries and labels out of the map's summary.
    pub fn from_summary(v: &Value) -> Result<RegimeMap, String> {
        let paper = v["variants"]
            .as_array()
            .and_then(|vs| vs.iter().find(|x| x["name"] == PAPER_VARIANT))
            .ok_or_else(|| format!("field `variants`: no variant named `{PAPER_VARIANT}`"))?;
        let b = &paper["boundaries"];
        let gamma_s = b["gamma_s"]
            .as_array()
            .into_iter()
            .flatten()
            .filter_map(|s| Some((s["of"].as_str()?.to_string(), interval(&s["boundary"])?)))
            .collect();
        let mut fluid_gammas: Vec<f64> = paper["labels"]
            .as_array()
            .into_iter()
            .flatten()
            .filter(|l| l["family"] == "random" && l["fluid"] == true)
            .filter_map(|l| l["gamma"].as_f64())
            .collect();
        fluid_gammas.sort_by(f64::total_cmp);
        let other_variants = v["variants"]
            .as_array()
            .map_or(0, |a| a.len().saturating_sub(1));
        let reaching_paper = v["reaching_paper"]
            .as_array()
            .into_iter()
            .flatten()
            .map(|r| {
                format!(
                    "{}: {} {}",
                    r["variant"].as_str().unwrap_or("?"),
                    r["boundary"].as_str().unwrap_or("?"),
                    r["interval"].as_str().unwrap_or("?")
                )
            })
            .collect();
        Ok(RegimeMap {
            gamma_f: interval(&b["gamma_f"]),
            fluid_gammas,
            gamma_s,
            other_variants,
            reaching_paper,
        })
    }

    /// Gamma_s of `reading`, if the map covers it.
    pub fn gamma_s_of(&self, reading: &str) -> Option<&Interval> {
        self.gamma_s
            .iter()
            .find(|(r, _)| r == reading)
            .map(|(_, i)| i)
    }

    /// RULES_V2 3: an ordered statement's nominal Gamma range `[g_lo, g_hi]` lies in a regime
    /// absent from the model when it lies above the upper end of Gamma_s's interval of the
    /// claim's reading: `g_lo > hi` (a range that reaches into the interval does not lie above
    /// it; a single Gamma is `g_lo = g_hi`). `None` when the map does not cover the reading.
    pub fn ordered_absent(&self, reading: &str, g_lo: f64) -> Option<bool> {
        self.gamma_s_of(reading).map(|i| g_lo > i.hi)
    }

    /// RULES_V2 3: the fluidized regime is absent at the nominal Gamma > 10 when every such
    /// Gamma of the claim's grid lies below the lower end of Gamma_f's interval (strictly: the
    /// lower end is itself a grid point the map labels not fluid, but the boundary may lie just
    /// above it). `false` when the map has no Gamma_f or the grid no such Gamma.
    pub fn fluid_absent(&self, nominal_gammas: &[f64]) -> bool {
        match &self.gamma_f {
            Some(i) => !nominal_gammas.is_empty() && nominal_gammas.iter().all(|g| *g < i.lo),
            None => false,
        }
    }

    /// RULES_V2 4.1: the runs the regime version decides on, for a claim whose grid is
    /// `claim_gammas`.
    pub fn fluid_runs(&self, claim_gammas: &[f64]) -> FluidRuns {
        if let Some(i) = &self.gamma_f {
            if claim_gammas.iter().any(|g| *g > i.hi) {
                return FluidRuns::Claim { above: i.hi };
            }
        }
        if self.fluid_gammas.is_empty() {
            return FluidRuns::NoFluid;
        }
        FluidRuns::Regime {
            gammas: self
                .fluid_gammas
                .iter()
                .take(REGIME_POINTS)
                .cloned()
                .collect(),
        }
    }

    /// `Gamma_f`'s interval as the map writes it, or why there is none.
    fn gamma_f_text(&self) -> &str {
        self.gamma_f
            .as_ref()
            .map_or("not found on the grid", |i| i.text.as_str())
    }

    /// The reproduction summary's block: where the paper's regimes lie in the model.
    pub fn page_block(&self) -> String {
        let s: Vec<String> = self
            .gamma_s
            .iter()
            .map(|(r, i)| format!("Gamma_s = {} ({r})", i.text))
            .collect();
        let reach = if self.reaching_paper.is_empty() {
            format!(
                "None of the map's {} variants of the choices the paper leaves open brings a boundary to the paper's value.",
                self.other_variants
            )
        } else {
            format!(
                "Variants that bring a boundary to the paper's value: {}.",
                self.reaching_paper.join("; ")
            )
        };
        let ordered = if s.is_empty() {
            "not mapped".to_string()
        } else {
            s.join("; ")
        };
        let fluid = self.gamma_f_text();
        let mut md = String::from("### Where the paper's regimes lie in the model\n\n");
        md.push_str(
            "From the regime map (report/explore_regimes/, the paper's table; RULES_V2 3 and 11 \
             say how the checks read it).\n\n| regime | the paper | this model | what the checks \
             do |\n|---|---|---|---|\n",
        );
        md.push_str(&format!(
            "| asymmetric ordered layouts intact | up to Gamma ~ 3; sign changes \"with fixed \
             structure\" in 0.8-1.05 | {ordered} | a statement that needs an intact layout at \
             a Gamma above the interval (the Gamma 1.25 panels) is inconclusive, \"regime absent\", \
             and its regime version decides where the layout holds |\n"
        ));
        md.push_str(&format!(
            "| random packings fluid | \"typically Gamma > 10\" | Gamma_f = {fluid}; fluid grid \
             Gammas {:?} | the nominal check decides at the claim's Gamma > 10; the regime version \
             on runs at the map's smallest fluid Gammas |\n\n{reach}\n\n",
            self.fluid_gammas
        ));
        md
    }

    /// One line for a claim's notes: the boundaries the claim reads.
    pub fn note(&self) -> String {
        let s: Vec<String> = self
            .gamma_s
            .iter()
            .map(|(r, i)| format!("Gamma_s ({r}) {}", i.text))
            .collect();
        format!(
            "regime map (report/explore_regimes, the paper's table): Gamma_f {}; {}; fluid grid Gammas {:?}",
            self.gamma_f_text(),
            if s.is_empty() { "no ordered layouts".to_string() } else { s.join(", ") },
            self.fluid_gammas
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn map(lo: f64, hi: f64, fluid: &[f64]) -> RegimeMap {
        let labels: Vec<Value> = fluid
            .iter()
            .map(|g| json!({"family": "random", "gamma": g, "fluid": true}))
            .chain([json!({"family": "random", "gamma": 1.0, "fluid": false})])
            .collect();
        RegimeMap::from_summary(&json!({"variants": [
            {"name": "e0.9", "boundaries": {}},
            {"name": "paper", "labels": labels, "boundaries": {
                "gamma_f": {"lo": lo, "hi": hi, "text": "t"},
                "gamma_s": [{"of": "r", "boundary": {"lo": 0.707, "hi": 1.0, "text": "s"}}]}}
        ]}))
        .unwrap()
    }

    #[test]
    fn the_map_reads_the_paper_variant() {
        let m = map(16.0, 32.0, &[45.3, 22.6, 32.0]);
        assert_eq!(m.fluid_gammas, vec![22.6, 32.0, 45.3]);
        assert_eq!(m.gamma_f.as_ref().map(|i| (i.lo, i.hi)), Some((16.0, 32.0)));
        assert!(RegimeMap::from_summary(&json!({"variants": []})).is_err());
    }

    #[test]
    fn fluid_rules_reach_every_outcome() {
        let m = map(16.0, 32.0, &[22.6, 32.0, 45.3]);
        // the lower end itself is not below it
        assert!(!m.fluid_absent(&[12.0, 14.0, 16.0]));
        assert!(m.fluid_absent(&[12.0, 14.0]));
        assert!(!m.fluid_absent(&[]));
        assert_eq!(
            m.fluid_runs(&[12.0, 40.0]),
            FluidRuns::Claim { above: 32.0 }
        );
        assert_eq!(
            m.fluid_runs(&[12.0, 16.0]),
            FluidRuns::Regime {
                gammas: vec![22.6, 32.0]
            }
        );
        assert_eq!(map(16.0, 32.0, &[]).fluid_runs(&[16.0]), FluidRuns::NoFluid);
    }

    #[test]
    fn ordered_rule_needs_the_range_above_the_interval() {
        let m = map(16.0, 32.0, &[]);
        assert_eq!(m.ordered_absent("r", 1.25), Some(true));
        assert_eq!(m.ordered_absent("r", 0.8), Some(false));
        assert_eq!(m.ordered_absent("r", 1.0), Some(false));
        assert_eq!(m.ordered_absent("other", 1.25), None);
    }

    #[test]
    fn the_page_block_names_the_boundaries_and_the_variants() {
        let m = map(16.0, 32.0, &[22.6]);
        let b = m.page_block();
        assert!(
            b.contains("Gamma_s = s (r)") && b.contains("Gamma_f = t"),
            "{b}"
        );
        assert!(b.contains("None of the map's 1 variants"), "{b}");
        let mut r = m.clone();
        r.reaching_paper = vec!["x: Gamma_f [8, 11]".into()];
        assert!(r.page_block().contains("x: Gamma_f [8, 11]"));
    }
}
