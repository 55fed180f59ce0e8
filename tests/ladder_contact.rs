//! Validation ladder, analytic contacts: Hertz head-on impact, restitution against impact
//! velocity, slip-to-roll of a sphere on a plate.

mod common;

use common::*;
use granular_drift::engine::Simulation;
use granular_drift::model::contact::{hertz_contact_time, hertz_peak_overlap, Coeffs};
use granular_drift::model::state::State;
use statrs::function::gamma::gamma;
use std::fmt::Write as _;

/// `int_0^1 dx / sqrt(1 - x^{5/2}) = (2/5) B(2/5, 1/2)`, computed independently of the
/// engine's constant.
fn hertz_integral() -> f64 {
    0.4 * gamma(0.4) * gamma(0.5) / gamma(0.9)
}

/// Hertz theory for `F = kn sqrt(R_eff) delta^{3/2}` acting on `m_eff`: peak overlap
/// `(5 m_eff v^2 / (4 kn sqrt(R_eff)))^{2/5}` and contact time `2 I delta_max / v`.
fn hertz_theory(kn: f64, reff: f64, meff: f64, v: f64) -> (f64, f64) {
    let dm = (5.0 * meff * v * v / (4.0 * kn * reff.sqrt())).powf(0.4);
    (dm, 2.0 * hertz_integral() * dm / v)
}

/// Least-squares slope of `ln y` against `ln x`.
fn log_log_slope(x: &[f64], y: &[f64]) -> f64 {
    let lx: Vec<f64> = x.iter().map(|v| v.ln()).collect();
    let ly: Vec<f64> = y.iter().map(|v| v.ln()).collect();
    let n = lx.len() as f64;
    let (mx, my) = (lx.iter().sum::<f64>() / n, ly.iter().sum::<f64>() / n);
    let sxy: f64 = lx.iter().zip(&ly).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = lx.iter().map(|a| (a - mx) * (a - mx)).sum();
    sxy / sxx
}

#[test]
fn hertz_head_on_impact_matches_theory() {
    // Two R = 2 mm steel grains, grain-grain kn, no damping, no friction, no gravity; nine
    // relative speeds from 0.01 to 1 m/s (two decades), one fixed dt = t_c(1 m/s) / 1000, so
    // every contact spans 1000 (v = 1 m/s) to 2500 (v = 0.01 m/s) steps.
    //
    // Tolerances. Velocity Verlet's global error is O((dt/t_c)^2): at 250, 500, 1000 and 2000
    // steps per contact the errors of both delta_max and t_c were measured at 8e-6, 2e-6,
    // 5e-7 and 1.3e-7 (coefficient ~0.5 (dt/t_c)^2). The zero crossings are located by linear
    // interpolation, exact to O(dt^{3.5}) because delta(t) = v t - O(t^{7/2}) near contact.
    // With >= 1000 steps per contact both errors are <= 5e-7, so the per-point bound
    // ETA = 1e-5 (20x margin) is a thousand times tighter than the ladder's 1%. The undamped
    // impact must also be elastic: the only energy error left after the contact comes from the
    // step that straddles the onset, where F ~ delta^{3/2} is not smooth; its local error is
    // O((dt/t_c)^{5/2}) relative and depends on where the crossing falls within the step
    // (measured |e - 1| <= 0.9 (dt/t_c)^{5/2} over these nine phases). Bound:
    // 10 (dt/t_c)^{5/2}, i.e. <= 3.2e-7 at 1000 steps.
    // The log-log slope of t_c(v) is -1/5; per-point errors below ETA move a least-squares
    // slope over ln(100) of abscissa by at most 2 ETA / ln(100) = 4.3e-6.
    const ETA: f64 = 1e-5;
    let r = 2e-3;
    let c = elastic_only(GRAIN_GRAIN);
    let m = mass(r);
    let (reff, meff) = (0.5 * r, 0.5 * m);
    let dt = hertz_theory(c.kn, reff, meff, 1.0).1 / 1000.0;
    let mut vs = vec![];
    let mut tcs = vec![];
    let mut worst = (0.0f64, 0.0f64, 0.0f64);
    for k in 0..=8 {
        let v = 0.01 * 10f64.powf(k as f64 / 4.0);
        let (dm, tc) = hertz_theory(c.kn, reff, meff, v);
        let imp = head_on(c, r, v, dt, 0.1);
        let (ed, et, ee) = (
            imp.peak_overlap / dm - 1.0,
            imp.contact_time / tc - 1.0,
            imp.restitution - 1.0,
        );
        println!(
            "v {v:.4} m/s: delta_max {:.4e} m (err {ed:.2e}), t_c {:.4e} s (err {et:.2e}), \
             e - 1 = {ee:.2e} = {:.2} (dt/t_c)^2.5, {} steps",
            imp.peak_overlap,
            imp.contact_time,
            ee / (dt / tc).powf(2.5),
            imp.steps_in_contact
        );
        assert!(ed.abs() < ETA, "v {v}: peak overlap error {ed:.3e}");
        assert!(et.abs() < ETA, "v {v}: contact time error {et:.3e}");
        let e_tol = 10.0 * (dt / tc).powf(2.5);
        assert!(
            ee.abs() < e_tol,
            "v {v}: undamped e - 1 = {ee:.3e} > {e_tol:.2e}"
        );
        worst = (
            worst.0.max(ed.abs()),
            worst.1.max(et.abs()),
            worst.2.max(ee.abs()),
        );
        vs.push(v);
        tcs.push(imp.contact_time);
        // the engine's helpers: same formula, with the integral truncated to 1.4716, i.e. a
        // relative error <= 0.5e-4 / 1.4716 = 3.4e-5
        let hd = hertz_peak_overlap(c.kn, reff, meff, v) / dm - 1.0;
        let ht = hertz_contact_time(c.kn, reff, meff, v) / tc - 1.0;
        assert!(hd.abs() < 1e-14, "hertz_peak_overlap off by {hd:.3e}");
        assert!(ht.abs() < 3.5e-5, "hertz_contact_time off by {ht:.3e}");
    }
    let slope = log_log_slope(&vs, &tcs);
    println!(
        "worst errors: delta_max {:.2e}, t_c {:.2e}, |e - 1| {:.2e}; slope {slope:.8}",
        worst.0, worst.1, worst.2
    );
    let slope_tol = 2.0 * ETA / 100f64.ln();
    assert!(
        (slope + 0.2).abs() < slope_tol,
        "log-log slope of t_c(v) {slope:.8}, expected -0.2 within {slope_tol:.2e}"
    );
}

/// First- and second-order coefficients of `1 - e = C1 x - C2 x^2 + ...` for the viscoelastic
/// Hertz law `m_eff delta'' = -kn sqrt(R_eff) delta^{3/2} - m_eff gamma_n sqrt(R_eff delta)
/// delta'`, with `x = (gamma_n m_eff / kn) alpha^{2/5} v^{1/5}`, `alpha = kn sqrt(R_eff) /
/// m_eff`. C1 follows from the energy dissipated along the undamped Hertz trajectory:
/// `C1 = 2 (5/4)^{3/5} (2/5) B(3/5, 3/2) = 1.15345`; C2 = 0.79826 is from Ramirez, Poeschel,
/// Brilliantov & Schwager, PRE 60, 4465 (1999), in the same variable.
fn restitution_series(kn: f64, gamma_n: f64, reff: f64, meff: f64, v: f64) -> (f64, f64) {
    let c1 = 2.0 * 1.25f64.powf(0.6) * 0.4 * gamma(0.6) * gamma(1.5) / gamma(2.1);
    let c2 = 0.79826;
    let alpha = kn * reff.sqrt() / meff;
    let x = gamma_n * meff / kn * alpha.powf(0.4) * v.powf(0.2);
    (c1 * x - c2 * x * x, x)
}

#[test]
fn restitution_against_impact_velocity() {
    // Gravity-free head-on impacts with the paper's normal laws (no friction: head-on impacts
    // have no tangential motion): grain-grain between two R = 2 mm grains, grain-plate of one
    // R = 2 mm grain on a static wall. "converged" runs use 4000 steps per (undamped Hertz)
    // contact time; "paper dt" runs use dt = 1.35e-5 s.
    let r = 2e-3;
    let m = mass(r);
    let gg = normal_only(GRAIN_GRAIN);
    let gp = normal_only(GRAIN_PLATE);
    let speeds = [0.01, 0.03, 0.1, 0.3, 1.0, 3.0];
    let mut table = String::from(
        "  v [m/s] | grain-grain 1-e: converged  paper dt | grain-plate e: converged  paper dt  (steps)\n",
    );
    let mut prev_gg = f64::INFINITY;
    let mut prev_gp = f64::INFINITY;
    for &v in &speeds {
        // grain-grain
        let (reff, meff) = (0.5 * r, 0.5 * m);
        let tc = hertz_contact_time(gg.kn, reff, meff, v);
        let e4 = head_on(gg, r, v, tc / 4000.0, 0.1).restitution;
        let e2 = head_on(gg, r, v, tc / 2000.0, 0.1).restitution;
        let ep = head_on(gg, r, v, PAPER_DT, 0.1);
        let (theory, x) = restitution_series(gg.kn, gg.gamma_n, reff, meff, v);
        println!(
            "gg v {v}: 1-e {:.6e} (2000 steps {:.6e}), series {theory:.6e}, residual/x^2 {:.3}",
            1.0 - e4,
            1.0 - e2,
            ((1.0 - e4) - theory) / (x * x)
        );
        // Here x <= 5.4e-4: the next term of the series is O(x^3) < 1e-3 x^2. Velocity Verlet
        // converges at second order, so the error at 4000 steps is a third of the change from
        // 2000 to 4000 steps; asserting that change below 0.1 x^2 (measured <= 0.031 x^2)
        // bounds the error at 4000 steps by 0.033 x^2, and the residual against the two-term
        // series below 0.1 x^2 (measured <= 0.018 x^2) checks C1 to 1e-4 relative and C2 to
        // ~10%.
        assert!(
            (e4 - e2).abs() < 0.1 * x * x,
            "grain-grain e not converged at v {v}: {e4} vs {e2}"
        );
        assert!(
            ((1.0 - e4) - theory).abs() < 0.1 * x * x,
            "grain-grain 1-e {:.6e} vs viscoelastic series {theory:.6e} at v {v}",
            1.0 - e4
        );
        assert!(e4 > 0.0 && e4 <= 1.0, "grain-grain e = {e4} at v {v}");
        assert!(
            e4 < prev_gg,
            "grain-grain e must decrease with v: {e4} at v {v}"
        );
        prev_gg = e4;
        // grain-plate (a static wall: R_eff = R, m_eff = m); the 3 m/s impact reaches ~12% of
        // R, so the overlap limit is raised to 0.2 for these runs
        let tcp = hertz_contact_time(gp.kn, r, m, v);
        let p4 = plate_impact(gp, r, v, tcp / 4000.0, 0.2).restitution;
        let p2 = plate_impact(gp, r, v, tcp / 2000.0, 0.2).restitution;
        let pp = plate_impact(gp, r, v, PAPER_DT, 0.2);
        // The plate law is strongly damped (x = 0.2 - 0.65, the series does not apply) and its
        // force ~ sqrt(delta) m gamma_n v is not smooth at the contact's ends, so convergence
        // is slower than second order: the 2000 -> 4000 change was measured at <= 1.4e-5 up to
        // 1 m/s. Asserting it below 5e-5 keeps the table's 4th digit meaningful.
        assert!(
            (p4 - p2).abs() < 5e-5,
            "grain-plate e not converged at v {v}: {p4} vs {p2}"
        );
        assert!(p4 > 0.0 && p4 <= 1.0, "grain-plate e = {p4} at v {v}");
        assert!(
            p4 < prev_gp,
            "grain-plate e must decrease with v: {p4} at v {v}"
        );
        prev_gp = p4;
        writeln!(
            table,
            "{v:>9} | {:>25.4e} {:>10.4e} | {:>24.4} {:>9.4}  ({})",
            1.0 - e4,
            1.0 - ep.restitution,
            p4,
            pp.restitution,
            pp.steps_in_contact
        )
        .unwrap();
    }
    println!("{table}");
    insta::assert_snapshot!("ladder_restitution_table", table);
}

#[test]
fn sliding_sphere_ends_rolling_at_five_sevenths() {
    // An R = 2 mm grain resting on a static frictional plate (paper grain-plate law), gravity
    // on, v_x = v0 = 0.1 m/s, omega = 0, at the paper's dt. It starts at its equilibrium
    // overlap (m g / (kn sqrt(R)))^{2/3}, so the normal force is m g from the first step.
    //
    // Friction is the only horizontal force and acts at the lever R used by the torque, so
    // m R v_x + I w_y is conserved (exactly in the discrete kicks too, which use the same force
    // for both); rolling (v_x = R w_y) therefore ends at v0 / (1 + 2/5) = 5/7 v0, up to the
    // ring-down of the tangential spring after sticking. That mode (stiffness
    // kt sqrt(R delta), mass m/3.5, damping m gamma_t sqrt(R delta)) decays at
    // c / (2 m_t) = 7.7 /s from an amplitude ~2e-2 v0, so after 1.5 s it is below 1e-6 v0:
    // the ladder's 0.5% bound on the ratio is met with a large margin, and the contact-point
    // velocity over the last 0.1 s must be below 1e-4 v0.
    let r = 2e-3;
    let m = mass(r);
    let c = GRAIN_PLATE;
    let v0 = 0.1;
    let d_eq = (m * G / (c.kn * r.sqrt())).powf(2.0 / 3.0);
    let mut st = State::default();
    st.push(r, RHO, [0.0, 0.0, r - d_eq], [v0, 0.0, 0.0], [0.0; 3]);
    let mut cfg = open_config(PAPER_DT, normal_only(GRAIN_GRAIN), 0.2);
    cfg.geom.lo = [-0.01, -0.01, 0.0];
    cfg.geom.hi = [0.2, 0.01, 0.01];
    cfg.gravity = [0.0, 0.0, -G];
    cfg.walls = vec![floor(c)];
    let mut sim = Simulation::new(st, cfg).expect("rolling sphere");
    // Sliding phase: v_x(t) = v0 - mu g t until t* = 2 v0 / (7 mu g) = 5.8 ms. The first
    // half kick uses the set-up force, whose tangential part is only the damping term, so the
    // deceleration starts late by less than one step: |error| <= mu g dt.
    let t_star = 2.0 * v0 / (7.0 * c.mu * G);
    let half = (0.5 * t_star / PAPER_DT).round() as u64;
    sim.run(half).expect("sliding");
    let slide_err = sim.state.vel[0][0] - (v0 - c.mu * G * sim.time());
    println!("sliding: v_x error at t*/2 = {slide_err:.3e} m/s");
    assert!(
        slide_err.abs() <= c.mu * G * PAPER_DT,
        "sliding deceleration: v_x error {slide_err:.3e} m/s at t = {}",
        sim.time()
    );
    let total = (1.5 / PAPER_DT).round() as u64;
    let last = (0.1 / PAPER_DT).round() as u64;
    sim.run(total - half - last).expect("rolling");
    let mut max_vc = 0.0f64;
    for _ in 0..last {
        sim.run(1).expect("rolling");
        let s = &sim.state;
        max_vc = max_vc.max((s.vel[0][0] - r * s.omega[0][1]).abs());
    }
    let ratio = sim.state.vel[0][0] / v0;
    let err = ratio / (5.0 / 7.0) - 1.0;
    println!("rolling: v/v0 = {ratio:.9} (5/7 error {err:.2e}), max |v_contact|/v0 over the last 0.1 s = {:.2e}", max_vc / v0);
    assert!(
        err.abs() < 5e-3,
        "final speed ratio {ratio}, 5/7 error {err:.3e}"
    );
    assert!(
        max_vc < 1e-4 * v0,
        "contact point slips at {max_vc:.3e} m/s"
    );
    // the grain stays on the plate, at its equilibrium overlap
    let dz = sim.state.pos[0][2] - (r - d_eq);
    assert!(dz.abs() < 1e-3 * d_eq, "height drifted by {dz:.3e} m");
}

#[test]
fn paper_law_tables_are_the_coefficients() {
    // the scene-text fixtures of the tests state the same law as the typed constants
    let t: std::collections::BTreeMap<String, std::collections::BTreeMap<String, Coeffs>> =
        toml::from_str(concat!(grain_grain_toml!(), grain_plate_toml!())).expect("toml");
    assert_eq!(t["contacts"]["grain_grain"], GRAIN_GRAIN);
    assert_eq!(t["contacts"]["plate"], GRAIN_PLATE);
}
