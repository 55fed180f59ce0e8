#!/bin/bash
# claim_symmetry and claim_mirror --full as one SLURM job array: 20 shards, then the two merges.
#
# The two claims share one sweep (the six layouts of the reading: 18 Gamma x 5 seeds, 10 seeds
# inside 0.8 <= Gamma <= 1.05 and 15 at Gamma 0.6 and 0.7 (report/RULES_V2.md 6.1): 990 runs of
# 0.5 s settle + 1 s transient + 20 s measured, one thread each); claim_mirror adds its exact
# mirror pairs (BL at Gamma 0.7, seeds 1-10, and the runs of their mirrored initial states: 10
# more runs, the originals are the sweep's own). The shards run claim_mirror, whose slice covers
# both. Members are dealt to shards round-robin.
# Cost: 7.6 CPU-seconds per run (median; the whole sweep for reading eight_columns-settle: 1000
# runs, 2.1 CPU hours, 68 min wall on 2 cores shared with builds, 2026-12-25), up to 27 s on a
# loaded core (the layout exploration's runs of the same length: report/explore_layouts/
# summary.json, 17155 s for 640 runs), so 2.1-7.5 CPU hours in all, 6-23 min per shard; the 1 h
# limit below leaves a factor of about 2.5 over the worst case.
#
# Usage, from the repository root on the cluster's login node (RUNS_DIR on the filesystem the
# compute nodes share; default target/claim-runs):
#   cargo build --release --bin claim_mirror --bin claim_symmetry
#   export RUNS_DIR=$PWD/target/claim-runs
#   jobid=$(sbatch --parsable --export=ALL experiments/slurm/claim_ordered.sh)
#   sbatch --dependency=afterok:$jobid --export=ALL --wrap \
#       "./target/release/claim_mirror --full --merge --runs-dir $RUNS_DIR --quiet && ./target/release/claim_symmetry --full --merge --runs-dir $RUNS_DIR --quiet"
# or, once every shard has finished, by hand:
#   ./target/release/claim_mirror --full --merge --runs-dir "$RUNS_DIR"
#   ./target/release/claim_symmetry --full --merge --runs-dir "$RUNS_DIR"
# The merges run nothing: they read the stored results, decide and write report/claim_mirror/
# and report/claim_symmetry/. A merge must name the same grid as its shards (here: --full and
# the default reading; with --reading NAME give it to the shards and to the merges alike). A
# shard that was killed (time limit) is simply resubmitted (sbatch --array=<k> ...): finished
# runs are never redone.
#
#SBATCH --job-name=claim_ordered
#SBATCH --array=0-19
#SBATCH --cpus-per-task=1
#SBATCH --mem=1G
#SBATCH --time=01:00:00
#SBATCH --output=claim_ordered_%A_%a.log

set -euo pipefail
SHARDS=20
# results directory shared by the shards and the merges (on the shared filesystem)
RUNS_DIR=${RUNS_DIR:-target/claim-runs}
BIN=${BIN:-./target/release/claim_mirror}
# extra options for every shard and for the merges alike (e.g. READING_ARGS="--reading plate_mirror-settle")
READING_ARGS=${READING_ARGS:-}

if [ ! -x "$BIN" ]; then
    echo "claim_ordered: $BIN not found; run 'cargo build --release --bin claim_mirror --bin claim_symmetry' first" >&2
    exit 2
fi
# shellcheck disable=SC2086
exec "$BIN" --full --shard "${SLURM_ARRAY_TASK_ID}/${SHARDS}" --threads 1 --quiet --runs-dir "$RUNS_DIR" $READING_ARGS
