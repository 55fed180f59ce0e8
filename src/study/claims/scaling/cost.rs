//! The measured cost of the runs and the estimate of the full sweep.

use super::*;

// ---------------------------------------------------------------- cost

/// Measured cost of the runs of one `N`: mean wall seconds per run (build, settle, transient
/// and measured window; one thread per run) and the cost per grain and simulated second.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SizeCost {
    pub modules: usize,
    pub runs: usize,
    pub grains: usize,
    /// Simulated seconds per run: settle + transient + measured window.
    pub simulated_seconds: f64,
    pub mean_wall_seconds: f64,
    /// `mean_wall_seconds / (grains * simulated_seconds)`, s.
    pub seconds_per_grain_second: f64,
    /// The same in CPU seconds: the mean of the runs' own thread CPU seconds
    /// ([`RunResult::cpu_seconds`]) when every run of the size has one; else the wall cost
    /// times the invocation's CPU time over the sum of its runs' wall times (`NaN` when the
    /// invocation did not run every member either). On a machine shared with other work the
    /// runs' wall times include waiting; their CPU times do not.
    pub cpu_seconds_per_grain_second: f64,
}

/// The settle time of a poured scene, s (0 for another builder).
pub fn settle_seconds(scene: &Scene) -> f64 {
    match &scene.particles {
        ParticlesSpec::Poured(p) => p.settle_time,
        ParticlesSpec::Hexagonal(h) => h.settle_time,
        _ => 0.0,
    }
}

/// CPU seconds per grain and simulated second of the runs `sel` (mean wall seconds `wall`,
/// `grain_seconds` = grains x simulated seconds of one run): the mean of the runs' thread CPU
/// seconds when every run has one (results stored before it was recorded have none), else
/// `cpu_over_wall x wall`, else `NaN`.
pub(crate) fn cpu_per_grain_second(
    sel: &[&RunResult],
    cpu_over_wall: Option<f64>,
    wall: f64,
    grain_seconds: f64,
) -> f64 {
    let cpu: Option<Vec<f64>> = sel.iter().map(|r| r.cpu_seconds).collect();
    cpu.filter(|c| !c.is_empty())
        .map(|c| stats::mean(&c))
        .or(cpu_over_wall.map(|f| f * wall))
        .map_or(f64::NAN, |cpu| cpu / grain_seconds)
}

/// Per `N`, the measured cost of the runs in `results` (`settle` s of settling each);
/// `cpu_over_wall`: the invocation's CPU seconds over the sum of the runs' wall seconds, when
/// it ran every member.
pub fn costs(
    results: &[RunResult],
    timing: &Timing,
    settle: f64,
    cpu_over_wall: Option<f64>,
) -> Vec<SizeCost> {
    let mut ns: Vec<usize> = results
        .iter()
        .filter_map(|r| modules_of(&r.label))
        .collect();
    ns.sort();
    ns.dedup();
    ns.into_iter()
        .map(|n| {
            let sel: Vec<&RunResult> = results
                .iter()
                .filter(|r| modules_of(&r.label) == Some(n))
                .collect();
            let wall = stats::mean(&sel.iter().map(|r| r.wall_seconds).collect::<Vec<_>>());
            let grains = sel.first().map_or(0, |r| r.grains);
            let sim =
                settle + timing.transient + sel.first().map_or(timing.measure, |r| r.measured);
            SizeCost {
                modules: n,
                runs: sel.len(),
                grains,
                simulated_seconds: sim,
                mean_wall_seconds: wall,
                seconds_per_grain_second: wall / (grains as f64 * sim),
                cpu_seconds_per_grain_second: cpu_per_grain_second(
                    &sel,
                    cpu_over_wall,
                    wall,
                    grains as f64 * sim,
                ),
            }
        })
        .collect()
}

/// CPU seconds of a sweep of `modules x gammas x seeds` runs of `settle + transient + measure`
/// simulated seconds, at the cost per grain and simulated second of the largest measured `N`
/// (CPU-based when known, else wall-based). `NaN` without a measurement.
pub fn cost_estimate(
    measured: &[SizeCost],
    modules: &[usize],
    gammas: usize,
    seeds: usize,
    simulated_seconds: f64,
) -> f64 {
    let Some(c) = measured.iter().max_by_key(|c| c.modules) else {
        return f64::NAN;
    };
    let grain_seconds: f64 = modules
        .iter()
        .map(|&n| (n * MODULE_GRAINS) as f64 * simulated_seconds)
        .sum();
    let per = if c.cpu_seconds_per_grain_second.is_finite() {
        c.cpu_seconds_per_grain_second
    } else {
        c.seconds_per_grain_second
    };
    grain_seconds * (gammas * seeds) as f64 * per
}
