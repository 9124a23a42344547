#!/bin/bash
# A Slurm job array that renders a marionette manifest: each array task runs its share of the
# jobs (`marionette batch` reads SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT and runs the
# units whose index is the task's number mod the task count; docs/batch.md).
#
#   sbatch --array=0-3 contrib/slurm/render.sbatch jobs.toml
#
# Resubmitting the same line after a failure or a cancellation redoes only the jobs without a
# matching done.json. `marionette batch jobs.toml --status` says where the whole job stands.
# Set MARIONETTE to the binary when it is not on the PATH of the compute nodes.
#
#SBATCH --job-name=marionette
#SBATCH --array=0-3
#SBATCH --cpus-per-task=1
#SBATCH --output=marionette-%A_%a.log
# SIGTERM (Slurm's time limit, scancel) stops a task between frames: the job it was on keeps
# no done.json and is redone by the next submission (docs/batch.md, "Resume and integrity").

set -euo pipefail

manifest=${1:?usage: sbatch --array=0-N contrib/slurm/render.sbatch jobs.toml [marionette batch flags]}
shift
exec "${MARIONETTE:-marionette}" batch "$manifest" --quiet "$@"
