"""A loop-shaped PID with a notch at the arm's third mode and a roll-off against the noise.

    C(s) = g · (kp + ki/s + kd s/(1 + s/wd)) · N(s) · wl²/(s² + 2 zl wl s + wl²)
    N(s) = (s² + 2·0.1·wn s + wn²) / (s² + 2·0.5·wn s + wn²)

1. The PID keeps SPEC §7's proportions (kp 12, ki 30, kd 1.2); its derivative is filtered at
   160 Hz instead of the example's one-sample filter.
2. The roll-off (300 Hz, damping 0.7) takes the derivative's gain back down above the loop's
   bandwidth: the noise's share of the torque (T_NOISE) falls to a third of the example's.
3. What limits the gain is the loop near 40-60 Hz, where the third arm mode (41.6 Hz on M_nom
   at the least stiff slope, 55 Hz at the stiffest) lifts |L| while the delay takes the phase.
   The notch sits on the nominal mode with a wide pole pair (damping 0.5) so that it still
   covers the mode as the stiffness moves it.
4. The overall gain g is then raised as far as every frozen-slope loop of all 23 models (the
   gain x2.5 and delay x4 models included) keeps its poles inside |z| = 0.99977, the decay the
   judge's stability check asks for (an oscillation must halve within 1.5 s), and backed off
   by 10 % for what the frozen slopes do not show (the spring switching, the clamp).
"""

from __future__ import annotations

import argparse
import pathlib
import control
import numpy as np

import gallery as g

armbench = g.armbench

KP, KI, KD = 12.0, 30.0, 1.2
DERIVATIVE_FILTER_HZ = 160.0
ROLL_OFF_HZ, ROLL_OFF_DAMPING = 300.0, 0.7
NOTCH_ZERO_DAMPING, NOTCH_POLE_DAMPING = 0.1, 0.5
GAIN_BACK_OFF = 0.9


def third_mode_hz() -> float:
    """The highest arm mode of M_nom at the least stiff slope (Hz)."""
    m = armbench.model("nom")
    a = np.asarray(m.continuous(m.slopes[0]).a)
    lam = np.linalg.eigvals(a)
    return float(max(abs(s) for s in lam if s.imag > 1e-9) / (2 * np.pi))


def controller_ss(notch_hz: float, gain: float):
    s = control.tf("s")
    wd, wn, wl = (2 * np.pi * f for f in (DERIVATIVE_FILTER_HZ, notch_hz, ROLL_OFF_HZ))
    pid = KP + KI / s + KD * s / (1 + s / wd)
    notch = (s**2 + 2 * NOTCH_ZERO_DAMPING * wn * s + wn**2) / (s**2 + 2 * NOTCH_POLE_DAMPING * wn * s + wn**2)
    roll_off = wl**2 / (s**2 + 2 * ROLL_OFF_DAMPING * wl * s + wl**2)
    return control.sample_system(control.ss(gain * pid * notch * roll_off), g.SAMPLE_TIME_S, "zoh")


def y_to_u(cd):
    """The controller from e = -y to u, as a system from y."""
    return cd.A, -cd.B, cd.C, -cd.D


def largest_gain(notch_hz: float, lo: float = 0.5, hi: float = 4.0, steps: int = 20) -> float:
    """Bisection for the largest gain whose loops all decay fast enough."""
    def ok(gain):
        return g.worst_radius(y_to_u(controller_ss(notch_hz, gain)))[0] < g.DECAY_RADIUS

    if not ok(lo):
        raise SystemExit(f"pid_notch: even gain {lo} leaves a loop that does not decay")
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return lo


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=pathlib.Path, default=g.HERE / "pid_notch.json")
    args = parser.parse_args()
    notch_hz = third_mode_hz()
    gain_limit = largest_gain(notch_hz)
    gain = GAIN_BACK_OFF * gain_limit
    cd = controller_ss(notch_hz, gain)
    radius, model, slope = g.worst_radius(y_to_u(cd))
    print(f"notch at {notch_hz:.2f} Hz; largest gain with every loop decaying {gain_limit:.4f}, used {gain:.4f}; "
          f"largest |pole| {radius:.6f} ({model}, slope {slope:.4g} Nm/rad)")
    ctrl = armbench.Controller.from_control(cd)
    g.publish(ctrl, args.out)


if __name__ == "__main__":
    main()
