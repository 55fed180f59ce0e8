//! Tests of `util::spectra`: the Welch PSD in the paper's normalization against exact
//! expectations (sampled OU and white noise), the single-Lorentzian fit of the fast component
//! (SM "Size effects") with and without the driving-frequency mask, and the error paths.
//!
//! Convention checked throughout (module doc of `spectra`): an OU velocity with
//! `<V^2> = var` and correlation time `tau` has `S(f) = (D/2pi)/(1 + (2 pi f tau)^2)` with
//! `D = 2 var tau` (the paper's `D = lim <dx^2>/t`); sampled white noise has `D = var dt`.
//!
//! Bounds: per-bin errors are the module's stated ones; a `chi^2` over `n` bins is accepted
//! within `Z_BOUND` standard deviations of its expectation `n`, the standard deviation being
//! `sqrt(2 sum_ij rho_ij^2)` from the stated bin correlations (Gaussian approximation).

use granular_drift::util::spectra::{
    fit_lorentzian, lorentzian, lorentzian_sampled, psd, FitOptions, LorentzModel, MeanRemoval,
    PsdOptions, SpectraError, Spectrum, Window,
};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64;
use std::f64::consts::PI;

/// Number of standard deviations accepted for a test statistic whose distribution is known
/// (false-alarm probability ~ 1e-6 for a Gaussian statistic).
const Z_BOUND: f64 = 5.0;

/// Sampling interval of the synthetic series (s).
const DT: f64 = 1e-3;
/// Fast OU correlation time (s).
const TAU1: f64 = 0.01;
/// Fast OU variance `<V^2>` (`[V]^2`).
const VAR1: f64 = 1.0;
/// Series length (samples): 4194 s at `DT`.
const N: usize = 1 << 22;

/// Exact discretization of an OU process with variance `var` and time `tau`, started in the
/// stationary state: `V_{n+1} = V_n e^{-dt/tau} + sqrt(var (1 - e^{-2 dt/tau})) xi_n`.
fn ou_series(n: usize, dt: f64, tau: f64, var: f64, rng: &mut Pcg64) -> Vec<f64> {
    let phi = (-dt / tau).exp();
    let kick = (var * (1.0 - phi * phi)).sqrt();
    let first: f64 = StandardNormal.sample(rng);
    let mut v = var.sqrt() * first;
    (0..n)
        .map(|_| {
            let out = v;
            let xi: f64 = StandardNormal.sample(rng);
            v = phi * v + kick * xi;
            out
        })
        .collect()
}

/// Exact expectation of the Welch raw bin `k` for the sampled OU above (no mean removal;
/// global mean removal changes only `k = 0, 1` with the Hann window):
/// `E S_k = dt/(2 pi U) sum_m c_m a_m cos(2 pi k m / L)`, `c_m = var phi^|m|`,
/// `a_m = sum_n w_n w_{n+m}`.
fn welch_expectation_ou(spec: &Spectrum, tau: f64, var: f64) -> Vec<f64> {
    let len = spec.segment_len;
    let w = spec.window.coefficients(len);
    let u: f64 = w.iter().map(|x| x * x).sum();
    let phi = (-spec.dt / tau).exp();
    // Lags beyond which phi^m < 1e-18 do not contribute at double precision.
    let m_max = ((18.0 * std::f64::consts::LN_10 / (spec.dt / tau)).ceil() as usize).min(len - 1);
    let a: Vec<f64> = (0..=m_max)
        .map(|m| (0..len - m).map(|n| w[n] * w[n + m]).sum())
        .collect();
    (0..=len / 2)
        .map(|k| {
            let mut s = var * a[0];
            let mut c = var;
            for (m, am) in a.iter().enumerate().skip(1) {
                c *= phi;
                s += 2.0 * c * am * (2.0 * PI * (k * m) as f64 / len as f64).cos();
            }
            spec.dt / (2.0 * PI * u) * s
        })
        .collect()
}

/// `chi^2 = sum z_i^2` of `bins` against `expect`, with `z_i = (S_i - E_i)/(E_i sqrt(v_i))`;
/// returns `(chi2, sum z, sd of chi2, sd of sum z)` with the standard deviations from the
/// stated correlations `rho_ij` (bins closer than `reach` indices).
fn chi2_stats(spec: &Spectrum, bins: &[usize], expect: &[f64], reach: usize) -> [f64; 4] {
    let z: Vec<f64> = bins
        .iter()
        .zip(expect)
        .map(|(&i, &e)| (spec.psd[i] - e) / (e * spec.rel_err(i)))
        .collect();
    let chi2 = z.iter().map(|x| x * x).sum();
    let sum_z = z.iter().sum();
    let (mut var_chi2, mut var_sum) = (0.0, 0.0);
    for a in 0..bins.len() {
        for b in a.saturating_sub(reach)..(a + reach + 1).min(bins.len()) {
            let (i, j) = (bins[a], bins[b]);
            let rho = spec.rel_cov(i, j) / (spec.rel_err(i) * spec.rel_err(j));
            var_chi2 += 2.0 * rho * rho;
            var_sum += rho;
        }
    }
    [chi2, sum_z, var_chi2.sqrt(), var_sum.sqrt()]
}

/// Standard deviation `sqrt(2 sum_ij rho_ij^2)` of a `chi^2` over `bins` (Gaussian
/// approximation, correlations from the spectrum's stated covariance of neighbouring bins).
fn chi2_sd(spec: &Spectrum, bins: &[usize]) -> f64 {
    let mut var = 0.0;
    for a in 0..bins.len() {
        for b in a.saturating_sub(4)..(a + 5).min(bins.len()) {
            let (i, j) = (bins[a], bins[b]);
            let rho = spec.rel_cov(i, j) / (spec.rel_err(i) * spec.rel_err(j));
            var += 2.0 * rho * rho;
        }
    }
    var.sqrt()
}

/// Mean of the model over the raw frequencies of bin `i`.
fn bin_mean(spec: &Spectrum, i: usize, model: impl Fn(f64) -> f64) -> f64 {
    let k0 = spec.k_first[i];
    (k0..k0 + spec.count[i])
        .map(|k| model(k as f64 * spec.df))
        .sum::<f64>()
        / spec.count[i] as f64
}

#[test]
fn ou_psd_matches_exact_expectation_and_lorentzian_within_stated_errors() {
    let mut rng = Pcg64::seed_from_u64(20240601);
    let v = ou_series(N, DT, TAU1, VAR1, &mut rng);
    let d_true = 2.0 * VAR1 * TAU1;

    // Raw bins against the exact expectation (window-smoothed, aliased Lorentzian).
    let opts = PsdOptions::default();
    let raw = psd(&v, DT, &opts).expect("psd");
    assert_eq!(raw.n_segments, 1 + (N - 8192) / 4096);
    let expect_all = welch_expectation_ou(&raw, TAU1, VAR1);
    let bins: Vec<usize> = (2..raw.len()).collect();
    let expect: Vec<f64> = bins.iter().map(|&i| expect_all[i]).collect();
    // The correlation table is negligible beyond 32 raw bins for the Hann window.
    assert!(raw.lag_cov[33..].iter().all(|&c| c < 1e-9 * raw.lag_cov[0]));
    let [chi2, sum_z, sd_chi2, sd_sum] = chi2_stats(&raw, &bins, &expect, 32);
    let n = bins.len() as f64;
    eprintln!(
        "raw OU: K = {}, K_eff = {:.1}, rel err/bin = {:.4}, chi2 = {chi2:.1} for n = {n} \
         (sd {sd_chi2:.1}), sum z = {sum_z:.1} (sd {sd_sum:.1})",
        raw.n_segments,
        raw.effective_segments(),
        raw.rel_err(100)
    );
    assert!(
        (chi2 - n).abs() < Z_BOUND * sd_chi2,
        "chi2 {chi2} vs {n} +- {sd_chi2}"
    );
    assert!(
        sum_z.abs() < Z_BOUND * sd_sum,
        "sum z {sum_z} vs 0 +- {sd_sum}"
    );

    // Log-binned spectrum against the analytic Lorentzian: the continuous one where aliasing
    // (relative (1 + (2 pi f tau)^2)(dt/tau)^2/12 <= 0.22 %) is below the bin errors, the
    // sampled one over the whole band.
    let log = psd(
        &v,
        DT,
        &PsdOptions {
            log_bins_per_decade: Some(20.0),
            ..opts
        },
    )
    .expect("psd");
    let band = |lo: f64, hi: f64| -> Vec<usize> {
        (0..log.len())
            .filter(|&i| log.freq[i] >= lo && log.freq[i] <= hi && log.k_first[i] >= 2)
            .collect()
    };
    let low = band(0.1, 20.0);
    let e_low: Vec<f64> = low
        .iter()
        .map(|&i| bin_mean(&log, i, |f| lorentzian(f, d_true, TAU1)))
        .collect();
    let [chi2, sum_z, sd_chi2, sd_sum] = chi2_stats(&log, &low, &e_low, 4);
    let n = low.len() as f64;
    eprintln!("log OU vs continuous Lorentzian 0.1-20 Hz: chi2 = {chi2:.1} for n = {n} (sd {sd_chi2:.1}), sum z = {sum_z:.2} (sd {sd_sum:.2})");
    assert!((chi2 - n).abs() < Z_BOUND * sd_chi2);
    assert!(sum_z.abs() < Z_BOUND * sd_sum);

    let all = band(0.1, 500.0);
    let e_all: Vec<f64> = all
        .iter()
        .map(|&i| bin_mean(&log, i, |f| lorentzian_sampled(f, d_true, TAU1, DT)))
        .collect();
    let [chi2, sum_z, sd_chi2, sd_sum] = chi2_stats(&log, &all, &e_all, 4);
    let n = all.len() as f64;
    eprintln!("log OU vs sampled Lorentzian 0.1-500 Hz: chi2 = {chi2:.1} for n = {n} (sd {sd_chi2:.1}), sum z = {sum_z:.2} (sd {sd_sum:.2})");
    assert!((chi2 - n).abs() < Z_BOUND * sd_chi2);
    assert!(sum_z.abs() < Z_BOUND * sd_sum);

    // The continuous Lorentzian over the whole band is visibly wrong (aliasing), which is
    // what the sampled one corrects.
    let e_bad: Vec<f64> = all
        .iter()
        .map(|&i| bin_mean(&log, i, |f| lorentzian(f, d_true, TAU1)))
        .collect();
    let [chi2_bad, ..] = chi2_stats(&log, &all, &e_bad, 4);
    eprintln!("log OU vs continuous Lorentzian 0.1-500 Hz: chi2 = {chi2_bad:.1} for n = {n}");
    assert!(chi2_bad > n + 10.0 * sd_chi2);
}

#[test]
fn ou_fit_recovers_d_and_tau() {
    let mut rng = Pcg64::seed_from_u64(77);
    let v = ou_series(N, DT, TAU1, VAR1, &mut rng);
    let d_true = 2.0 * VAR1 * TAU1;
    let spec = psd(
        &v,
        DT,
        &PsdOptions {
            log_bins_per_decade: Some(20.0),
            ..PsdOptions::default()
        },
    )
    .expect("psd");

    let check = |fit: &granular_drift::util::spectra::LorentzFit, label: &str| {
        eprintln!(
            "{label}: D = {:.6e} +- {:.2e} (true {d_true:.6e}, {:+.2} sigma), tau = {:.6e} +- \
             {:.2e} (true {TAU1:e}, {:+.2} sigma), chi2/dof = {:.3} (dof {}), iterations {}",
            fit.d,
            fit.d_err,
            (fit.d - d_true) / fit.d_err,
            fit.tau,
            fit.tau_err,
            (fit.tau - TAU1) / fit.tau_err,
            fit.chi2_per_dof,
            fit.dof,
            fit.iterations
        );
        assert!(fit.converged && fit.tau_constrained);
        assert!((fit.d - d_true).abs() < 3.0 * fit.d_err, "{label}: D");
        assert!((fit.tau - TAU1).abs() < 3.0 * fit.tau_err, "{label}: tau");
        assert!((fit.d / d_true - 1.0).abs() < 0.03, "{label}: D within 3 %");
        assert!(
            (fit.tau / TAU1 - 1.0).abs() < 0.03,
            "{label}: tau within 3 %"
        );
        let dof = fit.dof as f64;
        let sd = chi2_sd(&spec, &fit.bins);
        assert!(
            (fit.chi2 - dof).abs() < Z_BOUND * sd,
            "{label}: chi2 {} for dof {dof} (sd {sd})",
            fit.chi2
        );
    };

    // The paper's procedure: continuous Lorentzian from 0.1 Hz, up to 30 Hz where aliasing
    // stays below 0.4 %.
    let paper = FitOptions {
        f_max: Some(30.0),
        ..FitOptions::default()
    };
    let fit = fit_lorentzian(&spec, &paper).expect("fit");
    check(&fit, "continuous 0.1-30 Hz");

    // Aliasing-aware model up to Nyquist.
    let sampled = FitOptions {
        model: LorentzModel::Sampled,
        drive_freq: None,
        ..FitOptions::default()
    };
    let fit_s = fit_lorentzian(&spec, &sampled).expect("fit");
    check(&fit_s, "sampled 0.1-500 Hz");

    // The continuous model over the same band is biased (aliasing): tau off by many sigma.
    let cont_full = FitOptions {
        model: LorentzModel::Continuous,
        ..sampled
    };
    let bad = fit_lorentzian(&spec, &cont_full).expect("fit");
    eprintln!(
        "continuous 0.1-500 Hz: D = {:.6e} +- {:.2e}, tau = {:.6e} +- {:.2e}, chi2/dof = {:.1}",
        bad.d, bad.d_err, bad.tau, bad.tau_err, bad.chi2_per_dof
    );
    assert!((bad.tau - TAU1).abs() > 5.0 * bad.tau_err || bad.chi2_per_dof > 3.0);
}

/// The stated fit errors are calibrated: over independent realizations the pulls
/// `(D - D_true)/D_err` and `(tau - tau_true)/tau_err` have mean 0 and standard deviation 1
/// (both within `Z_BOUND` standard errors of those values: `1/sqrt(n)` for the mean,
/// `1/sqrt(2 n)` for the standard deviation).
#[test]
fn fit_errors_are_calibrated_over_realizations() {
    let realizations = 200;
    let d_true = 2.0 * VAR1 * TAU1;
    let opts = PsdOptions {
        segment_len: 2048,
        log_bins_per_decade: Some(20.0),
        ..PsdOptions::default()
    };
    let fit_opts = FitOptions {
        model: LorentzModel::Sampled,
        drive_freq: None,
        ..FitOptions::default()
    };
    let (mut pull_d, mut pull_tau, mut z_chi2) = (Vec::new(), Vec::new(), Vec::new());
    for seed in 0..realizations {
        let mut rng = Pcg64::seed_from_u64(31_000 + seed);
        let v = ou_series(1 << 17, DT, TAU1, VAR1, &mut rng);
        let spec = psd(&v, DT, &opts).expect("psd");
        let fit = fit_lorentzian(&spec, &fit_opts).expect("fit");
        pull_d.push((fit.d - d_true) / fit.d_err);
        pull_tau.push((fit.tau - TAU1) / fit.tau_err);
        z_chi2.push((fit.chi2 - fit.dof as f64) / chi2_sd(&spec, &fit.bins));
    }
    let n = realizations as f64;
    // The per-bin errors themselves (before any chi2 scaling): the standardized chi2 of the
    // fits averages 0 within Z_BOUND standard errors (each has unit variance by construction
    // of chi2_sd, so the mean has standard error 1/sqrt(n)).
    let mean_z = z_chi2.iter().sum::<f64>() / n;
    eprintln!("standardized fit chi2 over {realizations} realizations: mean {mean_z:.3}");
    assert!(
        mean_z.abs() < Z_BOUND / n.sqrt(),
        "mean standardized chi2 {mean_z}"
    );
    for (name, p) in [("D", &pull_d), ("tau", &pull_tau)] {
        let mean = p.iter().sum::<f64>() / n;
        let sd = (p.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0)).sqrt();
        eprintln!("pull of {name} over {realizations} realizations: mean {mean:.3}, sd {sd:.3}");
        assert!(mean.abs() < Z_BOUND / n.sqrt(), "{name}: pull mean {mean}");
        assert!(
            (sd - 1.0).abs() < Z_BOUND / (2.0 * n).sqrt(),
            "{name}: pull sd {sd}"
        );
    }
}

#[test]
fn two_ou_plus_drive_fit_recovers_fast_d_only_with_mask() {
    let tau2 = 50.0;
    let d1 = 2.0 * VAR1 * TAU1;
    let d2 = 2.0 * d1;
    let var2 = d2 / (2.0 * tau2);
    let amp = 0.3;
    let f_drive = 100.0;
    let mut rng = Pcg64::seed_from_u64(4242);
    let fast = ou_series(N, DT, TAU1, VAR1, &mut rng);
    let slow = ou_series(N, DT, tau2, var2, &mut rng);
    let phase = 1.234;
    let v: Vec<f64> = (0..N)
        .map(|n| fast[n] + slow[n] + amp * (2.0 * PI * f_drive * n as f64 * DT + phase).sin())
        .collect();
    let spec = psd(
        &v,
        DT,
        &PsdOptions {
            segment_len: 1 << 14,
            log_bins_per_decade: Some(20.0),
            ..PsdOptions::default()
        },
    )
    .expect("psd");

    let masked = FitOptions {
        model: LorentzModel::Sampled,
        ..FitOptions::default()
    };
    let fit = fit_lorentzian(&spec, &masked).expect("fit");
    eprintln!(
        "masked: D = {:.6e} +- {:.2e} (D1 {d1:e}, {:+.2} sigma; D1 + D2 = {:e}), tau = {:.5e} +- \
         {:.1e}, chi2/dof = {:.3} (dof {}), {} bins masked",
        fit.d,
        fit.d_err,
        (fit.d - d1) / fit.d_err,
        d1 + d2,
        fit.tau,
        fit.tau_err,
        fit.chi2_per_dof,
        fit.dof,
        fit.n_masked
    );
    assert!(fit.n_masked >= 1);
    assert!((fit.d - d1).abs() < 3.0 * fit.d_err);
    assert!((fit.d / d1 - 1.0).abs() < 0.03);
    assert!((fit.tau - TAU1).abs() < 3.0 * fit.tau_err);
    let dof = fit.dof as f64;
    let sd = chi2_sd(&spec, &fit.bins);
    assert!(
        (fit.chi2 - dof).abs() < Z_BOUND * sd,
        "chi2 {} dof {dof} sd {sd}",
        fit.chi2
    );

    let unmasked = FitOptions {
        drive_freq: None,
        ..masked
    };
    let bad = fit_lorentzian(&spec, &unmasked).expect("fit");
    eprintln!(
        "unmasked: D = {:.6e} +- {:.2e} ({:+.2} sigma from D1, {:+.2} % ), chi2/dof = {:.1} (dof {})",
        bad.d,
        bad.d_err,
        (bad.d - d1) / bad.d_err,
        100.0 * (bad.d / d1 - 1.0),
        bad.chi2_per_dof,
        bad.dof
    );
    let dof_bad = bad.dof as f64;
    let sd_bad = chi2_sd(&spec, &bad.bins);
    assert!(bad.chi2 > dof_bad + 20.0 * sd_bad);
}

#[test]
fn white_noise_pins_the_normalization() {
    let var: f64 = 2.5;
    let n = 1 << 20;
    let mut rng = Pcg64::seed_from_u64(9);
    let sd = var.sqrt();
    let x: Vec<f64> = (0..n)
        .map(|_| {
            let g: f64 = StandardNormal.sample(&mut rng);
            sd * g
        })
        .collect();
    // E S_k = var dt / (2 pi) for every k (any window, no mean removal), so D = var dt.
    let d_expect = var * DT;
    for window in [Window::Hann, Window::Rectangular] {
        for (overlap, mean_removal) in [(0.5, MeanRemoval::None), (0.0, MeanRemoval::Global)] {
            let spec = psd(
                &x,
                DT,
                &PsdOptions {
                    segment_len: 4096,
                    overlap,
                    window,
                    mean_removal,
                    log_bins_per_decade: None,
                },
            )
            .expect("psd");
            // Bins k >= 2 are unaffected by mean removal; with none, k = 0 is exact too.
            let first = if mean_removal == MeanRemoval::None {
                0
            } else {
                2
            };
            let bins: Vec<usize> = (first..spec.len()).collect();
            let expect = vec![d_expect / (2.0 * PI); bins.len()];
            let reach = spec.lag_cov.len() - 1;
            let [chi2, sum_z, sd_chi2, sd_sum] = chi2_stats(&spec, &bins, &expect, reach.min(40));
            let mean_d =
                2.0 * PI * bins.iter().map(|&i| spec.psd[i]).sum::<f64>() / bins.len() as f64;
            eprintln!(
                "white {window:?} overlap {overlap} {mean_removal:?}: 2 pi <S> = {mean_d:.6e} vs \
                 var dt = {d_expect:e}; chi2 = {chi2:.1} for {} (sd {sd_chi2:.1}); sum z = \
                 {sum_z:.2} (sd {sd_sum:.2}); D(0) = {:.4e} +- {:.1e}",
                bins.len(),
                2.0 * PI * spec.psd[0],
                2.0 * PI * spec.psd[0] * spec.rel_err(0)
            );
            assert!(sum_z.abs() < Z_BOUND * sd_sum);
            assert!((chi2 - bins.len() as f64).abs() < Z_BOUND * sd_chi2);
            if mean_removal == MeanRemoval::None {
                // D = 2 pi S(0) itself, within its stated error (2/K_eff relative variance).
                let d0 = 2.0 * PI * spec.psd[0];
                assert!((d0 - d_expect).abs() < Z_BOUND * d_expect * spec.rel_err(0));
            }
        }
    }

    // The Lorentzian fit of a flat spectrum: no knee in the band. D is the plateau
    // 2 pi S = var dt within its error, and the fitted tau puts the knee far above Nyquist
    // (2 pi f_N tau < 0.2, a drop of at most 4 % across the band, which the ~0.1 % bin errors
    // would resolve many times over).
    let spec = psd(&x, DT, &PsdOptions::default()).expect("psd");
    let fit = fit_lorentzian(&spec, &FitOptions::default()).expect("fit");
    eprintln!(
        "white fit: D = {:.5e} +- {:.1e} (var dt = {d_expect:e}), tau = {:.1e} s, \
         sigma(ln tau) = {:.1e}, tau_constrained {}, converged {}, iterations {}",
        fit.d,
        fit.d_err,
        fit.tau,
        fit.ln_cov[1][1].sqrt(),
        fit.tau_constrained,
        fit.converged,
        fit.iterations
    );
    assert!((fit.d - d_expect).abs() < Z_BOUND * fit.d_err);
    assert!(2.0 * PI * spec.nyquist() * fit.tau < 0.2);

    // Parseval, exactly: one rectangular segment of the whole series, no mean removal:
    // <x^2> = 2 pi int S df over both signs = 2 pi df (S_0 + 2 sum_{0<k<L/2} S_k + S_{L/2}).
    let spec = psd(
        &x,
        DT,
        &PsdOptions {
            segment_len: n,
            overlap: 0.0,
            window: Window::Rectangular,
            mean_removal: MeanRemoval::None,
            log_bins_per_decade: None,
        },
    )
    .expect("psd");
    let last = spec.len() - 1;
    let two_sided: f64 = spec.psd[0] + spec.psd[last] + 2.0 * spec.psd[1..last].iter().sum::<f64>();
    let mean_sq = x.iter().map(|v| v * v).sum::<f64>() / n as f64;
    let parseval = 2.0 * PI * spec.df * two_sided;
    assert!(
        (parseval / mean_sq - 1.0).abs() < 1e-10,
        "{parseval} vs {mean_sq}"
    );
}

#[test]
fn error_paths_return_typed_errors() {
    // Too short a series for one segment.
    let short = vec![0.5; 100];
    match psd(&short, DT, &PsdOptions::default()) {
        Err(SpectraError::TooFewPoints { got, need, .. }) => {
            assert_eq!((got, need), (100, 8192));
        }
        other => panic!("expected TooFewPoints, got {other:?}"),
    }
    // NaN input, its index named.
    let mut rng = Pcg64::seed_from_u64(1);
    let mut v = ou_series(20_000, DT, TAU1, VAR1, &mut rng);
    v[1234] = f64::NAN;
    match psd(&v, DT, &PsdOptions::default()) {
        Err(SpectraError::NonFinite { index, value, .. }) => {
            assert_eq!(index, 1234);
            assert!(value.is_nan());
        }
        other => panic!("expected NonFinite, got {other:?}"),
    }
    v[1234] = 0.0;
    // Invalid options.
    assert!(matches!(
        psd(&v, 0.0, &PsdOptions::default()),
        Err(SpectraError::InvalidOption { name: "dt", .. })
    ));
    assert!(matches!(
        psd(
            &v,
            DT,
            &PsdOptions {
                overlap: 1.0,
                ..PsdOptions::default()
            }
        ),
        Err(SpectraError::InvalidOption {
            name: "overlap",
            ..
        })
    ));
    // A band with too few bins: df = 15.6 Hz, so [0.1, 40] Hz holds only raw bin 2.
    let coarse = psd(
        &v,
        DT,
        &PsdOptions {
            segment_len: 64,
            ..PsdOptions::default()
        },
    )
    .expect("psd");
    let narrow = FitOptions {
        f_max: Some(40.0),
        ..FitOptions::default()
    };
    match fit_lorentzian(&coarse, &narrow) {
        Err(SpectraError::TooFewPoints { got, need, .. }) => assert_eq!((got, need), (1, 4)),
        other => panic!("expected TooFewPoints, got {other:?}"),
    }
    // Non-convergence within one iteration.
    let spec = psd(
        &v,
        DT,
        &PsdOptions {
            segment_len: 1024,
            ..PsdOptions::default()
        },
    )
    .expect("psd");
    let one = FitOptions {
        max_iter: 1,
        ..FitOptions::default()
    };
    match fit_lorentzian(&spec, &one) {
        Err(SpectraError::NoConvergence { iterations, .. }) => assert_eq!(iterations, 1),
        other => panic!("expected NoConvergence, got {other:?}"),
    }
    let unconverged = fit_lorentzian(
        &spec,
        &FitOptions {
            allow_unconverged: true,
            ..one
        },
    )
    .expect("fit");
    assert!(!unconverged.converged);
    // A zero PSD cannot be fitted in log space.
    let zeros = psd(
        &vec![0.0; 4096],
        DT,
        &PsdOptions {
            segment_len: 1024,
            ..PsdOptions::default()
        },
    )
    .expect("psd");
    assert!(matches!(
        fit_lorentzian(&zeros, &FitOptions::default()),
        Err(SpectraError::NonPositive { .. })
    ));
}
