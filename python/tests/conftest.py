"""Fixtures: the CLI the package is held against, and controllers these tests design."""

from __future__ import annotations

import json
import os
import pathlib
import subprocess

import numpy as np
import pytest

import armbench

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _cli() -> pathlib.Path:
    given = os.environ.get("ARMBENCH")
    if given:
        return pathlib.Path(given)
    for profile in ("release", "debug"):
        candidate = ROOT / "target" / profile / "armbench"
        if candidate.exists():
            return candidate
    raise RuntimeError("no armbench CLI: set ARMBENCH to its path or run `cargo build --release -p armbench`")


@pytest.fixture(scope="session")
def cli():
    """Runs the armbench CLI; returns its stdout (a non-zero exit above 1 fails the test)."""
    exe = _cli()

    def run(*args: str) -> str:
        done = subprocess.run([str(exe), *args], capture_output=True, text=True)
        assert done.returncode in (0, 1), f"armbench {' '.join(args)} exited {done.returncode}: {done.stderr}"
        return done.stdout

    return run


def example_pid_state_space() -> armbench.Controller:
    """SPEC §7's PID written as a state space: x = [Σe up to k-1, D_{k-1}, e_{k-1}]."""
    kp, ki, kd, ff, ts = 12.0, 30.0, 1.2, 0.5, 0.5e-3
    c = (1 - ff) * kd / ts
    a = [[1, 0, 0], [0, ff, -c], [0, 0, 0]]
    b = [1, c, 1]
    cc = [ki * ts, ff, -c]
    d = kp + ki * ts + c
    return armbench.Controller.state_space(a, b, cc, d, input="error")


def lqg_controller(order: int = 10) -> armbench.Controller:
    """An observer-based controller of ``order`` states designed on M_nom's softest slope: the
    delayed sampled plant with an integrating input disturbance, LQR on the tool position and a
    Kalman filter on y (scipy's discrete Riccati solver)."""
    from scipy.linalg import solve_discrete_are

    m = armbench.model("nom")
    p = m.discrete(m.slopes[0])
    n = p.a.shape[0]
    # Augment with a constant input disturbance d: x' = A x + B (u + d), d' = d.
    assert n + 1 == order, f"the delayed plant has {n} states"
    a = np.block([[p.a, p.b[:, :1]], [np.zeros((1, n)), np.ones((1, 1))]])
    b = np.vstack([p.b[:, :1], [[0.0]]])
    c_y = np.hstack([p.c[:1, :], [[0.0]]])
    c_z = np.hstack([p.c[1:2, :], [[0.0]]])
    # LQR on z and u (the disturbance state is not controllable: weight only the plant part).
    q = 1e3 * c_z.T @ c_z + 1e-6 * np.eye(order)
    r = np.array([[1e-2]])
    a_c, b_c = a[:n, :n], b[:n]
    x = solve_discrete_are(a_c, b_c, q[:n, :n], r)
    k = np.linalg.solve(r + b_c.T @ x @ b_c, b_c.T @ x @ a_c)
    k_full = np.hstack([k, [[1.0]]])  # cancel the estimated disturbance
    # Kalman filter: process noise on the disturbance and the torque, measurement noise on y.
    w = np.diag([1e-9] * n + [1e-2])
    v = np.array([[1e-8]])
    y = solve_discrete_are(a.T, c_y.T, w, v)
    l_gain = a @ y @ c_y.T @ np.linalg.inv(c_y @ y @ c_y.T + v)
    # Predictor form from y to u: x̂' = (A − B K − L C) x̂ + L y, u = −K x̂.
    a_k = a - b @ k_full - l_gain @ c_y
    return armbench.Controller.state_space(a_k, l_gain, -k_full, [[0.0]], input="y")


def comparable(document: dict) -> dict:
    """A result document without what cannot be the same in-process and from the CLI: the
    entry's name and module sources (paths), and the fuel a WebAssembly module spends."""
    doc = json.loads(json.dumps(document))
    doc["entry"]["name"] = None
    doc["entry"]["r1"]["source"] = None
    doc["entry"]["r2"]["source"] = None
    doc["fuel"] = None
    return doc
