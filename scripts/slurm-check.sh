#!/usr/bin/env bash
# Run the SLURM recipes of docs/cluster.md on a real, one-node SLURM cluster and check the results.
#
#   bash scripts/slurm-check.sh [--bin DIR] [--keep]
#
# It installs Debian's `slurm-wlm` and `munge` when they are missing, starts a private munged,
# slurmctld and slurmd (own key, socket, ports, config and state, all under runs/slurm/; no system
# config is read or changed), then submits, as the docs write them:
#   1. the collection as an array of 4 shards (`glad-collect --shard I/4 --resume`) and a merge job
#      that depends on it (`--dependency=afterok`); the merged file must be byte-identical (cmp) to
#      the same collection run in one process without SLURM;
#   2. the full simulation as an array of 2 shards (`glad sim full --shard I/2 --shard-out`) and a
#      dependent `glad sim merge-full`; its table (JSON and text) must equal a single run's, timing
#      fields aside.
# Exit 0 only when both hold, 1 when a result differs, 3 when no cluster can be started here.
# The daemons it started are stopped at the end unless --keep is given;
# a rerun stops a cluster a previous run left up and starts from a clean state.
#
#   --bin DIR   where glad and glad-collect are (default: cargo's target directory's debug/)
#   --keep      leave the cluster up (SLURM_CONF=runs/slurm/etc/slurm.conf sinfo)
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
. "$ROOT/scripts/cargo-target.sh"
BIN=$GLAD_TARGET/debug
KEEP=0
while [ $# -gt 0 ]; do
    case $1 in
        --bin) BIN=${2:?--bin needs a directory}; shift 2 ;;
        --bin=*) BIN=${1#--bin=}; shift ;;
        --keep) KEEP=1; shift ;;
        -h|--help) sed -n '2,20p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
        *) echo "slurm-check: unknown option $1 (see --help)" >&2; exit 2 ;;
    esac
done
BIN=$(cd "$BIN" 2>/dev/null && pwd) || { echo "slurm-check: no directory $BIN" >&2; exit 2; }
for b in glad glad-collect; do
    [ -x "$BIN/$b" ] || { echo "slurm-check: $BIN/$b is missing (build it, or give --bin)" >&2; exit 2; }
done

# The sizes: small, so the whole check takes a minute or two on 2 cores.
COLLECT_ARGS=(--preset quick --count 24 --image-size 32 --seed 7)
COLLECT_SHARDS=4
FULL_ARGS=(--estimator oracle --trials 4 --vehicles 30 --max-seconds 200)
FULL_SHARDS=2
JOB_TIMEOUT=${SLURM_CHECK_TIMEOUT:-900}   # seconds a submitted job chain may take

S=$ROOT/runs/slurm
ETC=$S/etc LOG=$S/log RUN=$S/run STATE=$S/state SPOOL=$S/spool MUNGE=$S/munge JOBS=$S/jobs OUT=$S/out
SUDO=; [ "$(id -u)" -eq 0 ] || SUDO=sudo
HOST=$(hostname -s)
NPROC=$(nproc)
CPT=$(( NPROC >= 2 ? 2 : 1 ))             # --cpus-per-task and --threads of each task, as in the docs
export SLURM_CONF=$ETC/slurm.conf
T0=$(date +%s.%N)
now() { date +%s.%N; }
since() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.1f", b - a }'; }
say() { printf '[%6s s] %s\n' "$(since "$T0")" "$*"; }
die() { say "FAIL: $*"; exit 1; }
# The machine cannot run a cluster at all (no packages, daemons that do not start): exit 3, which
# scripts/test.sh reports as a skip; a recipe whose results differ is a failure (exit 1).
unavailable() { say "UNAVAILABLE: $*"; exit 3; }

# --- 0. packages --------------------------------------------------------------------------------
need=()
command -v slurmctld >/dev/null || need+=(slurmctld)
command -v slurmd >/dev/null || need+=(slurmd)
command -v sbatch >/dev/null || need+=(slurm-client)
command -v munged >/dev/null || need+=(munge)
command -v jq >/dev/null || need+=(jq)
if [ ${#need[@]} -gt 0 ]; then
    say "installing ${need[*]}"
    $SUDO apt-get update -qq || unavailable "apt-get update failed"
    $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null \
        || unavailable "cannot install ${need[*]}"
fi
MUNGED=$(command -v munged)

# --- 1. a private cluster -----------------------------------------------------------------------
# Stop what a previous run of this script left up: only the pids it recorded, and only when the
# process there is still the daemon it started.
stop_cluster() {
    local name file pid pids=() i alive
    for name in slurmd slurmctld munged; do
        file=$RUN/$name.pid
        [ -s "$file" ] || continue
        pid=$(cat "$file")
        if [ -n "$pid" ] && [ "$(cat "/proc/$pid/comm" 2>/dev/null)" = "$name" ]; then
            $SUDO kill "$pid" 2>/dev/null && pids+=("$pid")
        fi
        rm -f "$file"
    done
    # Wait for them to go (10 s at most), then kill what is left.
    for i in $(seq 100); do
        alive=0
        for pid in "${pids[@]}"; do [ -d "/proc/$pid" ] && alive=1; done
        [ $alive -eq 1 ] || return 0
        sleep 0.1
    done
    for pid in "${pids[@]}"; do $SUDO kill -9 "$pid" 2>/dev/null || true; done
}
STARTED=0
finish() {
    local rc=$?
    if [ $STARTED -eq 1 ]; then
        if [ $KEEP -eq 1 ]; then
            say "cluster left up (--keep): SLURM_CONF=$SLURM_CONF sinfo; a rerun restarts it"
        else
            stop_cluster
            say "daemons stopped"
        fi
    fi
    exit $rc
}
trap finish EXIT
trap 'exit 130' INT TERM

stop_cluster
rm -rf "$STATE" "$SPOOL" "$RUN" "$JOBS" "$OUT" "$LOG"
mkdir -p "$ETC" "$LOG" "$RUN" "$STATE" "$SPOOL" "$MUNGE" "$JOBS" "$OUT"
mkdir -p "$SPOOL/slurmd-$HOST"
chmod 0700 "$MUNGE"

# munge: a key of our own (made once, kept for reruns), our own socket.
KEY=$MUNGE/munge.key
if [ ! -s "$KEY" ]; then
    mungekey --create --keyfile="$KEY" 2>/dev/null \
        || { dd if=/dev/urandom of="$KEY" bs=1 count=1024 status=none; }
fi
chmod 0400 "$KEY"
SOCK=$RUN/munge.socket
STARTED=1
"$MUNGED" --key-file="$KEY" --socket="$SOCK" --pid-file="$RUN/munged.pid" \
    --log-file="$LOG/munged.log" --seed-file="$MUNGE/munged.seed" --force \
    || unavailable "munged did not start (see $LOG/munged.log)"
for i in $(seq 50); do [ -S "$SOCK" ] && break; sleep 0.1; done
munge -n -S "$SOCK" | unmunge -S "$SOCK" >/dev/null || unavailable "munge round trip failed (see $LOG/munged.log)"

MEM_MB=$(awk '/MemTotal/ { m = int($2 / 1024 / 2); print (m > 4096 ? 4096 : m) }' /proc/meminfo)
cat > "$SLURM_CONF" <<EOF
# Written by scripts/slurm-check.sh: a private one-node cluster (see docs/cluster.md).
ClusterName=gladcheck
SlurmctldHost=$HOST(127.0.0.1)
SlurmctldPort=16817
SlurmdPort=16818
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$SOCK
StateSaveLocation=$STATE
SlurmdSpoolDir=$SPOOL/slurmd-%n
SlurmctldPidFile=$RUN/slurmctld.pid
SlurmdPidFile=$RUN/slurmd.pid
SlurmctldLogFile=$LOG/slurmctld.log
SlurmdLogFile=$LOG/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=$LOG/jobcomp.txt
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
DependencyParameters=kill_invalid_depend
ReturnToService=2
MinJobAge=3600
MpiDefault=none
MailProg=/bin/true
SwitchType=switch/none
NodeName=$HOST NodeAddr=127.0.0.1 CPUs=$NPROC RealMemory=$MEM_MB State=UNKNOWN
PartitionName=debug Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
EOF

say "starting slurmctld and slurmd ($HOST, $NPROC CPUs, config $SLURM_CONF)"
$SUDO env SLURM_CONF="$SLURM_CONF" slurmctld -c -f "$SLURM_CONF" || unavailable "slurmctld did not start (see $LOG/slurmctld.log)"
$SUDO env SLURM_CONF="$SLURM_CONF" slurmd -f "$SLURM_CONF" || unavailable "slurmd did not start (see $LOG/slurmd.log)"
state=
for i in $(seq 120); do
    state=$(sinfo -h -N -n "$HOST" -o '%T' 2>/dev/null || true)
    [ "$state" = idle ] && break
    sleep 0.5
done
[ "$state" = idle ] || unavailable "node $HOST is '${state:-not known}', not idle, after 60 s (see $LOG/)"
say "node $HOST idle: $(sinfo -h -o '%P %a %D %C')"

# Wait for jobs to leave the queue; then every one (array tasks included) must be COMPLETED.
wait_jobs() { # JOBID...
    local deadline=$(( $(date +%s) + JOB_TIMEOUT )) id states bad
    while [ -n "$(squeue -h -j "$(IFS=,; echo "$*")" -o %i 2>/dev/null)" ]; do
        [ "$(date +%s)" -lt $deadline ] || { squeue; die "jobs $* still queued after $JOB_TIMEOUT s"; }
        sleep 1
    done
    for id in "$@"; do
        states=$(scontrol -o show job "$id" | grep -o 'JobState=[A-Z_]*' | sort | uniq -c | tr -s ' ' | tr '\n' ' ')
        bad=$(scontrol -o show job "$id" | grep -v 'JobState=COMPLETED' \
            | grep -oE '^JobId=[0-9]+|ArrayTaskId=[0-9]+|JobState=[A-Z_]+|ExitCode=[0-9:]+' | paste -sd' ' || true)
        [ -z "$bad" ] || die "job $id did not complete: $bad (logs in $LOG/)"
        say "  job $id:$states"
    done
}

# --- 2. the collection: an array of shards and a dependent merge (docs/cluster.md) --------------
cat > "$JOBS/collect.sbatch" <<EOF
#!/bin/bash
#SBATCH --job-name=glad-collect --array=0-$((COLLECT_SHARDS - 1)) --cpus-per-task=$CPT --time=01:00:00
#SBATCH --output=$LOG/collect-%A_%a.out
"$BIN/glad-collect" ${COLLECT_ARGS[*]} --shard \${SLURM_ARRAY_TASK_ID}/$COLLECT_SHARDS --threads $CPT --resume --quiet \\
    --out "$OUT/x.shard-\${SLURM_ARRAY_TASK_ID}.h5"
EOF
cat > "$JOBS/collect-merge.sbatch" <<EOF
#!/bin/bash
#SBATCH --job-name=glad-collect-merge --output=$LOG/collect-merge-%j.out
set -e
"$BIN/glad-collect" merge --out "$OUT/merged.h5" "$OUT"/x.shard-*.h5
"$BIN/glad-collect" stats "$OUT/merged.h5"
EOF
t=$(now)
say "collection: sbatch an array of $COLLECT_SHARDS shards (${COLLECT_ARGS[*]}) and a merge after it"
A=$(sbatch --parsable "$JOBS/collect.sbatch") || die "sbatch of the collection array failed"
M=$(sbatch --parsable --dependency=afterok:"$A" "$JOBS/collect-merge.sbatch") || die "sbatch of the merge failed"
wait_jobs "$A" "$M"
T_COLLECT_SLURM=$(since "$t")
[ -s "$OUT/merged.h5" ] || die "the merge job wrote no $OUT/merged.h5"
t=$(now)
"$BIN/glad-collect" "${COLLECT_ARGS[@]}" --quiet --out "$OUT/single.h5" > "$LOG/collect-single.out" 2>&1 \
    || die "the single collection failed (see $LOG/collect-single.out)"
T_COLLECT_SINGLE=$(since "$t")
if cmp "$OUT/merged.h5" "$OUT/single.h5"; then
    COLLECT_OK=1; say "collection: merged.h5 and single.h5 are byte-identical ($(stat -c %s "$OUT/single.h5") bytes)"
else
    COLLECT_OK=0; say "collection: merged.h5 and single.h5 DIFFER"
fi

# --- 3. the full simulation: an array of shards and a dependent merge-full ----------------------
cat > "$JOBS/full.sbatch" <<EOF
#!/bin/bash
#SBATCH --job-name=glad-sim-full --array=0-$((FULL_SHARDS - 1)) --cpus-per-task=$CPT --time=00:30:00
#SBATCH --output=$LOG/full-%A_%a.out
"$BIN/glad" sim full ${FULL_ARGS[*]} --shard \${SLURM_ARRAY_TASK_ID}/$FULL_SHARDS \\
    --shard-out "$OUT/full.shard-\${SLURM_ARRAY_TASK_ID}.json"
EOF
cat > "$JOBS/full-merge.sbatch" <<EOF
#!/bin/bash
#SBATCH --job-name=glad-sim-merge-full --output=$LOG/full-merge-%j.out
set -e
"$BIN/glad" sim merge-full "$OUT"/full.shard-*.json > "$OUT/full.merged.txt"
"$BIN/glad" sim merge-full "$OUT"/full.shard-*.json --json > "$OUT/full.merged.json"
EOF
t=$(now)
say "full simulation: sbatch an array of $FULL_SHARDS shards (${FULL_ARGS[*]}) and a merge-full after it"
A=$(sbatch --parsable "$JOBS/full.sbatch") || die "sbatch of the simulation array failed"
M=$(sbatch --parsable --dependency=afterok:"$A" "$JOBS/full-merge.sbatch") || die "sbatch of merge-full failed"
wait_jobs "$A" "$M"
T_FULL_SLURM=$(since "$t")
t=$(now)
"$BIN/glad" sim full "${FULL_ARGS[@]}" --json > "$OUT/full.single.json" 2> "$LOG/full-single.err" \
    || die "the single full simulation failed (see $LOG/full-single.err)"
"$BIN/glad" sim full "${FULL_ARGS[@]}" > "$OUT/full.single.txt" 2>> "$LOG/full-single.err" \
    || die "the single full simulation failed (see $LOG/full-single.err)"
T_FULL_SINGLE=$(since "$t")

# JSON: merge-full's must have every key of the single run's, and each, timing fields (seconds,
# trials_per_s, renderer) aside, equal; the results (Table I, paired comparisons included) must be
# there.
TIMING='walk(if type == "object" then del(.seconds, .trials_per_s, .renderer) else . end)'
jq -S "$TIMING" "$OUT/full.single.json" > "$OUT/full.single.norm.json"
jq -S "$TIMING" "$OUT/full.merged.json" > "$OUT/full.merged.norm.json"
ONLY_SINGLE=$(jq -r -n --slurpfile a "$OUT/full.single.norm.json" --slurpfile b "$OUT/full.merged.norm.json" \
    '($a[0] | keys) - ($b[0] | keys) | join(", ")')
ONLY_MERGED=$(jq -r -n --slurpfile a "$OUT/full.single.norm.json" --slurpfile b "$OUT/full.merged.norm.json" \
    '($b[0] | keys) - ($a[0] | keys) | join(", ")')
COMMON='. as $x | $other[0] as $o | [keys[] | select(. as $k | $o | has($k))] as $ks | $x | with_entries(select(.key as $k | $ks | index($k)))'
jq -S --slurpfile other "$OUT/full.merged.norm.json" "$COMMON" "$OUT/full.single.norm.json" > "$OUT/full.single.common.json"
jq -S --slurpfile other "$OUT/full.single.norm.json" "$COMMON" "$OUT/full.merged.norm.json" > "$OUT/full.merged.common.json"
NRESULTS=$(jq '.results | length' "$OUT/full.merged.common.json")
# Text: the table as printed, less the run time at the end of its heading line.
strip_time() { sed -E '/^full simulation on /s/, [0-9.]+ s$//' "$1"; }
strip_time "$OUT/full.single.txt" > "$OUT/full.single.norm.txt"
strip_time "$OUT/full.merged.txt" > "$OUT/full.merged.norm.txt"
FULL_OK=1
if [ "$NRESULTS" -gt 0 ] && cmp -s "$OUT/full.single.common.json" "$OUT/full.merged.common.json"; then
    say "full simulation: merge-full --json equals the single run's ($NRESULTS methods; timing fields aside)"
else
    FULL_OK=0; say "full simulation: merge-full --json DIFFERS from the single run's:"
    diff "$OUT/full.single.common.json" "$OUT/full.merged.common.json" | head -40 || true
fi
if [ -n "$ONLY_SINGLE" ]; then
    FULL_OK=0; say "full simulation: merge-full --json LACKS keys of the single run's: $ONLY_SINGLE"
fi
[ -z "$ONLY_MERGED" ] || say "  (only in merge-full, not compared: $ONLY_MERGED)"
if cmp -s "$OUT/full.single.norm.txt" "$OUT/full.merged.norm.txt"; then
    say "full simulation: merge-full's table equals the single run's ($(wc -l < "$OUT/full.single.norm.txt") lines; run time aside)"
else
    FULL_OK=0; say "full simulation: merge-full's table DIFFERS from the single run's:"
    diff "$OUT/full.single.norm.txt" "$OUT/full.merged.norm.txt" | head -40 || true
fi

# --- 4. report ----------------------------------------------------------------------------------
echo
echo "SLURM check on $HOST ($(sinfo -V), $NPROC CPUs, $CPT per task), binaries from $BIN"
printf '  %-52s %8s   %s\n' \
    "collection, $COLLECT_SHARDS shards + merge (SLURM)" "${T_COLLECT_SLURM} s" "single run ${T_COLLECT_SINGLE} s" \
    "full simulation, $FULL_SHARDS shards + merge-full (SLURM)" "${T_FULL_SLURM} s" "single run ${T_FULL_SINGLE} s"
echo "  collection byte-identical:        $([ $COLLECT_OK -eq 1 ] && echo yes || echo NO)"
echo "  full simulation table identical:  $([ $FULL_OK -eq 1 ] && echo yes || echo NO)"
echo "  total $(since "$T0") s; outputs in ${OUT#"$ROOT"/}, job logs in ${LOG#"$ROOT"/}"
if [ $COLLECT_OK -eq 1 ] && [ $FULL_OK -eq 1 ]; then
    echo "PASS"
    exit 0
fi
echo "FAIL"
exit 1
