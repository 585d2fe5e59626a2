#!/usr/bin/env bash
# A real Slurm test of the job-array path (run by .ci/run): installs Debian's
# slurm-wlm and munge when missing, starts munged, slurmctld and slurmd for
# a one-node cluster on localhost in a scratch directory, submits a small
# study with study.sbatch as an array of 4 tasks, cancels one task in the
# middle of a run (scancel) and requeues another (scontrol requeue), resubmits
# the unfinished shards with resubmit.sh, and checks that the merged results
# equal the same study run locally without Slurm, file for file (timing
# aside), and that `servogp report` builds on them. It stops every daemon it
# started (by PID), removes what it created and prints its duration.
#
#   scripts/slurm/test.sh            # SERVOGP=path/to/servogp to test another binary
set -euo pipefail
started=$(date +%s)
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
servogp=${SERVOGP:-$repo/target/release/servogp}
say() { echo "slurm test: $*"; }
fail() { echo "slurm test: FAILED: $*" >&2; exit 1; }

if [ ! -x "$servogp" ]; then
    (cd "$repo" && cargo build --locked --release -p gp --bin servogp)
fi

# --- packages -----------------------------------------------------------------
need=()
command -v slurmctld >/dev/null 2>&1 || need+=(slurm-wlm)
command -v munged >/dev/null 2>&1 || need+=(munge)
if [ ${#need[@]} -gt 0 ]; then
    sudo=""
    if [ "$(id -u)" != 0 ]; then sudo="sudo"; fi
    say "installing ${need[*]}"
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "${need[@]}" >/dev/null
fi
say "$(slurmctld -V), munge $(munged -V 2>&1 | head -1 | awk '{print $2}')"

# --- a one-node cluster in a scratch directory ----------------------------------
work=$(mktemp -d /tmp/servogp-slurm.XXXXXX)
chmod 755 "$work"
pids=()
cleanup() {
    status=$?
    for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null || true; done
    for pid in "${pids[@]}"; do
        for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.2; done
        kill -9 "$pid" 2>/dev/null || true
    done
    if [ "$status" != 0 ]; then
        for f in "$work"/slurm-*.out "$work"/slurmctld.log "$work"/slurmd.log; do
            [ -f "$f" ] && { echo "--- $f"; tail -n 30 "$f"; }
        done
    fi
    rm -rf "$work"
    echo "slurm test: $( [ "$status" = 0 ] && echo passed || echo failed ) in $(( $(date +%s) - started )) s"
}
trap cleanup EXIT

user=$(id -un)
node=$(hostname -s)
mkdir -m 711 "$work/munge"
dd if=/dev/urandom bs=1024 count=1 of="$work/munge/munge.key" status=none
chmod 400 "$work/munge/munge.key"
socket=$work/munge/munge.socket.2
munged -F --force --key-file="$work/munge/munge.key" --socket="$socket" \
    --pid-file="$work/munge/munged.pid" --log-file="$work/munge/munged.log" \
    --seed-file="$work/munge/munged.seed" >"$work/munge/munged.out" 2>&1 &
pids+=($!)
for _ in $(seq 50); do [ -S "$socket" ] && break; sleep 0.1; done
munge -S "$socket" -n | unmunge -S "$socket" >/dev/null || fail "munge does not work"

memory=$(awk '/MemTotal/ { printf "%d", $2 / 1024 * 0.8 }' /proc/meminfo)
cpus=$(nproc)
cat > "$work/slurm.conf" <<CONF
ClusterName=servogp-test
SlurmctldHost=$node(127.0.0.1)
SlurmUser=$user
SlurmdUser=$user
SlurmctldPort=16817
SlurmdPort=16818
AuthType=auth/munge
AuthInfo=socket=$socket
CredType=cred/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU_Memory
SlurmdParameters=config_overrides
ReturnToService=2
MpiDefault=none
KillWait=30
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
NodeName=$node NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$memory State=UNKNOWN
PartitionName=test Nodes=$node Default=YES MaxTime=INFINITE State=UP
CONF
mkdir "$work/state" "$work/spool"
export SLURM_CONF=$work/slurm.conf
slurmctld -D -f "$SLURM_CONF" >"$work/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -N "$node" -f "$SLURM_CONF" >"$work/slurmd.out" 2>&1 &
pids+=($!)
for _ in $(seq 120); do
    [ "$(sinfo -h -o %t 2>/dev/null)" = idle ] && break
    sleep 0.5
done
[ "$(sinfo -h -o %t)" = idle ] || fail "the node did not come up: $(sinfo 2>&1)"
say "cluster up: node $node, $cpus CPUs, ${memory} MB"

# Waits until none of the given jobs is queued or running, for at most $1 seconds.
wait_jobs() {
    local limit=$1 t0=$SECONDS queue last=""
    shift
    while queue=$(squeue -h -j "$(IFS=,; echo "$*")" -o "%i %T %r" 2>/dev/null) && [ -n "$queue" ]; do
        [ $((SECONDS - t0)) -lt "$limit" ] || fail "jobs $* still queued after $limit s: $queue"
        if [ "$queue" != "$last" ]; then
            say "after $((SECONDS - t0)) s: $(tr '\n' ';' <<<"$queue")"
            last=$queue
        fi
        sleep 1
    done
}
# The study: 2 configurations × 4 repetitions, as 4 tasks of 2 runs each.
configs=(NA02 F01a)
reps=4
study=(--configs "$(IFS=,; echo "${configs[*]}")" --reps $reps --pop 400 --gens 30 --checkpoint-every 1)
exp=$work/exp
local_exp=$work/local

# Waits until a run of shard $1 (of 4) has a checkpoint, that is, is in the middle.
wait_checkpoint() {
    local shard=$1 t0=$SECONDS i dirs=()
    while [ ${#dirs[@]} = 0 ]; do
        # Empty until the first task has written experiment.json.
        for i in $("$servogp" shards "$exp" --count 4 --json 2>/dev/null | python3 -c \
            "import json,sys; print(*json.load(sys.stdin)['shards'][$shard]['runs'])" 2>/dev/null); do
            dirs+=("$exp/runs/${configs[i / reps]}-r$(printf %03d $((i % reps)))")
        done
        [ $((SECONDS - t0)) -lt 300 ] || fail "no experiment.json in $exp after 300 s"
        sleep 0.1
    done
    while :; do
        for d in "${dirs[@]}"; do
            [ -f "$d/checkpoint.ckpt" ] && [ ! -f "$d/run.json" ] && { echo "$d"; return; }
        done
        [ $((SECONDS - t0)) -lt 300 ] || fail "no run of shard $shard in the middle after 300 s"
        sleep 0.1
    done
}

say "the study run locally, without Slurm (2 threads)"
t0=$SECONDS
"$servogp" experiment --out "$local_exp" "${study[@]}" --threads 2 >"$work/local.log" 2>&1 \
    || { cat "$work/local.log"; fail "the local study failed"; }
say "local study: $((SECONDS - t0)) s"

cd "$work"
say "submitting the study as an array of 4 tasks (1 CPU each)"
t0=$SECONDS
job=$(sbatch --parsable --array=0-3 --cpus-per-task=1 --mem=1G --time=30 --open-mode=append \
    --output="$work/slurm-%A_%a.out" \
    --export="ALL,SERVOGP=$servogp,SERVOGP_OUT=$exp" "$here/study.sbatch" "${study[@]}")
say "job $job submitted"
run=$(wait_checkpoint 1)
scancel "${job}_1"
say "cancelled task 1 in the middle of $(basename "$run")"
run=$(wait_checkpoint 2)
scontrol requeue "${job}_2"
say "requeued task 2 in the middle of $(basename "$run")"
# Slurm holds a requeued job back for a while (its begin time); start it now.
for _ in $(seq 300); do
    [ "$(squeue -h -j "${job}_2" -o %T)" = PENDING ] && break
    sleep 0.2
done
scontrol update JobId="${job}_2" StartTime=now
wait_jobs 600 "$job"
say "job $job done in $((SECONDS - t0)) s"
log() { cat "$work/slurm-${job}_$1.out"; }
for k in 0 1 2 3; do
    log $k | grep -q "Slurm array task $k of 4: carrying out shard $k/4" \
        || fail "task $k did not say it carries out shard $k/4"
done
log 1 | grep -q "checkpoint written" || fail "the cancelled task wrote no checkpoint"
log 2 | grep -q "checkpoint written" || fail "the requeued task wrote no checkpoint when stopped"
log 2 | grep -q "resumed and finished" || fail "the requeued task did not resume its run"
unfinished=$("$servogp" shards "$exp" --count 4 --unfinished)
[ "$unfinished" = 1 ] || fail "unfinished shards after the cancel: '$unfinished', expected 1"

say "resubmitting the unfinished shards with resubmit.sh"
resubmitted=$(SERVOGP_OUT=$exp SERVOGP=$servogp "$here/resubmit.sh" 4 "${study[@]}")
wait_jobs 600 "$resubmitted"
out=$(cat "$work/slurm-${resubmitted}_1.out")
grep -q "carrying out shard 1/4\|shard 1/4 holds" <<<"$out" || fail "the resubmitted task did not take shard 1/4: $out"
grep -q "resumed and finished" <<<"$out" || fail "the resubmitted task did not resume the cancelled run"
[ -z "$("$servogp" shards "$exp" --count 4 --unfinished)" ] || fail "runs still unfinished after the resubmission"
[ -z "$(SERVOGP_OUT=$exp SERVOGP=$servogp "$here/resubmit.sh" 4 "${study[@]}")" ] \
    || fail "resubmit.sh submitted a job for a finished study"

say "comparing the merged results with the local study"
python3 - "$exp" "$local_exp" <<'PY' || fail "the merged results differ from the local study"
import json, os, sys
a, b = sys.argv[1:]
def files(root):
    out = set()
    for d, dirs, fs in os.walk(root):
        dirs[:] = [x for x in dirs if x != ".locks"]
        out |= {os.path.relpath(os.path.join(d, f), root) for f in fs}
    return out
fa, fb = files(a), files(b)
if fa != fb:
    sys.exit(f"different files: {sorted(fa ^ fb)}")
runs = 0
for f in sorted(fa):
    x, y = (open(os.path.join(r, f), "rb").read() for r in (a, b))
    if os.path.basename(f) == "run.json":
        x, y = json.loads(x), json.loads(y)
        x.pop("timing"); y.pop("timing")
        runs += 1
    if x != y:
        sys.exit(f"{f} differs")
print(f"slurm test: {len(fa)} files equal ({runs} runs; run.json without its timing)")
PY
"$servogp" report "$exp" --json >"$work/report.json" 2>"$work/report.log" \
    || { cat "$work/report.log"; fail "servogp report failed on the merged study"; }
python3 -c "import json,sys; r=json.load(open(sys.argv[1])); assert r['runs_finished']==r['runs_total']==8, r; print('slurm test: report of', r['runs_finished'], 'runs:', r['html'])" \
    "$work/report.json" || fail "the report does not hold the 8 runs"
