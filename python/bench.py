"""Speed of the in-process judge against the CLI's process, in alternating pairs (this machine's
speed drifts, so compare within one run and quote medians and ratios).

    python python/bench.py [--pairs 7] [--cli target/release/armbench]

Prints, per figure, the median over the pairs: in-process ``judge`` of a 10-state controller
against ``armbench judge`` of its module as a process; ``judge(noise=False)``; ``judge_many``'s
noise-free evaluations per second (cost-only, as an optimiser calls it).
"""

from __future__ import annotations

import argparse
import os
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

# The installed package, not the source tree beside this script (which lacks the compiled
# module): Python puts the script's folder first on the path.
HERE = pathlib.Path(__file__).resolve().parent
sys.path[:] = [p for p in sys.path if pathlib.Path(p or ".").resolve() != HERE]
sys.path.insert(0, str(HERE / "tests"))

import armbench  # noqa: E402
from conftest import ROOT, lqg_controller  # noqa: E402


def timed(f):
    t = time.perf_counter()
    f()
    return time.perf_counter() - t


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=7)
    parser.add_argument("--cli", default=os.environ.get("ARMBENCH", str(ROOT / "target" / "release" / "armbench")))
    parser.add_argument("--population", type=int, default=16)
    args = parser.parse_args()

    k = lqg_controller(10)
    with tempfile.TemporaryDirectory() as tmp:
        wasm = pathlib.Path(tmp) / "k.wasm"
        k.to_wasm(wasm)
        cli = lambda: subprocess.run([args.cli, "judge", str(wasm), "--json"], check=False, capture_output=True)  # noqa: E731
        in_process = lambda: armbench.judge(k)  # noqa: E731
        pid = armbench.Controller.builtin("pid")
        noise_free = lambda c: lambda: armbench.judge(c, noise=False)  # noqa: E731
        many = lambda c: lambda: armbench.judge_many([c] * args.population, noise=False)  # noqa: E731
        controllers = {"10-state": k, "example PID": pid}

        # Warm-up: the example PID's evaluation is kept per scenario, and the CLI's pages cached.
        in_process(), cli()
        for c in controllers.values():
            noise_free(c)(), many(c)()
        rows = {"cli": [], "judge": []}
        for name in controllers:
            rows[f"noise_free {name}"], rows[f"many {name}"] = [], []
        for _ in range(args.pairs):
            rows["cli"].append(timed(cli))
            rows["judge"].append(timed(in_process))
            for name, c in controllers.items():
                rows[f"noise_free {name}"].append(timed(noise_free(c)))
                rows[f"many {name}"].append(timed(many(c)) / args.population)

    med = {name: statistics.median(v) for name, v in rows.items()}
    ratios = [j / c for j, c in zip(rows["judge"], rows["cli"])]
    print(f"{os.cpu_count()} cores, {args.pairs} pairs, medians:")
    print(f"  armbench judge (process, 10-state module)    {med['cli'] * 1e3:8.1f} ms")
    print(f"  armbench.judge (in-process, same figures)    {med['judge'] * 1e3:8.1f} ms   ratio {statistics.median(ratios):.3f} (target <= 0.5)")
    for name in controllers:
        m = med[f"many {name}"]
        print(f"  armbench.judge(noise=False), {name:<12}   {med[f'noise_free {name}'] * 1e3:8.1f} ms   (target <= 40 ms)")
        print(f"  armbench.judge_many(noise=False), {name:<12} {m * 1e3:5.1f} ms an evaluation, {1 / m:.1f}/s (target >= 40)")


if __name__ == "__main__":
    main()
