#!/bin/bash
# claim_scaling --full as a SLURM job array: 30 shards, then one merge.
#
# The full sweep is 420 runs, one thread each:
# * random packings: 6 sizes (N = 1, 2, 4, 8, 16, 24 modules of 60 grains) x 3 Gamma x 10 pour
#   seeds = 180 runs of 102 simulated seconds (1 s settle + 1 s transient + 100 s measured), and
#   RULES_V2 6.3's 5 more pour seeds (11-15) at Gamma 1.5 and 3: 60 runs (3.1 CPU hours measured);
# * ordered packings (module BL of the layout reading at Gamma 0.7, the survival rule's choice;
#   READING_ARGS="--ordered-gamma 1.25" runs the paper's Fig. 4a-c value): 18 distinct packings (rows of
#   N = 1, 2, 4, 6, 8 modules at c = 1/N, 0.5, 1 and stacks of N = 2..7; shared packings run
#   once) x 10 velocity seeds = 180 runs of 101.5 simulated seconds (0.5 s settle + 1 s + 100 s).
# Members are dealt to shards round-robin (member i to shard i mod 30) in the order random
# (size, Gamma, seed), the extra seeds (size, Gamma, seed), then ordered (packing, seed): every
# shard gets six random runs of the grid, two of the extra seeds and six ordered runs.
# The summary of the quick default (report/quick/claim_scaling/README.md, "Full sweep estimate")
# gives the measured cost per grain and simulated second and an estimate of the whole sweep's CPU
# hours; the committed sweep took 14.8 CPU hours (summed from its runs' thread CPU seconds, on a
# shared 2-core machine), i.e. about 30 min per shard on average; the 2 h limit below leaves a
# factor of two or more for the shards with the largest packings.
#
# Usage, from the repository root on the cluster's login node (RUNS_DIR on the filesystem the
# compute nodes share; default target/claim-runs):
#   cargo build --release --bin claim_scaling
#   export RUNS_DIR=$PWD/target/claim-runs
#   jobid=$(sbatch --parsable --export=ALL experiments/slurm/claim_scaling.sh)
#   sbatch --dependency=afterok:$jobid --export=ALL --wrap \
#       "./target/release/claim_scaling --full --merge --runs-dir $RUNS_DIR --quiet"
# or, once every shard has finished, by hand:
#   ./target/release/claim_scaling --full --merge --runs-dir "$RUNS_DIR"
# The merge runs nothing: it reads the 420 results, fits the spectra, decides and writes
# report/claim_scaling/. A merge must name the same grid as its shards (here: --full and the
# default reading; with --reading NAME give it to the shards and to the merge alike). A shard
# that was killed (time limit) is simply resubmitted (sbatch --array=<k> ...): finished runs
# are never redone.
#
#SBATCH --job-name=claim_scaling
#SBATCH --array=0-29
#SBATCH --cpus-per-task=1
#SBATCH --mem=1G
#SBATCH --time=02:00:00
#SBATCH --output=claim_scaling_%A_%a.log

set -euo pipefail
SHARDS=30
# results directory shared by the shards and the merge (on the shared filesystem)
RUNS_DIR=${RUNS_DIR:-target/claim-runs}
BIN=${BIN:-./target/release/claim_scaling}
# extra options for every shard and for the merge alike (e.g. READING_ARGS="--reading cluster_flip-settle",
# or READING_ARGS="--ordered-gamma 1.25")
READING_ARGS=${READING_ARGS:-}

if [ ! -x "$BIN" ]; then
    echo "claim_scaling: $BIN not found; run 'cargo build --release --bin claim_scaling' first" >&2
    exit 2
fi
# shellcheck disable=SC2086
exec "$BIN" --full --shard "${SLURM_ARRAY_TASK_ID}/${SHARDS}" --threads 1 --quiet --runs-dir "$RUNS_DIR" $READING_ARGS
