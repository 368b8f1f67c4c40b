#!/usr/bin/env bash
# SLURM: the solver over MPI ranks (srun starts one rank per task). Submit from the case folder
# with cases/damBreak/slurm/submit, which chains the surface job array after it. The case must
# lie on a file system every node sees: the ranks write each output file together.
#SBATCH --job-name=damBreak-solve
#SBATCH --ntasks=4
#SBATCH --cpus-per-task=8
#SBATCH --time=01:00:00
set -eo pipefail
# numberOfSubdomains of system/decomposeParDict, when the case has one, must equal --ntasks.
# SLURM sends SIGTERM at the time limit: every rank stops at the same step and a last time
# folder is written (restart with startFrom latestTime).
export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}
srun sph-solve -parallel .
