//! `claim_robustness`: every DEM claim's key checks re-decided under the choices the paper does
//! not fix (issue 13): stiffness x10 and x100 with the restitution kept, dt / 2, the
//! preparation of the packing, the settle time, the measured window and the reading of the
//! ordered layouts; a check is robust when every variant keeps its base verdict
//! ([`granular_drift::study::robustness`]). The quick default writes
//! `report/quick/claim_robustness/`, `--full` writes `report/claim_robustness/`.

#[path = "cli/mod.rs"]
mod cli;

use clap::Parser;
use granular_drift::study::claims::ROBUSTNESS;
use granular_drift::study::robustness;

#[derive(Parser)]
#[command(name = "claim_robustness")]
struct Cli {
    #[command(flatten)]
    sweep: cli::SweepArgs,
    /// Skip the ratchet's noise sensitivity (ratchet_noise.*), which otherwise runs whenever
    /// the summary is written (also with --merge).
    #[arg(long)]
    no_ratchet: bool,
    /// Version 2's variant cells (report/RULES_V2.md section 7; needs --full): run the named
    /// variants (comma-separated, e.g. `stiffness_x10,dt_half`; every variant when none is
    /// named) on the grids where the claims' checks decide, with the claims' seeds, write one
    /// records file per variant to report/claim_robustness/v2/ and re-decide the v2 block. The
    /// v1 table is left as committed. Resumable; --shard / --merge as for the sweep.
    #[arg(long, value_name = "VARIANT", num_args = 0.., value_delimiter = ',')]
    v2: Option<Vec<String>>,
}

fn main() -> std::process::ExitCode {
    let cli: Cli = cli::parse(&ROBUSTNESS);
    let no_ratchet = cli.no_ratchet;
    if let Some(names) = cli.v2 {
        return cli::run_claim(ROBUSTNESS.binary, &cli.sweep, |cfg, _| {
            let base = granular_drift::study::claims::layouts::reading(cfg.reading.as_deref())
                .map_err(|m| granular_drift::study::error::StudyError::invalid("--reading", m))?;
            robustness::v2::run_v2(cfg, base, &names).map(|_| None)
        });
    }
    cli::run_claim(ROBUSTNESS.binary, &cli.sweep, |cfg, started| {
        robustness::claim_with_ratchet(cfg, started, !no_ratchet)
    })
}
