"""tuned.json's controller reshaped pole by pole and residue by residue, by CMA-ES on K_total.

tuned.py can only move the LQG's eight design numbers, and every one of them moves all of the
controller at once. Here the controller itself is the search space: tuned.json's (A, B, C, D)
is brought to real modal form (one 2x2 block per complex pole pair, the integrator and the
fast real pole kept as they are), and CMA-ES searches

* for every complex pole pair, the logarithm of 1 - |z| and of its angle arg z (how fast it
  decays and at which frequency it sits), relative to tuned.json's,
* every entry of C in modal form, relative to tuned.json's (two per pole pair: the residue's
  size and phase), and D, relative too.

The integrator (the pole at z = 1) stays where it is, so the steady-state offset stays zero.
The torque is clipped at OUTPUT_LIMIT_NM (below). Candidates are screened and scored as
tuned.py does (every frozen-slope loop of all 23 models must decay as fast as the judge's
stability check asks; a missed requirement costs 1000).

    python best.py                  # the search that gave the committed best.json, then the report
    python best.py --budget 12      # one generation: what CI runs
"""

from __future__ import annotations

import argparse
import pathlib

import numpy as np
import scipy.linalg

import gallery as g
import tuned

armbench = g.armbench

# The torque the controller itself never asks beyond. T_MAX, the peak torque of the reply to
# the 5 Nm tool pulse at t = 0 while the gear is soft, is the largest single cost of tuned.json
# (15.3 Nm on M2, 11.7 on M1, 9.3 on M_nom), and that peak is a brief overshoot: clipped at
# 9.5 Nm, tuned.json itself scores 129.6 instead of 134.7 with every requirement met. Below
# 8.5 Nm some M1/M2 models stop settling within the requirement (the estimator, which does not
# see the clip, drifts from the plant for too long), so 9.5 Nm keeps a 1 Nm margin to that edge.
OUTPUT_LIMIT_NM = 9.5


def modal(k):
    """(A, B, C, D) in real modal form: the pole pairs' 2x2 blocks and the real poles' indices."""
    a, b, c, d = (np.atleast_2d(np.asarray(m, dtype=float)) for m in k)
    b = b.reshape(-1, 1)
    c = c.reshape(1, -1)
    lam, v = np.linalg.eig(a)
    order = np.argsort(-np.abs(np.angle(lam)))
    lam, v = lam[order], v[:, order]
    lam_r, v_r = scipy.linalg.cdf2rdf(lam, v)
    t_inv = np.linalg.inv(v_r)
    am, bm, cm = t_inv @ a @ v_r, t_inv @ b, c @ v_r
    pairs = [i for i in range(len(lam) - 1) if lam[i].imag > 0 and np.isclose(lam[i + 1], np.conj(lam[i]))]
    return am, bm, cm, d, pairs




def base():
    import json

    ss = json.loads((g.HERE / "tuned.json").read_text())["state_space"]
    return modal((ss["a"], ss["b"], ss["c"], ss["d"]))


def dimension(b) -> int:
    am, bm, cm, d, pairs = b
    return 2 * len(pairs) + cm.shape[1] + 1


def candidate(theta: np.ndarray, b):
    """The (A, B, C, D) of the search variables theta (all zero: tuned.json's controller)."""
    am, bm, cm, d, pairs = b
    a = am.copy()
    i = 0
    for p in pairs:
        sigma, omega = am[p, p], am[p, p + 1]
        z = complex(sigma, abs(omega))
        # Move the pole: its distance from the unit circle and its angle.
        r, phi = abs(z), np.angle(z)
        r_new = 1 - (1 - r) * np.exp(theta[i])
        phi_new = phi * np.exp(theta[i + 1])
        z_new = r_new * np.exp(1j * phi_new)
        a[p, p] = a[p + 1, p + 1] = z_new.real
        a[p, p + 1] = np.sign(omega) * z_new.imag
        a[p + 1, p] = -np.sign(omega) * z_new.imag
        i += 2
    n = cm.shape[1]
    c = cm * (1 + theta[i:i + n])
    dd = d * (1 + theta[i + n])
    return a, bm, c, dd


def make(k):
    """The judge's controller: the linear (A, B, C, D) from y, its torque clipped at the limit."""
    return armbench.Controller.state_space(*k, input="y", output_limits=(-OUTPUT_LIMIT_NM, OUTPUT_LIMIT_NM))


def screened(theta: np.ndarray, b):
    k = candidate(theta, b)
    radius = g.worst_radius(k)[0]
    return k, max(0.0, radius - g.DECAY_RADIUS + 1e-12) if radius >= g.DECAY_RADIUS else 0.0


def search(budget: int, seed: int, popsize: int, sigma: float, checkpoint=None):
    import cma

    b = base()
    x0 = np.zeros(dimension(b))
    es = cma.CMAEvolutionStrategy(x0, sigma, {"seed": seed, "popsize": popsize, "maxfevals": budget, "verbose": -9})
    best, best_f = x0, np.inf
    while not es.stop():
        xs = es.ask()
        cands = [screened(np.asarray(x), b) for x in xs]
        judged = [i for i, (_, slow) in enumerate(cands) if slow == 0.0]
        results = armbench.judge_many(
            [make(cands[i][0]) for i in judged], noise=True, margins=False)
        fs = [tuned.SLOW_LOOP_PENALTY + 1e5 * slow for _, slow in cands]
        for i, r in zip(judged, results):
            fs[i] = tuned.objective(r)
        es.tell(xs, fs)
        i = int(np.argmin(fs))
        if fs[i] < best_f:
            best, best_f = np.array(xs[i]), fs[i]
            if checkpoint is not None:
                checkpoint(candidate(best, b), best_f)
        print(f"  {es.countevals:5d} evaluations: best {best_f:.3f}, this generation {min(fs):.3f}", flush=True)
    return candidate(best, b), best_f


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--budget", type=int, default=600, help="candidates (default 600)")
    parser.add_argument("--seed", type=int, default=1, help="CMA-ES seed")
    parser.add_argument("--popsize", type=int, default=12)
    parser.add_argument("--sigma", type=float, default=0.01, help="initial step (log units / relative)")
    parser.add_argument("--out", type=pathlib.Path, default=g.HERE / "best.json")
    args = parser.parse_args()

    def checkpoint(k, f):
        args.out.with_suffix(".partial.json").write_text(make(k).to_json())

    k, best_f = search(args.budget, args.seed, args.popsize, args.sigma, checkpoint)
    args.out.with_suffix(".partial.json").unlink(missing_ok=True)
    ctrl = make(k)
    g.publish(ctrl, args.out)


if __name__ == "__main__":
    main()
