#!/bin/bash
# Written by `dcil sweep --slurm`: one array task per sweep task.
# Each task writes OUT/records/<run>.json when it finishes (temporary file + rename).
#SBATCH --job-name=dcil-sweep
#SBATCH --array=0-7
#SBATCH --cpus-per-task=1
#SBATCH --mem=2G
#SBATCH --time=01:00:00
#SBATCH --chdir=/work/main
#SBATCH --output=/work/main/results/slurm-fig3/slurm/slurm/logs/task-%A-%a.out
set -eu
export RAYON_NUM_THREADS="${SLURM_CPUS_PER_TASK:-1}"
exec /tmp/notes/dcil-88e2711 sweep --config /work/main/results/slurm-fig3/slurm/slurm/config.toml --demos 1..2 --seeds 1 --variants full,no-overshoot,no-bonus,neither --methods dcil --out /work/main/results/slurm-fig3/slurm --quiet --task "$SLURM_ARRAY_TASK_ID"
