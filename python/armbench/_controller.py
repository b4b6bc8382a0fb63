"""Controllers: linear ones written as ``armbench-controller/v1`` documents (judged natively with
the arithmetic of the module ``armbench build-controller`` writes), WebAssembly modules, and the
built-in example PID."""

from __future__ import annotations

import json
import math
import os
from typing import Any, Dict, Optional, Sequence, Tuple, Union

import numpy as np

from . import _armbench

SAMPLE_TIME_S: float = _armbench.SAMPLE_TIME_S
#: How far a system's sample time may be from 0.5 ms (as the document reader allows).
_SAMPLE_TIME_TOLERANCE_S = 1e-12

PathLike = Union[str, "os.PathLike[str]"]


def _real_array(name: str, value: Any, ndim: Tuple[int, ...]) -> np.ndarray:
    """``value`` as a float64 array of one of the dimensions in ``ndim``, or ``ValueError``
    naming the argument and the reason. Any real dtype and memory layout is accepted."""
    try:
        array = np.asarray(value)
    except Exception as e:  # a ragged list, an object numpy cannot read
        raise ValueError(f"{name}: not an array of numbers ({e})") from None
    if array.dtype.kind == "c":
        raise ValueError(f"{name}: complex values; a controller's matrices are real")
    if array.dtype.kind not in "biuf":
        raise ValueError(f"{name}: expected real numbers, got an array of dtype {array.dtype}")
    array = np.ascontiguousarray(array, dtype=np.float64)
    if array.ndim not in ndim:
        raise ValueError(f"{name}: expected {' or '.join(f'{n}-d' for n in ndim)}, got shape {array.shape}")
    bad = np.argwhere(~np.isfinite(array))
    if bad.size:
        where = "".join(f"[{i}]" for i in bad[0])
        raise ValueError(f"{name}{where}: {array[tuple(bad[0])]} is not a finite number")
    return array


def _limits(output_limits: Optional[Sequence[float]]) -> Optional[list]:
    if output_limits is None:
        return None
    lo_hi = _real_array("output_limits", output_limits, (1,))
    if lo_hi.shape != (2,):
        raise ValueError(f"output_limits: expected (lo, hi) in Nm, got {lo_hi.shape[0]} numbers")
    return [float(lo_hi[0]), float(lo_hi[1])]


def _check_input(input: str) -> str:
    if input not in ("error", "y"):
        raise ValueError(f"input: expected \"error\" (e = 0 - y) or \"y\", got {input!r}")
    return input


class Controller:
    """A controller the judge can run: make one with :meth:`state_space`,
    :meth:`transfer_function`, :meth:`from_control`, :meth:`wasm`, :meth:`builtin` or
    :meth:`from_json`.

    A linear controller (a state space or a transfer function at 0.5 ms) is judged natively with
    exactly the arithmetic of the module ``armbench build-controller`` writes for its document
    (:meth:`to_wasm`), so its figures are that module's, bit for bit; only the fuel figures,
    which exist for WebAssembly alone, differ.
    """

    __slots__ = ("_native",)

    def __init__(self, native: "_armbench._Controller") -> None:
        if not isinstance(native, _armbench._Controller):
            raise TypeError("make a Controller with Controller.state_space, .transfer_function, "
                            ".from_control, .wasm, .builtin or .from_json")
        self._native = native

    # -- making one -------------------------------------------------------------------------

    @classmethod
    def _from_document(cls, document: Dict[str, Any], source: Optional[str]) -> "Controller":
        text = json.dumps(document, allow_nan=False)
        return cls(_armbench._Controller.from_document(text, source))

    @classmethod
    def state_space(
        cls,
        a: Any,
        b: Any,
        c: Any,
        d: Any,
        input: str = "error",
        output_limits: Optional[Sequence[float]] = None,
        anti_windup_gain: Optional[Any] = None,
        *,
        name: Optional[str] = None,
    ) -> "Controller":
        """``u = C x + D v``, ``x <- A x + B v`` per 0.5 ms sample, with ``v = 0 - y``
        (``input="error"``) or ``v = y``; ``output_limits=(lo, hi)`` clamps ``u`` (Nm), and
        ``anti_windup_gain`` (n numbers, with ``output_limits``) tells the state the clamped
        output (see controller-abi/README.md §11). ``b`` and ``c`` may be 1-d or a column/row;
        ``d`` a number or 1×1."""
        a_ = _real_array("state_space.a", a, (0, 1, 2))
        if a_.size == 0:
            n = 0
        elif a_.ndim == 2 and a_.shape[0] == a_.shape[1]:
            n = a_.shape[0]
        elif a_.size == 1:
            n = 1  # a first-order controller's A given as a number
        else:
            raise ValueError(f"state_space.a: expected a square n×n matrix, got shape {a_.shape}")
        b_ = _real_array("state_space.b", b, (1, 2)).reshape(-1)
        c_ = _real_array("state_space.c", c, (1, 2)).reshape(-1)
        d_ = _real_array("state_space.d", d, (0, 1, 2)).reshape(-1)
        if b_.size != n:
            raise ValueError(f"state_space.b: expected {n} numbers (one per state), got {b_.size}")
        if c_.size != n:
            raise ValueError(f"state_space.c: expected {n} numbers (one per state), got {c_.size}")
        if d_.size != 1:
            raise ValueError(f"state_space.d: expected one number (a SISO controller), got {d_.size}")
        document: Dict[str, Any] = {
            "schema": _armbench.CONTROLLER_SCHEMA,
            "sample_time_s": SAMPLE_TIME_S,
            "input": _check_input(input),
            "state_space": {
                "a": a_.reshape(n, n).tolist() if n else [],
                "b": b_.tolist(),
                "c": c_.tolist(),
                "d": float(d_[0]),
            },
        }
        limits = _limits(output_limits)
        if limits is not None:
            document["output_limits_nm"] = limits
        if anti_windup_gain is not None:
            gain = _real_array("anti_windup_gain", anti_windup_gain, (1, 2)).reshape(-1)
            document["anti_windup_gain"] = gain.tolist()
        return cls._from_document(document, name)

    @classmethod
    def transfer_function(
        cls,
        num: Any,
        den: Any,
        input: str = "error",
        output_limits: Optional[Sequence[float]] = None,
        *,
        name: Optional[str] = None,
    ) -> "Controller":
        """``H(z) = (num[0] + num[1] z⁻¹ + …) / (den[0] + den[1] z⁻¹ + …)`` at 0.5 ms
        (coefficients of ``z⁰, z⁻¹, …``, as scipy's ``lfilter`` takes them)."""
        document: Dict[str, Any] = {
            "schema": _armbench.CONTROLLER_SCHEMA,
            "sample_time_s": SAMPLE_TIME_S,
            "input": _check_input(input),
            "transfer_function": {
                "num": _real_array("transfer_function.num", num, (1,)).tolist(),
                "den": _real_array("transfer_function.den", den, (1,)).tolist(),
            },
        }
        limits = _limits(output_limits)
        if limits is not None:
            document["output_limits_nm"] = limits
        return cls._from_document(document, name)

    @classmethod
    def from_control(
        cls,
        sys: Any,
        input: str = "error",
        output_limits: Optional[Sequence[float]] = None,
        anti_windup_gain: Optional[Any] = None,
        *,
        name: Optional[str] = None,
    ) -> "Controller":
        """A discrete python-control system (``StateSpace`` or ``TransferFunction``) at
        ``dt = 0.0005``, SISO, from ``input`` to the torque. A continuous one is refused with
        the line that discretises it."""
        try:
            import control
        except ImportError:
            raise ImportError("Controller.from_control needs python-control: pip install control") from None
        if not isinstance(sys, (control.StateSpace, control.TransferFunction)):
            raise ValueError(f"sys: expected a python-control StateSpace or TransferFunction, got {type(sys).__name__}")
        dt = sys.dt
        if dt is None or dt is True or dt == 0:
            raise ValueError(
                "sys: a continuous-time system; discretise it at the benchmark's 0.5 ms first: "
                "control.c2d(sys, 0.0005, method='zoh')"
            )
        if abs(float(dt) - SAMPLE_TIME_S) > _SAMPLE_TIME_TOLERANCE_S:
            raise ValueError(
                f"sys: sample time {dt} s; the benchmark samples every 0.0005 s: "
                "control.sample_system(sys_continuous, 0.0005) or resample the design"
            )
        if sys.ninputs != 1 or sys.noutputs != 1:
            raise ValueError(f"sys: {sys.ninputs} inputs and {sys.noutputs} outputs; a controller is SISO ({input} -> torque)")
        ss = control.ss(sys)
        return cls.state_space(ss.A, ss.B, ss.C, ss.D, input=input, output_limits=output_limits,
                               anti_windup_gain=anti_windup_gain, name=name)

    @classmethod
    def wasm(cls, module: Union[bytes, bytearray, memoryview, PathLike]) -> "Controller":
        """A WebAssembly module (binary or text) from a path or its bytes, checked as
        ``armbench judge`` checks it; a refused module raises :class:`armbench.ModuleError`.
        It runs in the judge's sandbox, with the fuel figures of the CLI."""
        if isinstance(module, (bytes, bytearray, memoryview)):
            return cls(_armbench._Controller.from_wasm(bytes(module)))
        if isinstance(module, (str, os.PathLike)):
            return cls(_armbench._Controller.from_wasm_file(os.fspath(module)))
        raise ValueError(f"module: expected a path or bytes, got {type(module).__name__}")

    @classmethod
    def builtin(cls, name: str = "pid") -> "Controller":
        """A controller the judge carries: ``"pid"``, the organisers' example PID (SPEC §7)."""
        return cls(_armbench._Controller.builtin(name))

    @classmethod
    def from_json(cls, document: Union[str, Dict[str, Any], PathLike]) -> "Controller":
        """A controller document: its JSON text, the parsed object, or a path to the file."""
        if isinstance(document, dict):
            return cls(_armbench._Controller.from_document(json.dumps(document, allow_nan=False), None))
        if isinstance(document, os.PathLike) or (isinstance(document, str) and not document.lstrip().startswith("{")):
            path = os.fspath(document)
            with open(path, encoding="utf-8") as f:
                return cls(_armbench._Controller.from_document(f.read(), path))
        if isinstance(document, str):
            return cls(_armbench._Controller.from_document(document, None))
        raise ValueError(f"document: expected JSON text, a dict or a path, got {type(document).__name__}")

    # -- what it is ---------------------------------------------------------------------------

    @property
    def kind(self) -> str:
        """``"linear"``, ``"wasm"`` or ``"builtin"``."""
        return self._native.kind

    @property
    def order(self) -> Optional[int]:
        """The number of states of a linear controller."""
        return self._native.order

    @property
    def source(self) -> str:
        """How result documents name it."""
        return self._native.source

    @property
    def sha256(self) -> Optional[str]:
        """SHA-256 of the module judged (for a linear controller, of :meth:`to_wasm`'s bytes)."""
        return self._native.sha256

    def to_json(self, path: Optional[PathLike] = None) -> str:
        """The ``armbench-controller/v1`` document (written to ``path`` too, if given)."""
        text = self._native.document
        if text is None:
            raise ValueError(f"to_json: {self.source} is not a linear controller document")
        if path is not None:
            with open(os.fspath(path), "w", encoding="utf-8") as f:
                f.write(text)
        return text

    def to_wasm(self, path: Optional[PathLike] = None) -> bytes:
        """The module ``armbench build-controller`` writes for :meth:`to_json`'s document,
        byte for byte (written to ``path`` too, if given)."""
        data = bytes(self._native.wasm_bytes())
        if path is not None:
            with open(os.fspath(path), "wb") as f:
                f.write(data)
        return data

    def respond(self, y: Any) -> np.ndarray:
        """The torques a fresh instance gives for the measurements ``y`` (rad), Nm."""
        values = _real_array("y", y, (1,))
        return np.array(self._native.respond(values.tolist()), dtype=np.float64)

    def __repr__(self) -> str:
        return repr(self._native)


def native(controller: Any, what: str = "controller") -> "_armbench._Controller":
    if not isinstance(controller, Controller):
        raise ValueError(f"{what}: expected an armbench.Controller, got {type(controller).__name__} "
                         "(make one with Controller.state_space, .from_control, .wasm or .builtin)")
    return controller._native
