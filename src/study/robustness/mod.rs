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
//!   made, so the member's key (the hash of its scene and windows, [`crate::study::claims::run::member_key`]) is the
//!   variant's own: results of different variants never mix, and [`Variant::Base`] is the
//!   identity, whose keys are exactly those of the claims' own runs (their stored results are
//!   reused).
//! * [`decide`] is the robustness rule, fixed before any run: a check is *robust* when every
//!   variant keeps the base verdict; *not robust* when some variant reaches the opposite
//!   decided verdict (those variants are named); otherwise *inconclusive* (the base verdict is
//!   itself inconclusive, or some variant no longer decides; those are named).

use crate::model::lattice::Reading;
use crate::scene::{ParticlesSpec, Scene};
use crate::study::claims::layouts::{Candidate, Preparation};
use crate::study::claims::run::{DemRun, RunResult, Timing};
use crate::study::error::StudyError;
use crate::verdict::{Check, Verdict};
use serde::{Deserialize, Serialize};

mod claim;
mod sweep;
pub mod v2;

pub use self::claim::*;
pub use self::sweep::*;

// ---------------------------------------------------------------- variants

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
                crate::study::claims::run::set_seed(&mut trial, s);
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

impl Kind {
    /// The kind's name in paths and messages, `random` or `ordered`: the runs directory's
    /// folder of its members (v1's sweep and version 2's cells share it, so equal members share
    /// their stored results) and version 2's records folder.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Random => "random",
            Kind::Ordered => "ordered",
        }
    }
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
pub(crate) fn inserted(s: &mut Scene) -> Result<(), String> {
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
    /// claim_fluidization: [`crate::study::claims::fluid::coherent_motion`].
    Coherent,
    /// claim_fluidization: [`crate::study::claims::fluid::variance_set_by_driving`].
    Variance,
    /// claim_fluidization: [`crate::study::claims::fluid::drift_vanishes_when_fluidized`].
    Fluidized,
    /// claim_symmetry: [`crate::study::claims::ordered::symmetric_no_drift`] (intact parts).
    SymmetricNoDrift,
    /// claim_symmetry: [`crate::study::claims::ordered::asymmetric_drift`] (intact parts).
    AsymmetricDrift,
    /// claim_mirror: [`crate::study::claims::ordered::z_mirror_reverses`] (intact parts).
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
        use crate::study::claims::rules::{NULL_FAIL_K, SIGNIFICANCE_K};
        use crate::study::claims::{fluid, ordered};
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
        use crate::study::claims::{fluid, ordered};
        match self {
            KeyCheck::Coherent => fluid::coherent_motion(runs),
            KeyCheck::Variance => {
                fluid::variance_set_by_driving(&crate::study::claims::run::points(runs))
            }
            KeyCheck::Fluidized => fluid::drift_vanishes_when_fluidized(runs),
            KeyCheck::SymmetricNoDrift => {
                ordered::symmetric_no_drift(&crate::study::claims::run::intact_points(runs))
            }
            KeyCheck::AsymmetricDrift => {
                ordered::asymmetric_drift(&crate::study::claims::run::intact_points(runs))
            }
            KeyCheck::ZMirror => {
                ordered::z_mirror_reverses(&crate::study::claims::run::intact_points(runs))
            }
        }
    }

    /// The numbers behind a decision, with their errors, in one line (mm/s, mm^2/s^2).
    pub fn key_numbers(self, runs: &[RunResult]) -> String {
        let mm = |x: f64| x * 1e3;
        match self {
            KeyCheck::Coherent => {
                let c: Vec<f64> = runs
                    .iter()
                    .filter(|r| r.gamma <= crate::study::claims::fluid::COHERENT_GAMMA_MAX)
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
            KeyCheck::Variance => crate::study::claims::run::points(runs)
                .iter()
                .filter(|p| p.gamma <= crate::study::claims::fluid::DRIFT_GAMMA_MAX)
                .map(|p| {
                    format!(
                        "G{}: sigma^2 {:.3} ± {:.3}, spread of <Vx> {:.2} vs of sigma^2 {:.2}",
                        p.gamma,
                        p.var_mean * 1e6,
                        p.var_spread * 1e6 / (p.n as f64).sqrt(),
                        crate::study::claims::fluid::mean_spread(p),
                        crate::study::claims::fluid::variance_spread(p)
                    )
                })
                .collect::<Vec<_>>()
                .join("; "),
            KeyCheck::Fluidized => {
                let sel: Vec<&RunResult> = runs
                    .iter()
                    .filter(|r| r.gamma > crate::study::claims::fluid::FLUID_GAMMA_MIN)
                    .collect();
                let over = sel
                    .iter()
                    .filter(|r| r.z() > crate::study::claims::rules::SIGNIFICANCE_K)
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
                let pts = crate::study::claims::run::intact_points(runs);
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

pub(crate) fn row(
    check: KeyCheck,
    families: &[&str],
    gammas: &[f64],
    variants: Vec<Variant>,
) -> Row {
    Row {
        check,
        families: families.iter().map(|f| f.to_string()).collect(),
        gammas: gammas.to_vec(),
        variants,
    }
}

/// The asymmetric layouts of the z-mirror pairs (the ordered claims' own list).
pub(crate) const MIRROR_LAYOUTS: [&str; 4] = crate::study::claims::ordered::ASYMMETRIC;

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
            &[crate::study::claims::run::PLATE_GAMMA],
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
    let g = crate::study::claims::run::PLATE_GAMMA;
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

// ---------------------------------------------------------------- tests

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
        layouts::reading(None).expect("default reading")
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
            crate::study::claims::run::set_seed(&mut t, s);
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
            &ordered::members(&oscenes, &oplan, ordered::SeedPolicy::Plan).expect("members"),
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
        // 2 Gamma x 3 seeds twice (fluidized, variance), BL and BR x the quick seeds
        assert_eq!(n_base, 6 + 6 + 2 * ordered::QUICK_SEEDS);
        // random: 2 Gamma x 3 seeds x (3 + 2 variants); ordered: BL, BR x 2 variants x the seeds
        assert_eq!(rm.len() + om.len(), 30 + 2 * 2 * ordered::QUICK_SEEDS);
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
