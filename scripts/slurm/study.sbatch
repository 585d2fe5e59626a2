#!/usr/bin/env bash
# The paper's full study (27 configurations × 100 repetitions of a
# 500-generation run, 2700 runs) as a Slurm job array of 100 tasks, each
# carrying out one shard of 27 runs: `servogp experiment` reads the task's
# SLURM_ARRAY_TASK_ID/SLURM_ARRAY_TASK_COUNT and takes shard ID/COUNT.
# Every task writes into one experiment directory on a shared file system.
#
#   SERVOGP_OUT=$HOME/exp/paper sbatch scripts/slurm/study.sbatch
#   SERVOGP_OUT=$HOME/exp/paper sbatch scripts/slurm/study.sbatch --configs NA02,NA02b --reps 20
#
# Arguments after the script go to `servogp experiment` (anything but
# --out, --threads and --shard, which this script sets). Environment:
#   SERVOGP_OUT          the experiment directory (default: exp/paper, from the submit directory)
#   SERVOGP              the servogp binary (default: servogp on PATH)
#   SERVOGP_SHARD_COUNT  set by resubmit.sh: the array's original size, so a
#                        resubmitted task K still carries out shard K of that many
#
# Resources (see README.md, "The full study on a Slurm cluster", for the measurements):
# 2 CPUs per task, as the machines the run times were measured on; memory
# from the measured peak of a full run with ample margin; a time limit above
# the measured cost of a shard. --signal sends SIGTERM to servogp five
# minutes before the limit: it writes every run's checkpoint and exits
# (code 143), and the task's unfinished runs continue from those checkpoints
# when the task is requeued (--requeue: after a preemption or a node failure)
# or resubmitted with resubmit.sh.
#SBATCH --job-name=servogp-study
#SBATCH --array=0-99
#SBATCH --cpus-per-task=2
#SBATCH --mem=1G
#SBATCH --time=12:00:00
#SBATCH --requeue
#SBATCH --signal=B:TERM@300
#SBATCH --output=slurm-%A_%a.out
#SBATCH --open-mode=append
set -euo pipefail

out=${SERVOGP_OUT:-exp/paper}
args=(experiment --out "$out" --threads "${SLURM_CPUS_PER_TASK:-2}" --progress-every 60)
if [ -n "${SERVOGP_SHARD_COUNT:-}" ]; then
    args+=(--shard "${SLURM_ARRAY_TASK_ID:?not a job-array task}/$SERVOGP_SHARD_COUNT")
fi
echo "servogp study: task ${SLURM_ARRAY_TASK_ID:-?} of job ${SLURM_ARRAY_JOB_ID:-?} on $(hostname), restart ${SLURM_RESTART_COUNT:-0}"
# exec: servogp itself is the batch shell, so the signal reaches it.
exec "${SERVOGP:-servogp}" "${args[@]}" "$@"
