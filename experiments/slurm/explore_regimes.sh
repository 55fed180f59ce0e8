#!/bin/bash
# explore_regimes --full as a SLURM job array: 12 shards, then one merge.
#
# The full screen is 3434 distinct runs, one thread each (20 variants of the model; random
# packings at 14 Gamma from 0.5 to 45 with 5 pour seeds, 1 s settle + 0.5 s transient + 8 s
# measured; the BL, BR and FC layouts of two readings at 7 Gamma up to 4 with 3 velocity seeds,
# 0.5 s settle + 0.5 s + 3 s; the peak-to-peak reading shares the paper's runs but for two low
# points; the stiff_x10 variant runs at a time step sqrt 10 smaller). Members are dealt to
# shards round-robin (member i to shard i mod 12), so every shard holds a slice of every
# variant. Cost: about 1.2 CPU hours in all (estimated from the quick default's measured rates,
# 0.16-0.24 CPU seconds per simulated second; report/explore_regimes/README.md, "Cost", gives
# the measured figure), i.e. about 6 min per shard on one core; the 1 h limit below leaves a
# wide margin for loaded nodes.
#
# Usage, from the repository root on the cluster's login node (the repository on the filesystem
# the compute nodes share: the runs are kept in report/explore_regimes/runs/, compact, meant to
# be committed; RUNS_DIR=<dir> keeps them in <dir>/explore_regimes/ instead):
#   cargo build --release --bin explore_regimes
#   jobid=$(sbatch --parsable --export=ALL experiments/slurm/explore_regimes.sh)
#   sbatch --dependency=afterok:$jobid --export=ALL --wrap \
#       "./target/release/explore_regimes --full --merge --quiet"
# or, once every shard has finished, by hand:
#   ./target/release/explore_regimes --full --merge
# (with RUNS_DIR set, add --runs-dir "$RUNS_DIR" to the merge). The merge runs nothing: it reads
# the stored results, applies the rules and writes report/explore_regimes/. A merge must name
# the same plan as its shards (here: --full; with --variants, --gammas, ... give them to the
# shards and to the merge alike). A shard that was killed (time limit) is simply resubmitted
# (sbatch --array=<k> ...): finished runs are never redone.
#
#SBATCH --job-name=explore_regimes
#SBATCH --array=0-11
#SBATCH --cpus-per-task=1
#SBATCH --mem=1G
#SBATCH --time=01:00:00
#SBATCH --output=explore_regimes_%A_%a.log

set -euo pipefail
SHARDS=12
BIN=${BIN:-./target/release/explore_regimes}
# extra options for every shard and for the merge alike (e.g. PLAN_ARGS="--variants e0.9")
PLAN_ARGS=${PLAN_ARGS:-}
RUNS_ARGS=""
if [ -n "${RUNS_DIR:-}" ]; then
    RUNS_ARGS="--runs-dir ${RUNS_DIR}"
fi

if [ ! -x "$BIN" ]; then
    echo "explore_regimes: $BIN not found; run 'cargo build --release --bin explore_regimes' first" >&2
    exit 2
fi
# shellcheck disable=SC2086
exec "$BIN" --full --shard "${SLURM_ARRAY_TASK_ID}/${SHARDS}" --threads 1 --quiet $RUNS_ARGS $PLAN_ARGS
