#!/usr/bin/env bash
# SLURM: the surface stage as a job array, each task reconstructing its share of the time
# folders (disjoint -time ranges; docs/surface.md). Submitted by cases/damBreak/slurm/submit.
#SBATCH --job-name=damBreak-surface
#SBATCH --array=0-7
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=4
#SBATCH --time=00:30:00
set -eo pipefail
mapfile -t times < <(sph-solve -listTimes .)
n=${#times[@]}
k=${SLURM_ARRAY_TASK_COUNT:-1}
i=${SLURM_ARRAY_TASK_ID:-0}
lo=$(( i * n / k ))
hi=$(( (i + 1) * n / k - 1 ))
if [ "$lo" -le "$hi" ]; then
    sph-surface . -time "${times[$lo]}:${times[$hi]}" --threads "${SLURM_CPUS_PER_TASK:-1}"
fi
