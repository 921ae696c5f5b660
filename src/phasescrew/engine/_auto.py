"""``backend="auto"``: which engine serves a call, and what has served each function (:func:`backend_info`).

The rule (:func:`choose`), per call of a public function with compiled kernels:

1. its kernels are loaded in this process: the compiled kernels serve it;
2. else, while the numpy engine's work served so far by ``"auto"`` plus this call's, estimated as
   :data:`NUMPY_SECONDS_PER_JOINT_STATE` times states times joints, stays below :data:`THRESHOLD_SECONDS`, the
   numpy engine serves it (numba is not imported);
3. the call that reaches the threshold, and every later one, "engages" the compiled backend: the call's
   kernels load from the disk cache if they are there (this call waits for the load, about
   :data:`THRESHOLD_SECONDS`, and runs them), else they start compiling in the background
   (:func:`.compiled.compile_in_background`) and the numpy engine serves the call, and every call,
   until they are in the cache.

Why a budget of numpy work and not a batch size alone: loading the kernels costs a fresh process about half a
second (numba's import and its registries, 0.4-0.9 s measured on this project's 2-core machine), which a
single call of ``mass_matrix`` on fewer than about 10^6 joint-states does not save, but a loop of such calls
does; the budget makes the first call that would pay, counted over the calls so far, the one that loads.
The estimates are the numpy engine's measured cost (``reports/bench``: 0.1-0.6 µs per joint-state for the
values, 6-30 µs for the derivatives), rounded to one figure per family.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass, field

from . import compiled

__all__ = ["THRESHOLD_SECONDS", "NUMPY_SECONDS_PER_JOINT_STATE", "BackendInfo", "info", "choose", "served",
           "states_of", "numpy_seconds", "reset"]

#: Estimated seconds of numpy work after which ``"auto"`` loads the compiled kernels (what loading them costs).
THRESHOLD_SECONDS = 0.5
#: The numpy engine's cost per state and joint, by family (:func:`._catalog.family_of`).
NUMPY_SECONDS_PER_JOINT_STATE = {"values": 0.3e-6, "derivatives": 8e-6}

_lock = threading.Lock()
_state: dict = {"numpy_seconds": 0.0, "engaged": False}
_served: dict[str, dict[str, int]] = {}
_last: dict[str, str] = {}


@dataclass(frozen=True)
class BackendInfo:
    """What :func:`phasescrew.engine.backend_info` reports.

    ``setting``: the process-wide choice (:func:`~phasescrew.engine.get_backend`); ``engaged``: ``"auto"``
    now serves every call with compiled kernels when they load without a compile; ``numpy_seconds``: the
    numpy work ``"auto"`` estimated before it engaged, against ``threshold_seconds``; ``loaded``: the compiled
    kernels loaded in this process; ``compiling``: those compiling in the background; ``served``: per public
    function, how many calls each engine served; ``last``: the engine of each function's last call.
    """

    setting: str
    engaged: bool
    numpy_seconds: float
    threshold_seconds: float
    loaded: tuple = ()
    compiling: tuple = ()
    served: dict = field(default_factory=dict)
    last: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"setting": self.setting, "engaged": self.engaged, "numpy_seconds": self.numpy_seconds,
                "threshold_seconds": self.threshold_seconds, "loaded": list(self.loaded),
                "compiling": list(self.compiling), "served": {k: dict(v) for k, v in self.served.items()},
                "last": dict(self.last)}


def info(setting: str) -> BackendInfo:
    """Which engine has served each public function in this process, and the state of ``"auto"``, under the
    process-wide ``setting`` (:func:`phasescrew.engine.backend_info`)."""
    with _lock:
        return BackendInfo(setting, bool(_state["engaged"]), float(_state["numpy_seconds"]),
                           THRESHOLD_SECONDS, compiled.loaded_kernels(), compiled.background_compiling(),
                           {k: dict(v) for k, v in _served.items()}, dict(_last))


def states_of(arrays) -> int:
    """The number of states of a call: the product of the broadcast leading axes of its state arrays."""
    import numpy as np
    lead = [a.shape[:-1] for a in arrays if getattr(a, "ndim", 0) >= 1]
    try:
        return int(math.prod(np.broadcast_shapes(*lead))) if lead else 1
    except ValueError:
        return max((int(math.prod(s)) for s in lead), default=1)


def numpy_seconds(function: str, chain, states: int) -> float:
    """The numpy engine's estimated seconds for ``function`` on ``states`` states of ``chain``."""
    return float(states) * max(1, int(chain.n_joints)) * NUMPY_SECONDS_PER_JOINT_STATE[compiled.family_of(function)]


def _needed(function: str, chain) -> tuple:
    kernels = compiled.kernels_of(function)
    return kernels if chain.has_mimic else kernels[:1]


def choose(function: str, chain, states: int, *, work_seconds: float | None = None) -> str:
    """``"compiled"`` or ``"numpy"`` for one call (the rule of the module docstring); loads, or starts compiling
    in the background, the call's kernels when the call engages the compiled backend.

    ``work_seconds`` (a caller that knows its whole run, :func:`phasescrew.engine.backend.resolve`): the numpy
    seconds of that run, compared with the threshold alone (the process's budget is neither counted nor
    changed), and kernels that are not in the disk cache mean the numpy engine: nothing compiles for it.
    """
    needed = _needed(function, chain)
    if not needed:
        return "numpy"
    if all(compiled.loaded(k) for k in needed):
        return "compiled"
    if work_seconds is not None:
        if work_seconds < THRESHOLD_SECONDS or compiled.missing(needed):
            return "numpy"
    else:
        cost = numpy_seconds(function, chain, states)
        with _lock:
            if not _state["engaged"] and _state["numpy_seconds"] + cost < THRESHOLD_SECONDS:
                _state["numpy_seconds"] += cost
                return "numpy"
            _state["engaged"] = True
        pending = set(compiled.background_compiling())
        if pending & set(needed) or compiled.missing(needed):
            compiled.compile_in_background(needed)
            return "numpy"
    compiled.load_kernels(needed)
    return "compiled"


def served(function: str, which: str) -> None:
    """Count one call of ``function`` served by ``which``."""
    with _lock:
        counts = _served.setdefault(function, {})
        counts[which] = counts.get(which, 0) + 1
        _last[function] = which


def reset() -> None:
    """Forget the numpy work counted and the calls served (the loaded kernels stay loaded)."""
    with _lock:
        _state.update(numpy_seconds=0.0, engaged=False)
        _served.clear()
        _last.clear()
