"""The part of the `armbench` Python package's API that the gallery uses, through the CLI.

The design scripts import the package when it is installed and fall back to this module when
it is not, so that they run today against the judge's own command line: `armbench model
--json` for the plant, `armbench build-controller` and `armbench judge --json` for the
verdict, `armbench judge --trace-csv` for the signals. The figures are the CLI's, so they are
the same bits the package gives (both are the judge).

The binary is `$ARMBENCH_CLI` if set, else the workspace's `target/release/armbench`, else
`target/debug/armbench` (debug builds optimise the physics' dependencies and give the same
bits), else `armbench` on the `PATH`.
"""

from __future__ import annotations

import concurrent.futures
import csv
import functools
import json
import os
import pathlib
import shutil
import subprocess
import tempfile

import numpy as np

SAMPLE_TIME_S = 0.0005
SCHEMA = "armbench-controller/v1"
_ROOT = pathlib.Path(__file__).resolve().parents[2]


def _cli() -> str:
    explicit = os.environ.get("ARMBENCH_CLI")
    if explicit:
        return explicit
    for profile in ("release", "debug"):
        candidate = _ROOT / "target" / profile / "armbench"
        if candidate.is_file():
            return str(candidate)
    found = shutil.which("armbench")
    if found is None:
        raise RuntimeError(
            "armbench: no judge found: build it (cargo build --release -p armbench) or set ARMBENCH_CLI"
        )
    return found


def _run(args: list[str], accept: tuple[int, ...] = (0,)) -> subprocess.CompletedProcess:
    done = subprocess.run([_cli(), *args], capture_output=True, text=True)
    if done.returncode not in accept:
        last = (done.stderr.strip().splitlines() or ["(no message)"])[-1]
        raise RuntimeError(f"armbench {args[0]}: exit {done.returncode}: {last[:300]}")
    return done


@functools.lru_cache(maxsize=1)
def _model_document() -> dict:
    return json.loads(_run(["model", "--json"]).stdout)


def models(margin_runs: bool = False) -> list[str]:
    """The model keys, in the document's order: "nom", "m1.1" … "m2.10" (and the margin runs'
    "nom.gain_x2.5", "nom.delay_x4" with margin_runs=True)."""
    keys = [m["model"] for m in _model_document()["models"]]
    return keys if margin_runs else [k for k in keys if not k.startswith("nom.")]


class StateSpace:
    """Matrices of one linear system (numpy), with its input and output names."""

    def __init__(self, a, b, c, d, inputs, outputs, dt=None):
        self.a, self.b, self.c, self.d = (np.atleast_2d(np.array(m, dtype=float)) for m in (a, b, c, d))
        self.inputs, self.outputs, self.dt = list(inputs), list(outputs), dt


class Model:
    """One model of the document: the plant frozen at each gear-spring slope."""

    def __init__(self, doc: dict):
        self.key = doc["model"]
        self.label = doc["label"]
        self.parameters = doc["parameters"]
        self.loop_gain = doc["loop_gain"]
        self.measurement_delay = doc["measurement_delay"]
        self._slopes = {s["spring_slope_nm_per_rad"]: s for s in doc["slopes"]}
        self.slopes = list(self._slopes)

    def _slope(self, slope: float) -> dict:
        best = min(self._slopes, key=lambda s: abs(s - slope))
        if abs(best - slope) > 1e-9 * max(1.0, abs(slope)):
            raise ValueError(f"model {self.key}: no slope {slope} Nm/rad (slopes: {self.slopes})")
        return self._slopes[best]

    def continuous(self, slope: float) -> StateSpace:
        """dx/dt = A x + B [u, w, v], [y, z] = C x (y = qm in rad, z in mm)."""
        c = self._slope(slope)["continuous"]
        b = np.hstack([np.array(c[k], dtype=float) for k in ("b", "b_w", "b_v")])
        cc = np.vstack([np.array(c["c"], dtype=float), np.array(c["e"], dtype=float)])
        return StateSpace(c["a"], b, cc, np.zeros((2, 3)), ["u", "w", "v"], ["y", "z"])

    def discrete(self, slope: float) -> StateSpace:
        """The zero-order hold at 0.5 ms with the measurement delay's states appended: y is the
        delayed motor angle the controller receives (noise-free), z the tool position at t_k."""
        d = self._slope(slope)["delayed"]
        b = np.hstack([np.array(d[k], dtype=float) for k in ("gamma", "gamma_w", "gamma_v")])
        cc = np.vstack([np.array(d["c"], dtype=float), np.array(d["e"], dtype=float)])
        return StateSpace(d["phi"], b, cc, np.zeros((2, 3)), ["u", "w", "v"], ["y", "z"], SAMPLE_TIME_S)

    def to_control(self, slope: float):
        import control

        c = self.continuous(slope)
        return control.ss(c.a, c.b, c.c, c.d, inputs=c.inputs, outputs=c.outputs)


def model(key: str) -> Model:
    for m in _model_document()["models"]:
        if m["model"] == key:
            return Model(m)
    raise ValueError(f"armbench.model: no model {key!r} (models: {', '.join(models(margin_runs=True))})")


class Controller:
    """An armbench-controller/v1 document."""

    def __init__(self, doc: dict):
        self._doc = doc

    @staticmethod
    def state_space(a, b, c, d, input: str = "error", output_limits=None, anti_windup_gain=None) -> "Controller":
        a = np.atleast_2d(np.asarray(a, dtype=float))
        body = {
            "a": a.tolist() if a.size else [],
            "b": np.asarray(b, dtype=float).ravel().tolist(),
            "c": np.asarray(c, dtype=float).ravel().tolist(),
            "d": float(np.asarray(d, dtype=float).ravel()[0]),
        }
        ctrl = Controller._with(input, output_limits, state_space=body)
        if anti_windup_gain is not None:
            ctrl._doc["anti_windup_gain"] = np.asarray(anti_windup_gain, dtype=float).ravel().tolist()
        return ctrl

    @staticmethod
    def transfer_function(num, den, input: str = "error", output_limits=None) -> "Controller":
        body = {"num": [float(v) for v in num], "den": [float(v) for v in den]}
        return Controller._with(input, output_limits, transfer_function=body)

    @staticmethod
    def from_control(sys, input: str = "error", output_limits=None) -> "Controller":
        import control

        if sys.dt is None or sys.dt is True or abs(sys.dt - SAMPLE_TIME_S) > 1e-12:
            raise ValueError(f"Controller.from_control: dt {sys.dt}: must be a discrete system at {SAMPLE_TIME_S} s")
        s = control.ss(sys)
        return Controller.state_space(s.A, s.B, s.C, s.D, input=input, output_limits=output_limits)

    @staticmethod
    def _with(input, output_limits, **body) -> "Controller":
        if input not in ("error", "y"):
            raise ValueError(f"Controller: input {input!r}: must be 'error' or 'y'")
        doc = {"schema": SCHEMA, "sample_time_s": SAMPLE_TIME_S, "input": input, **body}
        if output_limits is not None:
            doc["output_limits_nm"] = [float(output_limits[0]), float(output_limits[1])]
        return Controller(doc)

    @staticmethod
    def from_json(text: str) -> "Controller":
        return Controller(json.loads(text))

    def to_json(self) -> str:
        return json.dumps(self._doc, indent=1, allow_nan=False) + "\n"

    def to_wasm(self, path) -> None:
        with tempfile.TemporaryDirectory() as tmp:
            doc = pathlib.Path(tmp) / "controller.json"
            doc.write_text(self.to_json())
            _run(["build-controller", str(doc), "-o", str(path)])


class Result:
    """The judge's result document (`armbench judge --json`), with the figures as attributes."""

    def __init__(self, doc: dict):
        self.document = doc
        self.k_total, self.k_nom, self.k1, self.k2 = (doc[k] for k in ("k_total", "k_nom", "k1", "k2"))
        self.valid = doc["valid"]
        self.verdict = doc["verdict"]
        self.requirements = doc["requirements"]
        self.margins = doc["margins"]
        sets = doc["sets"]
        self.criteria = {name: sets[name]["criteria"] for name in ("nom", "m1", "m2")}
        self.audit = doc["audit"]
        self.noise_spread = doc["noise_spread"]
        self.runs = doc["runs"]


def _judge_args(noise: bool, audit: bool, seeds: int, seed=None) -> list[str]:
    args = ["--json"]
    if not noise:
        args.append("--no-noise")
    if seed is not None:
        args += ["--seed", str(int(seed))]
    if audit:
        args.append("--audit")
    if seeds >= 2:
        args += ["--seeds", str(seeds)]
    return args


def judge(ctrl: Controller, noise: bool = True, margins: bool = True, audit: bool = False, seeds: int = 0,
          seed=None) -> Result:
    """Judges one controller as R1 and R2. The CLI always computes the margins (`margins` only
    matters to the package, which can skip them)."""
    with tempfile.TemporaryDirectory() as tmp:
        wasm = pathlib.Path(tmp) / "controller.wasm"
        ctrl.to_wasm(wasm)
        # Exit 1 is "judged, a requirement missed": still a result.
        done = _run(["judge", str(wasm), *_judge_args(noise, audit, seeds, seed)], accept=(0, 1))
        return Result(json.loads(done.stdout))


def judge_many(ctrls: list[Controller], noise: bool = True, margins: bool = False, seed=None) -> list[Result]:
    """judge() of each controller, in order, two processes at a time."""
    workers = max(1, int(os.environ.get("ARMBENCH_JOBS", "2")))
    with concurrent.futures.ThreadPoolExecutor(max_workers=workers) as pool:
        return list(pool.map(lambda c: judge(c, noise=noise, margins=margins, seed=seed), ctrls))


def simulate(ctrl: Controller, run: str = "nom", noise: bool = True):
    """One judged run at every sample: t, y, u, z, w, v, gear_deflection (numpy arrays)."""
    with tempfile.TemporaryDirectory() as tmp:
        wasm = pathlib.Path(tmp) / "controller.wasm"
        trace = pathlib.Path(tmp) / "run.csv"
        ctrl.to_wasm(wasm)
        args = ["judge", str(wasm), "--trace-csv", f"{run}={trace}"]
        if not noise:
            args.append("--no-noise")
        _run(args, accept=(0, 1))
        with open(trace, newline="") as f:
            rows = list(csv.reader(f))
    header, data = rows[0], np.array(rows[1:], dtype=float)
    return tuple(data[:, i] for i in range(len(header)))
