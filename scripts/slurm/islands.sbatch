#!/usr/bin/env bash
# One island run (gpuevo evolve --islands N) spread over the MPI ranks of a
# Slurm job: each task is one rank, which steps its block of the islands in
# one batch on its own backend; rank 0 writes the run folder. A requeued or
# resubmitted job with the same OUT resumes from the last checkpoint.
#
#   cargo build --release --features mpi        # once, with OpenMPI's headers
#   sbatch scripts/slurm/islands.sbatch         # defaults below
#   ISLANDS=12 PRESET=high SEED=7 sbatch scripts/slurm/islands.sbatch
#
# GPUs: add `#SBATCH --gpus-per-task=1` and run with BACKEND=gpu.
#SBATCH --job-name=gpuevo-islands
#SBATCH --ntasks=4
#SBATCH --cpus-per-task=8
#SBATCH --time=04:00:00
#SBATCH --output=gpuevo-islands-%j.log
set -euo pipefail

GPUEVO=${GPUEVO:-target/release/gpuevo}
ISLANDS=${ISLANDS:-12}          # at least as many as tasks
PRESET=${PRESET:-low}
SEED=${SEED:-1}
BACKEND=${BACKEND:-cpu}
OUT=${OUT:-runs/islands-$PRESET-seed$SEED}
# extra evolve flags, e.g. "--migrate-every 5 --migrants 2 --topology fully-connected"
EXTRA=${EXTRA:-}
# how ranks are started: srun (Slurm's PMI/PMIx) or mpirun inside the allocation
LAUNCH=${LAUNCH:-srun}
THREADS=${SLURM_CPUS_PER_TASK:-1}
# a cache every rank can read (scenarios are generated once, under a lock)
export GPUEVO_CACHE=${GPUEVO_CACHE:-$HOME/.cache/gpuevo}

if [ -f "$OUT/checkpoint.json" ]; then
    args=(evolve --resume "$OUT" --backend "$BACKEND")
else
    # shellcheck disable=SC2206
    args=(evolve --islands "$ISLANDS" --preset "$PRESET" --seed "$SEED"
          --backend "$BACKEND" --out "$OUT" $EXTRA)
fi

case "$LAUNCH" in
    srun) srun "$GPUEVO" --threads "$THREADS" "${args[@]}" ;;
    # --bind-to none: each rank's threads may use all of its task's cores
    mpirun) mpirun --bind-to none -np "${SLURM_NTASKS:-1}" "$GPUEVO" --threads "$THREADS" "${args[@]}" ;;
    *) echo "LAUNCH must be srun or mpirun, not $LAUNCH" >&2; exit 2 ;;
esac
