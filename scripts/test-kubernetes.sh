#!/usr/bin/env bash
# The Kubernetes deployment (deploy/kubernetes/) tested without a cluster:
#
# 1. every manifest validated against the Kubernetes API schemas of 1.30 and 1.37, strictly
#    (unknown fields refused), by the kubernetes-validate package (PyPI, into a venv under
#    target/), and a manifest with a misspelt field shown to fail that validation;
# 2. the judge Job's pods run here as the Job runs them: for each completion index K the
#    container's env from the manifest (JOB_COMPLETION_INDEX = K from the index annotation, the
#    volume's mount path mapped to a local folder), its command and args with $(VAR) expanded as
#    the kubelet does, all indices at once as parallelism allows; index 0 is first killed
#    half-way and run again, as the Job's per-index retry would;
# 3. the merge Job's command likewise, which builds the site too;
# 4. the merged leaderboard, results and traces compared byte for byte with one unsharded
#    `armbench batch` of the same 22 entries.
#
# Usage: scripts/test-kubernetes.sh
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
# shellcheck source=scripts/shard-test-lib.sh
source "$root/scripts/shard-test-lib.sh"
start=$SECONDS
say() { echo "test-kubernetes: $*"; }
work="$root/target/kubernetes-test"
venv="$root/target/kubernetes-validate-venv"
manifests=(deploy/kubernetes/pvc.yaml deploy/kubernetes/judge-job.yaml deploy/kubernetes/merge-job.yaml)
validate_version=1.37.0 # the package; it ships the schemas of Kubernetes 1.25 to 1.37

if ! "$venv/bin/python" -c "import kubernetes_validate, yaml" 2>/dev/null; then
    if ! python3 -c "import venv, ensurepip" 2>/dev/null; then
        if [ "$(id -u)" -ne 0 ]; then
            echo "test-kubernetes: python3's venv module is missing: install python3-venv, or run as root" >&2
            exit 1
        fi
        say "installing python3-venv"
        export DEBIAN_FRONTEND=noninteractive
        apt-get update -q && apt-get install -y -q --no-install-recommends python3-venv
    fi
    rm -rf "$venv"
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet --disable-pip-version-check "kubernetes-validate==$validate_version" PyYAML
fi

# 1. The schemas.
for k8s in 1.30.0 1.37.0; do
    "$venv/bin/kubernetes-validate" --strict --quiet -k "$k8s" "${manifests[@]}"
    say "manifests valid against Kubernetes $k8s (strict): ${manifests[*]}"
done
"$venv/bin/python" - "$root/deploy/kubernetes/kustomization.yaml" <<'PY'
import os, sys, yaml
path = sys.argv[1]
doc = yaml.safe_load(open(path))
assert doc["kind"] == "Kustomization", doc
for r in doc["resources"]:
    assert os.path.isfile(os.path.join(os.path.dirname(path), r)), f"{path}: no resource {r}"
PY
rm -rf "$work"
mkdir -p "$work"
sed 's/completionMode: Indexed/completionMod: Indexed/' deploy/kubernetes/judge-job.yaml > "$work/misspelt.yaml"
if "$venv/bin/kubernetes-validate" --strict --quiet -k 1.37.0 "$work/misspelt.yaml" >/dev/null 2>&1; then
    echo "test-kubernetes: a misspelt field passed the validation: it checks nothing" >&2
    exit 1
fi
say "a misspelt field (completionMod) is refused"

# 2.-3. The Jobs' commands, here.
shards_build_judge
# The site builder: ARMBENCH_LEADERBOARD if set (scripts/test.sh gives the one its tests built),
# else a release build.
if [ -n "${ARMBENCH_LEADERBOARD:-}" ]; then
    leaderboard_bin="$ARMBENCH_LEADERBOARD"
else
    cargo build --release --quiet -p armbench-leaderboard
    leaderboard_bin="$root/target/release/armbench-leaderboard"
fi
bin="$work/bin" # what the image's PATH holds
mkdir -p "$bin"
ln -sf "$armbench" "$bin/armbench"
ln -sf "$leaderboard_bin" "$bin/armbench-leaderboard"
data="$work/data" # the volume armbench-data
shards_make_entries "$data/entries" 22
"$venv/bin/python" - "$root/deploy/kubernetes" "$data" "$bin" <<'PY'
import os, re, signal, subprocess, sys, time, yaml

manifests, volume, bin_dir = sys.argv[1:4]
INDEX_ANNOTATION = "batch.kubernetes.io/job-completion-index"


def load(name):
    with open(os.path.join(manifests, name)) as f:
        return yaml.safe_load(f)


def expand(text, env):
    """The kubelet's $(VAR) expansion: defined variables only, $$ is a literal $."""
    def one(m):
        if m.group(0) == "$$":
            return "$"
        return env.get(m.group(1), m.group(0))
    return re.sub(r"\$\$|\$\(([A-Za-z_][A-Za-z0-9_]*)\)", one, text)


def pod(job, index):
    """The argv and environment of the Job's container for completion index `index`."""
    spec = job["spec"]["template"]["spec"]
    (container,) = spec["containers"]
    (mount,) = container["volumeMounts"]
    claim = next(v for v in spec["volumes"] if v["name"] == mount["name"])["persistentVolumeClaim"]["claimName"]
    assert claim == "armbench-data", claim
    mount_path = mount["mountPath"].rstrip("/")
    local = lambda v: volume + v[len(mount_path):] if v == mount_path or v.startswith(mount_path + "/") else v
    env = {}
    for var in container.get("env", []):
        if "value" in var:
            env[var["name"]] = expand(local(var["value"]), env)
        else:
            field = var["valueFrom"]["fieldRef"]["fieldPath"]
            assert field == f"metadata.annotations['{INDEX_ANNOTATION}']", field
            assert index is not None, "the completion index outside an Indexed Job"
            env[var["name"]] = str(index)
    if index is not None:
        env.setdefault("JOB_COMPLETION_INDEX", str(index))  # the Job controller adds it too
    argv = [local(expand(a, env)) for a in container.get("command", []) + container.get("args", [])]
    process_env = dict(os.environ, **env, PATH=bin_dir + os.pathsep + os.environ["PATH"])
    return argv, process_env


judge = load("judge-job.yaml")
spec = judge["spec"]
assert spec["completionMode"] == "Indexed", spec
n = spec["completions"]
shards_env = {v["name"]: v.get("value") for v in spec["template"]["spec"]["containers"][0]["env"]}
assert shards_env["SHARDS"] == str(n), f"SHARDS {shards_env['SHARDS']} but completions {n}"
merge = load("merge-job.yaml")
merge_env = {v["name"]: v.get("value") for v in merge["spec"]["template"]["spec"]["containers"][0]["env"]}
assert merge_env["SHARDS"] == str(n), f"the merge Job's SHARDS {merge_env['SHARDS']}, completions {n}"
print(f"test-kubernetes: judge Job: {n} completions, parallelism {spec['parallelism']}; pod 0 runs: "
      + " ".join(pod(judge, 0)[0]), flush=True)

def log(index):
    return open(os.path.join(volume, f"judge-{index}.log"), "ab")

# Index 0 killed half-way (its node went away), to be retried like the others below.
argv, env = pod(judge, 0)
first = subprocess.Popen(argv, env=env, stdout=log(0), stderr=subprocess.STDOUT)
results = os.path.join(volume, "out", "shards", "0", "results")
deadline = time.time() + 120
while not (os.path.isdir(results) and len([f for f in os.listdir(results) if f.endswith(".json")]) >= 2):
    assert first.poll() is None, "index 0 ended before it could be killed"
    assert time.time() < deadline, "index 0 made no progress"
    time.sleep(0.02)
first.send_signal(signal.SIGKILL)
first.wait()
assert not os.path.exists(os.path.join(volume, "out", "shards", "0", "shard.json"))
print(f"test-kubernetes: index 0 killed after {len(os.listdir(results))} results; the Job retries it", flush=True)

started = time.time()
running = {}
pending = list(range(n))
failed = []
while pending or running:
    while pending and len(running) < spec["parallelism"]:
        index = pending.pop(0)
        argv, env = pod(judge, index)
        running[index] = subprocess.Popen(argv, env=env, stdout=log(index), stderr=subprocess.STDOUT)
    for index, p in list(running.items()):
        if p.poll() is not None:
            del running[index]
            if p.returncode != 0:
                failed.append(index)
    time.sleep(0.05)
judged = time.time() - started
for index in range(n):
    with open(os.path.join(volume, f"judge-{index}.log")) as f:
        summary = [line for line in f if line.startswith("batch shard")]
    assert summary, f"index {index}: no summary line"
    print(f"test-kubernetes: index {index}: {summary[-1].split('; ')[0]}", flush=True)
assert not failed, f"indices {failed} failed"
print(f"test-kubernetes: every index complete in {judged:.1f} s", flush=True)

argv, env = pod(merge, None)
done = subprocess.run(argv, env=env, capture_output=True, text=True)
sys.stdout.write("".join(f"test-kubernetes: merge Job: {l}\n" for l in (done.stderr + done.stdout).splitlines()
                         if l.startswith(("merge:", "site", "wrote")) or "error" in l.lower()))
assert done.returncode == 0, f"the merge Job failed:\n{done.stderr}\n{done.stdout}"
PY
out="$data/out"
[ -f "$out/site/index.html" ] || { echo "test-kubernetes: the merge Job built no site" >&2; exit 1; }

# 4. The same entries on one machine.
"$armbench" batch "$data/entries" --out "$work/unsharded" > "$work/unsharded.txt" 2>&1
say "$(grep '^batch:' "$work/unsharded.txt" | sed 's/; .*//')"
shards_same "$work/unsharded" "$out"
rows="$(grep -c '"result_file"' "$out/leaderboard.json")"
say "the Indexed Job's leaderboard ($rows entries) is byte-identical to the unsharded one; site $out/site/index.html"
say "passed in $((SECONDS - start)) s"
