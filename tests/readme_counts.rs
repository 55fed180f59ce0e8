//! The run counts README.md states for the main job are the plan's (issue 30 item 4): the
//! distinct runs of `claim_mirror`'s quick default and of `--full` (the six layouts' sweep and
//! the exact mirror pairs, whose originals are partly the sweep's own runs), counted from the
//! members the binary would run, by key.

use granular_drift::study::claims::harness::SweepConfig;
use granular_drift::study::claims::{layouts, ordered};
use std::collections::BTreeSet;

/// `(sweep runs, extra mirror-pair runs)` of the plan `cfg` gives, counted by distinct key.
fn counts(cfg: &SweepConfig) -> (usize, usize) {
    let reading = layouts::reading(None).expect("the default reading");
    let (plan, scenes) = ordered::reading_scenes(cfg, reading).expect("the layouts' scenes");
    let sweep: BTreeSet<String> = ordered::members(&scenes, &plan, ordered::SeedPolicy::of(cfg))
        .expect("members")
        .iter()
        .map(|m| m.key().to_string())
        .collect();
    let pairs: BTreeSet<String> = ordered::mirror_pair_members(cfg, &plan, &scenes)
        .expect("mirror pairs")
        .iter()
        .map(|m| m.key().to_string())
        .filter(|k| !sweep.contains(k))
        .collect();
    (sweep.len(), pairs.len())
}

fn readme() -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).expect("README.md")
}

#[test]
fn readme_states_the_quick_jobs_run_count() {
    let (sweep, pairs) = counts(&SweepConfig::default());
    let text = format!("{sweep} runs of 0.5 s settling");
    let pair_text = format!("{pairs} runs of the exact mirror images");
    let md = readme();
    assert!(md.contains(&text), "README.md does not say {text:?}");
    assert!(
        md.contains(&pair_text),
        "README.md does not say {pair_text:?}"
    );
}

#[test]
fn readme_states_the_full_jobs_run_count() {
    let cfg = SweepConfig {
        full: true,
        ..SweepConfig::default()
    };
    let (sweep, pairs) = counts(&cfg);
    let text = format!(
        "{sweep} runs of the six layouts and {pairs} exact-mirror runs, {} in all",
        sweep + pairs
    );
    let md = readme().split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(md.contains(&text), "README.md does not say {text:?}");
}
