#!/usr/bin/env bash
# Resubmits only the shards of a study that have unfinished runs, as a
# job array of those task IDs; each resubmitted task K carries out shard K
# of the original N (SERVOGP_SHARD_COUNT) and resumes its in-flight runs
# from their checkpoints.
#
#   SERVOGP_OUT=$HOME/exp/paper scripts/slurm/resubmit.sh 100 [servogp experiment arguments]
#
# N is the size of the original array (100 for study.sbatch); the arguments
# must be those the study was submitted with (the experiment directory
# refuses any other definition, naming what differs). sbatch options go in
# the usual SBATCH_* variables (SBATCH_PARTITION, SBATCH_ACCOUNT,
# SBATCH_TIMELIMIT, …). Prints the new job's ID, or nothing when every run
# is finished.
set -euo pipefail

if [ $# -lt 1 ] || ! [[ $1 =~ ^[1-9][0-9]*$ ]]; then
    echo "usage: SERVOGP_OUT=DIR $0 N [servogp experiment arguments]  (N: the original array size)" >&2
    exit 2
fi
count=$1
shift
out=${SERVOGP_OUT:-exp/paper}
servogp=${SERVOGP:-servogp}
unfinished=$("$servogp" shards "$out" --count "$count" --unfinished)
if [ -z "$unfinished" ]; then
    echo "resubmit: every run of $out is finished; build the report with: servogp report $out" >&2
    exit 0
fi
echo "resubmit: shards $unfinished of $count have unfinished runs" >&2
exec sbatch --parsable --array="$unfinished" \
    --export="ALL,SERVOGP_OUT=$out,SERVOGP=$servogp,SERVOGP_SHARD_COUNT=$count" \
    "$(dirname "$0")/study.sbatch" "$@"
