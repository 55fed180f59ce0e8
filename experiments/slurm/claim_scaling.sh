#!/bin/bash
# claim_scaling --full as a SLURM job array: 30 shards, then one merge.
#
# The full sweep is 6 sizes (N = 1, 2, 4, 8, 16, 24 modules of 60 grains) x 3 Gamma x 10 pour
# seeds = 180 runs of 102 simulated seconds (1 s settle + 1 s transient + 100 s measured), one
# thread each. Members are dealt to shards round-robin (member i to shard i mod 30) in the order
# size, Gamma, seed, so with 30 shards every shard gets one run of every size: the shards cost
# the same. Per shard: sum over sizes of 60 N grains x 102 s ~ 3300 x 102 grain-seconds; see
# report/claim_scaling/README.md for the measured cost per grain and simulated second and the
# whole sweep's estimate.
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
# The merge runs nothing: it reads the 180 results, fits the spectra, decides and writes
# report/claim_scaling/. A shard that was killed (time limit) is simply resubmitted
# (sbatch --array=<k> ...): finished runs are never redone.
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

if [ ! -x "$BIN" ]; then
    echo "claim_scaling: $BIN not found; run 'cargo build --release --bin claim_scaling' first" >&2
    exit 2
fi
exec "$BIN" --full --shard "${SLURM_ARRAY_TASK_ID}/${SHARDS}" --threads 1 --quiet --runs-dir "$RUNS_DIR"
