#!/bin/bash
# A grainscope study across the nodes of a Slurm cluster (docs/studies.md, "On a cluster").
# Each rank runs its cases on its own node's cores, --jobs at a time with the study's
# `threads` each; rank 0 hands the cases out, longest first, and gathers DIR/study.h5.
# DIR must be on a file system that every node sees (the cases' run files are written there).
#
#   sbatch docs/study.sbatch docs/ensembles/ensemble.toml /shared/ensemble
#
# Killed by scancel or the time limit: every running case gets the signal, checkpoints and
# stops; submit the same script again and the study goes on where it stopped.
#SBATCH --job-name=grainscope-study
#SBATCH --nodes=4
#SBATCH --ntasks-per-node=1
#SBATCH --cpus-per-task=32
#SBATCH --time=12:00:00
#SBATCH --signal=B:INT@120
#SBATCH --output=grainscope-study-%j.log
set -euo pipefail
study=${1:?usage: sbatch study.sbatch STUDY.toml DIR}
dir=${2:?usage: sbatch study.sbatch STUDY.toml DIR}
# One case per core (the study's threads = 1): 32 cases at once on each node.
jobs=${GRAINSCOPE_JOBS:-$SLURM_CPUS_PER_TASK}
# Open MPI reads the allocation from Slurm: one rank per node. With a Slurm built with PMIx,
# `srun --mpi=pmix grainscope study ...` does the same.
exec mpirun -n "$SLURM_NTASKS" --map-by ppr:1:node:PE="$SLURM_CPUS_PER_TASK" \
    grainscope study "$study" -o "$dir" --jobs "$jobs"
