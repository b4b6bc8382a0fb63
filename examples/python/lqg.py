"""An LQG controller: a Kalman filter on the sampled, delayed plant and a state feedback with
integral action, both from the judge's own model.

Design model. M_nom at the second gear-spring slope (37.5 Nm/rad), zero-order hold at 0.5 ms,
with the measurement delay's state appended (`y_k = qm_{k-1}`). The arm resonances move from
7 to 36 Hz over the slopes and the twenty perturbed models, so a filter that believes the
nominal ones exactly cancels resonances that are elsewhere in the judged plant, and the loop
goes unstable at other slopes. The design model therefore keeps each mode's frequency but adds
0.32 to its damping ratio: the filter then tracks a mode without relying on where it is.

Cost. The tool position (mm), the motor angle and rate, and the integral of the measured
angle against the torque: `sum 100 z² + 1000 qm² + 800 dqm² + xi² + 20 u²`. The motor terms
damp the slow rigid-body swing that the soft gear of some M2 models (8.3 Nm/rad around rest)
otherwise turns into a limit cycle after the first tool pulse. The integral of y, not a
disturbance estimate, gives the zero steady-state motor angle under the load steps: an
estimated load would split between motor and tool through the gear stiffness, which the design
model gets wrong at most slopes.

Filter. Process noise on the motor torque (0.01 Nm² per sample) and on the tool torque (1.8),
the benchmark's measurement noise (sigma² = 1e-7 rad²) on y; current estimator (the torque of
sample k uses y_k), so the controller has direct feed-through.

The numbers were chosen by grids and a short random search over them, keeping only designs
whose frozen-slope loops decay fast enough at every slope of all 23 models (the two margin
models included; `gallery.DECAY_RADIUS`) and that the judge finds valid, and taking the lowest
K_total.
"""

from __future__ import annotations

import argparse
import pathlib
import numpy as np
import scipy.linalg as sla

import gallery as g

armbench = g.armbench

DESIGN_MODEL = "nom"
DESIGN_SLOPE_INDEX = 1  # 37.5 Nm/rad on M_nom
MEASUREMENT_NOISE = 1.0e-7  # rad², SPEC §3: (3.162e-4 rad)²
# The design's numbers (tuned.py searches around them).
WEIGHTS = {
    "added_damping": 0.32,
    "tool_position": 100.0,  # per mm²
    "motor_angle": 1000.0,  # per rad²
    "motor_rate": 800.0,  # per (rad/s)²
    "integral": 1.0,  # per (rad·sample)²
    "torque": 20.0,  # per Nm²
    "motor_torque_noise": 0.01,  # Nm² per sample
    "tool_torque_noise": 1.8,  # Nm² per sample
}


def design_model(added_damping: float):
    """(phi, gamma_u, gamma_v, c, e) of the damped, sampled, delayed design model."""
    m = armbench.model(DESIGN_MODEL)
    cont = m.continuous(m.slopes[DESIGN_SLOPE_INDEX])
    a = np.asarray(cont.a)
    b = np.asarray(cont.b)[:, [0, 2]]  # torque u and tool torque v
    c = np.asarray(cont.c)  # rows y (qm) and z
    lam, v = np.linalg.eig(a)
    damped = lam.copy()
    for i, s in enumerate(lam):
        if abs(s.imag) > 1e-9:
            w = abs(s)
            zeta = min(0.95, -s.real / w + added_damping)
            damped[i] = complex(-zeta * w, np.sign(s.imag) * w * np.sqrt(1 - zeta**2))
    a_design = np.real(v @ np.diag(damped) @ np.linalg.inv(v))
    n = a.shape[0]
    block = np.zeros((n + 2, n + 2))
    block[:n, :n] = a_design * g.SAMPLE_TIME_S
    block[:n, n:] = b * g.SAMPLE_TIME_S
    hold = sla.expm(block)
    phi = np.zeros((n + 1, n + 1))
    phi[:n, :n] = hold[:n, :n]
    phi[n, :n] = c[0]  # the delay state: qm of the previous sample
    gamma = np.zeros((n + 1, 2))
    gamma[:n] = hold[:n, n:]
    y_row = np.zeros((1, n + 1))
    y_row[0, n] = 1.0
    z_row = np.zeros((1, n + 1))
    z_row[0, :n] = c[1]
    return phi, gamma[:, 0:1], gamma[:, 1:2], y_row, z_row


def design(weights: dict[str, float] = WEIGHTS):
    """The controller (A, B, C, D) from the measured y to the torque."""
    phi, gu, gv, cy, ez = design_model(weights["added_damping"])
    n = phi.shape[0]
    # State feedback on [x; xi], xi_{k+1} = xi_k + y_k.
    a = np.block([[phi, np.zeros((n, 1))], [cy, np.ones((1, 1))]])
    b = np.vstack([gu, [[0.0]]])
    q = np.zeros((n + 1, n + 1))
    q[:n, :n] = weights["tool_position"] * ez.T @ ez
    q[0, 0] += weights["motor_angle"]
    q[4, 4] += weights["motor_rate"]
    q[n, n] = weights["integral"]
    r = weights["torque"]
    p = sla.solve_discrete_are(a, b, q, np.array([[r]]))
    k = np.linalg.solve(r + b.T @ p @ b, b.T @ p @ a)
    kx, ki = k[:, :n], k[:, n:]
    # Kalman filter, solved in units of the noise's standard deviation (better conditioned).
    w = weights["motor_torque_noise"] * gu @ gu.T + weights["tool_torque_noise"] * gv @ gv.T
    scale = 1.0 / np.sqrt(MEASUREMENT_NOISE)
    s = sla.solve_discrete_are(phi.T, scale * cy.T, w, np.array([[1.0]]))
    l = s @ cy.T * scale**2 / (scale**2 * (cy @ s @ cy.T) + 1.0)
    # Controller state [x_pred; xi]: x_hat = x_pred + l (y - cy x_pred), u = -kx x_hat - ki xi,
    # x_pred' = phi x_hat + gu u, xi' = xi + y.
    m = np.eye(n) - l @ cy
    ak = np.block([[(phi - gu @ kx) @ m, -gu @ ki], [np.zeros((1, n)), np.ones((1, 1))]])
    bk = np.vstack([(phi - gu @ kx) @ l, [[1.0]]])
    ck = np.hstack([-kx @ m, -ki])
    dk = -kx @ l
    return ak, bk, ck, dk


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=pathlib.Path, default=g.HERE / "lqg.json")
    args = parser.parse_args()
    k = design()
    radius, model, slope = g.worst_radius(k)
    print(f"LQG, {k[0].shape[0]} states: largest closed-loop |pole| over all models and slopes {radius:.6f} "
          f"({model}, slope {slope:.4g} Nm/rad)")
    if radius >= g.DECAY_RADIUS:
        raise SystemExit(f"lqg: a frozen-slope loop decays too slowly (|pole| {radius:.6f}); not written")
    ctrl = armbench.Controller.state_space(*k, input="y")
    g.publish(ctrl, args.out)


if __name__ == "__main__":
    main()
