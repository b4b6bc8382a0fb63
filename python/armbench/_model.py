"""The plant models: the judge's own linearised plant, as ``armbench model --json`` exports it."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from . import _armbench

SAMPLE_TIME_S: float = _armbench.SAMPLE_TIME_S

#: How far a slope given by value may be from one of the model's (relative): the slopes are
#: printed and read back as decimals in notebooks.
_SLOPE_RTOL = 1e-9


@dataclass(frozen=True)
class StateSpaceMatrices:
    """``x' = a x + b [u, w, v]``, ``[y, z] = c x + d [u, w, v]`` (continuous: ``dt == 0``;
    sampled: ``x_{k+1} = a x_k + b u_k``, ``dt`` the sample time).

    ``u`` is the controller's clamped torque before the loop gain (Nm), ``w`` the motor and ``v``
    the tool disturbance torque (Nm), ``y`` the motor angle (rad; sampled: the delayed
    measurement the controller gets, without noise) and ``z`` the tool position (mm), as in
    ``docs/plant-model.md``.
    """

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray
    dt: float
    states: Tuple[str, ...]
    inputs: Tuple[str, ...] = ("u", "w", "v")
    outputs: Tuple[str, ...] = ("y", "z")


def _matrix(rows: Sequence[Sequence[float]]) -> np.ndarray:
    m = np.array(rows, dtype=np.float64)
    m.setflags(write=False)
    return m


def _stack(*blocks: Sequence[Sequence[float]], axis: int) -> np.ndarray:
    m = np.concatenate([np.array(b, dtype=np.float64) for b in blocks], axis=axis)
    m.setflags(write=False)
    return m


def models(margin_runs: bool = False) -> List[str]:
    """The keys of the models the judge runs: ``"nom"``, ``"m1.1"`` … ``"m1.10"``, ``"m2.1"`` …
    ``"m2.10"`` (and the stability-margin variants ``"nom.gain_x2.5"``, ``"nom.delay_x4"`` with
    ``margin_runs=True``)."""
    return list(_armbench.models(margin_runs))


class Model:
    """One of the judge's plant models, linearised at each gear-spring slope.

    >>> m = armbench.model("nom")
    >>> m.slopes                       # Nm/rad, least stiff first
    (16.666..., 37.5, 58.33..., 79.16..., 100.0)
    >>> m.resonances_hz(m.slopes[0])   # the arm's three modes at the softest slope
    """

    def __init__(self, key: str) -> None:
        doc = _armbench.model_document(key)
        self._doc: Dict[str, Any] = doc["model"]
        self._frequency_hz = _matrix(doc["frequency_hz"])
        self.key: str = self._doc["model"]
        self.label: str = self._doc["label"]
        self.set: str = self._doc["set"]
        #: SPEC §1's parameters after the model's factors (``jm``, ``ja``, ``k_low``, …).
        self.parameters: Dict[str, Any] = dict(self._doc["parameters"])
        #: Multiplies the controller's clamped torque before it reaches the motor.
        self.loop_gain: float = self._doc["loop_gain"]
        #: ``td_s``, ``whole_samples``, ``fraction``, ``states`` (docs/plant-model.md).
        self.measurement_delay: Dict[str, Any] = dict(self._doc["measurement_delay"])
        #: The gear spring's segment slopes, Nm/rad, least stiff first.
        self.slopes: Tuple[float, ...] = tuple(s["spring_slope_nm_per_rad"] for s in self._doc["slopes"])

    def __repr__(self) -> str:
        slopes = ", ".join(f"{s:.3f}" for s in self.slopes)
        return f"<armbench.Model {self.key} ({self.label}): slopes {slopes} Nm/rad>"

    def _slope(self, slope: float) -> Dict[str, Any]:
        try:
            value = float(slope)
        except (TypeError, ValueError):
            raise ValueError(f"slope: expected a number (Nm/rad), got {type(slope).__name__}") from None
        for s in self._doc["slopes"]:
            k = s["spring_slope_nm_per_rad"]
            if abs(k - value) <= _SLOPE_RTOL * abs(k):
                return s
        known = ", ".join(repr(k) for k in self.slopes)
        raise ValueError(f"slope: {value!r} Nm/rad is not a slope of {self.label} (its slopes: {known})")

    def continuous(self, slope: float) -> StateSpaceMatrices:
        """The plant frozen at ``slope`` (Nm/rad): inputs ``u, w, v``, outputs ``y, z``."""
        s = self._slope(slope)
        c = s["continuous"]
        return StateSpaceMatrices(
            a=_matrix(c["a"]),
            b=_stack(c["b"], c["b_w"], c["b_v"], axis=1),
            c=_stack(c["c"], c["e"], axis=0),
            d=_matrix(np.zeros((2, 3))),
            dt=0.0,
            # The plant's own states lead the delayed model's (whose names the document carries).
            states=tuple(s["delayed"]["states"][:8]),
        )

    def discrete(self, slope: float) -> StateSpaceMatrices:
        """The zero-order hold at 0.5 ms with the measurement delay's states appended: ``y`` is
        exactly the judge's delayed (noise-free) measurement. The ``w`` and ``v`` columns are a
        zero-order-hold approximation (the judge's chirps vary within a sample)."""
        d = self._slope(slope)["delayed"]
        return StateSpaceMatrices(
            a=_matrix(d["phi"]),
            b=_stack(d["gamma"], d["gamma_w"], d["gamma_v"], axis=1),
            c=_stack(d["c"], d["e"], axis=0),
            d=_matrix(np.zeros((2, 3))),
            dt=SAMPLE_TIME_S,
            states=tuple(d["states"]),
        )

    def to_control(self, slope: float, discrete: bool = True):
        """A python-control ``StateSpace`` of :meth:`discrete` (or :meth:`continuous`), with its
        signals named. Needs python-control (``pip install control``)."""
        try:
            import control
        except ImportError:
            raise ImportError("Model.to_control needs python-control: pip install control") from None
        m = self.discrete(slope) if discrete else self.continuous(slope)
        dt = m.dt if discrete else 0
        return control.ss(
            m.a, m.b, m.c, m.d, dt,
            inputs=list(m.inputs), outputs=list(m.outputs), states=list(m.states),
            # python-control refuses '.' in a name (it separates signals): m1.3 -> m1_3.
            name=f"{self.key.replace('.', '_')}_slope{self._doc['slopes'].index(self._slope(slope))}",
        )

    def poles(self, slope: float) -> np.ndarray:
        """The eigenvalues ``s`` of the continuous plant at ``slope``, 1/s, ordered by frequency."""
        return np.array([complex(p["re"], p["im"]) for p in self._slope(slope)["poles"]])

    def resonances_hz(self, slope: float) -> np.ndarray:
        """The natural frequencies of the lightly damped pole pairs (the arm's modes), Hz, ascending."""
        rows = [p for p in self._slope(slope)["poles"] if p["im"] > 0]
        return np.array(sorted(p["natural_frequency_hz"] for p in rows))

    def frequency_response(self, slope: float) -> Dict[str, np.ndarray]:
        """The exported responses at ``frequency_hz`` (200 points, 0.1–1000 Hz): complex arrays
        ``motor_angle_per_torque``, ``motor_angle_per_torque_discrete``,
        ``measurement_per_torque_discrete``, ``tool_position_per_torque``,
        ``motor_acceleration_per_torque``, and ``frequency_hz``."""
        out: Dict[str, np.ndarray] = {"frequency_hz": self._frequency_hz}
        for name, r in self._slope(slope)["frequency_response"].items():
            out[name] = np.array(r["re"]) + 1j * np.array(r["im"])
        return out


def model(key: str) -> Model:
    """The model with this key (see :func:`models`)."""
    return Model(key)
