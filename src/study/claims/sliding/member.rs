//! One member of `claim_sliding`'s sweep: a scene at one `Gamma` with one seed, its plate recorded densely ([`SlidingRun`]).

use super::*;

// ---------------------------------------------------------------- the run

/// One sweep member: a scene at one `Gamma` with one seed, its plate recorded densely.
#[derive(Debug, Clone)]
pub struct SlidingRun {
    pub label: String,
    pub family: Family,
    pub scene: Scene,
    pub gamma: f64,
    pub seed: u64,
    pub timing: Timing,
    key: String,
}

impl SlidingRun {
    /// The member for `base` at `gamma` with `seed` (the scene's own output section is
    /// ignored; its duration becomes the transient plus the measured window).
    pub fn new(
        label: &str,
        family: Family,
        base: &Scene,
        gamma: f64,
        seed: u64,
        timing: Timing,
    ) -> Result<SlidingRun, String> {
        if !(gamma >= 0.0 && gamma.is_finite()) {
            return Err(format!("Gamma {gamma}: must be finite and >= 0"));
        }
        if !(timing.block > 0.0 && timing.sample > 0.0 && timing.transient >= 0.0) {
            return Err(format!(
                "timing {timing:?}: need block > 0, sample > 0, transient >= 0"
            ));
        }
        if !(timing.measure >= 2.0 * timing.block && timing.measure.is_finite()) {
            return Err(format!(
                "measured time {} s must hold at least two blocks of {} s",
                timing.measure, timing.block
            ));
        }
        if family == Family::Ordered {
            let valid = base.validate(label).map_err(|e| e.to_string())?;
            if structure_spec(&valid).is_none() {
                return Err(format!(
                    "{label}: an ordered family needs a hexagonal scene (the layers come from its lattice)"
                ));
            }
        }
        let scene = member_scene(base, gamma, seed, timing);
        let key = member_key(
            label,
            gamma,
            seed,
            &scene,
            &format!(
                "sliding{SLIDING_RESULT_FORMAT}|{family:?}|{timing:?}|{DENSE_EVERY_STEPS}|{}|{}|{}",
                sliding::SLIDING_EPS,
                FIGURE_SECONDS,
                crate::verdict::crate_version()
            ),
        )?;
        Ok(SlidingRun {
            key,
            label: label.to_string(),
            family,
            scene,
            gamma,
            seed,
            timing,
        })
    }

    /// The stable key of the member.
    pub fn key(&self) -> &str {
        &self.key
    }

    /// Run: the transient (with the structure probe for ordered packings), the layers at the
    /// start of the measured window, then the window with the centre-of-mass drift, the dense
    /// plate record over all of it and the per-grain record over its first
    /// [`DETAIL_SECONDS`].
    pub fn execute(&self) -> Result<SlidingResult, String> {
        let started = std::time::Instant::now();
        let file = format!("{} (Gamma {}, seed {})", self.label, self.gamma, self.seed);
        let err = |e: String| format!("{file}: {e}");
        let valid = self.scene.validate(&file).map_err(|e| e.to_string())?;
        let mut sim =
            build_valid(&valid, &BuildOptions::default()).map_err(|e| err(e.to_string()))?;
        let dt = sim.dt;
        let Windows {
            sample_steps,
            block_samples,
            block_steps,
            n_blocks,
            ..
        } = Windows::new(self.timing, dt);
        let every = DENSE_EVERY_STEPS;
        // the dense record starts one sample before the measured window, so that its
        // increments cover the window exactly
        let transient_steps = steps(self.timing.transient, dt).max(every);
        let bottom = observe::bottom_wall(&sim).ok_or_else(|| {
            err("the sliding claim needs a bottom plate (a wall facing against gravity)".into())
        })?;
        let spec = match self.family {
            Family::Ordered => Some(
                structure_spec(&valid)
                    .ok_or_else(|| err("an ordered family needs a hexagonal scene".into()))?,
            ),
            Family::Random => None,
        };
        let mut probe = match &spec {
            Some(s) => Some(
                structure::StructureProbe::start(
                    &sim,
                    s.clone(),
                    steps(structure::SNAPSHOT_SECONDS, dt),
                )
                .map_err(|e| err(e.to_string()))?,
            ),
            None => None,
        };
        let run_err = |e: crate::util::error::RunError| err(e.to_string());
        let pre = transient_steps - every;
        match probe.as_mut() {
            Some(p) => observe::drive(&mut sim, pre, &mut [p]).map_err(run_err)?,
            None => sim.run(pre).map_err(run_err)?,
        }
        let (layers, intact_at_start) = match &spec {
            Some(s) => {
                let snap = structure::match_state(s, &sim.state, sim.geom.periods()[0])
                    .map_err(|e| err(e.to_string()))?;
                (
                    Layers::from_snapshot(&snap).map_err(|e| err(e.to_string()))?,
                    snap.intact,
                )
            }
            None => (
                Layers::by_height(&sim, bottom).map_err(|e| err(e.to_string()))?,
                false,
            ),
        };
        let s0 = sim.step;
        let window_steps = n_blocks * block_steps;
        let s1 = s0 + every + window_steps;
        let mut dense = SlidingRecorder::new(
            &sim,
            bottom,
            every,
            &[(s0, s1)],
            Some(layers.clone()),
            false,
        )
        .map_err(|e| err(e.to_string()))?;
        let d_end = s0 + every + steps(DETAIL_SECONDS, dt).min(window_steps);
        let mut detail =
            SlidingRecorder::new(&sim, bottom, every, &[(s0 + every, d_end)], None, true)
                .map_err(|e| err(e.to_string()))?;
        {
            let mut obs: Vec<&mut dyn Observer> = vec![&mut dense];
            if let Some(p) = probe.as_mut() {
                obs.push(p);
            }
            observe::drive(&mut sim, every, &mut obs).map_err(run_err)?;
        }
        let mut cm = CmDrift::start(&sim, sample_steps, block_samples);
        {
            let mut obs: Vec<&mut dyn Observer> = vec![&mut cm, &mut dense, &mut detail];
            if let Some(p) = probe.as_mut() {
                obs.push(p);
            }
            observe::drive(&mut sim, window_steps, &mut obs).map_err(run_err)?;
        }
        let rec = dense.finish();
        let dense_block = ((block_steps as f64 / every as f64).round() as usize).max(1);
        let analysis = analyse(&rec, dense_block);
        let d = cm.finish();
        let structure = match probe {
            Some(p) => {
                let record = p.finish().map_err(|e| err(e.to_string()))?;
                let t0 = transient_steps as f64 * dt;
                let t1 = (transient_steps + window_steps) as f64 * dt;
                let intact = structure::intact_drift(&record, t0, t1, 1);
                Some(StructureState {
                    intact_fraction: intact.intact_fraction,
                    survival_time: record.track.survival_time.unwrap_or(f64::NAN),
                    never_broke: record.track.never_broke,
                    intact_at_start,
                })
            }
            None => None,
        };
        let fc_classes = classes(&rec, Definition::FcSummed);
        let cap_classes = classes(&rec, Definition::CapAll);
        let dts = every as f64 * dt;
        let nfig = (((FIGURE_SECONDS / dts).round() as usize) + 1).min(rec.samples.len());
        let s_first = rec.samples.first().copied().unwrap_or_default();
        let dx0 = s_first.x_bottom - s_first.x_second;
        let excerpt = Excerpt {
            t: (0..nfig).map(|i| i as f64 * dts).collect(),
            fc: rec.samples[..nfig].iter().map(|s| s.fc(rec.mu)).collect(),
            cap: rec.samples[..nfig]
                .iter()
                .map(|s| rec.mu * s.normal.abs())
                .collect(),
            class: fc_classes[..nfig].to_vec(),
            class_cap: cap_classes[..nfig].to_vec(),
            delta_x: rec.samples[..nfig]
                .iter()
                .map(|s| s.x_bottom - s.x_second - dx0)
                .collect(),
        };
        let stride = ((rec.period_samples() / 2.0).round() as usize).max(1);
        let cumulative = cumulative(&rec.samples, &fc_classes, dts, stride);
        let pts: Vec<[f32; 3]> = rec
            .samples
            .iter()
            .map(|s| [s.tangential_x as f32, s.vx_bottom as f32, s.normal as f32])
            .collect();
        let binned = harness::binned_force(&pts, 30);
        let detail = detail.finish().grains;
        Ok(SlidingResult {
            label: self.label.clone(),
            family: self.family,
            gamma: self.gamma,
            seed: self.seed,
            drift: RunResult {
                label: self.label.clone(),
                gamma: self.gamma,
                seed: self.seed,
                grains: sim.state.len(),
                measured: d.measured,
                block: d.block,
                vx_mean: d.vx_mean,
                vx_se: d.vx_se,
                vx_blocks: d.vx_blocks,
                vx_var: d.vx_var,
                vx_var_se: d.vx_var_se,
                wall_seconds: started.elapsed().as_secs_f64(),
                ..RunResult::default()
            },
            analysis,
            structure,
            excerpt,
            cumulative,
            binned,
            detail,
            wall_seconds: started.elapsed().as_secs_f64(),
        })
    }
}

impl harness::Timed for SlidingResult {
    fn without_times(&self) -> Self {
        SlidingResult {
            wall_seconds: 0.0,
            drift: self.drift.without_times(),
            ..self.clone()
        }
    }
}

impl crate::study::sweep::Member for SlidingRun {
    type Output = SlidingResult;
    fn key(&self) -> String {
        self.key.clone()
    }
    fn run(&self) -> Result<SlidingResult, String> {
        self.execute()
    }
}

/// One family of runs: a label, its packing kind and its scene.
#[derive(Debug, Clone)]
pub struct FamilySpec {
    pub label: String,
    pub family: Family,
    pub scene: Scene,
    /// Where the scene came from (file stem), for the summary.
    pub source: String,
}

/// The members: every family at each of its `Gamma` with every seed, in that order.
pub fn members(
    families: &[(FamilySpec, Vec<f64>)],
    seeds: &[u64],
    timing: Timing,
) -> Result<Vec<SlidingRun>, String> {
    let mut out = Vec::new();
    for (f, gammas) in families {
        for &g in gammas {
            for &s in seeds {
                out.push(SlidingRun::new(&f.label, f.family, &f.scene, g, s, timing)?);
            }
        }
    }
    Ok(out)
}

// ---------------------------------------------------------------- the committed record

impl SlidingResult {
    /// The committed record of this run, the output of `member` (`report/RULES_V2.md` 8): the
    /// drift's common fields, and as `derived` the family, the plate analysis (decomposition,
    /// stick-slip, asymmetries, with every number the checks and tables read), the structure
    /// state and the binned plate force; not the series only figures draw: the excerpts and
    /// running sums of Fig. 4a-c, the per-grain detail, the aligned stick-slip averages and
    /// the decomposition's per-block displacements (emptied: the fractions and errors made
    /// of them are kept).
    pub fn record(&self, member: &SlidingRun) -> crate::study::claims::run::RunRecord {
        let d = &self.drift;
        let mut analysis = json!(self.analysis);
        for k in ["decomposition", "decomposition_cap"] {
            if let Some(b) = analysis.get_mut(k).and_then(|x| x.get_mut("blocks")) {
                *b = json!([]);
            }
        }
        for k in ["stick_slip", "stick_slip_cap"] {
            if let Some(ss) = analysis.get_mut(k).and_then(|x| x.as_object_mut()) {
                for series in ["aligned", "aligned_surrogate"] {
                    if let Some(v) = ss.get_mut(series) {
                        *v = json!([]);
                    }
                }
            }
        }
        crate::study::claims::run::RunRecord {
            key: member.key.clone(),
            label: self.label.clone(),
            gamma: self.gamma,
            seed: self.seed,
            transient: member.timing.transient,
            measure: member.timing.measure,
            measured: d.measured,
            block: d.block,
            grains: d.grains,
            vx_mean: d.vx_mean,
            vx_se: d.vx_se,
            vx_blocks: d.vx_blocks.clone(),
            vx_var: d.vx_var,
            vx_var_se: d.vx_var_se,
            wall_seconds: self.wall_seconds,
            cpu_seconds: d.cpu_seconds,
            structure: None,
            plate: None,
            grain_stats: None,
            derived: Some(json!({
                "family": self.family,
                "analysis": analysis,
                "structure": self.structure,
                "binned": self.binned,
                "drift_wall_seconds": d.wall_seconds,
            })),
        }
    }

    /// The result [`SlidingResult::record`] keeps, rebuilt (the series it does not keep
    /// empty); `None` when the record is not a sliding run's.
    pub fn from_record(rec: &crate::study::claims::run::RunRecord) -> Option<SlidingResult> {
        let d = rec.derived.as_ref()?;
        let field = |k: &str| d.get(k).cloned();
        let mut synthetic = SlidingResult::synthetic(
            &rec.label,
            serde_json::from_value(field("family")?).ok()?,
            rec.gamma,
            rec.seed,
            rec.vx_mean,
            rec.vx_se,
            serde_json::from_value(field("analysis")?).ok()?,
        );
        synthetic.drift = RunResult {
            wall_seconds: d.get("drift_wall_seconds")?.as_f64()?,
            derived: None,
            ..rec.to_result()
        };
        synthetic.structure = serde_json::from_value(field("structure")?).ok()?;
        synthetic.binned = serde_json::from_value(field("binned")?).ok()?;
        synthetic.wall_seconds = rec.wall_seconds;
        Some(synthetic)
    }
}
