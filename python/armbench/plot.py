"""Plots with matplotlib (``pip install matplotlib``). Every figure drawn here is computed by the
judge (:func:`armbench.simulate`, :func:`armbench.loop_response`); these functions only draw."""

from __future__ import annotations

from typing import Any, Dict, List, Optional, Union

import numpy as np

from ._controller import Controller
from ._judge import Simulation, criteria, loop_response


def _pyplot():
    try:
        import matplotlib.pyplot as plt
    except ImportError:
        raise ImportError("armbench.plot needs matplotlib: pip install matplotlib") from None
    return plt


def response(simulation: Simulation, *, fig=None, title: Optional[str] = None):
    """The tool position z and the torque u of one run, with the e1–e8 windows shaded and named."""
    plt = _pyplot()
    fig = fig or plt.figure(figsize=(11, 6))
    ax_z, ax_u = fig.subplots(2, 1, sharex=True)
    ax_z.plot(simulation.t, simulation.z, lw=0.7, color="C0")
    ax_u.plot(simulation.t, simulation.u, lw=0.5, color="C3")
    for i, c in enumerate(c for c in criteria() if c["measure"] == "tool_peak_to_peak"):
        a, b = c["windows_s"][0]
        for ax in (ax_z, ax_u):
            ax.axvspan(a, b, color="0.92" if i % 2 else "0.85", zorder=0)
        ax_z.text((a + b) / 2, 1.0, c["heading"], transform=ax_z.get_xaxis_transform(), ha="center", va="bottom", fontsize=8)
    ax_u.axhline(20, color="0.5", lw=0.6, ls="--")
    ax_u.axhline(-20, color="0.5", lw=0.6, ls="--")
    ax_z.set_ylabel("tool position z (mm)")
    ax_u.set_ylabel("torque u (Nm)")
    ax_u.set_xlabel("t (s)")
    if simulation.end:
        ax_z.set_title(f"stopped: {simulation.end}", fontsize=9, color="C3")
    if title:
        fig.suptitle(title)
    return fig


Loop = Union[Controller, List[Dict[str, Any]]]


def _rows(loop: Loop, run: str) -> List[Dict[str, Any]]:
    return loop_response(loop, run) if isinstance(loop, Controller) else loop


def bode(loop: Loop, run: str = "nom", *, fig=None):
    """|L| and arg L of the loop (a controller, or :func:`armbench.loop_response`'s rows) at each
    gear-spring slope, with each slope's gain and phase crossovers and margins marked."""
    plt = _pyplot()
    fig = fig or plt.figure(figsize=(9, 6))
    ax_m, ax_p = fig.subplots(2, 1, sharex=True)
    for i, r in enumerate(_rows(loop, run)):
        f, l, m = r["frequency_hz"], r["response"], r["margins"]
        label = f"{r['spring_slope_nm_per_rad']:.1f} Nm/rad"
        ax_m.loglog(f, np.abs(l), lw=0.8, color=f"C{i}", label=label)
        ax_p.semilogx(f, np.degrees(np.unwrap(np.angle(l))), lw=0.8, color=f"C{i}")
        if m.gain_crossover_hz:
            ax_m.plot(m.gain_crossover_hz, 1.0, "o", color=f"C{i}", ms=4)
            if m.phase_margin_deg is not None:
                ax_p.annotate(f"PM {m.phase_margin_deg:.1f}°", (m.gain_crossover_hz, -180 + m.phase_margin_deg), fontsize=7, color=f"C{i}")
        if m.phase_crossover_hz and m.gain_margin:
            ax_m.plot(m.phase_crossover_hz, 1.0 / m.gain_margin, "s", color=f"C{i}", ms=4)
            ax_m.annotate(f"GM {m.gain_margin:.2f}", (m.phase_crossover_hz, 1.0 / m.gain_margin), fontsize=7, color=f"C{i}")
    ax_m.axhline(1.0, color="0.5", lw=0.6)
    ax_p.axhline(-180, color="0.5", lw=0.6)
    ax_m.set_ylabel("|L|")
    ax_p.set_ylabel("arg L (deg)")
    ax_p.set_xlabel("f (Hz)")
    ax_m.legend(fontsize=8)
    return fig


def nyquist(loop: Loop, run: str = "nom", *, ax=None):
    """L in the complex plane at each slope, with −1, the unit circle and the margins marked."""
    plt = _pyplot()
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 6))
    for i, r in enumerate(_rows(loop, run)):
        l, m = r["response"], r["margins"]
        ax.plot(l.real, l.imag, lw=0.8, color=f"C{i}", label=f"{r['spring_slope_nm_per_rad']:.1f} Nm/rad")
        if m.gain_margin:
            ax.plot(-1.0 / m.gain_margin, 0.0, "s", color=f"C{i}", ms=4)
    theta = np.linspace(0, 2 * np.pi, 400)
    ax.plot(np.cos(theta), np.sin(theta), color="0.7", lw=0.6)
    ax.plot(-1, 0, "+", color="k", ms=10)
    ax.set_xlim(-3, 1.5)
    ax.set_ylim(-2.5, 2.5)
    ax.set_aspect("equal")
    ax.set_xlabel("Re L")
    ax.set_ylabel("Im L")
    ax.legend(fontsize=8)
    return ax
