//! The figures, tables and assumptions of `claim_sliding`'s README.

use super::*;

// ---------------------------------------------------------------- outputs

/// The first run of a group, preferring `label` (for the example panels).
pub(crate) fn example<'a>(
    results: &'a [SlidingResult],
    family: Family,
    gamma: f64,
    label: &str,
) -> Option<&'a SlidingResult> {
    let g = group(results, family, gamma);
    g.iter()
        .find(|r| r.label == label)
        .or_else(|| g.first())
        .copied()
}

pub(crate) fn marks(
    t: &[f64],
    y: &[f64],
    c: &[SlideClass],
    want: SlideClass,
    scale: f64,
) -> Vec<(f64, f64)> {
    t.iter()
        .zip(y)
        .zip(c)
        .filter(|(_, &cl)| cl == want)
        .map(|((&t, &y), _)| (t * 1e3, y * scale))
        .collect()
}

/// Write `runs.csv` and the figures into `dir`; returns the figures with captions.
pub fn write_outputs(
    dir: &Path,
    results: &[SlidingResult],
) -> Result<Vec<(String, String)>, StudyError> {
    std::fs::create_dir_all(dir).map_err(|e| StudyError::io("create", dir, e))?;
    let rows: Vec<Vec<String>> = results
        .iter()
        .map(|r| {
            let a = &r.analysis;
            let ss = a.stick_slip.as_ref();
            vec![
                r.label.clone(),
                r.gamma.to_string(),
                r.seed.to_string(),
                r.drift.vx_mean.to_string(),
                r.drift.vx_se.to_string(),
                a.decomposition.dx_cm.to_string(),
                a.decomposition.dx_sliding.to_string(),
                a.decomposition.dx_stuck.to_string(),
                a.decomposition.dx_flight.to_string(),
                a.fractions.sliding.value.to_string(),
                a.fractions.sliding.se.to_string(),
                a.fractions_cap.sliding.value.to_string(),
                a.decomposition.time_sliding.to_string(),
                a.decomposition.time_flight.to_string(),
                a.decomposition_cap.time_sliding.to_string(),
                a.agreement.to_string(),
                ss.map_or(String::new(), |s| s.events.to_string()),
                ss.map_or(String::new(), |s| s.rel_rise.to_string()),
                ss.map_or(String::new(), |s| s.rel_drop.to_string()),
                a.gammas_bottom.plus.to_string(),
                a.gammas_bottom.minus.to_string(),
                a.gammas_bottom.diff_se.to_string(),
                a.gammas_touching.plus.to_string(),
                a.gammas_touching.minus.to_string(),
                a.sliding_fraction.grain_capped_fraction.to_string(),
                r.structure
                    .as_ref()
                    .map_or(String::new(), |s| s.intact_fraction.to_string()),
                r.structure
                    .as_ref()
                    .map_or(String::new(), |s| s.survival_time.to_string()),
                a.bottom_grains.to_string(),
                a.second_grains.to_string(),
                format!("{:.2}", r.wall_seconds),
            ]
        })
        .collect();
    crate::util::fs::write_csv_atomic(
        &dir.join("runs.csv"),
        &[
            "family",
            "gamma",
            "seed",
            "vx_mean_m_per_s",
            "vx_se",
            "dx_cm_m",
            "dx_bottom_sliding_m",
            "dx_bottom_stuck_m",
            "dx_bottom_flight_m",
            "f_sliding",
            "f_sliding_se",
            "f_sliding_cap",
            "time_sliding",
            "time_flight",
            "time_sliding_cap",
            "agreement_fc_cap",
            "sliding_ends",
            "rel_rise_excess",
            "rel_drop_excess",
            "gamma_plus_bottom_N_s_per_m",
            "gamma_minus_bottom",
            "gamma_diff_se",
            "gamma_plus_touching",
            "gamma_minus_touching",
            "grain_capped_fraction",
            "intact_fraction",
            "survival_time_s",
            "bottom_layer_grains",
            "second_layer_grains",
            "wall_seconds",
        ],
        &rows,
    )?;
    let gs = groups(results);
    let save = |figs: &[Figure], name: &str| -> Result<(), StudyError> {
        let cols = figs.len().clamp(1, 2);
        let rows = figs.len().div_ceil(cols).max(1);
        save_panels_png(
            figs,
            cols,
            &dir.join(name),
            900 * cols as u32,
            520 * rows as u32,
        )?;
        Ok(())
    };
    let title = |r: &SlidingResult| {
        let st = r.structure.as_ref().map_or(String::new(), |s| {
            format!(", intact {:.0} %", 100.0 * s.intact_fraction)
        });
        format!(
            "{} Gamma {} seed {}{st}",
            r.label.to_uppercase(),
            r.gamma,
            r.seed
        )
    };
    let mut fa = Vec::new();
    let mut fb = Vec::new();
    let mut fc = Vec::new();
    let mut fd = Vec::new();
    for &(f, g) in &gs {
        let Some(r) = example(results, f, g, MIRROR_LABELS[0]) else {
            continue;
        };
        let e = &r.excerpt;
        let mut a = Figure::new(
            format!("Fig. 4a: F_c(t), {}", title(r)),
            "t (ms)",
            "F_c = mu|F^N| - |F^T_x| (mN)",
        );
        a.h_lines.push(0.0);
        a = a
            .with(Series::line(
                "F_c (summed)",
                e.t.iter()
                    .zip(&e.fc)
                    .map(|(t, y)| (t * 1e3, y * 1e3))
                    .collect(),
            ))
            .with(Series::scatter(
                "sliding (F_c <= eps mu|F^N|)",
                marks(&e.t, &e.fc, &e.class, SlideClass::Sliding, 1e3),
            ))
            .with(Series::scatter(
                "flight (no contact)",
                marks(&e.t, &e.fc, &e.class, SlideClass::Flight, 1e3),
            ));
        fa.push(a);
        let c = &r.cumulative;
        let b = Figure::new(
            format!("Fig. 4b: displacements, {}", title(r)),
            "t (s)",
            "displacement (mm)",
        )
        .with(Series::line(
            "X_cm",
            c.t.iter()
                .zip(&c.x_cm)
                .map(|(t, y)| (*t, y * 1e3))
                .collect(),
        ))
        .with(Series::line(
            "Delta X^b_sl",
            c.t.iter()
                .zip(&c.sliding)
                .map(|(t, y)| (*t, y * 1e3))
                .collect(),
        ))
        .with(Series::line(
            "Delta X^b_ot",
            c.t.iter()
                .zip(&c.other)
                .map(|(t, y)| (*t, y * 1e3))
                .collect(),
        ));
        fb.push(b);
        let mut cc = Figure::new(
            format!("Fig. 4c: Delta X(t) - Delta X(0), {}", title(r)),
            "t (ms)",
            "Delta X (um)",
        );
        cc.h_lines.push(0.0);
        cc = cc
            .with(Series::line(
                "Delta X",
                e.t.iter()
                    .zip(&e.delta_x)
                    .map(|(t, y)| (t * 1e3, y * 1e6))
                    .collect(),
            ))
            .with(Series::scatter(
                "sliding instants",
                marks(&e.t, &e.delta_x, &e.class, SlideClass::Sliding, 1e6),
            ));
        fc.push(cc);
        // the aligned average over every run of the group
        let ss: Vec<&crate::observe::sliding::StickSlip> = group(results, f, g)
            .iter()
            .filter_map(|r| r.analysis.stick_slip.as_ref())
            .filter(|s| s.events >= MIN_EVENTS)
            .collect();
        // (a result rebuilt from its record keeps no aligned series: nothing to average)
        if let Some(first) = ss.first().filter(|s| !s.aligned.is_empty()) {
            let h = first.half_window;
            let dts_ms = r.analysis.dt_sample * 1e3;
            let same: Vec<&&crate::observe::sliding::StickSlip> =
                ss.iter().filter(|s| s.half_window == h).collect();
            let avg = |sel: &dyn Fn(&crate::observe::sliding::StickSlip) -> &Vec<f64>| {
                (0..=2 * h)
                    .map(|t| {
                        let v: Vec<f64> = same.iter().map(|s| sel(s)[t]).collect();
                        ((t as f64 - h as f64) * dts_ms, stats::mean(&v) * 1e6)
                    })
                    .collect::<Vec<_>>()
            };
            let mut d = Figure::new(
                format!(
                    "Fig. 4c aligned: {} Gamma {g}, {} runs with >= {MIN_EVENTS} ends of sliding intervals",
                    f.as_str(),
                    same.len()
                ),
                "tau from the end of sliding (ms)",
                "oriented Delta X(t_e + tau) - Delta X(t_e) (um)",
            );
            d.h_lines.push(0.0);
            d = d
                .with(Series::line(
                    "aligned on sliding ends",
                    avg(&|s| &s.aligned),
                ))
                .with(Series::line(
                    "surrogate (ends shifted by j/8 period)",
                    avg(&|s| &s.aligned_surrogate),
                ));
            fd.push(d);
        }
    }
    let mut figs = Vec::new();
    // results rebuilt from the records keep no excerpts: those figures stay as committed
    let series = results.iter().any(|r| !r.excerpt.t.is_empty());
    let excerpt_figs = [
        ("fig4a_fc.png", "Fig. 4a after the paper: the summed F_c = mu|F^N| - |F^T_x| of the bottom plate over the first 0.1 s of the measured window, one run per family and Gamma; marks: sliding instants (verdicts' definition) and flight"),
        ("fig4b_displacements.png", "Fig. 4b after the paper: X_cm(t) and the bottom layer's displacement accumulated in the sliding instants (Delta X^b_sl) and in all others (Delta X^b_ot), over the whole measured window"),
        ("fig4c_stick_slip.png", "Fig. 4c after the paper: Delta X(t), the mean x of the lowest layer minus that of the layer above it (relative to its start value), with the sliding instants marked"),
    ];
    if !series {
        for (name, caption) in excerpt_figs {
            figs.extend(harness::kept_figure(dir, name, caption));
        }
    } else if !fa.is_empty() {
        for ((name, caption), panels) in excerpt_figs.into_iter().zip([&fa, &fb, &fc]) {
            save(panels, name)?;
            figs.push((name.to_string(), caption.to_string()));
        }
    }
    let aligned = "The stick-slip check: Delta X oriented by the direction of the bottom layer's slide, averaged on the ends of sliding intervals (tau = 0), against the surrogate (the same events shifted by j/8 of a period, j = 1..7)";
    if !series {
        figs.extend(harness::kept_figure(dir, "fig4c_aligned.png", aligned));
    } else if !fd.is_empty() {
        save(&fd, "fig4c_aligned.png")?;
        figs.push(("fig4c_aligned.png".to_string(), aligned.to_string()));
    }
    // Fig. 3f-h: binned force against velocity, one panel per group, one curve per label/seed 1
    let mut fh = Vec::new();
    for &(f, g) in &gs {
        let mut fig = Figure::new(
            format!("Fig. 3f-h: {} packings, Gamma {g}", f.as_str()),
            "v_x = sum of vx of the bottom layer (mm/s)",
            "F^T_x of the plate (mN)",
        );
        fig.h_lines.push(0.0);
        let mut seen: Vec<String> = Vec::new();
        for r in group(results, f, g) {
            let tag = if f == Family::Ordered {
                r.label.clone()
            } else {
                format!("{} seed {}", r.label, r.seed)
            };
            if seen.contains(&tag) || (f == Family::Random && seen.len() >= 3) {
                continue;
            }
            seen.push(tag.clone());
            let ga = r.analysis.gammas_bottom;
            fig = fig.with(Series::line_scatter(
                format!(
                    "{} (seed {}): g+ {:.3}, g- {:.3} N s/m",
                    tag.to_uppercase(),
                    r.seed,
                    ga.plus,
                    ga.minus
                ),
                r.binned.iter().map(|(v, y)| (v * 1e3, y * 1e3)).collect(),
            ));
        }
        fh.push(fig);
    }
    if !fh.is_empty() {
        save(&fh, "fig3fh_force_velocity.png")?;
        figs.push(("fig3fh_force_velocity.png".to_string(), "Fig. 3f-h after the paper: binned x tangential force of the plate against the summed x velocity of the bottom layer, from the dense record (every 10 steps); gamma+- in the legend".to_string()));
    }
    // per-grain F_c of the first run's detail window
    let per_grain = "Per-grain F_c,j of the grains touching the plate over the first 0.05 s (first run): zero while a grain slides at its Coulomb cap";
    if !series {
        figs.extend(harness::kept_figure(dir, "fig4a_per_grain.png", per_grain));
    } else if let Some(r) = results.first() {
        let mu = r.analysis.mu;
        let dts = r.analysis.dt_sample;
        let mut grains: Vec<u32> = r.detail.iter().map(|c| c.grain).collect();
        grains.sort_unstable();
        grains.dedup();
        let mut fig = Figure::new(
            format!("Per-grain F_c,j = mu|F^N_j| - |F^T_x,j|, {}", title(r)),
            "t (ms)",
            "F_c,j (mN)",
        );
        fig.h_lines.push(0.0);
        for g in grains.iter().take(12) {
            fig = fig.with(Series::line(
                format!("grain {}", g + 1),
                r.detail
                    .iter()
                    .filter(|c| c.grain == *g)
                    .map(|c| (c.sample as f64 * dts * 1e3, c.fc(mu) * 1e3))
                    .collect(),
            ));
        }
        save(&[fig], "fig4a_per_grain.png")?;
        figs.push(("fig4a_per_grain.png".to_string(), per_grain.to_string()));
    }
    Ok(figs)
}

/// A Markdown table per group: drifts, fractions, stick-slip, gammas, structure.
pub fn tables(results: &[SlidingResult]) -> String {
    let mut s = String::from(
        "## Per run\n\n| family | Gamma | seed | <Vx_cm> (mm/s) | z | f_sl (F_c) | f_sl (cap) | f_sl+fl | time sliding / flight | agreement F_c-cap | ends | rise / drop excess | g+ / g- (N s/m) | intact |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in results {
        let a = &r.analysis;
        let ss = a.stick_slip.as_ref();
        s.push_str(&format!(
            "| {} | {} | {} | {:.4} | {:.1} | {:.2} ± {:.2} | {:.2} | {:.2} | {:.2} / {:.2} | {:.2} | {} | {} | {:.3} / {:.3} | {} |\n",
            r.label.to_uppercase(),
            r.gamma,
            r.seed,
            r.drift.vx_mean * 1e3,
            r.drift.z(),
            a.fractions.sliding.value,
            a.fractions.sliding.se,
            a.fractions_cap.sliding.value,
            a.fractions.sliding_or_flight.value,
            a.decomposition.time_sliding,
            a.decomposition.time_flight,
            a.agreement,
            ss.map_or(0, |s| s.events),
            ss.map_or("-".to_string(), |s| format!("{:.2} / {:.2}", s.rel_rise, s.rel_drop)),
            a.gammas_bottom.plus,
            a.gammas_bottom.minus,
            r.structure
                .as_ref()
                .map_or("n/a".to_string(), |s| format!("{:.0} %", 100.0 * s.intact_fraction)),
        ));
    }
    s
}

/// The assumptions the claim states.
pub fn assumptions(reading: Option<Candidate>) -> Vec<String> {
    let ordered = match reading {
        Some(c) => format!(
            "Ordered layouts: BL and BR of reading {} ({}), made from the FC scene {}; the paper's Fig. 1 images are not in the LaTeX source, the readings and the rule that selects one are in report/packings/README.md and report/explore_layouts/",
            c.name(),
            c.reading.description(),
            crate::study::claims::layouts::BASE_SCENE
        ),
        None => "Ordered layouts: not run".to_string(),
    };
    vec![
        format!("Sliding instants (fixed before any run): F_c = mu|sum F^N| - |sum F^T_x| on the plate's summed forces <= {} mu|F^N| with at least one grain on the plate (verdicts); every touching grain at the law's Coulomb cap (shown beside); instants without contact are flight, kept apart (the literal F_c ~ 0 reading, sliding or flight, shown beside).", sliding::SLIDING_EPS),
        format!("Dense plate recording every {DENSE_EVERY_STEPS} steps (74 samples per 100 Hz period at dt = 1.35e-5 s) over the whole measured window; each increment of the bottom layer's mean x is split in halves between the classes of its two end samples."),
        format!("Layers fixed at the start of the measured window: lattice rows 0 and 1 of the structure probe's assignment (ordered), by the height of the grains' lowest points within {} R_min (random).", sliding::LAYER_GAP_FRACTION),
        format!("{ordered}; the structure probe's intact fraction labels every analysed window; a window counts as intact from {:.0} % on.", 100.0 * INTACT_WINDOW_FRACTION),
        "gamma+- against the summed v_x of the bottom layer (the paper's 'bottom particles'); against the grains touching the plate shown beside.".into(),
    ]
}
