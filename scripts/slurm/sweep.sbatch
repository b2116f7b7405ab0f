#!/bin/bash
# One shard of an `underactuated sweep` per Slurm array task, or (with --merge) the job that
# joins the shards. Submit both with scripts/slurm/submit (see the README), or by hand:
#
#   jid=$(sbatch --parsable --array=0-3 scripts/slurm/sweep.sbatch OUT rotary-pendulum \
#           --over "theta=-3.0:0.0:61 theta_dot=-2:2:41")
#   sbatch --dependency=afterok:$jid scripts/slurm/sweep.sbatch --merge OUT 4
#
# Array task K of N writes OUT/shard-K with `--shard K/N`; a requeued task resumes its shard.
# The merge job writes OUT/merged: the same runs.csv and summary.json as one unsharded run.
# UNDERACTUATED names the binary (default: target/release/underactuated under the
# submission directory, else `underactuated` on PATH).
#SBATCH --job-name=underactuated-sweep
#SBATCH --cpus-per-task=1
#SBATCH --output=slurm-%x-%A_%a.out
set -euo pipefail

bin=${UNDERACTUATED:-}
if [ -z "$bin" ]; then
    if [ -x "${SLURM_SUBMIT_DIR:-.}/target/release/underactuated" ]; then
        bin="${SLURM_SUBMIT_DIR:-.}/target/release/underactuated"
    else
        bin=underactuated
    fi
fi

if [ "${1:-}" = "--merge" ]; then
    out=$2
    n=$3
    shards=()
    for ((k = 0; k < n; k++)); do shards+=("$out/shard-$k"); done
    exec "$bin" merge --out "$out/merged" "${shards[@]}"
fi

out=$1
shift
k=${SLURM_ARRAY_TASK_ID:?run as an array job (sbatch --array=0-N)}
n=${SLURM_ARRAY_TASK_COUNT:?run as an array job (sbatch --array=0-N)}
dir="$out/shard-$k"
resume=()
if [ -f "$dir/sweep.json" ]; then resume=(--resume); fi
exec "$bin" sweep "$@" --shard "$k/$n" --threads "${SLURM_CPUS_PER_TASK:-1}" --out "$dir" "${resume[@]}"
