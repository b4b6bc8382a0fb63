"""armbench: the judge of ABB's flexible-arm benchmark, in-process.

Judge, simulate and design controllers from a notebook with the CLI's figures, bit for bit::

    import armbench
    m = armbench.model("nom")                       # the judge's own plant, per gear slope
    k = armbench.Controller.state_space(a, b, c, d) # a discrete controller at 0.5 ms
    r = armbench.judge(k)                           # every run, requirement and margin
    r.k_total, r.valid, r.criteria_frame()
    t, y, u, z, w, v, deflection = armbench.simulate(k, "nom")

See ``docs/python.md`` for the tutorial.
"""

from . import _armbench
from ._armbench import ArmbenchError, ModuleError
from ._controller import Controller
from ._judge import Margin, Requirement, Result, Simulation, criteria, judge, judge_many, loop_response, simulate
from ._model import Model, StateSpaceMatrices, model, models

#: The judge's scoring revision: figures of different revisions are not comparable.
SCORING_REVISION: int = _armbench.SCORING_REVISION
#: The benchmark's sample time, s.
SAMPLE_TIME_S: float = _armbench.SAMPLE_TIME_S
#: The seed of the benchmark's own noise sequence.
BENCHMARK_SEED: int = _armbench.BENCHMARK_SEED
#: The largest order ``Controller.state_space`` accepts.
MAX_ORDER: int = _armbench.MAX_ORDER
__version__: str = _armbench.JUDGE_VERSION

__all__ = [
    "ArmbenchError",
    "BENCHMARK_SEED",
    "Controller",
    "MAX_ORDER",
    "Margin",
    "Model",
    "ModuleError",
    "Requirement",
    "Result",
    "SAMPLE_TIME_S",
    "SCORING_REVISION",
    "Simulation",
    "StateSpaceMatrices",
    "criteria",
    "judge",
    "judge_many",
    "loop_response",
    "model",
    "models",
    "simulate",
]
