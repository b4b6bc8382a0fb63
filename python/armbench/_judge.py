"""Judging and simulating in-process: the CLI's figures, bit for bit."""

from __future__ import annotations

import json
from dataclasses import dataclass, fields
from typing import Any, Dict, Iterable, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _armbench
from ._controller import Controller, native

Secret = Union[str, bytes, None]

#: The sets of a result, in report order: R1 on M_nom, R2 on M1 and M2.
SETS: Tuple[str, ...] = ("nom", "m1", "m2")


def _record(cls, row: Dict[str, Any]):
    """A document row as its dataclass; fields the row lacks are None (older documents)."""
    return cls(**{f.name: row.get(f.name) for f in fields(cls)})


@dataclass(frozen=True)
class Requirement:
    """A requirement of SPEC §6 with its worst measured figure (a row of ``requirements``)."""

    name: str
    controller: str
    scope: str
    #: The model with the worst figure, by key (``"nom"``, ``"m1.3"``).
    model: str
    #: Its label (``"M_nom"``, ``"M1 #3"``), for people.
    model_label: str
    passed: bool
    value: Optional[float]
    limit: float
    detail: Optional[str]


@dataclass(frozen=True)
class Margin:
    """The loop margins of one controller on one model frozen at one slope (SPEC §9)."""

    controller: str
    #: The model's key (``"nom"``, ``"m1.3"``, ``"nom.gain_x2.5"``).
    model: str
    #: Its label (``"M_nom"``, ``"M1 #3"``), for people.
    model_label: str
    spring_slope_nm_per_rad: float
    linear: bool
    closed_loop_stable: Optional[bool]
    gain_margin: Optional[float]
    phase_margin_deg: Optional[float]
    delay_margin_s: Optional[float]
    sensitivity_peak: Optional[float]
    gain_crossover_hz: Optional[float]
    phase_crossover_hz: Optional[float]


class Result:
    """One judged entry. Every figure is the one ``armbench judge --json`` gives for the same
    controllers (:meth:`json` is that document); fields that cannot be the same are the
    entry's ``source`` (a Python controller has no path) and, for a linear controller judged
    natively, ``fuel`` (fuel is what a WebAssembly module spends)."""

    def __init__(self, native_result: "_armbench._Result", controllers: Tuple[Controller, Optional[Controller]]) -> None:
        self._native = native_result
        self._controllers = controllers
        #: The result document (schema ``armbench-result``) as Python objects: exactly what
        #: ``json.loads`` gives for ``armbench judge --json``'s output (arrays are lists).
        self.document: Dict[str, Any] = json.loads(native_result.json())
        doc = self.document
        self.k_total: Optional[float] = doc["k_total"]
        self.k_nom: Optional[float] = doc["k_nom"]
        self.k1: Optional[float] = doc["k1"]
        self.k2: Optional[float] = doc["k2"]
        #: Judged to the end and every requirement met.
        self.valid: bool = doc["valid"]
        #: ``valid``, ``requirement_missed`` or ``disqualified``.
        self.verdict: str = doc["verdict"]
        self.requirements: List[Requirement] = [_record(Requirement, r) for r in doc["requirements"]]
        self.margins: List[Margin] = [_record(Margin, m) for m in doc["margins"]]
        #: With ``audit=True``: the audit section of the document (flags for review).
        self.audit: Optional[Dict[str, Any]] = doc.get("audit")
        #: With ``seeds >= 2``: the costs over more noise seeds.
        self.noise_spread: Optional[Dict[str, Any]] = doc.get("noise_spread")
        #: Why it was disqualified, if it was.
        self.disqualified: Optional[Dict[str, Any]] = doc.get("disqualified")

    @property
    def criteria(self) -> Dict[str, Optional[Dict[str, float]]]:
        """Per set (``nom``, ``m1``, ``m2``) the worst value of each criterion (by key: ``e1`` …
        ``t_rms``); None for a set that was not scored."""
        sets = self.document["sets"]
        return {s: (dict(sets[s]["criteria"]) if sets[s]["criteria"] is not None else None) for s in SETS}

    @property
    def worst_runs(self) -> Dict[str, Optional[Dict[str, Dict[str, Any]]]]:
        """Per set and criterion, where the set's figure came from: ``model`` (key),
        ``model_label``, and ``from_s``/``to_s``, when it happened on the benchmark's clock (a
        peak-to-peak's two extremes, a settling time's window start and settling instant,
        T_MAX's peak twice, T_RMS's whole run); None for a set that was not scored."""
        sets = self.document["sets"]
        return {
            s: ({w["criterion"]: {k: v for k, v in w.items() if k != "criterion"} for w in sets[s]["worst_runs"]}
                if sets[s]["worst_runs"] is not None else None)
            for s in SETS
        }

    def criteria_frame(self):
        """:attr:`criteria` as a pandas DataFrame: one row per criterion (heading, unit, weight)
        and one column per set, with each set's contribution to its K beside it, and the model
        and the time that gave it (:attr:`worst_runs`)."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("Result.criteria_frame needs pandas: pip install pandas") from None
        table = _armbench.criteria_table()
        sets = self.document["sets"]
        worst_runs = self.worst_runs
        rows = []
        for c in table:
            row: Dict[str, Any] = {"criterion": c["key"], "heading": c["heading"], "unit": c["unit"], "weight": c["weight"]}
            for s in SETS:
                crit, contrib, worst = sets[s]["criteria"], sets[s]["contributions"], worst_runs[s]
                row[s] = crit[c["key"]] if crit else None
                row[f"{s}_contribution"] = contrib[c["key"]] if contrib else None
                where = worst[c["key"]] if worst else {}
                row[f"{s}_model"] = where.get("model")
                row[f"{s}_from_s"] = where.get("from_s")
                row[f"{s}_to_s"] = where.get("to_s")
            rows.append(row)
        return pd.DataFrame(rows).set_index("criterion")

    def json(self) -> str:
        """The result document as ``armbench judge --json`` prints it."""
        return self._native.json()

    def report(self, per_model: bool = False) -> str:
        """The text report ``armbench judge`` prints."""
        return self._native.report(per_model)

    def plot(self, run: str = "nom", *, noise: bool = True, seed: Optional[int] = None, fig=None):
        """The tool position and torque of one run with the e1–e8 windows marked (matplotlib).
        The run is simulated again (the same bits the judge scored) with R1 on ``nom`` and R2
        elsewhere."""
        from .plot import response

        r1, r2 = self._controllers
        controller = r1 if run == "nom" or r2 is None else r2
        return response(simulate(controller, run, noise=noise, seed=seed), fig=fig, title=f"{self.document['entry']['name']}: {run}")

    def __repr__(self) -> str:
        k = "no K_total" if self.k_total is None else f"K_total {self.k_total:.3f}"
        return f"<armbench.Result {k}, {self.verdict}>"


def _pair(r1: Controller, r2: Optional[Controller]):
    return native(r1, "r1"), (None if r2 is None else native(r2, "r2"))


def judge(
    r1: Controller,
    r2: Optional[Controller] = None,
    *,
    noise: bool = True,
    seed: Optional[int] = None,
    audit: bool = False,
    seeds: int = 0,
    secret: Secret = None,
    margins: bool = True,
) -> Result:
    """Judges an entry as ``armbench judge`` does: ``r1`` on M_nom, ``r2`` (``r1`` when not
    given) on M_nom, M1 and M2, with every requirement, the stability verdicts and (with
    ``margins``) the linear analysis. ``margins=False`` is the CLI's cost-only ``--fast``: the
    same runs, costs and verdict without the linear analysis and the torque fingerprint
    (``torque_fingerprint_sha256`` is None). ``noise=False`` gives SPEC §8's deterministic figures;
    ``seed`` another noise realisation; ``audit`` the rule-breaker audit; ``seeds=N`` the spread
    over N more noise seeds; ``secret`` a secret scenario (official judging). The interpreter
    lock is released while judging."""
    a, b = _pair(r1, r2)
    return Result(
        _armbench.judge(a, b, noise=noise, seed=seed, audit=audit, seeds=seeds, secret=secret, margins=margins),
        (r1, r2),
    )


Entry = Union[Controller, Tuple[Controller, Optional[Controller]]]


def judge_many(
    controllers: Iterable[Entry],
    *,
    noise: bool = True,
    seed: Optional[int] = None,
    audit: bool = False,
    seeds: int = 0,
    secret: Secret = None,
    margins: bool = False,
) -> List[Result]:
    """Judges a population in one call, in parallel over the machine's cores: what an optimiser
    calls once per generation. Each item is a controller (R1 = R2) or a pair ``(r1, r2)``.
    ``margins`` is off by default: the cost-only mode of :func:`judge` (the linear analysis and
    the torque fingerprint enter no cost or verdict)."""
    items: List[Tuple[Controller, Optional[Controller]]] = []
    for i, c in enumerate(controllers):
        if isinstance(c, tuple):
            if len(c) != 2:
                raise ValueError(f"controllers[{i}]: expected a controller or a pair (r1, r2), got {len(c)} items")
            items.append((c[0], c[1]))
        else:
            items.append((c, None))
    natives = [( native(a, f"controllers[{i}]"), None if b is None else native(b, f"controllers[{i}]")) for i, (a, b) in enumerate(items)]
    results = _armbench.judge_many(natives, noise=noise, seed=seed, audit=audit, seeds=seeds, secret=secret, margins=margins)
    return [Result(r, pair) for r, pair in zip(results, items)]


@dataclass(frozen=True)
class Simulation:
    """One run at every sample, the columns of ``armbench judge --trace-csv`` bit for bit:
    ``t`` (s), ``y`` (the measurement the controller got, rad), ``u`` (the clamped torque, Nm),
    ``z`` (the tool position, mm), ``w``, ``v`` (the disturbance torques, Nm) and
    ``gear_deflection`` (rad). ``end`` is None when the run completed, else why it stopped."""

    run: str
    t: np.ndarray
    y: np.ndarray
    u: np.ndarray
    z: np.ndarray
    w: np.ndarray
    v: np.ndarray
    gear_deflection: np.ndarray
    end: Optional[str]

    def __iter__(self):
        # t, y, u, z, w, v, gear_deflection = armbench.simulate(...)
        return iter((self.t, self.y, self.u, self.z, self.w, self.v, self.gear_deflection))


def simulate(controller: Controller, run: str = "nom", *, noise: bool = True, seed: Optional[int] = None) -> Simulation:
    """Simulates one run of the benchmark (a model key, see :func:`armbench.models`) with a
    fresh instance of ``controller``, as the judge runs it."""
    columns, end = _armbench.simulate(native(controller), run, noise=noise, seed=seed)
    arrays = []
    for c in columns:
        a = np.frombuffer(c, dtype="<f8")
        a.setflags(write=False)
        arrays.append(a)
    return Simulation(run, *arrays, end=end)


def loop_response(controller: Controller, run: str = "nom", frequency_hz: Optional[Sequence[float]] = None) -> List[Dict[str, Any]]:
    """The loop ``L = Gain · K · Dly · G`` (SPEC §9) of the controller as the judge identifies
    it, on ``run``'s model frozen at each gear-spring slope: per slope a dict with
    ``spring_slope_nm_per_rad``, ``frequency_hz``, the complex ``response`` and its
    :class:`Margin`. Computed in the judge (the margins are the result document's); the plots in
    :mod:`armbench.plot` only draw it."""
    if frequency_hz is None:
        # The judge's own log-frequency grid, up to just below the Nyquist frequency.
        frequency_hz = _armbench.frequency_grid_hz(0.1, 999.9, 2000)
    f = np.asarray(frequency_hz, dtype=np.float64).reshape(-1)
    rows = _armbench.loop_response(native(controller), run, f.tolist())
    return [
        {
            "spring_slope_nm_per_rad": r["spring_slope_nm_per_rad"],
            "frequency_hz": f,
            "response": np.array(r["re"]) + 1j * np.array(r["im"]),
            "margins": _record(Margin, r["margins"]),
        }
        for r in rows
    ]


def criteria() -> List[Dict[str, Any]]:
    """The criteria table (SPEC §5–§6): key, heading, description, unit, weight, measure, the
    windows it is measured over and its requirement's limit per set."""
    return list(_armbench.criteria_table())
