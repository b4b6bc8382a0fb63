"""What the three designs share: the package (or its CLI stand-in), the linear checks against
every model and slope, and the report of a judged controller."""

from __future__ import annotations

import pathlib

import numpy as np

try:
    import armbench
except ImportError:  # the package is not installed: the same API through the judge's CLI
    import _armbench_cli as armbench

HERE = pathlib.Path(__file__).resolve().parent
SAMPLE_TIME_S = 0.0005
TORQUE_LIMIT_NM = 20.0
# The judge's stability check asks an oscillation at rest to halve within 1.5 s (SPEC §10: the
# last of four 0.5 s windows under half the first): a frozen-slope loop needs its poles inside
# this radius, not merely inside the unit circle.
DECAY_RADIUS = float(np.exp(-np.log(2.0) / 1.5 * SAMPLE_TIME_S))
CRITERIA = ["e1", "e2", "e3", "e4", "e5", "e6", "e7", "e8", "ts1", "ts2", "ts3", "ts4", "t_noise", "t_max", "t_rms"]


def delayed_plant(model, slope: float):
    """(phi, gamma, c): held torque -> the delayed motor angle the controller receives."""
    d = model.discrete(slope)
    return np.asarray(d.a), np.asarray(d.b)[:, 0:1], np.asarray(d.c)[0:1, :]


def closed_loop_radius(k, model, slope: float) -> float:
    """Spectral radius of the frozen-slope loop with controller k = (A, B, C, D) from the
    measured y to the torque (negative feedback already inside k)."""
    ak, bk, ck, dk = (np.atleast_2d(m) for m in k)
    phi, gamma, c = delayed_plant(model, slope)
    top = np.hstack([phi + gamma @ dk @ c, gamma @ ck])
    bottom = np.hstack([bk @ c, ak])
    return float(max(abs(np.linalg.eigvals(np.vstack([top, bottom])))))


def field(row, key: str):
    """A requirement's or margin's figure: the package gives dataclasses, the CLI stand-in dicts."""
    return row[key] if isinstance(row, dict) else getattr(row, key)


def worst_radius(k, models=None) -> tuple[float, str, float]:
    """The largest closed-loop spectral radius over the models (default: all 23, the two margin
    runs' included) and their slopes, with the model and slope where it occurs: below 1 is
    stable at every frozen slope."""
    worst = (-1.0, "", 0.0)
    for key in models or armbench.models(margin_runs=True):
        m = armbench.model(key)
        for s in m.slopes:
            r = closed_loop_radius(k, m, s)
            if r > worst[0]:
                worst = (r, key, s)
    return worst


def loop_frequency_response(k, model, slope: float, f_hz: np.ndarray) -> np.ndarray:
    """L(e^{jωTs}) = K·P with K from e = -y to u (SPEC §9's loop, broken at the torque)."""
    ak, bk, ck, dk = (np.atleast_2d(m) for m in k)
    phi, gamma, c = delayed_plant(model, slope)
    out = np.empty(len(f_hz), dtype=complex)
    for i, f in enumerate(f_hz):
        z = np.exp(2j * np.pi * f * SAMPLE_TIME_S)
        p = (c @ np.linalg.solve(z * np.eye(phi.shape[0]) - phi, gamma))[0, 0]
        kz = (ck @ np.linalg.solve(z * np.eye(ak.shape[0]) - ak, bk))[0, 0] + dk[0, 0] if ak.size else dk[0, 0]
        out[i] = -kz * p  # k maps y to u; the loop's controller maps e = -y to u
    return out


def write_controller(ctrl, path: pathlib.Path) -> None:
    path.write_text(ctrl.to_json())
    print(f"wrote {path.name}")


def publish(ctrl, path: pathlib.Path):
    """What every design ends with: its document written, then judged as the leaderboard judges
    it (noise on, the linear analysis included) and explained, with its nominal run's signals."""
    write_controller(ctrl, path)
    result = armbench.judge(ctrl, noise=True, margins=True)
    print_breakdown(result)
    print_signals(ctrl)
    return result


def print_breakdown(result) -> None:
    """K_total and its parts, the criteria of each set, the verdict and the loop margins."""
    print(f"verdict {result.verdict}: K_total {result.k_total:.3f} = 0.6 K_nom + K1 + 0.3 K2 "
          f"(K_nom {result.k_nom:.3f}, K1 {result.k1:.3f}, K2 {result.k2:.3f})")
    print("        " + " ".join(f"{c:>7}" for c in CRITERIA))
    for name in ("nom", "m1", "m2"):
        row = result.criteria[name]
        print(f"{name:>7} " + " ".join(f"{row[c]:7.3f}" for c in CRITERIA))
    for r in result.requirements:
        if not field(r, "passed"):
            print(f"  missed: {field(r, 'name')} on {field(r, 'model')}: {field(r, 'value')} (limit {field(r, 'limit')})")
    # The margin runs' own models are left out: what matters there is that the loop survives.
    margins = [m for m in result.margins
               if field(m, "linear") and "x2.5" not in field(m, "model") and "x4" not in field(m, "model")]
    if margins:
        def least(key):
            values = [(field(m, key), m) for m in margins if field(m, key) is not None]
            return min(values, key=lambda v: v[0]) if values else (None, None)

        for key, unit, scale in (("gain_margin", "", 1), ("phase_margin_deg", " deg", 1), ("delay_margin_s", " ms", 1e3)):
            v, m = least(key)
            if v is not None:
                print(f"  least {key}: {v * scale:.3f}{unit} ({field(m, 'model')}, "
                      f"slope {field(m, 'spring_slope_nm_per_rad'):.4g} Nm/rad)")
        peaks = [field(m, "sensitivity_peak") for m in margins if field(m, "sensitivity_peak") is not None]
        print(f"  largest sensitivity peak: {max(peaks):.3f}")
    if result.audit is not None:
        print(f"  audit: {'FLAGGED' if result.audit['flagged'] else 'clean'}")


def print_signals(ctrl, run: str = "nom") -> dict:
    """The torque, motor angle and tool position of one judged run, summarised."""
    t, y, u, z, w, v, deflection = armbench.simulate(ctrl, run=run, noise=True)
    clamped = np.abs(u) >= TORQUE_LIMIT_NM
    summary = {
        "torque_peak_nm": float(np.max(np.abs(u))),
        "torque_rms_nm": float(np.sqrt(np.mean(u**2))),
        "clamp_time_s": float(np.count_nonzero(clamped) * SAMPLE_TIME_S),
        "motor_angle_peak_rad": float(np.max(np.abs(y))),
        "tool_position_peak_mm": float(np.max(np.abs(z))),
        # The torque's sample-to-sample change: what the noise makes it chatter with.
        "torque_step_rms_nm": float(np.sqrt(np.mean(np.diff(u) ** 2))),
    }
    print(f"  run {run}: torque peak {summary['torque_peak_nm']:.2f} Nm, RMS {summary['torque_rms_nm']:.2f} Nm, "
          f"at the clamp {summary['clamp_time_s']:.4f} s, sample-to-sample change RMS {summary['torque_step_rms_nm']:.3f} Nm; "
          f"motor angle peak {summary['motor_angle_peak_rad']:.4f} rad, tool position peak {summary['tool_position_peak_mm']:.2f} mm")
    return summary


def load_controller(path: pathlib.Path):
    """A committed controller document, as the judge reads it."""
    return armbench.Controller.from_json(path.read_text())
