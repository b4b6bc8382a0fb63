"""best.json's controller with its estimator told the clipped torque, the clip lowered to
8.25 Nm, and then reshaped by CMA-ES on K_total averaged over other noise seeds.

best.json clips its torque at 9.5 Nm, but the clip is a plain one: the controller's state moves
as if the unclipped torque had been applied, so while the clip acts its estimate of the plant
drifts from the plant, and below about 8.5 Nm some M1/M2 models no longer settle in time. The
controller document can tell the state the clipped torque (`anti_windup_gain` L: with
δ = u_clipped - u_raw, x' = A x + B y + L δ). The controller is an observer-based one (tuned.json's
LQG, reshaped), and its estimate's torque input is the column G = [gu; 0] of the design model
(`lqg.design_model`): with L = G the estimator predicts the plant with the torque that was
applied, which is what it would do had it been designed with the clip in view. Here L is that
column brought to best.json's modal coordinates, times a scale the search may move.

With the estimator kept honest, the clip can be lowered, and T_MAX (the reply to the 5 Nm tool
pulse while the gear is soft, the largest single cost) falls with it on every model. With
best.json's controller and L = G, clips of 9.5, 9, 8.75, 8.25 and 7.75 Nm score 127.09, 126.04,
125.52, 124.92 and 126.16 (all valid; best.json's plain 9.5 Nm clip scores 128.82, and without
the anti-windup 8.25 Nm misses M1 #7's settling); 7 Nm is still valid (138.0) and 6.75 Nm is
not (M2 #7 no longer settles). OUTPUT_LIMIT_NM is the best of those, 1.25 Nm above the last
valid clip tried.

Then CMA-ES (as best.py: every complex pole pair's log(1 - |z|) and log(arg z), every modal C
entry and D, now relative to best.json's, and the log of L's scale, from START_GAIN_SCALE), each
generation judged together with `armbench.judge_many`; candidates are screened and penalised as
in tuned.py, and a candidate's score is its K_total averaged over SEARCH_SEEDS, noise
realisations other than the benchmark's (see there why). The anti-windup changes nothing while
the clip does not act, so the frozen-slope screen is best.py's, with the clipped controller
asked to be stable by itself besides.

    python windup.py                # the search that gave the committed windup.json, then the report
    python windup.py --budget 12    # one generation: what CI runs
"""

from __future__ import annotations

import argparse
import json
import pathlib

import numpy as np
import scipy.linalg
import scipy.optimize

import best
import gallery as g
import lqg
import tuned

armbench = g.armbench

# The torque the controller never asks beyond (see the docstring for the choice).
OUTPUT_LIMIT_NM = 8.25
# L's scale the search starts from, relative to G: with best.json's controller and the 8.25 Nm
# clip, 1.0, 1.1, 1.2, 1.3 and 1.38 score 124.92, 124.85, 124.79, 124.74 and 124.81, and over
# the audit's eight other noise seeds 125.00, 124.95, 124.92, 124.86 and 124.81 on average;
# beyond 1.38 the clipped controller is itself unstable (above).
START_GAIN_SCALE = 1.3
# The noise realisations the search scores candidates on: never the benchmark's own (2004), and
# none of the audit's (derived from its key). Scored on the benchmark's seed, as best.py is,
# the search chose noise: its best candidate scored 124.67 there but 125.04 on average over the
# audit's eight other seeds, against 124.74 and 124.86 for its start.
SEARCH_SEEDS = (1, 2, 3, 4)


def tuned_added_damping() -> float:
    """The added modal damping tuned.json was designed with (tuned.py keeps only the document).

    The LQG's A_k is [[phi m, 0], [0, 1]] + G C_k with m = I - l cy, and cy picks the delay
    state (the last of phi's), so m changes only that column: in every other column
    A_k - G C_k is the design model's phi itself. The damping is the one whose design model
    makes that hold; it is found to the precision of the document's numbers."""
    ss = json.loads((g.HERE / "tuned.json").read_text())["state_space"]
    ak, ck = np.asarray(ss["a"]), np.asarray(ss["c"])

    def residual(damping: float) -> float:
        phi, gu, _, _, _ = lqg.design_model(damping)
        n = phi.shape[0]
        return float(np.linalg.norm(ak[:n, :n - 1] - gu @ ck[None, :n - 1] - phi[:, :n - 1]))

    grid = np.arange(0.01, tuned.MAX_ADDED_DAMPING, 0.005)
    start = grid[int(np.argmin([residual(d) for d in grid]))]
    found = scipy.optimize.minimize_scalar(residual, bounds=(start - 0.005, start + 0.005), method="bounded",
                                           options={"xatol": 1e-12})
    if found.fun > 1e-6:
        raise SystemExit(f"windup: tuned.json is not lqg.py's structure (residual {found.fun:.3g})")
    return float(found.x)


def base():
    """best.json's (A, B, C, D) (already in the real modal form of best.py, with tuned.json's pole
    pairs), its pole pairs, and the estimator's torque column G in those coordinates."""
    ss = json.loads((g.HERE / "tuned.json").read_text())["state_space"]
    # best.py's modal coordinates: x_modal = V^-1 x, with V from tuned.json's eigenvectors.
    a = np.asarray(ss["a"])
    lam, v = np.linalg.eig(a)
    order = np.argsort(-np.abs(np.angle(lam)))
    _, v_r = scipy.linalg.cdf2rdf(lam[order], v[:, order])
    pairs = best.modal((ss["a"], ss["b"], ss["c"], ss["d"]))[4]
    _, gu, _, _, _ = lqg.design_model(tuned_added_damping())
    column = np.linalg.solve(v_r, np.vstack([gu, [[0.0]]])).ravel()  # the integral state gets no torque
    sb = json.loads((g.HERE / "best.json").read_text())["state_space"]
    am = np.asarray(sb["a"], dtype=float)
    bm = np.asarray(sb["b"], dtype=float).reshape(-1, 1)
    if np.abs(bm.ravel() - np.linalg.solve(v_r, np.asarray(ss["b"]))).max() > 1e-9 * np.abs(bm).max():
        raise SystemExit("windup: best.json is not in tuned.json's modal coordinates")
    cm = np.asarray(sb["c"], dtype=float).reshape(1, -1)
    d = np.atleast_2d(float(sb["d"]))
    return (am, bm, cm, d, pairs), column


def saturated_radius(k, gain) -> float:
    """The spectral radius of the controller while the clip holds, the integrator's pole left out.

    Clipped, u no longer depends on the state: x' = (A - L C) x + (B - L D) y + L u_clip. With
    L = G, A - L C is the estimator's own error dynamics next to the integrator (the integral of
    y, which the torque does not drive, so G is 0 there and its pole stays at 1): stable (0.985
    for best.json's controller). A larger L is not: at 1.45 G the clipped controller has a pole
    at |z| = 1.017 and M2 #4 no longer settles."""
    a, _, c, _ = (np.atleast_2d(np.asarray(m, dtype=float)) for m in k)
    poles = np.linalg.eigvals(a - np.outer(gain, c))
    integrator = int(np.argmin(abs(poles - 1.0)))
    return float(max(abs(np.delete(poles, integrator))))


def dimension(b) -> int:
    """best.py's search variables, and the logarithm of L's scale."""
    return best.dimension(b) + 1


def candidate(theta: np.ndarray, b, column):
    """The (A, B, C, D) and the anti-windup gain L of the search variables theta (all zero:
    best.json's controller with L = G; the search starts at L = START_GAIN_SCALE G)."""
    return best.candidate(theta[:-1], b), column * np.exp(theta[-1])


def too_slow(k, gain) -> float:
    """How much too slowly the candidate's slowest frozen-slope loop decays (as in best.py), or
    how far the clipped controller is from being stable by itself; 0 when neither."""
    radius = g.worst_radius(k)[0]
    excess = radius - g.DECAY_RADIUS + 1e-12 if radius >= g.DECAY_RADIUS else 0.0
    clipped = saturated_radius(k, gain)
    return max(excess, clipped - 1.0 + 1e-12 if clipped >= 1.0 else 0.0)


def make(k, gain):
    """The judge's controller: (A, B, C, D) from y, the torque clipped, the state told the clip."""
    return armbench.Controller.state_space(*k, input="y", output_limits=(-OUTPUT_LIMIT_NM, OUTPUT_LIMIT_NM),
                                           anti_windup_gain=gain)


def search(budget: int, seed: int, popsize: int, sigma: float, checkpoint=None):
    import cma

    b, column = base()
    x0 = np.zeros(dimension(b))
    x0[-1] = np.log(START_GAIN_SCALE)
    es = cma.CMAEvolutionStrategy(x0, sigma, {"seed": seed, "popsize": popsize, "maxfevals": budget, "verbose": -9})
    def scores(ctrls):
        """Each candidate's objective (tuned.py's) averaged over SEARCH_SEEDS."""
        runs = [armbench.judge_many(ctrls, noise=True, seed=s, margins=False) for s in SEARCH_SEEDS]
        return [float(np.mean([tuned.objective(r) for r in rs])) for rs in zip(*runs)]

    # The start itself is judged first: the search returns nothing worse than best.json with its L.
    best_x, best_f = x0, scores([make(*candidate(x0, b, column))])[0]
    print(f"  start (best.json, L = {START_GAIN_SCALE} G, clip {OUTPUT_LIMIT_NM} Nm): {best_f:.3f} "
          f"(mean K_total over seeds {', '.join(map(str, SEARCH_SEEDS))})", flush=True)
    while not es.stop():
        xs = es.ask()
        cands = [candidate(np.asarray(x), b, column) for x in xs]
        slow = [too_slow(*c) for c in cands]
        judged = [i for i, s in enumerate(slow) if s == 0.0]
        fs = [tuned.SLOW_LOOP_PENALTY + 1e5 * s for s in slow]
        for i, f in zip(judged, scores([make(*cands[i]) for i in judged])):
            fs[i] = f
        es.tell(xs, fs)
        i = int(np.argmin(fs))
        if fs[i] < best_f:
            best_x, best_f = np.array(xs[i]), fs[i]
            if checkpoint is not None:
                checkpoint(*candidate(best_x, b, column), best_f)
        print(f"  {es.countevals:5d} evaluations: best {best_f:.3f}, this generation {min(fs):.3f}", flush=True)
    k, gain = candidate(best_x, b, column)
    print(f"  L = {np.exp(best_x[-1]):.4f} G; clipped controller's radius {saturated_radius(k, gain):.4f}")
    return k, gain, best_f


def clip_report(ctrl) -> None:
    """Where the clip acts: per run (noise on), the time at the clip, in how many spells, the
    longest, and the torque's sample-to-sample change (RMS and largest); the runs that never
    reach the clip are named together at the end."""
    never = []
    for run in armbench.models():
        _, _, u, *_ = armbench.simulate(ctrl, run=run, noise=True)  # t, y, u, …
        u = np.asarray(u)
        at = np.abs(u) >= OUTPUT_LIMIT_NM - 1e-12
        if not at.any():
            never.append(run)
            continue
        edges = np.diff(np.concatenate([[0], at.astype(int), [0]]))
        spells = np.flatnonzero(edges == -1) - np.flatnonzero(edges == 1)
        step = np.diff(u)
        print(f"  {run:>6}: at the {OUTPUT_LIMIT_NM} Nm clip {at.sum() * g.SAMPLE_TIME_S:.4f} s in {len(spells)} spells "
              f"(longest {spells.max() * g.SAMPLE_TIME_S * 1e3:.1f} ms); torque RMS {np.sqrt(np.mean(u**2)):.2f} Nm, "
              f"sample-to-sample change RMS {np.sqrt(np.mean(step**2)):.3f} Nm, largest {np.abs(step).max():.2f} Nm")
    print(f"  never at the clip: {', '.join(never) or 'none'}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--budget", type=int, default=360, help="candidates (default 360)")
    parser.add_argument("--seed", type=int, default=1, help="CMA-ES seed")
    parser.add_argument("--popsize", type=int, default=12)
    parser.add_argument("--sigma", type=float, default=0.005, help="initial step (log units / relative)")
    parser.add_argument("--out", type=pathlib.Path, default=g.HERE / "windup.json")
    args = parser.parse_args()

    def checkpoint(k, gain, f):
        args.out.with_suffix(".partial.json").write_text(make(k, gain).to_json())

    k, gain, _ = search(args.budget, args.seed, args.popsize, args.sigma, checkpoint)
    args.out.with_suffix(".partial.json").unlink(missing_ok=True)
    ctrl = make(k, gain)
    g.publish(ctrl, args.out)
    clip_report(ctrl)


if __name__ == "__main__":
    main()
