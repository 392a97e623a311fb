#!/usr/bin/env bash
# Sweeps on a real Slurm: starts a one-node cluster on this machine (Debian's slurm-wlm and munge,
# installed when missing; its own munged, slurmctld and slurmd, configured in a temporary folder,
# on free ports) and runs the 4-point sweep tests/data/slurm/sweep.toml with
# `flocdem sweep --slurm --submit`, then checks:
#   1. the cluster's MaxArraySize (3 here) read from `scontrol show config` splits the 4 points
#      into two arrays (points 0-2, then point 3 at offset 3), which Slurm accepts and runs;
#   2. the combine job runs after both and its sweep.csv (and final_aggregates.csv and every
#      point's timeseries.csv) equals byte for byte what `flocdem sweep --jobs 2` writes;
#   3. resubmitted with one point's folder removed, only that point runs (one array, offset 2),
#      the finished points' files are left alone, and sweep.csv is the same again;
#   4. resubmitted with every point finished, only the combine job is written and submitted;
#   5. when a point's task fails, Slurm cancels the combine job (its dependency can never be met).
# Shuts the daemons down at the end, also on failure (printing the jobs' logs).
# Usage: tools/slurm_test.sh [FLOCDEM]   (default: target/release/flocdem). Needs root.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
flocdem=$(realpath "${1:-target/release/flocdem}")
sweep=$root/tests/data/slurm/sweep.toml
started=$(date +%s)
timeout_s=900

say() { echo "slurm test: $*"; }
fail() { echo "slurm test: FAILED: $*" >&2; exit 1; }

test -x "$flocdem" || fail "$flocdem is not an executable (build it with cargo build --release)"
[ "$(id -u)" = 0 ] || fail "needs root (it installs packages and starts munged as the munge user)"

if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v sbatch >/dev/null || ! command -v munged >/dev/null; then
    say "installing slurm-wlm and munge"
    export DEBIAN_FRONTEND=noninteractive
    apt-get install -y -qq --no-install-recommends slurm-wlm munge >/dev/null 2>&1 \
        || { apt-get update -qq && apt-get install -y -qq --no-install-recommends slurm-wlm munge >/dev/null; }
fi

work=$(mktemp -d /tmp/flocdem_slurm_test.XXXXXX)
chmod 755 "$work"
mkdir -p "$work/munge" "$work/state" "$work/spool" "$work/log"
chown munge:munge "$work/munge"
chmod 755 "$work/munge"  # munged wants its socket folder open to all (execute)
export SLURM_CONF=$work/slurm.conf

shutdown() {
    local status=$?
    set +e
    if [ "$status" != 0 ]; then
        for log in "$work"/out_slurm/slurm/*.log "$work"/log/*.log; do
            [ -f "$log" ] && { echo "----- $log"; tail -n 40 "$log"; }
        done
        squeue 2>/dev/null
    fi
    [ -f "$work/slurmctld.pid" ] && timeout 10 scancel --user=root 2>/dev/null
    for pidfile in "$work/slurmd.pid" "$work/slurmctld.pid" "$work/munge/munged.pid"; do
        [ -f "$pidfile" ] && kill "$(cat "$pidfile")" 2>/dev/null
    done
    sleep 1
    rm -rf "$work"
    exit "$status"
}
trap shutdown EXIT

# A private munged: its own key (a copy of the system's, or a new one), socket and logs.
if [ -f /etc/munge/munge.key ]; then
    cp /etc/munge/munge.key "$work/munge/munge.key"
else
    dd if=/dev/urandom of="$work/munge/munge.key" bs=1024 count=1 2>/dev/null
fi
chown munge:munge "$work/munge/munge.key"
chmod 400 "$work/munge/munge.key"
runuser -u munge -- munged --socket="$work/munge/munge.socket" --key-file="$work/munge/munge.key" \
    --pid-file="$work/munge/munged.pid" --log-file="$work/munge/munged.log" --seed-file="$work/munge/munged.seed"

# Two free TCP ports for slurmctld and slurmd.
free_port() {
    local port
    while :; do
        port=$((20000 + RANDOM % 20000))
        (exec 3<>"/dev/tcp/127.0.0.1/$port") 2>/dev/null || { echo "$port"; return; }
    done
}
ctld_port=$(free_port)
slurmd_port=$(free_port)
[ "$ctld_port" != "$slurmd_port" ] || slurmd_port=$((ctld_port + 1))

cat >"$SLURM_CONF" <<EOF
ClusterName=flocdem_test
SlurmctldHost=localhost
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$work/munge/munge.socket
CredType=cred/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerParameters=sched_interval=2,bf_interval=2
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
ReturnToService=2
MaxArraySize=3
NodeName=localhost CPUs=$(nproc) State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES State=UP MaxTime=INFINITE
EOF
slurmctld
slurmd -N localhost
for _ in $(seq 30); do
    sinfo -h -o %T 2>/dev/null | grep -q idle && break
    sleep 1
done
sinfo -h -o %T | grep -q idle || fail "the node did not come up: $(sinfo 2>&1)"
say "one-node cluster up in $(( $(date +%s) - started )) s (slurmctld port $ctld_port, MaxArraySize $(scontrol show config | sed -n 's/^MaxArraySize *= *//p'))"

# Submits the sweep into $1 (--slurm --submit, printing flocdem's lines into $1.submitted) and waits
# for its combine job to end; fails unless it ended ${2:-COMPLETED}.
submit_and_wait() {
    local out=$1 expected=${2:-COMPLETED} combine state reason
    "$flocdem" sweep "$sweep" --out "$out" --slurm --submit --time 10 >"$out.submitted"
    cat "$out.submitted"
    combine=$(sed -n 's/^submitted .*combine\.sbatch: job \([0-9]*\)$/\1/p' "$out.submitted")
    [ -n "$combine" ] || fail "no combine job among: $(cat "$out.submitted")"
    while :; do
        state=$(scontrol -o show job "$combine" | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p')
        reason=$(scontrol -o show job "$combine" | sed -n 's/.* Reason=\([^ ]*\).*/\1/p')
        case "$state" in
            PENDING | RUNNING | CONFIGURING | COMPLETING) ;;
            "$expected") return 0 ;;
            *) fail "combine job $combine ended $state ($reason), expected $expected" ;;
        esac
        [ $(( $(date +%s) - started )) -lt $timeout_s ] || fail "timed out after $timeout_s s waiting for job $combine ($state, $reason)"
        sleep 1
    done
}

out_slurm=$work/out_slurm
out_local=$work/out_local

# 1 and 2: two arrays below MaxArraySize 3, then the combine job; the same files as --jobs 2.
submit_and_wait "$out_slurm"
grep -q '^#SBATCH --array=0-2$' "$out_slurm/slurm/array_0.sbatch" || fail "array_0 is not points 0-2: $(grep array= "$out_slurm/slurm/array_0.sbatch")"
grep -q '^#SBATCH --array=0$' "$out_slurm/slurm/array_1.sbatch" && grep -q '^point=\$((3 + SLURM_ARRAY_TASK_ID))$' "$out_slurm/slurm/array_1.sbatch" \
    || fail "array_1 is not point 3 at offset 3"
[ "$(grep -c '^submitted ' "$out_slurm.submitted")" = 3 ] || fail "expected two arrays and the combine job"
"$flocdem" sweep "$sweep" --out "$out_local" --jobs 2 --quiet
cmp "$out_slurm/sweep.csv" "$out_local/sweep.csv" || fail "sweep.csv differs from --jobs 2's"
cmp "$out_slurm/final_aggregates.csv" "$out_local/final_aggregates.csv" || fail "final_aggregates.csv differs from --jobs 2's"
for k in 0 1 2 3; do
    cmp "$out_slurm/p00$k/timeseries.csv" "$out_local/p00$k/timeseries.csv" || fail "point $k's timeseries.csv differs"
done
rows=$(tail -n +2 "$out_slurm/sweep.csv" | cut -d, -f5 | sort | uniq -c | tr -s ' ')
[ "$rows" = " 4 finished" ] || fail "sweep.csv: expected 4 finished points, got $rows"
say "sweep.csv of the Slurm arrays equals --jobs 2's byte for byte ($(( $(date +%s) - started )) s)"

# 3: point 2's folder removed: only point 2 is resubmitted, the others stay as they are.
before=$(stat -c %y "$out_slurm"/p00{0,1,3}/summary.json)
rm -rf "$out_slurm/p002"
submit_and_wait "$out_slurm"
[ "$(grep -c '^submitted ' "$out_slurm.submitted")" = 2 ] || fail "expected one array and the combine job"
grep -q '^#SBATCH --array=0$' "$out_slurm/slurm/array_0.sbatch" && grep -q '^point=\$((2 + SLURM_ARRAY_TASK_ID))$' "$out_slurm/slurm/array_0.sbatch" \
    || fail "the resubmitted array is not point 2"
[ ! -e "$out_slurm/slurm/array_1.sbatch" ] || fail "the earlier array_1.sbatch was left beside the new split"
[ "$(stat -c %y "$out_slurm"/p00{0,1,3}/summary.json)" = "$before" ] || fail "finished points were run again"
cmp "$out_slurm/sweep.csv" "$out_local/sweep.csv" || fail "sweep.csv differs from --jobs 2's after the resubmission"
say "resubmission ran point 2 alone; sweep.csv the same ($(( $(date +%s) - started )) s)"

# 4: everything finished: the combine job alone.
submit_and_wait "$out_slurm"
[ "$(grep -c '^submitted ' "$out_slurm.submitted")" = 1 ] || fail "expected the combine job alone"
[ ! -e "$out_slurm/slurm/array_0.sbatch" ] || fail "an array was written with every point finished"
cmp "$out_slurm/sweep.csv" "$out_local/sweep.csv" || fail "sweep.csv differs after the combine-only resubmission"
say "every point finished: the combine job alone"

# 5: a point whose task fails (its folder's lock held here, so the task exits 2): Slurm cancels
# the combine job, whose dependency can never be met.
rm -rf "$out_slurm/p003"
mkdir -p "$out_slurm/p003"
exec 9>"$out_slurm/p003/.flocdem.lock"
flock -n 9 || fail "could not take point 3's lock"
submit_and_wait "$out_slurm" CANCELLED
grep -q 'in use by another flocdem run' "$out_slurm/slurm/array_0_0.log" || fail "point 3's log does not say why it failed"
flock -u 9
exec 9>&-
say "a failed point: the combine job cancelled"

say "passed in $(( $(date +%s) - started )) s"
