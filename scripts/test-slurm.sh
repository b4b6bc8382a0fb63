#!/usr/bin/env bash
# The Slurm deployment (deploy/slurm/) tested on a real single-node Slurm: Debian's slurm-wlm
# and munge (installed when missing), configured for localhost under target/slurm-test and
# started here; a 4-shard job array over a test batch of 22 entries with the merge job depending
# on it, submitted by deploy/slurm/submit.sh; the merged leaderboard, results and traces
# compared byte for byte with one unsharded `armbench batch` of the same entries. The daemons
# are stopped at the end (and any this script left running before, by their pid files).
#
# Needs root (to install the packages and run slurmd). Usage: scripts/test-slurm.sh
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
# shellcheck source=scripts/shard-test-lib.sh
source "$root/scripts/shard-test-lib.sh"
start=$SECONDS
shards=4
entries_count=22
work="$root/target/slurm-test"
say() { echo "test-slurm: $*"; }

if [ "$(id -u)" -ne 0 ]; then
    echo "test-slurm: needs root (installs slurm-wlm and munge, runs slurmd)" >&2
    exit 1
fi
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v sbatch >/dev/null \
    || ! command -v munged >/dev/null; then
    say "installing slurm-wlm and munge"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -q
    apt-get install -y -q --no-install-recommends slurm-wlm munge
fi

# Daemons an earlier run left (killed before its trap ran), by the pids it recorded.
stop_daemons() {
    local f pid jobs
    # Jobs first, so that no job step outlives its slurmd (the test cluster's own jobs only:
    # its own slurm.conf).
    if [ -f "$work/slurm.conf" ] && [ -f "$work/run/slurmctld.pid" ] \
        && kill -0 "$(cat "$work/run/slurmctld.pid" 2>/dev/null || echo 0)" 2>/dev/null; then
        jobs="$(SLURM_CONF="$work/slurm.conf" squeue -h -o %A 2>/dev/null | xargs || true)"
        if [ -n "$jobs" ]; then
            # shellcheck disable=SC2086 # a list of job ids
            SLURM_CONF="$work/slurm.conf" scancel $jobs 2>/dev/null || true
            for _ in $(seq 150); do
                [ -z "$(SLURM_CONF="$work/slurm.conf" squeue -h -o %A 2>/dev/null)" ] && break
                sleep 0.1
            done
        fi
    fi
    for f in "$work"/run/slurmd.pid "$work"/run/slurmctld.pid "$work"/run/munged.pid; do
        [ -f "$f" ] || continue
        pid="$(cat "$f" 2>/dev/null || true)"
        if [ -n "$pid" ] && kill -0 "$pid" 2>/dev/null; then
            kill "$pid" 2>/dev/null || true
            for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
            kill -9 "$pid" 2>/dev/null || true
        fi
        rm -f "$f"
    done
}
stop_daemons
rm -rf "$work"
mkdir -p "$work"/{run,state,spool,log,munge}
chmod 0700 "$work/munge"
trap stop_daemons EXIT

shards_build_judge
say "judge $armbench"
entries="$work/entries"
shards_make_entries "$entries" "$entries_count"

# munge: its own key, socket and files, so that a munged of the machine is left alone.
dd if=/dev/urandom of="$work/munge/munge.key" bs=1024 count=1 status=none
chmod 0400 "$work/munge/munge.key"
socket="$work/munge/munge.socket"
munged --force --key-file="$work/munge/munge.key" --socket="$socket" --pid-file="$work/run/munged.pid" \
    --log-file="$work/log/munged.log" --seed-file="$work/munge/munged.seed"
for _ in $(seq 50); do [ -S "$socket" ] && break; sleep 0.1; done
[ -S "$socket" ] || { cat "$work/log/munged.log" >&2; echo "test-slurm: munged did not start" >&2; exit 1; }

# slurm.conf for this machine: one node, localhost, with what slurmd finds (CPUs, memory).
node="$(slurmd -C | head -1 | sed -e 's/^NodeName=[^ ]*/NodeName=localhost/' -e 's/ UpTime=.*//')"
memory="$(sed -n 's/.*RealMemory=\([0-9]*\).*/\1/p' <<< "$node")"
node="$(sed "s/RealMemory=[0-9]*/RealMemory=$((memory * 9 / 10))/" <<< "$node")"
export SLURM_CONF="$work/slurm.conf"
cat > "$SLURM_CONF" <<CONF
ClusterName=armbench-test
SlurmctldHost=localhost
SlurmctldPort=16817
SlurmdPort=16818
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$socket
CredType=cred/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/run/slurmctld.pid
SlurmdPidFile=$work/run/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
# In a container: no cgroups.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
ReturnToService=2
MinJobAge=600
$node State=UNKNOWN
PartitionName=test Nodes=localhost Default=YES MaxTime=INFINITE State=UP
CONF
say "slurm.conf node: $node"
slurmctld -c
slurmd -N localhost
ready=""
for _ in $(seq 120); do
    state="$(sinfo -h -N -o %T 2>/dev/null | head -1 || true)"
    case "$state" in
        idle) ready=1; break ;;
        down* | drain*) scontrol update NodeName=localhost State=RESUME 2>/dev/null || true ;;
    esac
    sleep 0.5
done
if [ -z "$ready" ]; then
    tail -20 "$work/log/slurmctld.log" "$work/log/slurmd.log" >&2 || true
    echo "test-slurm: the node did not become idle (state: ${state:-none})" >&2
    exit 1
fi
say "slurm up: $(sinfo -h -o '%P %D %T %C')"

# The sharded batch, submitted as an organiser would.
out="$work/out"
submitted=$SECONDS
ARMBENCH="$armbench" "$root/deploy/slurm/submit.sh" --shards "$shards" --sbatch "--cpus-per-task=1" \
    "$entries" "$out" -- --no-noise
read -r array merge < "$out/slurm-jobs.txt"
deadline=$((SECONDS + 600))
while [ -n "$(squeue -h -j "$array,$merge" -o %i 2>/dev/null)" ]; do
    if [ "$SECONDS" -gt "$deadline" ]; then
        squeue >&2 || true
        scancel "$array" "$merge" || true
        echo "test-slurm: the jobs did not finish within 10 minutes" >&2
        exit 1
    fi
    sleep 1
done
sharded_s=$((SECONDS - submitted))
for job in "$array" "$merge"; do
    states="$(scontrol -o show job "$job" | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' | sort | uniq -c | xargs)"
    say "job $job: $states"
    if grep -qv COMPLETED <<< "$(scontrol -o show job "$job" | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p')"; then
        cat "$out"/armbench-*.log >&2 || true
        echo "test-slurm: job $job did not complete" >&2
        exit 1
    fi
done
for ((k = 0; k < shards; k++)); do
    log="$out/armbench-judge-${array}_$k.log"
    grep -q "^batch shard $k/$shards: " "$log" || { cat "$log" >&2; echo "test-slurm: no summary in $log" >&2; exit 1; }
    say "shard $k: $(grep "^batch shard" "$log" | sed 's/; .*//')"
done
say "$(grep '^merge:' "$out/armbench-merge-$merge.log" | sed 's/; leaderboard.*//')"

# The same entries on one machine, unsharded.
"$armbench" batch "$entries" --out "$work/unsharded" --no-noise > "$work/log/unsharded.txt" 2>&1
say "$(grep '^batch:' "$work/log/unsharded.txt" | sed 's/; .*//')"
shards_same "$work/unsharded" "$out"
rows="$(grep -c '"result_file"' "$out/leaderboard.json")"
[ "$rows" -eq "$entries_count" ] || { echo "test-slurm: $rows leaderboard rows, expected $entries_count" >&2; exit 1; }
say "the sharded leaderboard ($rows entries, $shards shards: $sharded_s s from submission to merge) is byte-identical to the unsharded one"
say "passed in $((SECONDS - start)) s"
