#!/usr/bin/env bash
# Runs a sharded armbench batch on Kubernetes: the judge Indexed Job, then (Kubernetes has no
# dependencies between Jobs) the merge Job once every index has completed.
#
#   deploy/kubernetes/run.sh [--namespace NS] [--timeout 2h]
#
# The volume armbench-data must hold the entries at /data/entries (see README.md). Run it again
# after a failure: the Jobs are replaced, every shard reuses what it had judged.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ns=()
timeout=2h
while [ "$#" -gt 0 ]; do
    case "$1" in
        --namespace) ns=(--namespace "$2"); shift 2 ;;
        --timeout) timeout="$2"; shift 2 ;;
        *) echo "run.sh: unknown argument $1" >&2; exit 2 ;;
    esac
done
k() { kubectl "${ns[@]}" "$@"; }

k apply -f "$here/pvc.yaml"
# A Job's pod template cannot be changed in place: a rerun replaces the Jobs.
k delete job armbench-judge armbench-merge --ignore-not-found --wait=true
k apply -f "$here/judge-job.yaml"
echo "run.sh: waiting for the judge Job (every index complete, at most $timeout)"
if ! k wait --for=condition=Complete job/armbench-judge --timeout="$timeout"; then
    k get pods -l app.kubernetes.io/component=judge
    echo "run.sh: the judge Job did not complete; see \`kubectl logs\` of its pods, then run this again (shards resume)" >&2
    exit 1
fi
k apply -f "$here/merge-job.yaml"
if ! k wait --for=condition=Complete job/armbench-merge --timeout="$timeout"; then
    k logs job/armbench-merge || true
    echo "run.sh: the merge Job failed (its log above names the shard or entry)" >&2
    exit 1
fi
k logs job/armbench-merge
echo "run.sh: merged; leaderboard.json and site/ are in /data/out on the volume armbench-data"
