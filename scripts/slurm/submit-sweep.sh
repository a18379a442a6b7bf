#!/usr/bin/env bash
# Queues the sweep (scripts/slurm/sweep.sbatch, one array task per
# (preset, seed) pair) and, after every task has succeeded, `gpuevo merge`
# of all its runs into $SWEEP/merged (merged.csv, merged.md, merged.json).
#
#   PRESETS="low high" SEEDS="1 2 3 4 5 6" SWEEP=runs/sweep scripts/slurm/submit-sweep.sh
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
export PRESETS=${PRESETS:-low high}
export SEEDS=${SEEDS:-1 2 3 4 5 6}
export SWEEP=${SWEEP:-runs/sweep}
GPUEVO=${GPUEVO:-target/release/gpuevo}
export GPUEVO
read -r -a presets <<< "$PRESETS"
read -r -a seeds <<< "$SEEDS"
n=$(( ${#presets[@]} * ${#seeds[@]} ))
array=$(sbatch --parsable --export=ALL --array=0-$(( n - 1 )) "$here/sweep.sbatch")
echo "sweep: job array $array ($n runs into $SWEEP)"
runs=()
for p in "${presets[@]}"; do
    for s in "${seeds[@]}"; do
        runs+=("$SWEEP/$p-seed$s")
    done
done
merge=$(sbatch --parsable --dependency=afterok:"$array" --job-name=gpuevo-merge \
    --ntasks=1 --time=00:10:00 --output="gpuevo-merge-%j.log" \
    --wrap="$(printf '%q ' "$GPUEVO" merge "${runs[@]}" --out "$SWEEP/merged")")
echo "merge:  job $merge (after $array succeeds) -> $SWEEP/merged/merged.csv"
