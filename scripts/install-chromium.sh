#!/usr/bin/env bash
# Installs Debian's `chromium` package, which the leaderboard's browser test drives headless
# (leaderboard/tests/it/browser.rs). Idempotent: does nothing but print the version when
# /usr/bin/chromium is already there. Non-interactive, for CI running as root; as another user
# it uses sudo (without a password prompt: `sudo -n`).
#
# Usage: scripts/install-chromium.sh
set -euo pipefail

chromium=/usr/bin/chromium

if [ ! -x "$chromium" ]; then
    if [ "$(id -u)" -eq 0 ]; then
        sudo=()
    elif command -v sudo >/dev/null 2>&1; then
        sudo=(sudo -n)
    else
        echo "error: $chromium is missing and installing it needs root (no sudo found)" >&2
        exit 1
    fi
    command -v apt-get >/dev/null 2>&1 ||
        { echo "error: $chromium is missing and apt-get is not available (not Debian?)" >&2; exit 1; }
    export DEBIAN_FRONTEND=noninteractive
    echo "installing chromium with apt-get..."
    "${sudo[@]}" apt-get update -q
    "${sudo[@]}" apt-get install -y -q --no-install-recommends \
        -o Dpkg::Options::=--force-confdef -o Dpkg::Options::=--force-confold \
        chromium fonts-dejavu-core
    [ -x "$chromium" ] || { echo "error: apt-get installed chromium but $chromium is missing" >&2; exit 1; }
fi

# `--version` needs no display and no profile.
"$chromium" --version
