//! `claim_robustness` (issue 13): every DEM claim's key checks re-decided under the choices the
//! paper does not fix, and the rule that says whether a verdict survives them.
//!
//! * [`Variant`] is one such choice: the paper's softened moduli stiffened x10 or x100 with the
//!   restitution kept (as in `accuracy_cost`, [`crate::study::accuracy::stiffen`], each at its
//!   own `dt = 0.2 t_ray(Y)`), the time step halved, another preparation of the packing
//!   (random insertion into the closed box with a short settle for the random packings; with or
//!   without the settle for the ordered ones), the settle doubled, the measured window doubled,
//!   and another reading of the ordered layouts. A variant acts on a claim's family scene and
//!   windows by pure functions ([`Variant::apply`], [`Variant::candidate`]) before the member is
//!   made, so the member's key (the hash of its scene and windows, [`super::run::member_key`]) is the
//!   variant's own: results of different variants never mix, and [`Variant::Base`] is the
//!   identity, whose keys are exactly those of the claims' own runs (their stored results are
//!   reused).
//! * [`decide`] is the robustness rule, fixed before any run: a check is *robust* when every
//!   variant keeps the base verdict; *not robust* when some variant reaches the opposite
//!   decided verdict (those variants are named); otherwise *inconclusive* (the base verdict is
//!   itself inconclusive, or some variant no longer decides; those are named).

use super::layouts::{Candidate, Preparation};
use super::run::{DemRun, RunResult, Timing};
use crate::model::lattice::Reading;
use crate::scene::{ParticlesSpec, Scene};
use crate::study::error::StudyError;
use crate::verdict::{Check, Verdict};
use serde::{Deserialize, Serialize};

/// The stiffness factors of the issue: every Young's modulus times 10 and 100 (x1000 is real
/// steel, 24x the cost of the paper's run in `accuracy_cost`).
pub const STIFFNESS_FACTORS: [u32; 2] = [10, 100];

/// The settle of the [`Variant::Inserted`] preparation lasts this many free-fall times of the
/// box height, `sqrt(2 H / g)` (0.10 s for the 50 mm of quasi2d_random): long enough for a grain
/// released at the lid to reach the floor and for a few bounces (restitution 0.69) to decay,
/// short next to the poured builder's 1 s. A "short settle", by a rule on the geometry only.
pub const INSERT_SETTLE_FREE_FALLS: f64 = 3.0;

/// A realization of the [`Variant::Inserted`] preparation whose insertion finds no room for
/// every grain (random sequential insertion at the box's solid fraction can jam: the quasi-2D
/// slab holds the grains at an area fraction near 0.47) is redrawn with the seed
/// `seed + k INSERT_RESEED_STRIDE`, `k = 1, 2, ...` (the first that inserts), at most
/// [`INSERT_MAX_REDRAWS`] times. Fixed when the first full run met such a seed (seed 6), before
/// any inserted run of it: the rule looks at the insertion only, never at a run's outcome.
pub const INSERT_RESEED_STRIDE: u64 = 1000;

/// See [`INSERT_RESEED_STRIDE`].
pub const INSERT_MAX_REDRAWS: u64 = 10;

/// The seeds of the [`Variant::Inserted`] realizations of `scene` (already prepared by
/// [`Variant::apply`]): each of `seeds`, or its redraw ([`INSERT_RESEED_STRIDE`]) when its
/// insertion jams; an error when no redraw inserts.
pub fn inserted_seeds(scene: &Scene, seeds: &[u64]) -> Result<Vec<u64>, String> {
    seeds
        .iter()
        .map(|&seed| {
            for k in 0..=INSERT_MAX_REDRAWS {
                let s = seed + k * INSERT_RESEED_STRIDE;
                let mut trial = scene.clone();
                super::run::set_seed(&mut trial, s);
                let valid = trial
                    .validate("claim_robustness inserted variant")
                    .map_err(|e| e.to_string())?;
                match crate::build::pour_insertion(&valid) {
                    Some(Ok(_)) | None => return Ok(s),
                    Some(Err(_)) => continue,
                }
            }
            Err(format!(
                "the inserted preparation of seed {seed} jams for every redraw up to seed {}",
                seed + INSERT_MAX_REDRAWS * INSERT_RESEED_STRIDE
            ))
        })
        .collect()
}

/// Which builder a family's scene uses, and so which variants apply to it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Kind {
    /// Random polydisperse packings (the poured builder): claim_fluidization.
    Random,
    /// The ordered layouts (the hexagonal builder): claim_symmetry, claim_mirror.
    Ordered,
}

/// One choice the paper leaves open, as it is varied here.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Variant {
    /// The claims' own runs (identity).
    Base,
    /// Every Young's modulus times the factor, restitution kept, `dt` over `sqrt(factor)`
    /// (`0.2 t_ray` of the stiffer grain).
    Stiffness(u32),
    /// The time step halved (0.1 t_ray).
    HalfDt,
    /// Random packings: grains inserted at random without overlap over the whole height between
    /// the plates, at rest, then a short settle ([`INSERT_SETTLE_FREE_FALLS`]) instead of the
    /// pour into a region above the box and its 1 s settle.
    Inserted,
    /// Ordered layouts: this preparation instead of the reading's (with or without the
    /// settle, [`Preparation`]).
    Prepared(Preparation),
    /// The settle before the vibration twice as long.
    SettleX2,
    /// The measured window twice as long (same transient and blocks).
    WindowX2,
    /// Ordered layouts: this reading of the paper's Fig. 1b-g instead of the configured one
    /// (same preparation).
    Reading(Reading),
}

impl Variant {
    /// The name in tables and on the command line: `base`, `stiffness_x10`, `dt_half`,
    /// `inserted`, `nosettle`, `settle_x2`, `window_x2`, `reading_cluster_flip`, ...
    pub fn name(&self) -> String {
        match self {
            Variant::Base => "base".into(),
            Variant::Stiffness(f) => format!("stiffness_x{f}"),
            Variant::HalfDt => "dt_half".into(),
            Variant::Inserted => "inserted".into(),
            Variant::Prepared(p) => p.name().into(),
            Variant::SettleX2 => "settle_x2".into(),
            Variant::WindowX2 => "window_x2".into(),
            Variant::Reading(r) => format!("reading_{}", r.name()),
        }
    }

    /// What the variant changes, for the README.
    pub fn describe(&self) -> String {
        match self {
            Variant::Base => "the claim's own runs".into(),
            Variant::Stiffness(f) => format!(
                "every Young's modulus x{f} (kn, kt x{f}; gamma_n, gamma_t x{f}^(3/5), restitution kept), dt = 0.2 t_ray(Y) (the paper's dt / sqrt({f}))"
            ),
            Variant::HalfDt => "dt / 2 (0.1 t_ray)".into(),
            Variant::Inserted => format!(
                "grains inserted at random without overlap over the whole height between the plates, at rest, then a settle of {INSERT_SETTLE_FREE_FALLS} free-fall times of that height (instead of the pour above the box and its 1 s settle); a seed whose insertion jams is redrawn as seed + {INSERT_RESEED_STRIDE} k"
            ),
            Variant::Prepared(p) => format!(
                "ordered packing prepared {} ({} s settle before the vibration)",
                p.name(),
                p.settle_time()
            ),
            Variant::SettleX2 => "the settle before the vibration twice as long".into(),
            Variant::WindowX2 => "the measured window twice as long".into(),
            Variant::Reading(r) => format!("layouts of reading {} ({})", r.name(), r.description()),
        }
    }

    /// Whether the variant applies to families of `kind`.
    pub fn applies(&self, kind: Kind) -> bool {
        match self {
            Variant::Inserted => kind == Kind::Random,
            Variant::Prepared(_) | Variant::Reading(_) => kind == Kind::Ordered,
            _ => true,
        }
    }

    /// The ordered layouts' reading and preparation under this variant, from the configured
    /// `base` (the identity for every variant but [`Variant::Prepared`] and
    /// [`Variant::Reading`]).
    pub fn candidate(&self, base: Candidate) -> Candidate {
        match *self {
            Variant::Prepared(prep) => Candidate { prep, ..base },
            Variant::Reading(reading) => Candidate { reading, ..base },
            _ => base,
        }
    }

    /// A family's scene and windows under this variant (a pure function; the ordered layouts'
    /// reading and preparation change through [`Variant::candidate`], so those two variants
    /// are the identity here). `Err` when the variant does not apply to the scene's builder.
    pub fn apply(&self, scene: &Scene, timing: Timing) -> Result<(Scene, Timing), String> {
        let kind = match &scene.particles {
            ParticlesSpec::Poured(_) => Kind::Random,
            ParticlesSpec::Hexagonal(_) => Kind::Ordered,
            _ => {
                return Err(format!(
                    "scene `{}`: claim_robustness varies poured or hexagonal packings only",
                    scene.name.as_deref().unwrap_or("(unnamed)")
                ))
            }
        };
        if !self.applies(kind) {
            return Err(format!(
                "variant {} does not apply to the {kind:?} packings of scene `{}`",
                self.name(),
                scene.name.as_deref().unwrap_or("(unnamed)")
            ));
        }
        let mut s = scene.clone();
        let mut t = timing;
        match *self {
            Variant::Base | Variant::Prepared(_) | Variant::Reading(_) => {}
            Variant::Stiffness(f) => {
                let f = f as f64;
                crate::study::accuracy::stiffen(&mut s, f);
                s.run.dt /= f.sqrt();
            }
            Variant::HalfDt => s.run.dt /= 2.0,
            Variant::Inserted => inserted(&mut s)?,
            Variant::SettleX2 => match &mut s.particles {
                ParticlesSpec::Poured(p) => p.settle_time *= 2.0,
                ParticlesSpec::Hexagonal(h) => h.settle_time *= 2.0,
                _ => {}
            },
            Variant::WindowX2 => t.measure *= 2.0,
        }
        Ok((s, t))
    }
}

/// The [`Variant::Inserted`] preparation of a poured scene: the insertion region is the whole
/// height `H` between the floor and the lid (its solid fraction, the grains' volume over the
/// box's, rounded up to 1e-4 so that the region stays inside the box) and the settle lasts
/// [`INSERT_SETTLE_FREE_FALLS`] `sqrt(2 H / |g|)` (rounded to the millisecond). The grains start
/// at rest inside the box; the builder settles them with the lid removed, which they do not
/// reach.
fn inserted(s: &mut Scene) -> Result<(), String> {
    let valid = s
        .validate("claim_robustness inserted variant")
        .map_err(|e| e.to_string())?;
    let (lo, hi) = valid.between_walls();
    let g = s.run.gravity;
    let ga = (0..3)
        .max_by(|&a, &b| g[a].abs().total_cmp(&g[b].abs()))
        .unwrap_or(2);
    let gnorm = g[ga].abs();
    if !(gnorm > 0.0) {
        return Err("the inserted preparation needs gravity".into());
    }
    let height = hi[ga] - lo[ga];
    let area: f64 = (0..3).filter(|&a| a != ga).map(|a| hi[a] - lo[a]).product();
    let ParticlesSpec::Poured(p) = &mut s.particles else {
        return Err("the inserted preparation needs a poured scene".into());
    };
    let volume: f64 = p
        .species
        .iter()
        .map(|sp| sp.count as f64 * 4.0 / 3.0 * std::f64::consts::PI * sp.radius.powi(3))
        .sum();
    p.fill_fraction = (volume / (area * height) * 1e4).ceil() / 1e4;
    p.settle_time = (INSERT_SETTLE_FREE_FALLS * (2.0 * height / gnorm).sqrt() * 1e3).round() / 1e3;
    Ok(())
}

/// The variants of `kind`'s families for `base` (the configured reading of the ordered
/// layouts), in table order: the base, the stiffness factors, dt / 2, the other preparation,
/// settle x2, window x2, and (ordered) the other readings.
pub fn variants(kind: Kind, base: Candidate) -> Vec<Variant> {
    let mut v = vec![Variant::Base];
    v.extend(STIFFNESS_FACTORS.iter().map(|&f| Variant::Stiffness(f)));
    v.push(Variant::HalfDt);
    match kind {
        Kind::Random => v.push(Variant::Inserted),
        Kind::Ordered => {
            let other = match base.prep {
                Preparation::Settled => Preparation::Unsettled,
                Preparation::Unsettled => Preparation::Settled,
            };
            v.push(Variant::Prepared(other));
        }
    }
    if !(kind == Kind::Ordered && base.prep == Preparation::Unsettled) {
        // doubling no settle changes nothing
        v.push(Variant::SettleX2);
    }
    v.push(Variant::WindowX2);
    if kind == Kind::Ordered {
        v.extend(
            Reading::ALL
                .iter()
                .filter(|&&r| r != base.reading)
                .map(|&r| Variant::Reading(r)),
        );
    }
    v
}

/// Whether a check keeps its verdict under the variants ([`decide`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Robustness {
    /// Every variant keeps the base verdict.
    Robust,
    /// Some variant reaches the opposite decided verdict.
    NotRobust,
    /// The base verdict is inconclusive, or some variant no longer decides (and none flips).
    Inconclusive,
}

impl Robustness {
    /// `robust`, `not_robust`, `inconclusive`.
    pub fn as_str(self) -> &'static str {
        match self {
            Robustness::Robust => "robust",
            Robustness::NotRobust => "not_robust",
            Robustness::Inconclusive => "inconclusive",
        }
    }

    /// As a check's verdict in `summary.json`: robust is the robustness claim reproduced, not
    /// robust not reproduced.
    pub fn verdict(self) -> Verdict {
        match self {
            Robustness::Robust => Verdict::Reproduced,
            Robustness::NotRobust => Verdict::NotReproduced,
            Robustness::Inconclusive => Verdict::Inconclusive,
        }
    }
}

/// The robustness of one check: its base verdict, the variants that flip it and those that do
/// not decide.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Decision {
    pub robustness: Robustness,
    pub base: Verdict,
    /// Variants whose decided verdict is the opposite of the base's.
    pub flipped: Vec<String>,
    /// Variants whose verdict is inconclusive while the base's is decided.
    pub undecided: Vec<String>,
}

/// The rule, fixed before any run. `base` is the check's verdict on the claim's own runs,
/// `variants` the verdicts under the other variants (only those that apply and were run).
/// * base inconclusive: [`Robustness::Inconclusive`] (there is no decided verdict to keep;
///   the variants that decide are listed as `flipped`, since they reach a verdict the base does
///   not);
/// * else, some variant decided the other way: [`Robustness::NotRobust`], naming them;
/// * else, some variant inconclusive: [`Robustness::Inconclusive`], naming them;
/// * else (every variant keeps it, including when there is no variant): [`Robustness::Robust`].
pub fn decide(base: Verdict, variants: &[(String, Verdict)]) -> Decision {
    let decided = |v: Verdict| v != Verdict::Inconclusive;
    let flipped: Vec<String> = variants
        .iter()
        .filter(|(_, v)| decided(*v) && *v != base)
        .map(|(n, _)| n.clone())
        .collect();
    let undecided: Vec<String> = variants
        .iter()
        .filter(|(_, v)| !decided(*v) && decided(base))
        .map(|(n, _)| n.clone())
        .collect();
    let robustness = if !decided(base) {
        Robustness::Inconclusive
    } else if !flipped.is_empty() {
        Robustness::NotRobust
    } else if !undecided.is_empty() {
        Robustness::Inconclusive
    } else {
        Robustness::Robust
    };
    Decision {
        robustness,
        base,
        flipped,
        undecided,
    }
}

/// A claim is robust when every one of its checks is; not robust when any is not; otherwise
/// inconclusive ([`Verdict::combine`] of [`Robustness::verdict`]).
pub fn combine(rows: &[Robustness]) -> Robustness {
    match Verdict::combine(rows.iter().map(|r| r.verdict())) {
        Verdict::Reproduced => Robustness::Robust,
        Verdict::NotReproduced => Robustness::NotRobust,
        Verdict::Inconclusive => Robustness::Inconclusive,
    }
}

/// A check of a DEM claim that `claim_robustness` re-decides, with the claim's own rule.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KeyCheck {
    /// claim_fluidization: [`super::fluid::coherent_motion`].
    Coherent,
    /// claim_fluidization: [`super::fluid::variance_set_by_driving`].
    Variance,
    /// claim_fluidization: [`super::fluid::drift_vanishes_when_fluidized`].
    Fluidized,
    /// claim_symmetry: [`super::ordered::symmetric_no_drift`] (intact parts).
    SymmetricNoDrift,
    /// claim_symmetry: [`super::ordered::asymmetric_drift`] (intact parts).
    AsymmetricDrift,
    /// claim_mirror: [`super::ordered::z_mirror_reverses`] (intact parts).
    ZMirror,
}

impl KeyCheck {
    /// The claim the check belongs to.
    pub fn claim(self) -> &'static str {
        match self {
            KeyCheck::Coherent | KeyCheck::Variance | KeyCheck::Fluidized => "claim_fluidization",
            KeyCheck::SymmetricNoDrift | KeyCheck::AsymmetricDrift => "claim_symmetry",
            KeyCheck::ZMirror => "claim_mirror",
        }
    }

    /// The check's name in its claim's summary.
    pub fn name(self) -> &'static str {
        match self {
            KeyCheck::Coherent => "grains_follow_centre_of_mass",
            KeyCheck::Variance => "variance_set_by_driving",
            KeyCheck::Fluidized => "drift_vanishes_when_fluidized",
            KeyCheck::SymmetricNoDrift => "symmetric_layouts_no_drift",
            KeyCheck::AsymmetricDrift => "asymmetric_layouts_drift",
            KeyCheck::ZMirror => "z_mirror_reverses_drift",
        }
    }

    /// The packings the check runs on.
    pub fn kind(self) -> Kind {
        match self {
            KeyCheck::Coherent | KeyCheck::Variance | KeyCheck::Fluidized => Kind::Random,
            _ => Kind::Ordered,
        }
    }

    /// The pass and fail thresholds of the check's value (for the figure).
    pub fn thresholds(self) -> [f64; 2] {
        use super::rules::{NULL_FAIL_K, SIGNIFICANCE_K};
        use super::{fluid, ordered};
        match self {
            KeyCheck::Coherent => [fluid::COHERENT_PASS, fluid::COHERENT_FAIL],
            KeyCheck::Variance => [fluid::SPREAD_RATIO_PASS, fluid::SPREAD_RATIO_FAIL],
            KeyCheck::Fluidized | KeyCheck::SymmetricNoDrift => [SIGNIFICANCE_K, NULL_FAIL_K],
            KeyCheck::AsymmetricDrift => [1.0, 0.5],
            KeyCheck::ZMirror => [1.0, ordered::MIRROR_INCONCLUSIVE_FRACTION],
        }
    }

    /// The claim's own decision on `runs` (for the ordered checks, on the intact parts of the
    /// windows, as the claims decide).
    pub fn decide(self, runs: &[RunResult]) -> Check {
        use super::{fluid, ordered};
        match self {
            KeyCheck::Coherent => fluid::coherent_motion(runs),
            KeyCheck::Variance => fluid::variance_set_by_driving(&super::run::points(runs)),
            KeyCheck::Fluidized => fluid::drift_vanishes_when_fluidized(runs),
            KeyCheck::SymmetricNoDrift => {
                ordered::symmetric_no_drift(&super::run::intact_points(runs))
            }
            KeyCheck::AsymmetricDrift => {
                ordered::asymmetric_drift(&super::run::intact_points(runs))
            }
            KeyCheck::ZMirror => ordered::z_mirror_reverses(&super::run::intact_points(runs)),
        }
    }

    /// The numbers behind a decision, with their errors, in one line (mm/s, mm^2/s^2).
    pub fn key_numbers(self, runs: &[RunResult]) -> String {
        let mm = |x: f64| x * 1e3;
        match self {
            KeyCheck::Coherent => {
                let c: Vec<f64> = runs
                    .iter()
                    .filter(|r| r.gamma <= super::fluid::COHERENT_GAMMA_MAX)
                    .filter_map(|r| r.grain_stats.as_ref().map(|g| g.coherence))
                    .collect();
                format!(
                    "coherence per run: {}",
                    c.iter()
                        .map(|x| format!("{x:.2}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            }
            KeyCheck::Variance => super::run::points(runs)
                .iter()
                .filter(|p| p.gamma <= super::fluid::DRIFT_GAMMA_MAX)
                .map(|p| {
                    format!(
                        "G{}: sigma^2 {:.3} ± {:.3}, spread of <Vx> {:.2} vs of sigma^2 {:.2}",
                        p.gamma,
                        p.var_mean * 1e6,
                        p.var_spread * 1e6 / (p.n as f64).sqrt(),
                        super::fluid::mean_spread(p),
                        super::fluid::variance_spread(p)
                    )
                })
                .collect::<Vec<_>>()
                .join("; "),
            KeyCheck::Fluidized => {
                let sel: Vec<&RunResult> = runs
                    .iter()
                    .filter(|r| r.gamma > super::fluid::FLUID_GAMMA_MIN)
                    .collect();
                let over = sel
                    .iter()
                    .filter(|r| r.z() > super::rules::SIGNIFICANCE_K)
                    .count();
                let worst = sel.iter().max_by(|a, b| a.z().total_cmp(&b.z()));
                format!(
                    "{over}/{} runs beyond 3 se{}",
                    sel.len(),
                    worst.map_or(String::new(), |w| format!(
                        "; worst G{} s{}: {:.3} ± {:.3} mm/s",
                        w.gamma,
                        w.seed,
                        mm(w.vx_mean),
                        mm(w.vx_se)
                    ))
                )
            }
            KeyCheck::SymmetricNoDrift | KeyCheck::AsymmetricDrift | KeyCheck::ZMirror => {
                let pts = super::run::intact_points(runs);
                if pts.is_empty() {
                    return "no intact point (the layouts broke)".into();
                }
                pts.iter()
                    .map(|p| {
                        format!(
                            "{} G{}: {:.3} ± {:.3}",
                            p.label.to_uppercase(),
                            p.gamma,
                            mm(p.mean),
                            mm(p.se)
                        )
                    })
                    .collect::<Vec<_>>()
                    .join("; ")
            }
        }
    }
}

/// One row of the table: a check, where it is decided and under which variants.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    pub check: KeyCheck,
    /// The families (`random`, or layout keys).
    pub families: Vec<String>,
    /// The `Gamma` grid.
    pub gammas: Vec<f64>,
    /// The variants, [`Variant::Base`] first.
    pub variants: Vec<Variant>,
}

fn row(check: KeyCheck, families: &[&str], gammas: &[f64], variants: Vec<Variant>) -> Row {
    Row {
        check,
        families: families.iter().map(|f| f.to_string()).collect(),
        gammas: gammas.to_vec(),
        variants,
    }
}

/// The asymmetric layouts of the z-mirror pairs.
const MIRROR_LAYOUTS: [&str; 4] = ["bl", "br", "tl", "tr"];

/// The rows of the quick default (the issue's priorities, at the claims' quick windows):
/// the fluidized drift at Gamma 12 and 16 under stiffness x10 and x100; the variance at
/// Gamma 0.7 and 2 under the closed-box insertion; the z-mirror of BL/BR at Gamma 0.7 under
/// stiffness x10.
pub fn quick_rows() -> Vec<Row> {
    use Variant::*;
    vec![
        row(
            KeyCheck::Fluidized,
            &["random"],
            &[12.0, 16.0],
            vec![Base, Stiffness(10), Stiffness(100)],
        ),
        row(
            KeyCheck::Variance,
            &["random"],
            &[0.7, 2.0],
            vec![Base, Inserted],
        ),
        row(
            KeyCheck::ZMirror,
            &["bl", "br"],
            &[super::ordered::PLATE_GAMMA],
            vec![Base, Stiffness(10)],
        ),
    ]
}

/// The rows of `--full`: every variant of [`variants`] on the fluidized drift (Gamma 12, 16);
/// every one but stiffness x100 on the coherence (Gamma 0.7), the variance (0.7, 2) and, for
/// the four asymmetric layouts at Gamma 0.7 (where they keep their structure), the z-mirror
/// and the asymmetric drift (the same runs). Stiffness x100 costs 8x a base run; it is spent on
/// the issue's first priority only.
pub fn full_rows(base: Candidate) -> Vec<Row> {
    let no_x100 = |k: Kind| -> Vec<Variant> {
        variants(k, base)
            .into_iter()
            .filter(|v| *v != Variant::Stiffness(100))
            .collect()
    };
    let g = super::ordered::PLATE_GAMMA;
    vec![
        row(
            KeyCheck::Fluidized,
            &["random"],
            &[12.0, 16.0],
            variants(Kind::Random, base),
        ),
        row(
            KeyCheck::Variance,
            &["random"],
            &[0.7, 2.0],
            no_x100(Kind::Random),
        ),
        row(
            KeyCheck::Coherent,
            &["random"],
            &[0.7],
            no_x100(Kind::Random),
        ),
        row(
            KeyCheck::ZMirror,
            &MIRROR_LAYOUTS,
            &[g],
            no_x100(Kind::Ordered),
        ),
        row(
            KeyCheck::AsymmetricDrift,
            &MIRROR_LAYOUTS,
            &[g],
            no_x100(Kind::Ordered),
        ),
    ]
}

/// The members of one cell (row, variant): every family, `Gamma` and seed, with the claim's
/// own probes; `scene_of(variant, family)` gives the family's scene before the variant's
/// [`Variant::apply`].
pub fn cell_members(
    row: &Row,
    variant: Variant,
    seeds: &[u64],
    timing: Timing,
    scene_of: &mut dyn FnMut(Variant, &str) -> Result<Scene, StudyError>,
) -> Result<Vec<DemRun>, StudyError> {
    let mut out = Vec::new();
    for f in &row.families {
        let base = scene_of(variant, f)?;
        let (scene, t) = variant.apply(&base, timing).map_err(StudyError::Claim)?;
        let seeds = if variant == Variant::Inserted {
            inserted_seeds(&scene, seeds).map_err(StudyError::Claim)?
        } else {
            seeds.to_vec()
        };
        let plan = super::harness::Plan {
            gammas: row.gammas.clone(),
            seeds,
            timing: t,
        };
        let fam = [(f.clone(), scene)];
        out.extend(match row.check.kind() {
            Kind::Random => super::harness::members(&fam, &plan, super::fluid::probes)?,
            Kind::Ordered => super::ordered::members(&fam, &plan, None)?,
        });
    }
    Ok(out)
}

/// One cell of the table, decided.
#[derive(Debug, Clone, Serialize)]
pub struct Cell {
    pub claim: String,
    pub check: String,
    pub variant: String,
    pub verdict: Verdict,
    pub value: f64,
    /// [`KeyCheck::key_numbers`].
    pub numbers: String,
    pub runs: usize,
    /// Sum of the runs' CPU seconds ([`run_cost`]).
    pub core_seconds: f64,
    /// Simulated seconds of the runs (settle, transient and window).
    pub simulated_seconds: f64,
    /// The check as the claim writes it.
    pub details: serde_json::Value,
}

/// Simulated seconds of a member: the builder's settle, the transient and the window.
pub fn simulated_seconds(m: &DemRun) -> f64 {
    let settle = match &m.scene.particles {
        ParticlesSpec::Poured(p) => p.settle_time,
        ParticlesSpec::Hexagonal(h) => h.settle_time,
        _ => 0.0,
    };
    settle + m.timing.transient + m.timing.measure
}

/// Cost of one variant over its distinct runs.
#[derive(Debug, Clone, Serialize)]
pub struct VariantCost {
    pub kind: Kind,
    pub variant: String,
    pub runs: usize,
    pub core_seconds: f64,
    pub simulated_seconds: f64,
    /// Core-seconds per simulated second.
    pub rate: f64,
    /// `rate` over the base's of the same kind.
    pub relative: f64,
    /// Runs whose CPU time was recorded (the others count with their wall time).
    pub cpu_timed_runs: usize,
}

/// A run's cost: the CPU seconds of its thread when recorded, else its wall seconds (results
/// stored before the CPU time was recorded; each run runs on one thread).
pub fn run_cost(r: &RunResult) -> f64 {
    r.cpu_seconds.unwrap_or(r.wall_seconds)
}

/// Everything the robustness sweep found.
pub struct Outcome {
    pub rows: Vec<Row>,
    pub cells: Vec<Cell>,
    pub decisions: Vec<(KeyCheck, Decision)>,
    pub costs: Vec<VariantCost>,
    pub ran: usize,
    pub reused: usize,
    pub runs: usize,
}

/// The seeds and windows of `kind`'s runs: the claims' own (claim_fluidization's for the
/// random packings, the ordered claims' for the layouts), quick or `--full`, with the command
/// line's overrides.
pub fn kind_plan(
    cfg: &super::harness::SweepConfig,
    kind: Kind,
) -> Result<super::harness::Plan, StudyError> {
    match kind {
        Kind::Random => cfg.plan(&super::fluid::sizes()),
        Kind::Ordered => cfg.plan(&super::ordered::sizes()),
    }
}

/// The rows of `cfg` (quick or full; `--gammas` replaces every row's grid).
pub fn rows_of(cfg: &super::harness::SweepConfig, base: Candidate) -> Vec<Row> {
    let mut rows = if cfg.full {
        full_rows(base)
    } else {
        quick_rows()
    };
    if let Some(g) = &cfg.gammas {
        for r in &mut rows {
            r.gammas = g.clone();
        }
    }
    rows
}

/// Every cell's members for `cfg`: per row and variant, the member indices into the distinct
/// members of each kind (the random ones, then the ordered ones).
#[allow(clippy::type_complexity)]
pub fn plan_members(
    cfg: &super::harness::SweepConfig,
    rows: &[Row],
    base: Candidate,
) -> Result<(Vec<DemRun>, Vec<DemRun>, Vec<Vec<Vec<(Kind, usize)>>>), StudyError> {
    let random = cfg.scene(super::fluid::SCENE)?;
    let mut ordered_cache: Vec<(Candidate, Vec<(String, Scene)>)> = Vec::new();
    let mut scene_of = |v: Variant, family: &str| -> Result<Scene, StudyError> {
        if family == super::fluid::LABEL {
            return Ok(random.clone());
        }
        let c = v.candidate(base);
        if !ordered_cache.iter().any(|(k, _)| *k == c) {
            let (_, scenes) = super::ordered::reading_scenes(cfg, c)?;
            ordered_cache.push((c, scenes));
        }
        let (_, scenes) = ordered_cache
            .iter()
            .find(|(k, _)| *k == c)
            .ok_or_else(|| StudyError::Claim("reading cache".into()))?;
        scenes
            .iter()
            .find(|(l, _)| l == family)
            .map(|(_, s)| s.clone())
            .ok_or_else(|| StudyError::Invalid {
                what: format!("family {family}"),
                message: "not a layout of the ordered claims".into(),
            })
    };
    let rp = kind_plan(cfg, Kind::Random)?;
    let op = kind_plan(cfg, Kind::Ordered)?;
    let mut lists: [Vec<DemRun>; 2] = [Vec::new(), Vec::new()];
    let mut index: [std::collections::HashMap<String, usize>; 2] = Default::default();
    let mut cells = Vec::new();
    for r in rows {
        let (k, plan) = match r.check.kind() {
            Kind::Random => (0, &rp),
            Kind::Ordered => (1, &op),
        };
        let mut per_variant = Vec::new();
        for &v in &r.variants {
            let ms = cell_members(r, v, &plan.seeds, plan.timing, &mut scene_of)?;
            let mut idx = Vec::new();
            for m in ms {
                let i = match index[k].get(m.key()) {
                    Some(&i) => i,
                    None => {
                        let i = lists[k].len();
                        index[k].insert(m.key().to_string(), i);
                        lists[k].push(m);
                        i
                    }
                };
                idx.push((r.check.kind(), i));
            }
            per_variant.push(idx);
        }
        cells.push(per_variant);
    }
    let [random_members, ordered_members] = lists;
    Ok((random_members, ordered_members, cells))
}

/// Run (or resume, or merge) every cell's runs and decide the table; `None` after a
/// `--shard` slice.
pub fn run(
    cfg: &super::harness::SweepConfig,
    base: Candidate,
) -> Result<Option<Outcome>, StudyError> {
    use super::harness::{self, Outcome as Sweep};
    let rows = rows_of(cfg, base);
    let (rm, om, cells) = plan_members(cfg, &rows, base)?;
    eprintln!(
        "claim_robustness: {} runs of random packings, {} of ordered layouts ({} rows)",
        rm.len(),
        om.len(),
        rows.len()
    );
    let mut results: [Vec<RunResult>; 2] = [Vec::new(), Vec::new()];
    let (mut ran, mut reused, mut sharded) = (0, 0, false);
    for (k, (members, dir)) in [(&rm, "random"), (&om, "ordered")].into_iter().enumerate() {
        if members.is_empty() {
            continue;
        }
        match harness::run(members, cfg, dir)? {
            Sweep::Shard {
                ran: a,
                reused: b,
                members: n,
            } => {
                sharded = true;
                println!("claim_robustness: shard of the {dir} runs done: {n} runs ({a} run now, {b} already done)");
            }
            Sweep::Complete {
                results: r,
                ran: a,
                reused: b,
            } => {
                results[k] = r;
                ran += a;
                reused += b;
            }
        }
    }
    if sharded {
        println!("claim_robustness: run with --merge once every shard has finished");
        return Ok(None);
    }
    let members = [&rm, &om];
    let pick = |idx: &[(Kind, usize)]| -> Vec<RunResult> {
        idx.iter()
            .map(|(k, i)| results[(*k == Kind::Ordered) as usize][*i].clone())
            .collect()
    };
    let mut out_cells = Vec::new();
    let mut decisions = Vec::new();
    for (r, per_variant) in rows.iter().zip(&cells) {
        let mut verdicts = Vec::new();
        let mut base_verdict = Verdict::Inconclusive;
        for (v, idx) in r.variants.iter().zip(per_variant) {
            let runs = pick(idx);
            let check = r.check.decide(&runs);
            let sim: f64 = idx
                .iter()
                .map(|(k, i)| simulated_seconds(&members[(*k == Kind::Ordered) as usize][*i]))
                .sum();
            if *v == Variant::Base {
                base_verdict = check.verdict;
            } else {
                verdicts.push((v.name(), check.verdict));
            }
            out_cells.push(Cell {
                claim: r.check.claim().into(),
                check: r.check.name().into(),
                variant: v.name(),
                verdict: check.verdict,
                value: check.value,
                numbers: r.check.key_numbers(&runs),
                runs: runs.len(),
                core_seconds: runs.iter().map(run_cost).sum(),
                simulated_seconds: sim,
                details: check.details,
            });
        }
        decisions.push((r.check, decide(base_verdict, &verdicts)));
    }
    let costs = variant_costs(&rows, &cells, &members, &results);
    Ok(Some(Outcome {
        runs: rm.len() + om.len(),
        rows,
        cells: out_cells,
        decisions,
        costs,
        ran,
        reused,
    }))
}

/// Per kind and variant, the cost of its distinct runs.
fn variant_costs(
    rows: &[Row],
    cells: &[Vec<Vec<(Kind, usize)>>],
    members: &[&Vec<DemRun>; 2],
    results: &[Vec<RunResult>; 2],
) -> Vec<VariantCost> {
    let mut seen: Vec<(Kind, Variant, std::collections::BTreeSet<usize>)> = Vec::new();
    for (r, per_variant) in rows.iter().zip(cells) {
        for (v, idx) in r.variants.iter().zip(per_variant) {
            let k = r.check.kind();
            let pos = match seen.iter().position(|(a, b, _)| *a == k && b == v) {
                Some(p) => p,
                None => {
                    seen.push((k, *v, Default::default()));
                    seen.len() - 1
                }
            };
            seen[pos].2.extend(idx.iter().map(|x| x.1));
        }
    }
    let mut out: Vec<VariantCost> = seen
        .iter()
        .map(|(k, v, set)| {
            let j = (*k == Kind::Ordered) as usize;
            let core: f64 = set.iter().map(|&i| run_cost(&results[j][i])).sum();
            let timed = set
                .iter()
                .filter(|&&i| results[j][i].cpu_seconds.is_some())
                .count();
            let sim: f64 = set.iter().map(|&i| simulated_seconds(&members[j][i])).sum();
            VariantCost {
                kind: *k,
                variant: v.name(),
                runs: set.len(),
                core_seconds: core,
                simulated_seconds: sim,
                rate: core / sim,
                relative: f64::NAN,
                cpu_timed_runs: timed,
            }
        })
        .collect();
    for i in 0..out.len() {
        let base = out
            .iter()
            .find(|c| c.kind == out[i].kind && c.variant == "base")
            .map_or(f64::NAN, |c| c.rate);
        out[i].relative = out[i].rate / base;
    }
    out
}

/// The estimated core-seconds of `members` (of `kind`) from measured rates: a variant's own
/// measured rate when `costs` has it, else the base rate of its kind times the step ratio of
/// its time step (stiffness `sqrt(f)`, dt / 2 two), the others at the base rate. Returns
/// (estimate, of which base runs).
pub fn estimate(members: &[(Kind, Variant, f64)], costs: &[VariantCost]) -> (f64, f64) {
    let rate = |k: Kind, v: Variant| -> f64 {
        if let Some(c) = costs
            .iter()
            .find(|c| c.kind == k && c.variant == v.name() && c.rate.is_finite())
        {
            return c.rate;
        }
        let base = costs
            .iter()
            .find(|c| c.kind == k && c.variant == "base")
            .or_else(|| costs.iter().find(|c| c.variant == "base"))
            .map_or(f64::NAN, |c| c.rate);
        base * match v {
            Variant::Stiffness(f) => (f as f64).sqrt(),
            Variant::HalfDt => 2.0,
            _ => 1.0,
        }
    };
    let mut total = 0.0;
    let mut base = 0.0;
    for &(k, v, sim) in members {
        let c = rate(k, v) * sim;
        total += c;
        if v == Variant::Base {
            base += c;
        }
    }
    (total, base)
}

/// The members of the `--full` table as (kind, variant, simulated seconds), each distinct run
/// once.
pub fn full_plan_seconds(
    cfg: &super::harness::SweepConfig,
    base: Candidate,
) -> Result<Vec<(Kind, Variant, f64)>, StudyError> {
    let full = super::harness::SweepConfig {
        full: true,
        gammas: None,
        seeds: None,
        time: None,
        transient: None,
        block: None,
        ..cfg.clone()
    };
    let rows = rows_of(&full, base);
    let (rm, om, cells) = plan_members(&full, &rows, base)?;
    let members = [&rm, &om];
    let mut seen = std::collections::BTreeSet::new();
    let mut out = Vec::new();
    for (r, per_variant) in rows.iter().zip(&cells) {
        for (v, idx) in r.variants.iter().zip(per_variant) {
            for &(k, i) in idx {
                if seen.insert((k == Kind::Ordered, i)) {
                    let m = &members[(k == Kind::Ordered) as usize][i];
                    out.push((k, *v, simulated_seconds(m)));
                }
            }
        }
    }
    Ok(out)
}

/// The claim's name: the binary and its report directory.
pub const CLAIM: &str = super::ROBUSTNESS.binary;

/// The rule, as the summary states it.
pub const RULE: &str = "per check: robust when every variant keeps the base verdict (the claim's own runs); \
    not_robust when some variant reaches the opposite decided verdict (named); inconclusive when the base \
    verdict is inconclusive or some variant no longer decides (named); per claim: not_robust if any of its \
    checks is, else inconclusive if any is, else robust";

fn fmt_num(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.3}")
    } else {
        "-".into()
    }
}

/// `claim_robustness`: run (or resume, or merge) the table, decide every row by [`decide`],
/// write `summary.json`, `README.md`, `table.csv` and `robustness.png` into
/// [`super::harness::SweepConfig::report_dir`]`("claim_robustness")`. `None` after a shard
/// slice.
pub fn claim(
    cfg: &super::harness::SweepConfig,
    started: std::time::Instant,
) -> Result<Option<Verdict>, StudyError> {
    use crate::verdict::ClaimReport;
    use serde_json::json;
    let base =
        super::ordered::reading(cfg.reading.as_deref()).map_err(|m| StudyError::Invalid {
            what: "--reading".into(),
            message: m,
        })?;
    let Some(out) = run(cfg, base)? else {
        return Ok(None);
    };
    let dir = cfg.report_dir(CLAIM);
    std::fs::create_dir_all(&dir).map_err(|e| StudyError::io("create", &dir, e))?;
    let rp = kind_plan(cfg, Kind::Random)?;
    let op = kind_plan(cfg, Kind::Ordered)?;
    // the estimate of --full from the costs measured here
    let full = full_plan_seconds(cfg, base)?;
    let (est, est_base) = estimate(&full, &out.costs);
    let full_runs = full.len();
    let full_base_runs = full.iter().filter(|m| m.1 == Variant::Base).count();
    // checks: one per row
    let mut checks = Vec::new();
    for (r, (k, d)) in out.rows.iter().zip(&out.decisions) {
        let cells: Vec<&Cell> = out
            .cells
            .iter()
            .filter(|c| c.check == k.name() && c.claim == k.claim())
            .collect();
        checks.push(Check {
            name: format!("{}/{}", k.claim(), k.name()),
            statement: format!(
                "{}'s check {} keeps its verdict under the choices the paper does not fix ({})",
                k.claim(),
                k.name(),
                r.variants
                    .iter()
                    .filter(|v| **v != Variant::Base)
                    .map(|v| v.name())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            criterion: RULE.into(),
            verdict: d.robustness.verdict(),
            value: d.flipped.len() as f64,
            details: json!({"robustness": d.robustness.as_str(), "base": d.base,
                "flipped": d.flipped, "undecided": d.undecided,
                "families": r.families, "gammas": r.gammas,
                "cells": cells.iter().map(|c| json!({"variant": c.variant, "verdict": c.verdict,
                    "value": c.value, "numbers": c.numbers, "runs": c.runs,
                    "core_seconds": c.core_seconds})).collect::<Vec<_>>()}),
        });
    }
    let mut claims: Vec<&str> = out.rows.iter().map(|r| r.check.claim()).collect();
    claims.dedup();
    let per_claim: Vec<(String, Robustness)> = claims
        .iter()
        .map(|c| {
            let rs: Vec<Robustness> = out
                .decisions
                .iter()
                .filter(|(k, _)| k.claim() == *c)
                .map(|(_, d)| d.robustness)
                .collect();
            (c.to_string(), combine(&rs))
        })
        .collect();
    // table.csv
    let rows_csv: Vec<Vec<String>> = out
        .cells
        .iter()
        .map(|c| {
            vec![
                c.claim.clone(),
                c.check.clone(),
                c.variant.clone(),
                c.verdict.as_str().into(),
                c.value.to_string(),
                c.runs.to_string(),
                format!("{:.1}", c.core_seconds),
                format!("{:.1}", c.simulated_seconds),
                c.numbers.clone(),
            ]
        })
        .collect();
    crate::util::fs::write_csv_atomic(
        &dir.join("table.csv"),
        &[
            "claim",
            "check",
            "variant",
            "verdict",
            "value",
            "runs",
            "core_seconds",
            "simulated_seconds",
            "key_numbers",
        ],
        &rows_csv,
    )?;
    figure(&dir.join("robustness.png"), &out)?;
    let cpu = super::harness::process_cpu_seconds();
    let wall = started.elapsed().as_secs_f64();
    let metrics = json!({
        "rule": RULE,
        "reading": base.name(),
        "per_claim": per_claim.iter().map(|(c, r)| json!({"claim": c, "robustness": r.as_str()})).collect::<Vec<_>>(),
        "rows": out.rows,
        "cells": out.cells,
        "variant_costs": out.costs,
        "variants": out.rows.iter().flat_map(|r| r.variants.iter().map(|v| (v.name(), v.describe())))
            .collect::<std::collections::BTreeMap<_, _>>(),
        "random_plan": {"seeds": rp.seeds, "timing": rp.timing},
        "ordered_plan": {"seeds": op.seeds, "timing": op.timing, "reading": base.name()},
        "runs_this_invocation": out.ran,
        "runs_reused": out.reused,
        "invocation": {"wall_seconds": wall, "cpu_seconds": cpu,
            "threads": cfg.worker_threads(),
            "load_average": std::fs::read_to_string("/proc/loadavg").ok().map(|s| s.trim().to_string())},
        "full_estimate": {"runs": full_runs, "base_runs": full_base_runs,
            "core_seconds": est, "core_seconds_of_base_runs": est_base,
            "hours_on_2_cores": est / 7200.0,
            "hours_on_2_cores_without_base": (est - est_base) / 7200.0,
            "note": "from the core-seconds per simulated second measured here per variant (unmeasured variants: the base rate times their step ratio); the base runs are the claims' own --full runs, free when those are stored in --runs-dir"},
        "full": cfg.full,
    });
    let body = readme_body(
        &out,
        &per_claim,
        &rp,
        &op,
        base,
        (full_runs, full_base_runs, est, est_base),
        wall,
        cpu,
    );
    let report = ClaimReport {
        claim: CLAIM.into(),
        title: Some(
            "claim_robustness: the verdicts under the choices the paper does not fix".into(),
        ),
        command: format!(
            "cargo run --release --bin {CLAIM}{}",
            if cfg.full { " -- --full" } else { "" }
        ),
        statement: super::ROBUSTNESS.statement.into(),
        criterion: RULE.into(),
        checks,
        metrics,
        runs: out.runs,
        seeds: rp.seeds.clone(),
        scene_hashes: Vec::new(),
        wall_seconds: wall,
        body,
    };
    let summary = report.write(&dir)?;
    println!(
        "{} runs ({} run now, {} reused), wall {:.1} s, CPU {}; --full estimated at {:.0} core-s ({:.2} h on 2 cores; {:.2} h without its {} base runs); wrote {}",
        out.runs,
        out.ran,
        out.reused,
        wall,
        cpu.map_or("-".into(), |c| format!("{c:.0} s")),
        est,
        est / 7200.0,
        (est - est_base) / 7200.0,
        full_base_runs,
        dir.join("summary.json").display()
    );
    Ok(Some(summary.verdict))
}

#[allow(clippy::too_many_arguments)]
fn readme_body(
    out: &Outcome,
    per_claim: &[(String, Robustness)],
    rp: &super::harness::Plan,
    op: &super::harness::Plan,
    base: Candidate,
    est: (usize, usize, f64, f64),
    wall: f64,
    cpu: Option<f64>,
) -> String {
    use crate::util::markdown::table;
    let mut md = format!(
        "Every row re-decides one check of a DEM claim with the claim's own rule on runs under each variant; \
         the base column is the claim's own runs (same keys: stored results are reused). {RULE}.\n\n\
         Random packings: seeds {:?}, per run the scene's settle, {} s transient, {} s measured in {} s blocks. \
         Ordered layouts (reading `{}`): seeds {:?}, {} s transient, {} s measured. {} runs ({} run now, {} reused); \
         this invocation took {:.0} s wall, {} CPU.\n\n",
        rp.seeds,
        rp.timing.transient,
        rp.timing.measure,
        rp.timing.block,
        base.name(),
        op.seeds,
        op.timing.transient,
        op.timing.measure,
        out.runs,
        out.ran,
        out.reused,
        wall,
        cpu.map_or("-".into(), |c| format!("{c:.0} s"))
    );
    md.push_str("## Robustness\n\n");
    md.push_str(&table(
        &[
            "claim",
            "check",
            "base verdict",
            "robustness",
            "flipped by",
            "no longer decided under",
        ],
        out.decisions.iter().enumerate().map(|(i, (k, d))| {
            // one anchor per claim (its first row), which the claims' READMEs link
            let first = out.decisions[..i]
                .iter()
                .all(|(j, _)| j.claim() != k.claim());
            vec![
                if first {
                    format!("<a id=\"{}\"></a>{}", k.claim(), k.claim())
                } else {
                    k.claim().to_string()
                },
                format!("`{}`", k.name()),
                d.base.as_str().to_string(),
                format!("**{}**", d.robustness.as_str()),
                d.flipped.join(", "),
                d.undecided.join(", "),
            ]
        }),
    ));
    md.push_str("\nPer claim (over the checks above): ");
    md.push_str(
        &per_claim
            .iter()
            .map(|(c, r)| format!("{c} **{}**", r.as_str()))
            .collect::<Vec<_>>()
            .join(", "),
    );
    md.push_str(".\n\n## Claim x variant\n\n");
    md.push_str(&table(
        &[
            "claim",
            "check",
            "variant",
            "verdict",
            "value",
            "key numbers (mm/s, mm^2/s^2; ± one se)",
            "runs",
            "core-s",
        ],
        out.cells.iter().map(|c| {
            vec![
                c.claim.clone(),
                format!("`{}`", c.check),
                c.variant.clone(),
                c.verdict.as_str().to_string(),
                fmt_num(c.value),
                c.numbers.clone(),
                c.runs.to_string(),
                format!("{:.0}", c.core_seconds),
            ]
        }),
    ));
    md.push_str("\n![robustness.png](robustness.png)\n\n*Each check's value per variant (numbered as in the legend), with the check's pass and fail thresholds (dashed).*\n\n## Variants and their cost\n\n");
    let mut descr: Vec<(Kind, Variant)> = Vec::new();
    for r in &out.rows {
        for v in &r.variants {
            if !descr.contains(&(r.check.kind(), *v)) {
                descr.push((r.check.kind(), *v));
            }
        }
    }
    md.push_str(&table(
        &[
            "packings",
            "variant",
            "what changes",
            "runs",
            "core-s",
            "core-s per simulated s",
            "x base",
        ],
        descr.iter().map(|(k, v)| {
            let c = out
                .costs
                .iter()
                .find(|c| c.kind == *k && c.variant == v.name());
            vec![
                format!("{k:?}").to_lowercase(),
                v.name(),
                v.describe(),
                c.map_or("-".into(), |c| {
                    if c.cpu_timed_runs == c.runs {
                        c.runs.to_string()
                    } else {
                        format!(
                            "{} ({} timed by wall clock)",
                            c.runs,
                            c.runs - c.cpu_timed_runs
                        )
                    }
                }),
                c.map_or("-".into(), |c| format!("{:.0}", c.core_seconds)),
                c.map_or("-".into(), |c| format!("{:.3}", c.rate)),
                c.map_or("-".into(), |c| format!("{:.2}", c.relative)),
            ]
        }),
    ));
    md.push_str(&format!(
        "\nCore-seconds are the CPU seconds of the thread of each run (one thread per run; a stored result \
         without a recorded CPU time counts with its wall time). `--full`: {} runs, estimated from these rates at {:.0} core-s, \
         {:.2} h on 2 cores; {} of them are base runs ({:.0} core-s), the claims' own `--full` runs, free when \
         those are stored: {:.2} h without them.\n\nThe ratchet's noise sensitivity (beside claim_ratchet's \
         pre-registered check, which it leaves as it is): [ratchet_noise.md](ratchet_noise.md).\n",
        est.0,
        est.2,
        est.2 / 7200.0,
        est.1,
        est.3,
        (est.2 - est.3) / 7200.0
    ));
    md
}

/// `robustness.png`: one panel per row, the check's value against the variant's number.
fn figure(path: &std::path::Path, out: &Outcome) -> Result<(), StudyError> {
    use crate::util::plot::{save_panels_png, Figure, Series};
    let mut panels = Vec::new();
    for r in &out.rows {
        let mut fig = Figure::new(
            format!("{} / {}", r.check.claim(), r.check.name()),
            "variant",
            "value of the check",
        );
        fig.h_lines.extend(r.check.thresholds());
        for (i, v) in r.variants.iter().enumerate() {
            let Some(c) = out
                .cells
                .iter()
                .find(|c| c.check == r.check.name() && c.variant == v.name())
            else {
                continue;
            };
            let pts = if c.value.is_finite() {
                vec![(i as f64 + 1.0, c.value)]
            } else {
                Vec::new()
            };
            fig = fig.with(Series::scatter(
                format!(
                    "{}: {} ({}{})",
                    i + 1,
                    v.name(),
                    c.verdict.as_str(),
                    if c.value.is_finite() {
                        ""
                    } else {
                        ", no value"
                    }
                ),
                pts,
            ));
        }
        fig.x_range = Some((0.5, r.variants.len() as f64 + 0.5));
        // room above the points for the legend
        let vals: Vec<f64> = out
            .cells
            .iter()
            .filter(|c| c.check == r.check.name() && c.value.is_finite())
            .map(|c| c.value)
            .chain(r.check.thresholds())
            .collect();
        let hi = vals.iter().cloned().fold(0.0, f64::max);
        let lo = vals.iter().cloned().fold(0.0, f64::min);
        fig.y_range = Some((lo, lo + 1.6 * (hi - lo).max(1e-9)));
        panels.push(fig);
    }
    let cols = panels.len().clamp(1, 3);
    let rows = panels.len().div_ceil(cols).max(1) as u32;
    save_panels_png(&panels, cols, path, 600 * cols as u32, 450 * rows)?;
    Ok(())
}

/// The ratchet's noise sensitivity ([`crate::ratchet::noise`]) with claim_ratchet's
/// parameters: `ratchet_noise.json/.csv/.png/.md` beside the summary.
pub fn ratchet_noise(cfg: &super::harness::SweepConfig) -> Result<(), StudyError> {
    use crate::ratchet::{noise, report};
    let started = std::time::Instant::now();
    let loaded =
        report::load(None, &Default::default()).map_err(|e| StudyError::Claim(e.to_string()))?;
    let mut spec = if cfg.full {
        noise::NoiseSpec::full()
    } else {
        noise::NoiseSpec::quick()
    };
    spec.a_values = loaded.spec.a_values.clone();
    let eps: Vec<f64> = loaded
        .spec
        .epsilons
        .iter()
        .copied()
        .filter(|e| *e != 0.0)
        .collect();
    if cfg.full {
        spec.epsilons = eps;
    } else {
        spec.epsilons = eps.into_iter().filter(|e| *e > 0.0).take(1).collect();
    }
    eprintln!(
        "claim_robustness: the ratchet's noise sensitivity (eps {:?}, {} A_x + {} across the onset, D = 0 and {:?})",
        spec.epsilons,
        spec.a_values.len(),
        spec.fine_count,
        spec.d_ladder
    );
    let r = noise::run(&loaded.file.model, &loaded.file.run, &spec);
    let dir = cfg.report_dir(CLAIM);
    noise::write(&dir, &r)?;
    // the committed value of the pre-registered check, for the table
    let committed =
        std::fs::read_to_string(std::path::Path::new(report::DEFAULT_OUT).join("summary.json"))
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .and_then(|v| {
                v["metrics"]["checks"].as_array().and_then(|cs| {
                    cs.iter()
                        .find(|c| c["name"] == "noise_close_to_deterministic")
                        .and_then(|c| c["value"].as_f64())
                })
            });
    let md = format!(
        "# claim_robustness: the ratchet's noise sensitivity\n\nGenerated by `{}`; {} runs in {:.0} s wall.\n\n{}",
        if cfg.full { "cargo run --release --bin claim_robustness -- --full" } else { "cargo run --release --bin claim_robustness" },
        r.runs,
        started.elapsed().as_secs_f64(),
        r.markdown(committed)
    );
    crate::util::fs::write_atomic(&dir.join("ratchet_noise.md"), md.as_bytes())?;
    println!(
        "claim_robustness: ratchet noise sensitivity ({} runs, {:.0} s) in {}",
        r.runs,
        started.elapsed().as_secs_f64(),
        dir.join("ratchet_noise.md").display()
    );
    Ok(())
}

/// The rows of a plan for `--help`: per row the check, its families and Gamma grid, and the
/// variants.
fn rows_help(rows: &[Row]) -> String {
    rows.iter()
        .map(|r| {
            format!(
                "- {} ({}): {} at Gamma {}: {}",
                r.check.name(),
                r.check.claim(),
                r.families.join(", "),
                super::harness::gammas_text(&r.gammas),
                r.variants
                    .iter()
                    .map(|v| v.name())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// `claim_robustness --help`: the rule, the variants and rows of both plans, the measured cost.
pub fn help() -> String {
    let base = super::ordered::reading(None).expect("the default reading is a candidate");
    let mut described: Vec<(String, String)> = Vec::new();
    for r in quick_rows().iter().chain(full_rows(base).iter()) {
        for v in &r.variants {
            if !described.iter().any(|d| d.0 == v.name()) {
                described.push((v.name(), v.describe()));
            }
        }
    }
    format!(
        "Re-decides key checks of the claims with their own rules on runs under variants of the choices the \
         paper does not fix (the base runs are the claims' own, found under the same keys). Rule: {RULE}.\n\n\
         The variants:\n{}\n\nDefault (the issue's priorities at the claims' quick windows):\n{}\n\n--full:\n{}\n\n\
         --gammas replaces every row's grid. Measured: the default 510 CPU-s for its DEM runs plus 28 CPU-s for the \
         ratchet part (about 4.5 min on 2 free cores, 24 min wall on a 2-core machine shared at load 9); --full 420 \
         runs, 5141 CPU-s, 0.71 h on 2 cores (0.65 h when the claims' own --full base runs are stored in \
         --runs-dir; report/claim_robustness/), plus about 90 CPU-s for the ratchet part; a job array: \
         experiments/slurm/claim_robustness.sh. The ratchet's noise sensitivity (granular_drift::ratchet::noise; \
         claim_ratchet's pre-registered verdict is left as it is; --no-ratchet skips it): the D = 0 curve with the \
         same integrator as D > 0, a ladder of D, a finer A_x grid across the observed onset of the D = 0 drift, \
         and the SNR distance with and without that window. Runs are shared with the claims in --runs-dir/{{{}}}; \
         --shard k/n and --merge split a sweep over a job array.",
        described
            .iter()
            .map(|(n, d)| format!("- {n}: {d}"))
            .collect::<Vec<_>>()
            .join("\n"),
        rows_help(&quick_rows()),
        rows_help(&full_rows(base)),
        super::ROBUSTNESS.runs_dirs.join(",")
    )
}

/// [`claim`], then (when `ratchet` and the summary was written) [`ratchet_noise`]: what
/// `claim_robustness` runs. `None` after a shard slice.
pub fn claim_with_ratchet(
    cfg: &super::harness::SweepConfig,
    started: std::time::Instant,
    ratchet: bool,
) -> Result<Option<Verdict>, StudyError> {
    let v = claim(cfg, started)?;
    if v.is_some() && ratchet {
        ratchet_noise(cfg)?;
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::claims::{
        fluid, layouts, ordered,
        run::{DemRun, Probes},
    };

    fn scene(name: &str) -> Scene {
        let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("experiments/scenes")
            .join(format!("{name}.toml"));
        crate::scene::load_scene(&p).expect("scene").into_scene()
    }

    fn timing() -> Timing {
        fluid::sizes().timing
    }

    fn ordered_base() -> Candidate {
        ordered::reading(None).expect("default reading")
    }

    fn ordered_scene(c: Candidate, layout: &str) -> Scene {
        let l = crate::model::lattice::Layout::from_name(layout).expect("layout");
        layouts::candidate_scene(&scene(layouts::BASE_SCENE), c, l).expect("candidate")
    }

    #[test]
    fn base_is_the_identity_and_keeps_the_claims_keys() {
        let random = scene(fluid::SCENE);
        let t = timing();
        let (s, t2) = Variant::Base.apply(&random, t).expect("base");
        assert_eq!(s, random);
        assert_eq!(t2, t);
        // the key claim_fluidization gives the same member
        let claim =
            DemRun::new(fluid::LABEL, &random, 12.0, 3, t, fluid::probes(12.0)).expect("member");
        let ours = DemRun::new(fluid::LABEL, &s, 12.0, 3, t2, fluid::probes(12.0)).expect("member");
        assert_eq!(claim.key(), ours.key());
        let c = ordered_base();
        assert_eq!(Variant::Base.candidate(c), c);
        let bl = ordered_scene(c, "bl");
        assert_eq!(Variant::Base.apply(&bl, t).expect("base").0, bl);
    }

    #[test]
    fn every_variant_has_its_own_key() {
        let random = scene(fluid::SCENE);
        let t = timing();
        let mut keys = std::collections::BTreeSet::new();
        for v in variants(Kind::Random, ordered_base()) {
            let (s, t2) = v.apply(&random, t).expect("applies");
            let k = DemRun::new(fluid::LABEL, &s, 12.0, 1, t2, fluid::probes(12.0))
                .expect("member")
                .key()
                .to_string();
            assert!(keys.insert(k), "{} repeats a key", v.name());
        }
        let c = ordered_base();
        let probes = Probes {
            structure: true,
            ..Default::default()
        };
        let mut okeys = std::collections::BTreeSet::new();
        for v in variants(Kind::Ordered, c) {
            let base = ordered_scene(v.candidate(c), "bl");
            let (s, t2) = v.apply(&base, t).expect("applies");
            let k = DemRun::new("bl", &s, 0.7, 1, t2, probes)
                .expect("member")
                .key()
                .to_string();
            assert!(okeys.insert(k), "{} repeats a key", v.name());
        }
        assert_eq!(okeys.len(), variants(Kind::Ordered, c).len());
    }

    #[test]
    fn variants_change_what_they_name() {
        let random = scene(fluid::SCENE);
        let t = timing();
        let (s10, _) = Variant::Stiffness(10).apply(&random, t).expect("x10");
        let gg = random.contacts["grain_grain"];
        let k = s10.contacts["grain_grain"];
        assert!((k.kn / gg.kn - 10.0).abs() < 1e-12);
        assert!((k.gamma_n / gg.gamma_n - 10f64.powf(0.6)).abs() < 1e-12);
        assert_eq!(k.mu, gg.mu);
        assert!((s10.run.dt * 10f64.sqrt() / random.run.dt - 1.0).abs() < 1e-12);
        assert_eq!(
            s10.grains.young.expect("young"),
            random.grains.young.expect("young") * 10.0
        );
        let (h, _) = Variant::HalfDt.apply(&random, t).expect("dt/2");
        assert_eq!(h.run.dt * 2.0, random.run.dt);
        let (_, w) = Variant::WindowX2.apply(&random, t).expect("window");
        assert_eq!(w.measure, 2.0 * t.measure);
        assert_eq!((w.transient, w.block), (t.transient, t.block));
        let settle = |s: &Scene| match &s.particles {
            ParticlesSpec::Poured(p) => (p.settle_time, p.fill_fraction),
            ParticlesSpec::Hexagonal(h) => (h.settle_time, f64::NAN),
            _ => panic!("builder"),
        };
        let (sx2, _) = Variant::SettleX2.apply(&random, t).expect("settle");
        assert_eq!(settle(&sx2).0, 2.0 * settle(&random).0);
        // inserted: the region is the box (50 mm over 32 x 5 mm: fill 0.2828), 3 free falls
        let (ins, _) = Variant::Inserted.apply(&random, t).expect("inserted");
        let (st, fill) = settle(&ins);
        assert_eq!(fill, 0.2828);
        assert_eq!(st, 0.303);
        // ordered: preparation and reading through the candidate
        let c = ordered_base();
        let un = Variant::Prepared(Preparation::Unsettled).candidate(c);
        assert_eq!((un.reading, un.prep), (c.reading, Preparation::Unsettled));
        let r = Variant::Reading(Reading::PlateMirror).candidate(c);
        assert_eq!((r.reading, r.prep), (Reading::PlateMirror, c.prep));
        // what does not apply says so
        let bl = ordered_scene(c, "bl");
        let e = Variant::Inserted.apply(&bl, t).expect_err("ordered");
        assert!(e.contains("does not apply"), "{e}");
        assert!(Variant::Reading(Reading::PlateMirror)
            .apply(&random, t)
            .is_err());
    }

    #[test]
    fn a_jammed_insertion_is_redrawn_and_the_others_keep_their_seeds() {
        let random = scene(fluid::SCENE);
        let (ins, _) = Variant::Inserted
            .apply(&random, timing())
            .expect("inserted");
        let seeds: Vec<u64> = (1..=10).collect();
        let got = inserted_seeds(&ins, &seeds).expect("every seed inserts or is redrawn");
        // seed 6 jams (grain 58 finds no room); its redraw 1006 inserts; the others are kept
        let jams = |s: u64| {
            let mut t = ins.clone();
            super::super::run::set_seed(&mut t, s);
            let v = t.validate("t").expect("valid");
            crate::build::pour_insertion(&v).expect("poured").is_err()
        };
        for (a, b) in seeds.iter().zip(&got) {
            if jams(*a) {
                assert_eq!(*b % INSERT_RESEED_STRIDE, *a);
                assert!(*b > *a && !jams(*b), "{a} -> {b}");
            } else {
                assert_eq!(a, b);
            }
        }
        assert!(jams(6), "the seed that stopped the first full run");
        // the plain pour (above the box) never needs a redraw
        assert_eq!(inserted_seeds(&random, &seeds).expect("pour"), seeds);
    }

    #[test]
    fn the_inserted_packing_builds_inside_the_box() {
        let random = scene(fluid::SCENE);
        let (mut ins, _) = Variant::Inserted
            .apply(&random, timing())
            .expect("inserted");
        ins.run.duration.seconds = Some(0.0);
        let sim = crate::build::build(&ins, "inserted", &Default::default()).expect("build");
        assert_eq!(sim.state.len(), 60);
        for p in &sim.state.pos {
            assert!(p[2] > 0.0 && p[2] < 0.05, "{p:?}");
        }
    }

    #[test]
    fn variant_lists_follow_the_builders() {
        let c = ordered_base();
        let names = |k| {
            variants(k, c)
                .iter()
                .map(|v| v.name())
                .collect::<Vec<_>>()
                .join(",")
        };
        assert_eq!(
            names(Kind::Random),
            "base,stiffness_x10,stiffness_x100,dt_half,inserted,settle_x2,window_x2"
        );
        assert_eq!(
            names(Kind::Ordered),
            "base,stiffness_x10,stiffness_x100,dt_half,nosettle,settle_x2,window_x2,reading_plate_mirror,reading_cluster_flip"
        );
        for k in [Kind::Random, Kind::Ordered] {
            assert!(variants(k, c).iter().all(|v| v.applies(k)));
        }
    }

    fn table(vs: &[(&str, Verdict)]) -> Vec<(String, Verdict)> {
        vs.iter().map(|(n, v)| (n.to_string(), *v)).collect()
    }

    #[test]
    fn the_rule_on_synthetic_tables() {
        use Verdict::*;
        let robust = decide(
            NotReproduced,
            &table(&[("stiffness_x10", NotReproduced), ("dt_half", NotReproduced)]),
        );
        assert_eq!(robust.robustness, Robustness::Robust);
        assert!(robust.flipped.is_empty() && robust.undecided.is_empty());
        assert_eq!(decide(Reproduced, &[]).robustness, Robustness::Robust);
        let flip = decide(
            NotReproduced,
            &table(&[
                ("stiffness_x10", Reproduced),
                ("stiffness_x100", Reproduced),
                ("dt_half", NotReproduced),
                ("inserted", Inconclusive),
            ]),
        );
        assert_eq!(flip.robustness, Robustness::NotRobust);
        assert_eq!(flip.flipped, vec!["stiffness_x10", "stiffness_x100"]);
        assert_eq!(flip.undecided, vec!["inserted"]);
        let lost = decide(
            Reproduced,
            &table(&[("inserted", Inconclusive), ("dt_half", Reproduced)]),
        );
        assert_eq!(lost.robustness, Robustness::Inconclusive);
        assert_eq!(lost.undecided, vec!["inserted"]);
        let undecided_base = decide(
            Inconclusive,
            &table(&[("inserted", Reproduced), ("dt_half", Inconclusive)]),
        );
        assert_eq!(undecided_base.robustness, Robustness::Inconclusive);
        assert_eq!(undecided_base.flipped, vec!["inserted"]);
        assert!(undecided_base.undecided.is_empty());
        // claims
        use Robustness as R;
        assert_eq!(combine(&[R::Robust, R::Robust]), R::Robust);
        assert_eq!(combine(&[R::Robust, R::Inconclusive]), R::Inconclusive);
        assert_eq!(combine(&[R::Inconclusive, R::NotRobust]), R::NotRobust);
        assert_eq!(R::Robust.verdict(), Reproduced);
    }

    #[test]
    fn the_base_cells_are_the_claims_own_runs() {
        use crate::study::claims::harness::{self, SweepConfig};
        use std::collections::BTreeSet;
        let cfg = SweepConfig {
            scenes: std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/scenes"),
            ..SweepConfig::default()
        };
        let base = ordered_base();
        let rows = quick_rows();
        let (rm, om, cells) = plan_members(&cfg, &rows, base).expect("plan");
        let keys = |ms: &[DemRun]| -> BTreeSet<String> {
            ms.iter().map(|m| m.key().to_string()).collect()
        };
        // claim_fluidization's and the ordered claims' quick members (all Gamma)
        let fplan = cfg.plan(&fluid::sizes()).expect("plan");
        let fscenes = vec![(
            fluid::LABEL.to_string(),
            cfg.scene(fluid::SCENE).expect("scene"),
        )];
        let mut claims = keys(&harness::members(&fscenes, &fplan, fluid::probes).expect("members"));
        let (oplan, oscenes) = ordered::reading_scenes(&cfg, base).expect("scenes");
        claims.extend(keys(
            &ordered::members(&oscenes, &oplan, None).expect("members"),
        ));
        let lists = [&rm, &om];
        let mut n_base = 0;
        for (r, per) in rows.iter().zip(&cells) {
            for (v, idx) in r.variants.iter().zip(per) {
                for &(k, i) in idx {
                    let key = lists[(k == Kind::Ordered) as usize][i].key();
                    if *v == Variant::Base {
                        assert!(claims.contains(key), "base run {key} is not a claim's run");
                        n_base += 1;
                    } else {
                        assert!(
                            !claims.contains(key),
                            "{} run {key} has a claim's key",
                            v.name()
                        );
                    }
                }
            }
        }
        // 2 Gamma x 3 seeds twice (fluidized, variance), BL and BR x 5 seeds
        assert_eq!(n_base, 6 + 6 + 10);
        assert_eq!(rm.len() + om.len(), 50);
    }

    #[test]
    fn the_estimate_uses_measured_rates_and_step_ratios() {
        let cost = |variant: &str, rate: f64| VariantCost {
            kind: Kind::Random,
            variant: variant.into(),
            runs: 1,
            core_seconds: rate,
            simulated_seconds: 1.0,
            rate,
            relative: f64::NAN,
            cpu_timed_runs: 1,
        };
        let costs = [cost("base", 0.2), cost("stiffness_x10", 0.3)];
        let m = [
            (Kind::Random, Variant::Base, 10.0),
            (Kind::Random, Variant::Stiffness(10), 10.0),
            (Kind::Random, Variant::HalfDt, 10.0),
            (Kind::Random, Variant::WindowX2, 20.0),
        ];
        let (total, base) = estimate(&m, &costs);
        assert!((base - 2.0).abs() < 1e-12);
        // 2 (base) + 3 (measured x10) + 4 (dt/2: twice the base rate) + 4 (window: base rate)
        assert!((total - 13.0).abs() < 1e-12, "{total}");
    }

    #[test]
    fn the_claims_linking_their_row_are_the_rows_claims() {
        let mut claims: Vec<&str> = quick_rows()
            .iter()
            .chain(full_rows(ordered_base()).iter())
            .map(|r| r.check.claim())
            .collect();
        claims.sort();
        claims.dedup();
        let mut linked: Vec<&str> = crate::study::claims::CLAIMS
            .iter()
            .filter(|c| c.robustness_rows)
            .map(|c| c.binary)
            .collect();
        linked.sort();
        assert_eq!(claims, linked);
    }
}
