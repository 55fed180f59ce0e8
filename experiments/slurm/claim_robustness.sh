#!/bin/bash
# claim_robustness --full as a SLURM job array: 10 shards, then one merge.
#
# The full table is 420 distinct runs, one thread each (members dealt to shards round-robin,
# the random packings' list and the ordered layouts' list each on its own):
# * random packings (quasi2d_random, 10 pour seeds, 1 s settle + 1 s transient + 40 s measured):
#   Gamma 12 and 16 under all 7 variants, Gamma 0.7 and 2 under 6 (all but stiffness x100);
# * ordered layouts BL, BR, TL, TR of the reading (5 seeds, Gamma 0.7, 0.5 s settle + 1 s + 20 s)
#   under 8 variants (all but stiffness x100).
# 60 of the runs are the base column, i.e. the claims' own --full runs (claim_fluidization's and
# the ordered claims'), found under the same keys in RUNS_DIR if those sweeps ran there.
# Cost: the full table measured 5141 CPU-s (0.71 h on 2 cores; report/claim_robustness/README.md,
# "Variants and their cost"), i.e. about 9 min per shard on one core; the 1 h
# limit below leaves a factor of five. The merge also runs the ratchet's noise sensitivity
# (about 70 CPU-s, deterministic, on the merge's threads).
#
# Usage, from the repository root on the cluster's login node (RUNS_DIR on the filesystem the
# compute nodes share; default target/claim-runs):
#   cargo build --release --bin claim_robustness
#   export RUNS_DIR=$PWD/target/claim-runs
#   jobid=$(sbatch --parsable --export=ALL experiments/slurm/claim_robustness.sh)
#   sbatch --dependency=afterok:$jobid --export=ALL --wrap \
#       "./target/release/claim_robustness --full --merge --runs-dir $RUNS_DIR --quiet"
# or, once every shard has finished, by hand:
#   ./target/release/claim_robustness --full --merge --runs-dir "$RUNS_DIR"
# The merge runs no DEM run: it reads the stored results, decides every row and writes
# report/claim_robustness/. A merge must name the same table as its shards (here: --full and the
# default reading; with --reading NAME give it to the shards and to the merge alike). A shard
# that was killed (time limit) is simply resubmitted (sbatch --array=<k> ...): finished runs
# are never redone.
#
#SBATCH --job-name=claim_robustness
#SBATCH --array=0-9
#SBATCH --cpus-per-task=1
#SBATCH --mem=1G
#SBATCH --time=01:00:00
#SBATCH --output=claim_robustness_%A_%a.log

set -euo pipefail
SHARDS=10
# results directory shared by the shards and the merge (on the shared filesystem)
RUNS_DIR=${RUNS_DIR:-target/claim-runs}
BIN=${BIN:-./target/release/claim_robustness}
# extra options for every shard and for the merge alike (e.g. READING_ARGS="--reading plate_mirror-settle")
READING_ARGS=${READING_ARGS:-}

if [ ! -x "$BIN" ]; then
    echo "claim_robustness: $BIN not found; run 'cargo build --release --bin claim_robustness' first" >&2
    exit 2
fi
# shellcheck disable=SC2086
exec "$BIN" --full --shard "${SLURM_ARRAY_TASK_ID}/${SHARDS}" --threads 1 --quiet --runs-dir "$RUNS_DIR" $READING_ARGS
