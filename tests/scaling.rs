//! `claim_scaling`: the spectrum probe on a synthetic Ornstein-Uhlenbeck velocity driven through
//! a simulation, the claim's Lorentzian fit on spectra of known `D`, the builders of the
//! N-module packings (random scenes and ordered rows and stacks), every verdict of every check
//! on synthetic points, and an insta snapshot of a tiny sweep.

mod common;

use common::claims::{r6, scene, scenes_dir};
use granular_drift::engine::Simulation;
use granular_drift::model::lattice::{Layout, Site};
use granular_drift::model::modules::{
    row_of_modules, row_with_concentration, spread_defects, stack_of_modules, Concentration, Module,
};
use granular_drift::model::state::State;
use granular_drift::observe::{self, spectrum::CmVelocitySeries};
use granular_drift::scene::{load_scene, ParticlesSpec, Scene};
use granular_drift::study::claims::scaling::{
    self, drift_spread, fit_options, psd_options, SizeDrift, SizePoint,
};
use granular_drift::study::claims::{
    harness, layouts, ordered,
    run::{self, Probes, RunResult, Timing},
};
use granular_drift::study::sweep::{run_members, Shard, SweepOptions};
use granular_drift::util::spectra::{fit_lorentzian, lorentzian, psd, Spectrum};
use granular_drift::verdict::Verdict::{Inconclusive, NotReproduced, Reproduced};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64;
use std::path::PathBuf;

/// Standard deviations accepted for a statistic of known distribution (false alarm ~ 1e-6).
const Z_BOUND: f64 = 5.0;

/// The grain count of a scene, through its validation.
fn grains(s: &Scene) -> Option<usize> {
    s.validate("scene").expect("valid scene").grain_count()
}

/// Exact OU recursion `V_{n+1} = phi V_n + sqrt(var (1 - phi^2)) xi`, stationary start.
fn ou(n: usize, delta: f64, tau: f64, var: f64, rng: &mut Pcg64) -> Vec<f64> {
    let phi = (-delta / tau).exp();
    let kick = (var * (1.0 - phi * phi)).sqrt();
    let x0: f64 = StandardNormal.sample(rng);
    let mut v = var.sqrt() * x0;
    (0..n)
        .map(|_| {
            let out = v;
            let xi: f64 = StandardNormal.sample(rng);
            v = phi * v + kick * xi;
            out
        })
        .collect()
}

/// `2 pi S(0)` of the OU recursion sampled every `delta`: `delta var (1 + phi)/(1 - phi)`
/// (the displacement's `lim <dx^2>/t` of the piecewise-constant velocity).
fn d_of_sequence(delta: f64, tau: f64, var: f64) -> f64 {
    let phi = (-delta / tau).exp();
    delta * var * (1.0 + phi) / (1.0 - phi)
}

// ---- the spectrum probe through a simulation ----

/// One free grain (no gravity, no wall, no contact) whose `v_x` is set to the OU value at the
/// start of every sample interval: the centre of mass then moves by `v_n Delta` over interval
/// `n`, and the observer, driven by `observe::drive`, must return `v_n` and a spectrum whose
/// fit with the claim's options gives the sequence's `D`.
#[test]
fn spectrum_probe_on_a_synthetic_ou_velocity_recovers_d() {
    let dt = 1e-4;
    let every = 10u64;
    let delta = every as f64 * dt;
    let (tau, var) = (0.01, 1e-6); // s, (m/s)^2: <dx^2> stays ~ mm over the run
    let duration = 200.0;
    let n = (duration / delta) as usize;
    let mut rng = Pcg64::seed_from_u64(12);
    let v = ou(n, delta, tau, var, &mut rng);

    let mut st = State::default();
    st.push(1e-3, common::RHO, [0.0; 3], [0.0; 3], [0.0; 3]);
    let cfg = common::open_config(dt, common::GRAIN_GRAIN, 0.05);
    let mut sim = Simulation::new(st, cfg).expect("simulation");
    let mut obs = CmVelocitySeries::start(&sim, every);
    assert!((obs.sample_interval() - delta).abs() < 1e-18);
    for &vn in &v {
        sim.state.vel[0] = [vn, 0.0, 0.0];
        observe::drive(&mut sim, every, &mut [&mut obs]).expect("drive");
    }
    assert_eq!(obs.series().len(), n);
    let worst = obs
        .series()
        .iter()
        .zip(&v)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-9 * var.sqrt(), "interval means off by {worst:e}");

    let opts = psd_options(duration, delta);
    assert_eq!(opts.segment_len, scaling::PSD_SEGMENT_LEN);
    let spec = obs.spectrum(n, &opts).expect("spectrum");
    assert_eq!(spec.segment_len, scaling::PSD_SEGMENT_LEN);
    let fit = fit_lorentzian(&spec, &fit_options()).expect("fit");
    let d0 = d_of_sequence(delta, tau, var);
    let pull = (fit.d - d0) / fit.d_err;
    assert!(
        pull.abs() < Z_BOUND,
        "D {:e} +- {:e} vs {d0:e}",
        fit.d,
        fit.d_err
    );
    assert!(
        fit.d_err / fit.d < 0.05,
        "relative error {}",
        fit.d_err / fit.d
    );
    assert!(
        ((fit.tau - tau) / fit.tau_err).abs() < Z_BOUND,
        "tau {}",
        fit.tau
    );
    assert!(fit.tau_constrained);
    // 2 pi S(0) = D = 2 <V^2> tau for the OU (to O((delta/tau)^2))
    assert!((d0 / (2.0 * var * tau) - 1.0).abs() < 1e-3);
}

// ---- the fit at the claim's settings ----

/// A noise-free spectrum (the Lorentzian averaged over each log bin's raw bins, on the binning
/// of a real Welch estimate at the full-size settings) is fitted exactly, with the knee inside
/// the band and with the band on the plateau only.
#[test]
fn claim_fit_recovers_d_of_an_exact_lorentzian() {
    let delta = run::SAMPLE_SECONDS;
    let opts = psd_options(scaling::FULL_MEASURE, delta);
    let n = (scaling::FULL_MEASURE / delta) as usize;
    let mut rng = Pcg64::seed_from_u64(3);
    let white: Vec<f64> = (0..n).map(|_| StandardNormal.sample(&mut rng)).collect();
    let template = psd(&white, delta, &opts).expect("psd");
    for (d0, tau0, knee_in_band) in [(3e-8, 0.01, true), (1e-9, 0.05, true), (2e-8, 2e-4, false)] {
        let mut spec: Spectrum = template.clone();
        for i in 0..spec.len() {
            let k0 = spec.k_first[i];
            let m = spec.count[i];
            // The fit reads ln S_i + v_i/2 + v_i^2/12 as an unbiased estimate of ln L_i (the
            // log of a Gamma-distributed Welch bin, util::spectra::fit_lorentzian), so the
            // noise-free input whose corrected log is ln L exactly is L exp(-v/2 - v^2/12).
            let v = spec.rel_var[i];
            spec.psd[i] = (k0..k0 + m)
                .map(|k| lorentzian(k as f64 * spec.df, d0, tau0))
                .sum::<f64>()
                / m as f64
                * (-v / 2.0 - v * v / 12.0).exp();
        }
        let fit = fit_lorentzian(&spec, &fit_options()).expect("fit");
        assert!((fit.d / d0 - 1.0).abs() < 1e-6, "D {} vs {d0}", fit.d);
        assert_eq!(fit.tau_constrained, knee_in_band);
        if knee_in_band {
            assert!(
                (fit.tau / tau0 - 1.0).abs() < 1e-6,
                "tau {} vs {tau0}",
                fit.tau
            );
        }
        assert!(fit
            .bins
            .iter()
            .all(|&i| spec.freq[i] >= scaling::FIT_F_MIN && spec.freq[i] <= scaling::FIT_F_MAX));
    }
}

/// The wide band of `d_minimum_gamma_0_7` (RULES_V2 4.9): a Lorentzian with its knee at
/// 80 Hz (tau = 2 ms, the Gamma 0.7 runs' scale), seen through the interval mean's
/// sinc^2 response, is recovered by the response-corrected wide-band fit (D and tau within
/// 1 %); without the correction the same fit is biased by more.
#[test]
fn wide_band_fit_undoes_the_interval_mean_response() {
    let delta = run::SAMPLE_SECONDS;
    let opts = psd_options(scaling::FULL_MEASURE, delta);
    let n = (scaling::FULL_MEASURE / delta) as usize;
    let mut rng = Pcg64::seed_from_u64(5);
    let white: Vec<f64> = (0..n).map(|_| StandardNormal.sample(&mut rng)).collect();
    let mut spec: Spectrum = psd(&white, delta, &opts).expect("psd");
    let (d0, tau0) = (1e-9, 2e-3);
    for i in 0..spec.len() {
        let (k0, m, v) = (spec.k_first[i], spec.count[i], spec.rel_var[i]);
        spec.psd[i] = (k0..k0 + m)
            .map(|k| {
                let f = k as f64 * spec.df;
                lorentzian(f, d0, tau0) * scaling::interval_mean_response(f, delta)
            })
            .sum::<f64>()
            / m as f64
            * (-v / 2.0 - v * v / 12.0).exp();
    }
    let wide = scaling::wide_d(&spec);
    assert_eq!(wide.method, Some(scaling::DMethod::Lorentzian), "{wide:?}");
    assert!((wide.d / d0 - 1.0).abs() < 0.01, "D {} vs {d0}", wide.d);
    assert!(
        (wide.tau / tau0 - 1.0).abs() < 0.01,
        "tau {} vs {tau0}",
        wide.tau
    );
    let raw = scaling::estimate_d_in(&spec, &scaling::wide_options(delta));
    assert!(
        (raw.d / d0 - 1.0).abs() > (wide.d / d0 - 1.0).abs(),
        "uncorrected {} corrected {}",
        raw.d,
        wide.d
    );
}

/// Over many synthetic OU series of the full-size length and sampling, the claim's `D` is
/// unbiased and its error is right: the pulls `(D - D0)/d_err` have mean ~ 0 and standard
/// deviation ~ 1.
#[test]
fn claim_fit_errors_are_calibrated_at_full_size() {
    let delta = run::SAMPLE_SECONDS;
    let n = (scaling::FULL_MEASURE / delta) as usize;
    let opts = psd_options(scaling::FULL_MEASURE, delta);
    assert_eq!(opts.segment_len, 16384);
    let (tau, var) = (0.008, 2e-7);
    let d0 = d_of_sequence(delta, tau, var);
    let reps = 60;
    let mut pulls = Vec::new();
    for rep in 0..reps {
        let mut rng = Pcg64::seed_from_u64(1000 + rep);
        let v = ou(n, delta, tau, var, &mut rng);
        let spec = psd(&v, delta, &opts).expect("psd");
        let fit = fit_lorentzian(&spec, &fit_options()).expect("fit");
        pulls.push((fit.d - d0) / fit.d_err);
    }
    let m = pulls.iter().sum::<f64>() / reps as f64;
    let sd = (pulls.iter().map(|p| (p - m).powi(2)).sum::<f64>() / (reps - 1) as f64).sqrt();
    // mean of 60 unit pulls: sd 0.13; sample sd of 60: relative sd ~ 0.09
    assert!(m.abs() < 4.0 / (reps as f64).sqrt(), "mean pull {m}");
    assert!(sd > 0.7 && sd < 1.35, "pull sd {sd}");
}

/// The rule for a run's `D`: the Lorentzian when the band holds the knee; the plateau when the
/// knee lies above the band (white noise: `D = sigma^2 Delta`); nothing when the band sees
/// only the `1/f^2` side.
#[test]
fn estimate_d_takes_the_lorentzian_the_plateau_or_nothing() {
    let delta = run::SAMPLE_SECONDS;
    let n = (scaling::FULL_MEASURE / delta) as usize;
    let opts = psd_options(scaling::FULL_MEASURE, delta);
    let mut rng = Pcg64::seed_from_u64(77);
    // knee at 16 Hz: Lorentzian
    let v = ou(n, delta, 0.01, 1e-6, &mut rng);
    let e = scaling::estimate_d(&psd(&v, delta, &opts).unwrap());
    assert_eq!(e.method, Some(scaling::DMethod::Lorentzian));
    let d0 = d_of_sequence(delta, 0.01, 1e-6);
    assert!(((e.d - d0) / e.d_err).abs() < Z_BOUND);
    // white noise: no knee, D = var * delta
    let w: Vec<f64> = (0..n)
        .map(|_| {
            let x: f64 = StandardNormal.sample(&mut rng);
            1e-3 * x
        })
        .collect();
    let spec = psd(&w, delta, &opts).unwrap();
    let e = scaling::estimate_d(&spec);
    assert_eq!(e.method, Some(scaling::DMethod::Plateau), "{e:?}");
    let d0 = 1e-6 * delta;
    assert!(((e.d - d0) / e.d_err).abs() < Z_BOUND, "{} vs {d0}", e.d);
    assert!(e.d_err / e.d < 0.02);
    assert!(e.tau.is_nan());
    // the plateau fit alone on the same bins
    let bins = granular_drift::util::psd_fit::band_bins(&spec, &fit_options());
    assert!(bins
        .iter()
        .all(|&i| spec.freq[i] >= 0.1 && spec.freq[i] <= 40.0));
    let (d, _, chi) = granular_drift::util::psd_fit::plateau_fit(&spec, &bins).unwrap();
    assert_eq!(d, e.d);
    assert!(chi < 2.0);
    // tau = 20 s: the band sees only the 1/f^2 side
    let slow = ou(n, delta, 20.0, 1e-6, &mut rng);
    let e = scaling::estimate_d(&psd(&slow, delta, &opts).unwrap());
    assert!(
        e.method.is_none() || e.method == Some(scaling::DMethod::Lorentzian),
        "{e:?}"
    );
    if e.method.is_none() {
        assert!(e.lorentz_error.is_some());
    }
}

#[test]
fn psd_options_follow_the_run_length() {
    let d = run::SAMPLE_SECONDS;
    // full size: 74074 samples hold 8 segments of 16384
    let full = psd_options(100.0, d);
    assert_eq!(full.segment_len, 16384);
    assert_eq!(full.log_bins_per_decade, Some(scaling::LOG_BINS_PER_DECADE));
    // the default's 20 s: 14814 samples; 4 half-overlapping segments need 2.5 L
    let def = psd_options(20.0, d);
    assert_eq!(def.segment_len, 4096);
    let n = (20.0 / d) as usize;
    assert!(1 + (n - 4096) / 2048 >= scaling::MIN_WELCH_SEGMENTS);
    assert_eq!(psd_options(0.6, d).segment_len, 128);
    // the fit band stays within the boxcar tolerance of the interval means
    assert!(
        scaling::FIT_F_MAX <= observe::spectrum::boxcar_band_limit(d, scaling::BOXCAR_TOLERANCE)
    );
}

// ---- drift estimator ----

#[test]
fn drift_spread_removes_the_block_noise() {
    // |V| = 3, 4 with block errors 1: mean square 12.5, noise 1, A^2 = 11.5
    let (a2, ln_se) = drift_spread(&[3.0, -4.0], &[1.0, 1.0]);
    assert!((a2 - 11.5).abs() < 1e-12);
    let expect = (2.0f64 * 2.0 * 12.5 * 12.5).sqrt() / (2.0 * 2.0 * 11.5);
    assert!((ln_se - expect).abs() < 1e-12);
    // no noise: 1/sqrt(2 n)
    let (_, s) = drift_spread(&[1.0; 10], &[0.0; 10]);
    assert!((s - 1.0 / 20f64.sqrt()).abs() < 1e-12);
    // noise-dominated: unresolved
    assert!(drift_spread(&[0.1, -0.1], &[1.0, 1.0]).0.is_nan());
    // the estimator is unbiased: Gaussian drifts of spread 2 with noise 1 and 3
    let mut rng = Pcg64::seed_from_u64(5);
    let mut acc = 0.0;
    let reps = 4000;
    for _ in 0..reps {
        let se = [1.0, 3.0];
        let v: Vec<f64> = se
            .iter()
            .map(|e| {
                let a: f64 = StandardNormal.sample(&mut rng);
                let b: f64 = StandardNormal.sample(&mut rng);
                2.0 * a + e * b
            })
            .collect();
        let ms = v.iter().map(|x| x * x).sum::<f64>() / 2.0;
        acc += ms - 5.0;
    }
    let mean = acc / reps as f64;
    assert!((mean - 4.0).abs() < 0.4, "mean A^2 {mean}");
}

#[test]
fn merged_block_errors_average_neighbouring_blocks() {
    use granular_drift::util::stats;
    let b = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
    assert_eq!(
        granular_drift::util::blocks::merged_block_se(&b, 1),
        stats::std_error(&b)
    );
    // merged pairs 1.5, 3.5, 5.5: standard deviation 2, three blocks
    let two = granular_drift::util::blocks::merged_block_se(&b, 2);
    assert!((two - 2.0 / 3f64.sqrt()).abs() < 1e-12, "{two}");
    // a trailing part shorter than k is dropped
    let seven = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 100.0];
    assert_eq!(
        granular_drift::util::blocks::merged_block_se(&seven, 2),
        two
    );
    // fewer than two merged blocks, or k = 0: no error
    assert!(granular_drift::util::blocks::merged_block_se(&b, 4).is_nan());
    assert!(granular_drift::util::blocks::merged_block_se(&b, 0).is_nan());
}

/// A random-packing run of `n` modules at `gamma` whose 2 s block velocities are `blocks`
/// (drift and block error from them, as the drift observer gives).
fn random_run(n: usize, gamma: f64, seed: u64, blocks: Vec<f64>) -> RunResult {
    use granular_drift::util::stats;
    let mut r = ordered_run(&scaling::label(n), seed, 0.0, 0.0, 0.0);
    r.gamma = gamma;
    r.grains = n * scaling::MODULE_GRAINS;
    r.structure = None;
    r.block = scaling::BLOCK;
    r.measured = blocks.len() as f64 * scaling::BLOCK;
    r.vx_mean = stats::mean(&blocks);
    r.vx_se = stats::std_error(&blocks);
    r.vx_blocks = blocks;
    r
}

/// Runs of N = 1..24 at `gamma`, drift spread `N^-1/2` and AR(1) block noise of coefficient
/// `phi` between successive 2 s blocks.
fn correlated_runs(gamma: f64, phi: f64, rng: &mut Pcg64) -> Vec<RunResult> {
    let mut out = Vec::new();
    for &n in &scaling::FULL_MODULES {
        for seed in 1..=10u64 {
            let z: f64 = StandardNormal.sample(rng);
            let drift = 1e-4 * (n as f64).powf(-0.5) * z;
            let mut e = 0.0;
            let blocks: Vec<f64> = (0..50)
                .map(|_| {
                    let w: f64 = StandardNormal.sample(rng);
                    e = phi * e + (1.0 - phi * phi).sqrt() * 2e-5 * w;
                    drift + e
                })
                .collect();
            out.push(random_run(n, gamma, seed, blocks));
        }
    }
    out
}

#[test]
fn block_sensitivity_repeats_the_check_and_sees_correlated_blocks() {
    let mut rng = Pcg64::seed_from_u64(11);
    for (phi, ratio_lo, ratio_hi) in [(0.0, 0.8, 1.2), (0.8, 1.5, f64::INFINITY)] {
        let res = correlated_runs(1.5, phi, &mut rng);
        let rows = scaling::block_sensitivity(&res, &[], &[1.5]);
        assert_eq!(rows.len(), scaling::SENSITIVITY_BLOCKS.len());
        // the checks' own block length: the drift check itself, to the bit
        let check = scaling::drift_exponent_check(&scaling::size_points(&res, &[]), 1.5);
        assert_eq!(rows[0].merged, 1);
        assert_eq!(rows[0].median_se_ratio, 1.0);
        assert_eq!(rows[0].exponent.to_bits(), check.value.to_bits());
        assert_eq!(rows[0].verdict, check.verdict);
        // 10 s blocks: five merged; independent blocks keep their error, correlated ones do not
        let long = rows.last().expect("rows");
        assert_eq!(long.merged, 5);
        assert!(
            long.median_se_ratio > ratio_lo && long.median_se_ratio < ratio_hi,
            "phi {phi}: median se ratio {}",
            long.median_se_ratio
        );
        assert!(long.exponent.is_finite());
    }
    let table = scaling::block_sensitivity_table(&scaling::block_sensitivity(
        &correlated_runs(1.5, 0.5, &mut rng),
        &[],
        &[1.5],
    ));
    assert_eq!(table.matches("| 1.5 |").count(), 3, "{table}");
}

// ---- verdicts on synthetic points ----

/// Points `A = a0 N^b`, `D = d0 N^e` on the full module grid with the given errors.
fn synthetic(gamma: f64, b: f64, e: f64, ln_se: f64, jitter: f64) -> Vec<SizePoint> {
    scaling::FULL_MODULES
        .iter()
        .enumerate()
        .map(|(i, &n)| {
            let wiggle = if i % 2 == 0 { jitter } else { -jitter };
            let nf = n as f64;
            SizePoint::synthetic(
                n,
                gamma,
                1e-4 * nf.powf(b) * wiggle.exp(),
                ln_se,
                3e-8 * nf.powf(e) * (-wiggle).exp(),
                ln_se,
            )
        })
        .collect()
}

#[test]
fn drift_exponent_reaches_every_verdict() {
    let c = |pts: &[SizePoint]| scaling::drift_exponent_check(pts, 1.5);
    let ok = c(&synthetic(1.5, -0.5, -1.0, 0.1, 0.0));
    assert_eq!(ok.verdict, Reproduced);
    assert!((ok.value + 0.5).abs() < 1e-12);
    assert_eq!(
        c(&synthetic(1.5, 0.0, -1.0, 0.1, 0.0)).verdict,
        NotReproduced
    );
    assert_eq!(
        c(&synthetic(1.5, -1.0, -1.0, 0.1, 0.0)).verdict,
        NotReproduced
    );
    // errors so large that the interval holds both -1/2 and 0
    assert_eq!(
        c(&synthetic(1.5, -0.3, -1.0, 1.5, 0.0)).verdict,
        Inconclusive
    );
    // scatter beyond the errors widens the interval (chi2 scaling, Student t)
    let scattered = c(&synthetic(1.5, -0.5, -1.0, 0.01, 0.3));
    let f: granular_drift::util::fit::PowerLaw =
        serde_json::from_value(scattered.details["fit"].clone()).expect("fit");
    assert!(f.scaled && f.half_width() > 0.1);
    // another Gamma, or too few points: no fit
    assert_eq!(
        c(&synthetic(0.7, -0.5, -1.0, 0.1, 0.0)).verdict,
        Inconclusive
    );
    let few: Vec<SizePoint> = synthetic(1.5, -0.5, -1.0, 0.1, 0.0)
        .into_iter()
        .take(2)
        .collect();
    assert_eq!(c(&few).verdict, Inconclusive);
    // unresolved drifts are left out
    let mut holes = synthetic(1.5, -0.5, -1.0, 0.1, 0.0);
    for p in holes.iter_mut().skip(2) {
        p.drift_rms = f64::NAN;
    }
    assert_eq!(c(&holes).verdict, Inconclusive);
}

#[test]
fn d_exponent_reaches_every_verdict() {
    let c = |pts: &[SizePoint]| scaling::d_exponent_check(pts, 3.0);
    assert_eq!(c(&synthetic(3.0, -0.5, -1.0, 0.1, 0.0)).verdict, Reproduced);
    assert_eq!(
        c(&synthetic(3.0, -0.5, -0.5, 0.1, 0.0)).verdict,
        NotReproduced
    );
    assert_eq!(
        c(&synthetic(3.0, -0.5, -0.6, 2.0, 0.0)).verdict,
        Inconclusive
    );
}

#[test]
fn ratio_flat_reaches_every_verdict() {
    let c = |pts: &[SizePoint]| scaling::ratio_flat_check(pts, 1.5);
    // D/A^2 ~ N^(e - 2b)
    assert_eq!(c(&synthetic(1.5, -0.5, -1.0, 0.1, 0.0)).verdict, Reproduced);
    assert_eq!(
        c(&synthetic(1.5, 0.0, -1.0, 0.1, 0.0)).verdict,
        NotReproduced
    );
    assert_eq!(
        c(&synthetic(1.5, -0.5, -1.0, 0.5, 0.0)).verdict,
        Inconclusive
    );
}

#[test]
fn random_checks_cover_the_grid() {
    let mut pts = synthetic(0.7, -0.5, -0.2, 0.1, 0.0);
    pts.extend(synthetic(1.5, -0.5, -1.0, 0.1, 0.0));
    pts.extend(synthetic(3.0, -0.5, -1.0, 0.1, 0.0));
    let checks = scaling::random_checks(&pts, &scaling::GAMMAS);
    let names: Vec<&str> = checks.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "drift_exponent_gamma_0_7",
            "drift_exponent_gamma_1_5",
            "drift_exponent_gamma_3",
            "d_exponent_gamma_1_5",
            "ratio_flat_gamma_1_5",
            "d_exponent_gamma_3",
            "ratio_flat_gamma_3"
        ]
    );
    assert!(checks.iter().all(|c| c.verdict == Reproduced));
}

#[test]
fn power_law_fit_is_exact_on_a_power_law() {
    let n = [1.0, 2.0, 4.0, 8.0];
    let y: Vec<f64> = n.iter().map(|x: &f64| 5.0 * x.powf(-0.7)).collect();
    let f =
        granular_drift::util::fit::fit_power_law(&n, &y, &[0.1; 4], 0.95, scaling::MIN_FIT_POINTS)
            .expect("fit");
    assert!((f.exponent + 0.7).abs() < 1e-12 && (f.prefactor - 5.0).abs() < 1e-10);
    assert!(!f.scaled);
    // unscaled: normal quantile and the slope error of weighted least squares
    assert!((f.quantile - 1.959964).abs() < 1e-5);
    let x: Vec<f64> = n.iter().map(|v| v.ln()).collect();
    let mx = x.iter().sum::<f64>() / 4.0;
    let sxx: f64 = x.iter().map(|v| (v - mx).powi(2)).sum();
    assert!((f.exponent_se - 0.1 / sxx.sqrt()).abs() < 1e-12);
    assert!(granular_drift::util::fit::fit_power_law(
        &[1.0, 1.0, 1.0],
        &[1.0, 2.0, 3.0],
        &[0.1; 3],
        0.95,
        scaling::MIN_FIT_POINTS
    )
    .is_none());
}

#[test]
fn ordered_checks_reach_every_verdict() {
    let d = |modules: usize, mean: f64, se: f64| SizeDrift { modules, mean, se };
    let dec = |ds: &[SizeDrift]| scaling::ordered_decreasing("c1n", "s", ds).verdict;
    // a significant single-module drift that falls to 1/8
    assert_eq!(dec(&[d(1, -1.0, 0.05), d(8, -0.125, 0.05)]), Reproduced);
    assert_eq!(dec(&[d(1, -1.0, 0.05), d(8, -0.9, 0.05)]), NotReproduced);
    assert_eq!(dec(&[d(1, -1.0, 0.05), d(8, -0.45, 0.2)]), Inconclusive);
    // nothing to weaken
    assert_eq!(dec(&[d(1, -0.1, 0.05), d(8, 0.0, 0.05)]), Inconclusive);
    let lev =
        |ds: &[SizeDrift]| scaling::ordered_levels_off("c1", "s", &d(1, 1.0, 0.05), ds).verdict;
    assert_eq!(lev(&[d(2, 0.9, 0.05), d(12, 0.6, 0.05)]), Reproduced);
    assert_eq!(lev(&[d(2, 0.5, 0.05), d(12, 0.05, 0.05)]), NotReproduced);
    assert_eq!(lev(&[d(2, 0.5, 0.05), d(12, 0.3, 0.2)]), Inconclusive);
    // a drift that reverses does not level off
    assert_eq!(lev(&[d(12, -0.5, 0.05)]), NotReproduced);
    let sl = |f: &[(usize, f64)]| scaling::stack_sliding(f).verdict;
    assert_eq!(sl(&[(3, 0.2), (6, 0.0), (8, 5e-4)]), Reproduced);
    assert_eq!(sl(&[(3, 0.2), (6, 0.05)]), NotReproduced);
    assert_eq!(sl(&[(6, 5e-3)]), Inconclusive);
    assert_eq!(sl(&[(3, 0.2)]), Inconclusive);
}

// ---- builders ----

#[test]
fn random_module_scenes_scale_counts_and_period_and_match_the_committed_files() {
    let base = scene(scaling::BASE_SCENE);
    assert_eq!(grains(&base), Some(scaling::MODULE_GRAINS));
    assert_eq!(scaling::random_modules(&base, 1).unwrap(), base);
    for &n in scaling::FULL_MODULES.iter().filter(|&&n| n > 1) {
        let s = scaling::random_modules(&base, n).unwrap();
        assert_eq!(grains(&s), Some(60 * n));
        let l = s.domain.hi[0] - s.domain.lo[0];
        assert!((l - 0.032 * n as f64).abs() < 1e-12, "period {l}");
        let ParticlesSpec::Poured(pour) = &s.particles else {
            panic!("poured")
        };
        assert!(pour.species.iter().all(|sp| sp.count == 20 * n));
        assert_eq!(s.walls, base.walls);
        assert_eq!(s.contacts, base.contacts);
        s.validate("generated").expect("valid");
        let committed = scenes_dir().join(format!("{}.toml", scaling::scene_name(n)));
        let text = std::fs::read_to_string(&committed).unwrap_or_else(|e| {
            panic!(
                "{}: {e} (run claim_scaling --write-scenes)",
                committed.display()
            )
        });
        assert_eq!(
            text,
            scaling::module_scene_text(&base, n).unwrap(),
            "{} is out of date: run claim_scaling --write-scenes",
            committed.display()
        );
        assert_eq!(load_scene(&committed).unwrap().into_scene(), s);
    }
    assert!(scaling::random_modules(&base, 0).is_err());
    assert!(scaling::random_modules(&scene("quasi2d_ordered_bl"), 2).is_err());
}

#[test]
fn a_two_module_pour_builds_120_grains_in_the_64_mm_period() {
    let base = scene(scaling::BASE_SCENE);
    let mut s = scaling::random_modules(&base, 2).unwrap();
    if let ParticlesSpec::Poured(p) = &mut s.particles {
        p.settle_time = 0.3;
    }
    let sim = granular_drift::build::build(&s, "n2", &Default::default()).expect("build");
    assert_eq!(sim.state.len(), 120);
    assert!(sim.state.pos.iter().all(|p| p[0] >= 0.0 && p[0] < 0.064));
    assert!((sim.geom.periods()[0] - 0.064).abs() < 1e-12);
}

fn bl_module() -> Module {
    Module::new(7, 9, &Layout::Bl.vacancies()).expect("module")
}

#[test]
fn rows_of_modules_have_the_stated_counts_periods_and_concentrations() {
    let m = bl_module();
    assert_eq!(m.defective_grains(), 60);
    assert_eq!(m.free_grains(), 63);
    for n in [1usize, 2, 4, 6, 8] {
        for c in Concentration::ALL {
            let Ok(p) = row_with_concentration(&m, n, c) else {
                assert!(c == Concentration::Half && n % 2 == 1);
                continue;
            };
            let k = p.defective.iter().filter(|&&d| d).count();
            let expect_k = match c {
                Concentration::OneModule => 1,
                Concentration::Half => n / 2,
                Concentration::All => n,
            };
            assert_eq!(k, expect_k, "{n} {c:?}");
            assert!((p.concentration() - expect_k as f64 / n as f64).abs() < 1e-12);
            assert_eq!(p.rows, 7);
            assert_eq!(p.columns, 9 * n);
            assert_eq!(p.grains(), 60 * k + 63 * (n - k));
            assert!((p.lattice(2e-3).period_x() - 0.036 * n as f64).abs() < 1e-12);
            for j in 0..n {
                let v = p.module_vacancies(&m, j);
                if p.defective[j] {
                    assert_eq!(v, m.defect_vacancies);
                } else {
                    assert!(v.is_empty());
                }
            }
        }
    }
    // arrangement: evenly spread
    assert_eq!(spread_defects(4, 2), [true, false, true, false]);
    assert_eq!(
        spread_defects(6, 1),
        [true, false, false, false, false, false]
    );
    assert_eq!(spread_defects(3, 3), [true, true, true]);
    assert!(Concentration::Half.defective_modules(3).is_err());
    assert!(row_of_modules(&m, &[]).is_err());
    assert!(Module::new(7, 9, &[Site::new(7, 0)]).is_err());
    assert!(Module::new(7, 9, &[Site::new(1, 1), Site::new(1, 1)]).is_err());
}

#[test]
fn stacks_copy_the_module_exactly_and_keep_the_top_module_defect_free() {
    let r = 2e-3;
    for rows in [7usize, 8] {
        let m = Module::new(rows, 9, &Layout::Bl.vacancies()).expect("module");
        for n in 1..=6 {
            let p = stack_of_modules(&m, n).expect("stack");
            assert_eq!(p.rows, n * rows);
            assert_eq!(p.columns, 9);
            assert!(p.stacked);
            let k = if n == 1 { 1 } else { n - 1 };
            assert_eq!(
                p.grains(),
                k * m.defective_grains() + (n - k) * m.free_grains()
            );
            assert_eq!(
                p.defective[n - 1],
                n == 1,
                "top module defect-free for N >= 2"
            );
            if n >= 2 {
                assert!(p.module_vacancies(&m, n - 1).is_empty());
            }
            let big = p.lattice(r);
            let small = m.lattice(r);
            let period = big.period_x();
            for j in 0..n {
                if !p.defective[j] {
                    continue;
                }
                assert_eq!(p.module_vacancies(&m, j), m.defect_vacancies);
                // module j is module 0 translated by (-R (j rows mod 2), j rows sqrt(3) R)
                let shift = -r * ((j * rows) % 2) as f64;
                let lift = (j * rows) as f64 * 3f64.sqrt() * r;
                let mut want: Vec<[i64; 2]> = m
                    .defect_vacancies
                    .iter()
                    .map(|s| {
                        let q = small.position(*s);
                        let x = (q[0] + shift).rem_euclid(period);
                        [
                            (x * 1e7).round() as i64,
                            ((q[2] + lift) * 1e7).round() as i64,
                        ]
                    })
                    .collect();
                let mut got: Vec<[i64; 2]> = p
                    .vacancies
                    .iter()
                    .filter(|s| s.row / rows == j)
                    .map(|s| {
                        let q = big.position(*s);
                        [
                            (q[0].rem_euclid(period) * 1e7).round() as i64,
                            (q[2] * 1e7).round() as i64,
                        ]
                    })
                    .collect();
                want.sort();
                got.sort();
                assert_eq!(got, want, "rows {rows}, N {n}, module {j}");
            }
        }
    }
    assert!(stack_of_modules(&bl_module(), 0).is_err());
}

#[test]
fn ordered_scenes_build_the_packing() {
    let base = scene(&ordered::scene_name("bl"));
    let m = bl_module();
    let row = row_with_concentration(&m, 4, Concentration::Half).unwrap();
    let stack = stack_of_modules(&m, 3).unwrap();
    for (p, name) in [(&row, "row4"), (&stack, "stack3")] {
        let mut s = scaling::ordered_scene(&base, p, 7, 9, name).expect("scene");
        if let ParticlesSpec::Hexagonal(h) = &mut s.particles {
            h.settle_time = 0.0;
        }
        s.validate(name).expect("valid");
        let sim = granular_drift::build::build(&s, name, &Default::default()).expect("build");
        assert_eq!(sim.state.len(), p.grains());
        let top = |s: &Scene| {
            s.walls
                .iter()
                .find(|w| w.normal == "-z")
                .map(|w| w.position)
                .unwrap()
        };
        let extra = (p.rows - 7) as f64 * 3f64.sqrt() * 2e-3;
        assert!((top(&s) - top(&base) - extra).abs() < 1e-12);
        let zmax = sim
            .state
            .pos
            .iter()
            .map(|q| q[2] + 2e-3)
            .fold(0.0, f64::max);
        assert!(zmax < top(&s));
    }
    assert!(scaling::ordered_scene(&scene(scaling::BASE_SCENE), &row, 7, 9, "x").is_err());
}

// ---- a tiny sweep ----

#[test]
fn tiny_scaling_sweep_snapshot() {
    let base = scene(scaling::BASE_SCENE);
    let timing = Timing {
        transient: 0.05,
        measure: 1.5,
        block: 0.3,
        sample: run::SAMPLE_SECONDS,
    };
    let fams: Vec<(String, Scene)> = [1usize, 2]
        .iter()
        .map(|&n| {
            let mut s = scaling::random_modules(&base, n).unwrap();
            if let ParticlesSpec::Poured(p) = &mut s.particles {
                p.settle_time = 0.3;
            }
            (scaling::label(n), s)
        })
        .collect();
    let plan = harness::Plan {
        gammas: vec![1.5],
        seeds: vec![1, 2],
        timing,
    };
    let popts = psd_options(timing.measure, timing.sample);
    let members = harness::members(&fams, &plan, |_| Probes {
        spectrum: Some(popts),
        ..Default::default()
    })
    .expect("members");
    let dir = std::env::temp_dir().join(format!("gd-scaling-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let opts = SweepOptions {
        dir: dir.clone(),
        shard: Shard::ALL,
        threads: 2,
        progress: false,
    };
    let (done, _) = run_members(&members, &opts).expect("sweep");
    let res: Vec<RunResult> = done.into_iter().map(|d| d.2).collect();
    for r in &res {
        let s = r.spectrum.as_ref().expect("spectrum asked for");
        assert_eq!(s.segment_len, 256);
        assert_eq!(s.n_segments, 1 + (1110 - 256) / 128, "1.5 s = 1110 samples");
        // 2 pi S at the lowest bin vs the sampled variance: a spectrum of the right size
        assert!(s.psd.iter().all(|x| x.is_finite() && *x >= 0.0));
    }
    let fits = scaling::run_fits(&res);
    assert_eq!(fits.len(), res.len());
    let pts = scaling::size_points(&res, &fits);
    assert_eq!(pts.len(), 2);
    let checks = scaling::random_checks(&pts, &plan.gammas);
    assert!(
        checks.iter().all(|c| c.verdict == Inconclusive),
        "two sizes fit nothing"
    );
    let digest = serde_json::json!({
        "checks": checks.iter().map(|c| serde_json::json!({"name": c.name, "verdict": c.verdict})).collect::<Vec<_>>(),
        "points": pts.iter().map(|p| serde_json::json!({
            "modules": p.modules, "gamma": p.gamma, "runs": p.runs, "grains": p.grains,
            "drift_mean": r6(p.drift_mean), "drift_rms": r6(p.drift_rms), "var_mean": r6(p.var_mean),
            "d_runs": p.d_runs, "d_mean": r6(p.d_mean), "ratio": r6(p.ratio)})).collect::<Vec<_>>(),
        "fits": fits.iter().map(|f| serde_json::json!({"label": f.label, "seed": f.seed,
            "method": f.d.method, "d": r6(f.d.d), "tau": r6(f.d.tau), "bins": f.d.n_bins,
            "error": f.d.lorentz_error})).collect::<Vec<_>>(),
    });
    insta::assert_json_snapshot!("tiny_scaling_sweep", digest);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn ordered_families_cover_the_grid_and_their_checks_decide() {
    let base = scene(&ordered::scene_name("bl"));
    let fams = scaling::ordered_families(
        &base,
        &bl_module(),
        &scaling::ORDERED_X_MODULES,
        &scaling::ORDERED_Z_MODULES,
    )
    .expect("families");
    // c = 1/N and c = 1 at 5 sizes, c = 0.5 at the 4 even ones, 7 stacks
    assert_eq!(fams.len(), 5 + 4 + 5 + 7);
    let f = fams
        .iter()
        .find(|f| f.label == "ord_c05_n6")
        .expect("c05 n6");
    assert_eq!(f.packing.grains(), 3 * 60 + 3 * 63);
    assert_eq!(grains(&f.scene), Some(f.packing.grains()));
    let s = fams
        .iter()
        .find(|f| f.label == "ord_stack_n7")
        .expect("stack");
    assert_eq!(s.packing.rows, 49);
    assert_eq!(grains(&s.scene), Some(6 * 60 + 63));
    for f in &fams {
        f.scene.validate(&f.label).expect("valid scene");
    }
    let d = |modules: usize, mean: f64| SizeDrift {
        modules,
        mean,
        se: 0.02,
    };
    use granular_drift::model::modules::Concentration::*;
    let rows = vec![
        (OneModule, vec![d(1, -1.0), d(8, -0.1)]),
        (Half, vec![d(2, -0.8), d(8, -0.6)]),
        (All, vec![d(1, -1.0), d(8, -0.05)]),
    ];
    let checks = scaling::ordered_checks(&rows, &[d(1, -1.0), d(7, -0.9)]);
    let v: Vec<_> = checks.iter().map(|c| c.verdict).collect();
    assert_eq!(v, [Reproduced, Reproduced, NotReproduced, NotReproduced]);
    assert!(scaling::ordered_checks(&[], &[])
        .iter()
        .all(|c| c.verdict == Inconclusive));
}

// ---- ordered packings of a layout reading ----

#[test]
fn every_reading_builds_its_ordered_families_from_the_candidate_module_scene() {
    use granular_drift::study::claims::layouts::{self, Candidate};
    let fc = scene(layouts::BASE_SCENE);
    for cand in Candidate::all() {
        let module = scaling::reading_module(cand).expect("module");
        assert_eq!(module.rows, cand.reading.shape().0);
        assert_eq!(module.columns, cand.reading.shape().1);
        assert_eq!(
            module.defect_vacancies,
            cand.reading.vacancies(scaling::ORDERED_LAYOUT)
        );
        let fams = scaling::reading_families(
            &fc,
            cand,
            &scaling::ORDERED_X_MODULES,
            &scaling::ORDERED_Z_MODULES,
        )
        .expect("families");
        // the single module is the candidate's own scene of the layout, up to name and
        // description (same lattice, vacancies, period, preparation)
        let single = fams.iter().find(|f| f.label == "ord_c1_n1").expect("n1");
        let mut want = layouts::candidate_scene(&fc, cand, scaling::ORDERED_LAYOUT).unwrap();
        let mut got = single.scene.clone();
        for s in [&mut want, &mut got] {
            s.name = None;
            s.description = None;
        }
        assert_eq!(got.particles, want.particles, "{}", cand.name());
        assert!((got.domain.hi[0] - want.domain.hi[0]).abs() < 1e-12);
        for f in &fams {
            let n = f.modules;
            assert_eq!(grains(&f.scene), Some(f.packing.grains()), "{}", f.label);
            f.scene.validate(&f.label).expect("valid scene");
            if let ParticlesSpec::Hexagonal(h) = &f.scene.particles {
                assert_eq!(h.settle_time, cand.prep.settle_time());
            }
            let defective = f.packing.defective.iter().filter(|&&d| d).count();
            match f.kind {
                scaling::OrderedKind::Row(c) => {
                    assert_eq!(defective, c.defective_modules(n).unwrap(), "{}", f.label);
                    let period = f.scene.domain.hi[0] - f.scene.domain.lo[0];
                    assert!((period - n as f64 * want.domain.hi[0]).abs() < 1e-9);
                }
                scaling::OrderedKind::Stack => {
                    // the top module defect-free, every other one a copy of the module
                    if n > 1 {
                        assert!(f.packing.module_vacancies(&module, n - 1).is_empty());
                    }
                    for k in 0..n.saturating_sub(1).max(1) {
                        assert_eq!(
                            f.packing.module_vacancies(&module, k),
                            module.defect_vacancies,
                            "{} module {k}",
                            f.label
                        );
                    }
                }
            }
        }
        // equal packings share their runs: 12 rows and 6 stacks of more than one module
        let runs = scaling::ordered_runs(&fams);
        assert_eq!(runs.len(), 18, "{}", cand.name());
        let run = |l: &str| fams.iter().find(|f| f.label == l).unwrap().run.clone();
        assert_eq!(run("ord_c1n_n1"), "ord_x_D");
        assert_eq!(run("ord_stack_n1"), "ord_x_D");
        assert_eq!(run("ord_c05_n2"), run("ord_c1n_n2"));
        assert_eq!(run("ord_c05_n4"), "ord_x_DFDF");
        assert_eq!(run("ord_stack_n3"), "ord_z_DDF");
    }
}

/// A run of `label` with drift `mean +- se` whose structure held `intact` seconds of its 5 s
/// window (the intact part drifting at `mean +- se` too).
fn ordered_run(label: &str, seed: u64, mean: f64, se: f64, intact: f64) -> RunResult {
    use granular_drift::observe::structure::{IntactDrift, StructureRecord, StructureTrack};
    use granular_drift::study::claims::run::StructureSummary;
    let nan_if_none = |x: f64| if intact > 0.0 { x } else { f64::NAN };
    RunResult {
        label: label.into(),
        gamma: scaling::ORDERED_GAMMA,
        seed,
        grains: 60,
        measured: 5.0,
        block: 1.0,
        vx_mean: mean,
        vx_se: se,
        vx_blocks: Vec::new(),
        vx_var: 0.0,
        vx_var_se: 0.0,
        grain_stats: None,
        trace: None,
        plate: None,
        structure: Some(StructureSummary {
            record: StructureRecord {
                track: StructureTrack::new(),
                x_cm: Vec::new(),
            },
            intact: IntactDrift {
                window: (1.0, 6.0),
                intact_time: intact,
                intact_fraction: intact / 5.0,
                vx_mean: nan_if_none(mean),
                vx_se: nan_if_none(se),
                blocks: Vec::new(),
            },
        }),
        spectrum: None,
        sliding: None,
        rotations: None,
        contacts: None,
        swirl: None,
        fluidity: None,
        touch: None,
        derived: None,
        wall_seconds: 1.0,
        cpu_seconds: None,
    }
}

#[test]
fn ordered_points_decide_on_intact_parts_and_a_broken_size_is_inconclusive() {
    use granular_drift::study::claims::layouts::Candidate;
    let fc = scene(granular_drift::study::claims::layouts::BASE_SCENE);
    let cand = layouts::reading(None).expect("default reading");
    assert_eq!(Candidate::from_name(layouts::DEFAULT_READING), Some(cand));
    let fams = scaling::reading_families(&fc, cand, &[1, 2, 4], &[1, 2, 3]).expect("families");
    let runs = scaling::ordered_runs(&fams);
    // every packing: three seeds; the single module drifts at -1 mm/s; c = 1/N falls as 1/N,
    // c = 1 and c = 0.5 keep most of it; the stacks broke (intact 0.5 s, below the 2 s rule)
    let v = |run: &str| -> (f64, f64) {
        match run {
            "ord_x_D" => (-1e-3, 0.05e-3),
            "ord_x_DF" => (-0.5e-3, 0.05e-3),
            "ord_x_DFFF" => (-0.25e-3, 0.05e-3),
            "ord_x_DFDF" => (-0.6e-3, 0.05e-3),
            r if r.starts_with("ord_x_") => (-0.9e-3, 0.05e-3),
            _ => (-0.1e-3, 0.05e-3),
        }
    };
    let results: Vec<RunResult> = runs
        .iter()
        .flat_map(|(l, _)| {
            let (m, e) = v(l);
            let intact = if l.starts_with("ord_z_") { 0.5 } else { 5.0 };
            (1..=3).map(move |s| ordered_run(l, s, m, e, intact))
        })
        .collect();
    let pts = scaling::ordered_points(&fams, &results);
    assert_eq!(pts.len(), fams.len());
    let p = pts.iter().find(|p| p.label == "ord_stack_n3").unwrap();
    assert!(p.intact.is_none(), "broken stacks have no intact point");
    assert_eq!(p.whole.n, 3);
    assert_eq!(p.intact_runs, 0);
    assert!(pts
        .iter()
        .filter(|p| p.run.starts_with("ord_x_"))
        .all(|p| p.intact_runs == 3 && p.intact.as_ref().map(|q| q.n) == Some(3)));
    // one stack run that held its structure is counted, though too few make no point
    let mut one_held = results.clone();
    let k = one_held
        .iter()
        .position(|r| r.label == p.run)
        .expect("a run of the 3-stack");
    one_held[k] = ordered_run(&p.run, 1, -0.1e-3, 0.05e-3, 5.0);
    let q = scaling::ordered_points(&fams, &one_held)
        .into_iter()
        .find(|q| q.label == "ord_stack_n3")
        .expect("the 3-stack");
    assert_eq!((q.intact_runs, q.intact.is_none()), (1, true));
    let (rows, stack) = scaling::family_drifts(&pts, true);
    assert_eq!(stack.len(), 3);
    assert!(
        stack[0].mean.is_finite(),
        "the stack of one module is the intact single module"
    );
    assert!(stack[2].mean.is_nan(), "a missing point stays on the grid");
    let checks = scaling::ordered_checks(&rows, &stack);
    let verdicts: Vec<_> = checks
        .iter()
        .map(|c| (c.name.as_str(), c.verdict))
        .collect();
    assert_eq!(
        verdicts,
        [
            ("ordered_c1n_weakens", Reproduced),
            ("ordered_c05_levels_off", Reproduced),
            ("ordered_c1_levels_off", Reproduced),
            ("ordered_stack_suppressed", Inconclusive),
        ]
    );
    // over whole windows the stack's drift falls to 0.1 of the single module's
    let (wrows, wstack) = scaling::family_drifts(&pts, false);
    assert_eq!(
        scaling::ordered_checks(&wrows, &wstack)[3].verdict,
        Reproduced
    );
    let timing = Timing {
        transient: 1.0,
        measure: 5.0,
        block: 1.0,
        sample: run::SAMPLE_SECONDS,
    };
    let cost = scaling::ordered_costs(&runs, &results, &timing, None);
    assert_eq!(cost.len(), runs.len());
    assert!(cost
        .iter()
        .all(|c| c.runs == 3 && c.cpu_seconds_per_grain_second.is_nan()));
    // with the runs' own CPU seconds (half their wall time) the CPU cost is theirs; one run
    // without it leaves its packing to the invocation's ratio (here none: NaN)
    let mut with_cpu: Vec<_> = results
        .iter()
        .cloned()
        .map(|mut r| {
            r.cpu_seconds = Some(0.5 * r.wall_seconds);
            r
        })
        .collect();
    let cost = scaling::ordered_costs(&runs, &with_cpu, &timing, Some(0.9));
    for c in &cost {
        let ratio = c.cpu_seconds_per_grain_second / c.seconds_per_grain_second;
        assert!((ratio - 0.5).abs() < 1e-12, "{}: {ratio}", c.run);
    }
    let first = with_cpu
        .iter()
        .position(|r| r.label == runs[0].0)
        .expect("a run of the first packing");
    with_cpu[first].cpu_seconds = None;
    let cost = scaling::ordered_costs(&runs, &with_cpu, &timing, None);
    assert!(cost[0].cpu_seconds_per_grain_second.is_nan());
    assert!(cost[1].cpu_seconds_per_grain_second.is_finite());
    let est = scaling::ordered_cost_estimate(&cost, &runs, 10, 1.0, 100.0);
    assert!(est.is_finite() && est > 0.0);
}

// ---- the job-array script ----

/// The SLURM script's shard count agrees with the library's, every option it passes exists in
/// the binary's `--help`, and its merge command reaches the merge of the whole `--full` grid
/// (here: every member missing, so the error names their number).
#[test]
fn slurm_script_matches_the_binary() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let script = std::fs::read_to_string(root.join("experiments/slurm/claim_scaling.sh"))
        .expect("experiments/slurm/claim_scaling.sh");
    let n = scaling::SLURM_SHARDS;
    assert!(script.contains(&format!("\nSHARDS={n}\n")), "SHARDS={n}");
    assert!(script.contains(&format!("#SBATCH --array=0-{}\n", n - 1)));
    let exe = env!("CARGO_BIN_EXE_claim_scaling");
    let help = std::process::Command::new(exe)
        .arg("--help")
        .output()
        .expect("claim_scaling --help");
    let help = String::from_utf8_lossy(&help.stdout).to_string();
    let exec = script
        .lines()
        .find(|l| l.starts_with("exec "))
        .expect("an exec line");
    let merge = script
        .lines()
        .find(|l| l.contains("--merge"))
        .expect("a merge command");
    for line in [exec, merge] {
        for flag in line.split_whitespace().filter(|w| w.starts_with("--")) {
            let flag = flag.trim_matches('"');
            assert!(
                help.contains(flag),
                "{flag} of `{line}` is not an option of claim_scaling"
            );
        }
    }
    // the merge of --full over an empty results directory: every member is missing
    let dir = common::TempDir::new("slurm-merge");
    let out = std::process::Command::new(exe)
        .current_dir(&root)
        .args(["--full", "--merge", "--quiet", "--runs-dir"])
        .arg(dir.path().join("runs"))
        .arg("--report")
        .arg(dir.path().join("report"))
        .output()
        .expect("claim_scaling --full --merge");
    assert_eq!(out.status.code(), Some(2));
    let fc = scene(granular_drift::study::claims::layouts::BASE_SCENE);
    let ordered_runs = scaling::ordered_runs(
        &scaling::reading_families(
            &fc,
            layouts::reading(None).unwrap(),
            &scaling::ORDERED_X_MODULES,
            &scaling::ORDERED_Z_MODULES,
        )
        .unwrap(),
    )
    .len();
    let total = scaling::full_sweep_members(ordered_runs);
    // 360 of the grid and the 60 extra pour seeds of RULES_V2 6.3 at Gamma 1.5 and 3
    assert_eq!(total, 420);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(&format!(
            "{total} of {total} sweep members have no result yet"
        )),
        "{err}"
    );
}

// ---- the stacks' sliding count ----

/// The ordered members' keys: the stacks of more than one module count the plate's sliding
/// (their key changes), every other run keeps the key it had before the count existed (the
/// key text of that time written out here), and so do the random runs.
#[test]
fn only_the_stacks_keys_change_with_the_sliding_count() {
    use granular_drift::study::claims::run::{RESULT_FORMAT, STRUCTURE_FORMAT};
    use granular_drift::verdict::crate_version;
    let old_key = |m: &granular_drift::study::claims::run::DemRun, probes_text: &str| {
        let mut h = blake3::Hasher::new();
        h.update(m.scene.to_toml().unwrap().as_bytes());
        h.update(
            format!(
                "{RESULT_FORMAT}|{:?}|Probes {{ grains: false, trace_every: None, plate: false }}{probes_text}|{}",
                m.timing,
                crate_version()
            )
            .as_bytes(),
        );
        format!(
            "{}-G{}-s{}-{}",
            m.label,
            m.gamma,
            m.seed,
            &h.finalize().to_hex()[..12]
        )
    };
    let fc = scene(granular_drift::study::claims::layouts::BASE_SCENE);
    let cand = layouts::reading(None).expect("default reading");
    let fams = scaling::reading_families(&fc, cand, &[1, 2], &[1, 2, 3]).expect("families");
    let runs = scaling::ordered_runs(&fams);
    let plan = harness::Plan {
        gammas: vec![scaling::ORDERED_GAMMA],
        seeds: vec![1, 2],
        timing: scaling::ordered_sizes().timing,
    };
    let members = scaling::ordered_members(&runs, &plan).expect("members");
    assert_eq!(members.len(), runs.len() * 2);
    let structure = format!(
        "|structure{STRUCTURE_FORMAT}@{}",
        granular_drift::observe::structure::SNAPSHOT_SECONDS
    );
    let (mut stacks, mut others) = (0, 0);
    for m in &members {
        assert!(!m.scene.run.mirror_x);
        let before = old_key(m, &structure);
        if m.label.starts_with("ord_z_") {
            stacks += 1;
            assert_eq!(
                m.probes.sliding_every,
                Some(scaling::STACK_SLIDING_EVERY_STEPS)
            );
            assert_ne!(m.key(), before, "{}: the stack counts sliding", m.label);
        } else {
            others += 1;
            assert_eq!(m.probes.sliding_every, None);
            assert_eq!(m.key(), before, "{}: key unchanged", m.label);
        }
    }
    // ord_z_DF, ord_z_DDF; ord_x_D, ord_x_DF, ord_x_DD
    assert_eq!((stacks, others), (2 * 2, 3 * 2));
    assert!(
        !scaling::counts_sliding("ord_x_D"),
        "the stack of one module"
    );

    // the random runs (as claim_scaling makes them) keep theirs
    let base = scene(scaling::BASE_SCENE);
    let t = scaling::sizes().timing;
    let popts = psd_options(t.measure, t.sample);
    let rplan = harness::Plan {
        gammas: vec![1.5],
        seeds: vec![1],
        timing: t,
    };
    let r = harness::members(&[(scaling::label(1), base)], &rplan, |_| Probes {
        spectrum: Some(popts),
        ..Default::default()
    })
    .unwrap();
    assert_eq!(r[0].key(), old_key(&r[0], &format!("|spectrum{popts:?}")));
}

#[test]
fn stack_sliding_is_decided_on_the_seed_means_of_the_stacks_counts() {
    use granular_drift::observe::sliding::SlidingFraction;
    let fc = scene(granular_drift::study::claims::layouts::BASE_SCENE);
    let cand = layouts::reading(None).expect("default reading");
    let fams = scaling::reading_families(&fc, cand, &[1], &[1, 2, 6, 7]).expect("families");
    let runs = scaling::ordered_runs(&fams);
    let counted = |f: f64| SlidingFraction {
        samples: 1000,
        contact_samples: if f.is_nan() { 0 } else { 1000 },
        sliding_fc: if f.is_nan() { 0 } else { (f * 1000.0) as usize },
        sliding_cap: 0,
        fraction_fc: f,
        fraction_cap: f64::NAN,
        grain_capped_fraction: f64::NAN,
        grain_fc_small_fraction: f64::NAN,
    };
    let results = |n7: [f64; 3]| -> Vec<RunResult> {
        runs.iter()
            .flat_map(|(l, _)| {
                let f: [f64; 3] = match l.as_str() {
                    "ord_z_DF" => [0.2, 0.3, 0.1],
                    // a seed without any contact sample (NaN) is left out of the mean
                    r if r.starts_with("ord_z_") && r.len() == 12 => [0.0, 1e-3, f64::NAN],
                    r if r.starts_with("ord_z_") => n7,
                    _ => [f64::NAN; 3],
                };
                let l = l.clone();
                (0..3).map(move |s| {
                    let mut r = ordered_run(&l, s as u64 + 1, -1e-4, 5e-5, 5.0);
                    if scaling::counts_sliding(&l) {
                        r.sliding = Some(counted(f[s]));
                    }
                    r
                })
            })
            .collect()
    };
    let pts = scaling::ordered_points(&fams, &results([0.0, 0.0, 0.0]));
    let fr = scaling::stack_fractions(&pts);
    assert_eq!(
        fr.len(),
        3,
        "the stack of one module is not counted: {fr:?}"
    );
    assert_eq!(fr[0].0, 2);
    assert!((fr[0].1 - 0.2).abs() < 1e-12);
    assert_eq!(fr[1].0, 6);
    assert!((fr[1].1 - 5e-4).abs() < 1e-12, "mean of 0 and 1e-3");
    let p6 = pts.iter().find(|p| p.label == "ord_stack_n6").unwrap();
    assert_eq!(p6.sliding_runs, 2);
    assert_eq!(
        scaling::stack_sliding(&fr).verdict,
        Reproduced,
        "N = 2 slides, N = 6 and 7 do not"
    );
    let table = scaling::ordered_table(&pts, &[], scaling::ORDERED_GAMMA);
    assert!(table.contains("plate sliding fraction"));
    assert!(table.contains("5.00e-4 (2 runs)"), "{table}");
    assert!(table.contains("- (not counted)"));
    // one seed of N = 7 sliding 6 % of the time: mean 2 % > SLIDING_SEEN
    let pts = scaling::ordered_points(&fams, &results([0.06, 0.0, 0.0]));
    let c = scaling::stack_sliding(&scaling::stack_fractions(&pts));
    assert_eq!(c.verdict, NotReproduced);
    assert!((c.value - 0.02).abs() < 1e-12);
    // between the levels
    let pts = scaling::ordered_points(&fams, &results([0.009, 0.0, 0.0]));
    assert_eq!(
        scaling::stack_sliding(&scaling::stack_fractions(&pts)).verdict,
        Inconclusive
    );
}

/// A survival row of the layout exploration with the given median intact fraction.
fn survival_row(
    family: &str,
    gamma: f64,
    median: f64,
) -> granular_drift::study::claims::layouts::Survival {
    granular_drift::study::claims::layouts::Survival {
        family: family.into(),
        gamma,
        intact: vec![median; 5],
        survival_time: vec![1.0; 5],
        never_broke: vec![false; 5],
        median_intact: median,
        mean_intact: median,
        seeds_passing: 0,
    }
}

/// The ordered Gamma rule on synthetic survival tables: the paper's 1.25 when BL holds there,
/// the next candidate down when it does not, the smallest candidate when BL holds nowhere or
/// the reading is missing; other layouts' and other readings' rows never count.
#[test]
fn ordered_gamma_rule_takes_the_first_candidate_where_the_module_holds() {
    use granular_drift::study::claims::layouts::Candidate;
    use granular_drift::study::claims::scaling::{ordered_gamma_rule, ORDERED_MIN_INTACT};
    let c = Candidate::from_name(layouts::DEFAULT_READING).expect("default reading");
    let other = Candidate::all()
        .into_iter()
        .find(|x| x.name() != c.name())
        .expect("another reading");
    let bl = c.family(Layout::Bl);
    let table = |m: [f64; 3]| {
        let mut t = vec![
            survival_row(&bl, 1.25, m[0]),
            survival_row(&bl, 1.0, m[1]),
            survival_row(&bl, 0.7, m[2]),
        ];
        // distractors: BR of the same reading and BL of another, intact everywhere
        for g in [0.7, 1.0, 1.25] {
            t.push(survival_row(&c.family(Layout::Br), g, 1.0));
            t.push(survival_row(&other.family(Layout::Bl), g, 1.0));
        }
        t
    };
    assert_eq!(ordered_gamma_rule(&table([0.9, 0.9, 0.9]), c).0, 1.25);
    assert_eq!(ordered_gamma_rule(&table([0.2, 0.9, 0.9]), c).0, 1.0);
    assert_eq!(
        ordered_gamma_rule(&table([0.0, 0.0, ORDERED_MIN_INTACT]), c).0,
        0.7
    );
    assert_eq!(ordered_gamma_rule(&table([0.0, 0.0, 0.1]), c).0, 0.7);
    let (g, found) = ordered_gamma_rule(&[], c);
    assert_eq!(g, 0.7);
    assert!(found.iter().all(|(_, m)| m.is_none()));
    let (_, found) = ordered_gamma_rule(&table([0.2, 0.4, 0.6]), c);
    assert_eq!(
        found,
        vec![(1.25, Some(0.2)), (1.0, Some(0.4)), (0.7, Some(0.6))]
    );
}

/// `ORDERED_GAMMA` is what the rule gives on the committed full layout exploration, for every
/// reading it explored (changing the table, the rule or the constant without the others
/// fails here).
#[test]
fn ordered_gamma_is_the_rule_on_the_committed_exploration() {
    use granular_drift::study::claims::layouts::{Candidate, Survival};
    use granular_drift::study::claims::scaling::{ordered_gamma_rule, ORDERED_GAMMA};
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("report/explore_layouts/summary.json");
    let text = std::fs::read_to_string(&p).expect("committed report/explore_layouts/summary.json");
    let v: serde_json::Value = serde_json::from_str(&text).expect("summary JSON");
    assert_eq!(
        v["full"],
        serde_json::Value::Bool(true),
        "not a full exploration"
    );
    let table: Vec<Survival> =
        serde_json::from_value(v["survival"].clone()).expect("survival table");
    for c in Candidate::all() {
        let (g, found) = ordered_gamma_rule(&table, c);
        assert!(
            found.iter().all(|(_, m)| m.is_some()),
            "{}: candidates missing from the table",
            c.name()
        );
        assert_eq!(g, ORDERED_GAMMA, "{}", c.name());
    }
}

/// Another ordered Gamma never writes over the rule's report; a bad one is refused by name.
#[test]
fn another_ordered_gamma_writes_its_own_report() {
    use granular_drift::study::claims::scaling::{ordered_gamma_config, ORDERED_GAMMA};
    let cfg = harness::SweepConfig {
        full: true,
        ..Default::default()
    };
    let same = ordered_gamma_config(&cfg, Some(ORDERED_GAMMA)).expect("cfg");
    assert_eq!(
        same.report_dir("claim_scaling"),
        cfg.report_dir("claim_scaling")
    );
    let none = ordered_gamma_config(&cfg, None).expect("cfg");
    assert_eq!(
        none.report_dir("claim_scaling"),
        cfg.report_dir("claim_scaling")
    );
    let other = ordered_gamma_config(&cfg, Some(1.25)).expect("cfg");
    assert_eq!(
        other.report_dir("claim_scaling"),
        cfg.report_root().join("ordered_gamma/1.25/claim_scaling")
    );
    for bad in [0.0, -1.0, f64::NAN] {
        let e = ordered_gamma_config(&cfg, Some(bad)).expect_err("refused");
        assert!(e.to_string().contains("--ordered-gamma"), "{e}");
    }
}
