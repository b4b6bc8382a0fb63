# Shared by scripts/test-slurm.sh, scripts/test-kubernetes.sh and scripts/bench-shards.sh
# (sourced, not run): the judge binary, a test batch of entries, the unsharded reference and
# the byte-for-byte comparison of two output folders.

# The armbench binary: $ARMBENCH if set, else target/release/armbench, built (once, cargo skips
# an up-to-date build) by this function. Sets $armbench.
shards_build_judge() {
    if [ -n "${ARMBENCH:-}" ]; then
        armbench="$ARMBENCH"
    else
        cargo build --release --quiet -p armbench --bin armbench
        armbench="$root/target/release/armbench"
    fi
    [ -x "$armbench" ] || { echo "$0: no judge at $armbench" >&2; exit 1; }
}

# shards_make_entries DIR COUNT: COUNT entry folders in DIR (emptied first): the example PID in
# WAT (sample-controllers/pid-wat/pid.wat) with other proportional and derivative gains, one
# folder whose name is not a plain id (its id gets a hash suffix), one module that does not
# compile (not judged: it is on the leaderboard with its reason) and one manifest that is refused.
shards_make_entries() {
    local dir="$1" count="$2" wat="$root/sample-controllers/pid-wat/pid.wat"
    rm -rf "$dir"
    mkdir -p "$dir"
    local i kp kd folder
    for ((i = 0; i < count - 2; i++)); do
        kp=$(awk -v i="$i" 'BEGIN { printf "%.2f", 10 + (i % 7) * 0.5 }')
        kd=$(awk -v i="$i" 'BEGIN { printf "%.3f", 0.9 + int(i / 7) * 0.15 + (i % 3) * 0.01 }')
        folder=$(printf 'pid-%02d' "$i")
        [ "$i" -eq 3 ] && folder="PID mit Ümlaut 03"
        mkdir -p "$dir/$folder"
        sed -e "s/(f64.const 12)/(f64.const $kp)/" -e "s/(f64.const 1.2)/(f64.const $kd)/" "$wat" > "$dir/$folder/pid.wat"
        printf '{"name": "PID kp %s kd %s", "team": "team %d", "r1": "pid.wat"}\n' "$kp" "$kd" "$((i % 5))" \
            > "$dir/$folder/entry.json"
    done
    mkdir -p "$dir/broken-module" "$dir/bad-manifest"
    printf '(module' > "$dir/broken-module/m.wat"
    printf '{"name": "broken module", "team": "team 9", "r1": "m.wat"}\n' > "$dir/broken-module/entry.json"
    printf '{"name": "bad manifest", "r1": "m.wat", "unknown_field": 1}\n' > "$dir/bad-manifest/entry.json"
}

# shards_same A B: the two output folders have byte-identical leaderboards, results and traces
# (every entry the leaderboard names); prints the differences and fails otherwise.
shards_same() {
    local a="$1" b="$2" f bad=0
    if ! diff <(cd "$a" && ls results traces) <(cd "$b" && ls results traces) >&2; then
        echo "$0: $a and $b hold different result or traces files" >&2
        return 1
    fi
    if ! cmp -s "$a/leaderboard.json" "$b/leaderboard.json"; then
        echo "$0: $a/leaderboard.json and $b/leaderboard.json differ:" >&2
        diff "$a/leaderboard.json" "$b/leaderboard.json" | head -20 >&2 || true
        return 1
    fi
    for f in "$a"/results/*.json "$a"/traces/*.json; do
        [ -e "$f" ] || continue
        f="${f#"$a"/}"
        if ! cmp -s "$a/$f" "$b/$f"; then
            echo "$0: $f differs between $a and $b" >&2
            bad=1
        fi
    done
    return "$bad"
}
