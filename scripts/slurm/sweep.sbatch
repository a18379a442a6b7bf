#!/usr/bin/env bash
# A sweep of independent runs as a Slurm job array: task i runs one
# (preset, seed) pair of PRESETS x SEEDS with plain `gpuevo evolve` (no MPI
# needed). Submit it with scripts/slurm/submit-sweep.sh, which also queues
# `gpuevo merge` of every finished run once the whole array has succeeded;
# or by hand, with the array size matching the lists:
#
#   sbatch --array=0-11 scripts/slurm/sweep.sbatch     # 2 presets x 6 seeds
#
# A task that is requeued or resubmitted resumes its run from its checkpoint;
# a finished run is left as it is.
#SBATCH --job-name=gpuevo-sweep
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=8
#SBATCH --time=02:00:00
#SBATCH --output=gpuevo-sweep-%A_%a.log
set -euo pipefail

GPUEVO=${GPUEVO:-target/release/gpuevo}
SWEEP=${SWEEP:-runs/sweep}
read -r -a presets <<< "${PRESETS:-low high}"
read -r -a seeds <<< "${SEEDS:-1 2 3 4 5 6}"
BACKEND=${BACKEND:-auto}
# extra evolve flags for every run, e.g. "--islands 6" or "--evolutions 6"
EXTRA=${EXTRA:-}
export GPUEVO_CACHE=${GPUEVO_CACHE:-$HOME/.cache/gpuevo}

i=${SLURM_ARRAY_TASK_ID:?run as a job array (sbatch --array=0-N)}
n=$(( ${#presets[@]} * ${#seeds[@]} ))
if [ "$i" -ge "$n" ]; then
    echo "array task $i is past the $n (preset, seed) pairs" >&2
    exit 2
fi
preset=${presets[$(( i / ${#seeds[@]} ))]}
seed=${seeds[$(( i % ${#seeds[@]} ))]}
out=$SWEEP/$preset-seed$seed
mkdir -p "$SWEEP"

if [ -f "$out/checkpoint.json" ]; then
    "$GPUEVO" --threads "${SLURM_CPUS_PER_TASK:-1}" evolve --resume "$out" --backend "$BACKEND"
else
    # shellcheck disable=SC2086
    "$GPUEVO" --threads "${SLURM_CPUS_PER_TASK:-1}" evolve --preset "$preset" --seed "$seed" \
        --backend "$BACKEND" --out "$out" $EXTRA
fi
