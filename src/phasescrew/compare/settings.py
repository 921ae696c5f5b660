"""The settings of a comparison run: :class:`RunSettings`, checked once, at construction.

Every entry point (:func:`~phasescrew.validate`, :func:`~phasescrew.diagnose`,
:func:`~phasescrew.compare.run_comparison`, :func:`phasescrew.conformance.run_matrix`,
:func:`phasescrew.testing.assert_matches_pinocchio`) takes ``settings=RunSettings(...)`` and the robot's
``options=LoadOptions(...)`` (:class:`phasescrew.model.LoadOptions`); their keyword arguments
(``samples=50``, ``floating_base=True``, ...) are a thin front that builds or amends them
(:func:`run_settings`). The command line builds them from its arguments (:mod:`phasescrew.cli.options`), the
conformance matrix passes one to every cell.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..contract.quantities import ALL_NAMES
from ..errors import InvalidInputError, InvalidTypeError
from ..model.options import LoadOptions

__all__ = ["RunSettings", "run_settings", "ARMATURE", "DTYPES", "BACKEND_CHOICES"]

#: The armature settings: the chain as loaded (``None``), none (``"zero"``) or the model's (``"model"``).
ARMATURE = (None, "zero", "model")
#: The engine settings a run may pin phasescrew's engine to (``None``: the process-wide one,
#: :func:`phasescrew.engine.get_backend`): :data:`phasescrew.engine.CHOICES`.
BACKEND_CHOICES = ("auto", "compiled", "numpy")
#: The dtypes a run may judge an implementation in (``None``: the one it declares, :class:`~phasescrew.contract.Declared`).
DTYPES = (None, "float32", "float64", "longdouble")


def _integer(value: Any, what: str, minimum: int | None = None) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, float, str)) and not hasattr(value, "__index__"):
        raise InvalidTypeError(f"{what} must be an integer, got {value!r}")
    try:
        n = int(value)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{what} must be an integer, got {value!r}") from None
    if minimum is not None and n < minimum:
        raise InvalidInputError(f"{what} must be at least {minimum}, got {n}")
    return n


def _names(value: Any, what: str) -> tuple[str, ...] | None:
    if value is None:
        return None
    if isinstance(value, str):
        value = [n for n in value.split(",") if n.strip()]
    if not isinstance(value, Sequence) and not hasattr(value, "__iter__"):
        raise InvalidTypeError(f"{what} must be a list of names, got {value!r}")
    return tuple(str(n).strip() for n in value)


@dataclass(frozen=True)
class RunSettings:
    """How one implementation is compared with Pinocchio on one robot; each field checked here (an
    :class:`~phasescrew.errors.InvalidInputError` otherwise).

    ``samples`` random states from ``seed`` (:func:`phasescrew.reference.draw_states`); ``tolerance``: the
    largest relative error that passes (finite, ``>= 0``); ``quantities``: registry names (default every one
    the implementation provides); ``derivative_samples``: the derivative quantities are compared on the first
    this many states (default :data:`~.derivative_checks.DERIVATIVE_SAMPLES`); ``backend``: the engine's
    backend while phasescrew's own engine is compared (``None``: the process-wide one,
    :func:`phasescrew.engine.get_backend`; ``"auto"``, ``"compiled"`` or ``"numpy"``: the run pins one engine per
    quantity, :func:`~.comparison.engine_backends`); ``isolate``: the implementation in child processes, ``timeout``
    seconds for the whole run (isolated runs only); ``dtype``: the precision the implementation is judged in
    (``None``: its declared ``DTYPE``, float64 when it declares none); ``armature``: ``"model"`` includes the
    model's armature in M, ``"zero"`` none, ``None`` takes the chain as loaded; ``frames``: the frame set of
    the frame-level quantities (default the root link and every leaf link); ``jobs``: the run's chunks of states
    evaluated in up to that many forked worker processes, Pinocchio and the implementation alike (:mod:`.chunks`;
    the results are those of ``jobs=1``, bit for bit; a run of one chunk, given values and isolated runs use one
    process). ``jobs`` is how the run is computed, not what is compared: no report names it.
    """

    samples: int = 1000
    seed: int = 0
    tolerance: float = 1e-9
    quantities: tuple[str, ...] | None = None
    derivative_samples: int | None = None
    backend: str | None = None
    isolate: bool = False
    timeout: float | None = None
    dtype: str | None = None
    armature: str | None = None
    frames: tuple[str, ...] | None = None
    jobs: int = 1

    def __post_init__(self) -> None:
        object.__setattr__(self, "samples", _integer(self.samples, "samples", 1))
        object.__setattr__(self, "seed", _integer(self.seed, "seed"))
        try:
            tolerance = float(self.tolerance)
        except (TypeError, ValueError):
            raise InvalidInputError(f"tolerance must be a finite number >= 0, got {self.tolerance!r}") from None
        if not (tolerance >= 0.0 and math.isfinite(tolerance)):
            raise InvalidInputError(f"tolerance must be a finite number >= 0, got {tolerance}")
        object.__setattr__(self, "tolerance", tolerance)
        quantities = _names(self.quantities, "quantities")
        unknown = [k for k in quantities or () if k not in ALL_NAMES]
        if unknown:
            raise InvalidInputError(f"unknown quantities {unknown}; known: {', '.join(ALL_NAMES)}")
        object.__setattr__(self, "quantities", quantities)
        if self.derivative_samples is not None:
            object.__setattr__(self, "derivative_samples",
                               _integer(self.derivative_samples, "derivative_samples", 1))
        if self.backend is not None and self.backend not in BACKEND_CHOICES:
            raise InvalidInputError(f"backend must be one of {', '.join(map(repr, BACKEND_CHOICES))}, got "
                                    f"{self.backend!r}")
        if not isinstance(self.isolate, (bool, int)) or self.isolate not in (0, 1):
            raise InvalidTypeError(f"isolate must be True or False, got {self.isolate!r}")
        object.__setattr__(self, "isolate", bool(self.isolate))
        self._check_timeout()
        if self.dtype not in DTYPES:
            raise InvalidInputError(f"dtype must be one of {', '.join(map(repr, DTYPES[1:]))} (or None), got "
                                    f"{self.dtype!r}")
        if self.armature not in ARMATURE:
            raise InvalidInputError(f"armature must be 'zero' or 'model' (or None), got {self.armature!r}")
        object.__setattr__(self, "frames", _names(self.frames, "frames"))
        if isinstance(self.jobs, bool) or not isinstance(self.jobs, (int, np.integer)) or self.jobs < 1:
            raise InvalidInputError(f"jobs must be a positive integer, got {self.jobs!r}")
        object.__setattr__(self, "jobs", int(self.jobs))

    def _check_timeout(self) -> None:
        if self.timeout is None:
            return
        try:
            timeout = float(self.timeout)
        except (TypeError, ValueError):
            timeout = math.nan
        if not (self.isolate and timeout > 0 and math.isfinite(timeout)):
            raise InvalidInputError(f"timeout must be a positive number of seconds, with isolate=True; got "
                                    f"{self.timeout}")
        object.__setattr__(self, "timeout", timeout)

    @classmethod
    def of(cls, settings: RunSettings | None = None, **keywords: Any) -> RunSettings:
        """``settings`` (default ``RunSettings()``) with the keywords given (not ``None``) replaced."""
        if settings is not None and not isinstance(settings, RunSettings):
            raise InvalidTypeError(f"settings must be a RunSettings, got {type(settings).__name__}")
        unknown = set(keywords) - FIELDS
        if unknown:
            raise InvalidTypeError(f"unknown setting(s) {', '.join(sorted(unknown))}")
        given = {k: v for k, v in keywords.items() if v is not None}
        base = settings if settings is not None else cls()
        return dataclasses.replace(base, **given) if given else base

    def replaced(self, **changes: Any) -> RunSettings:
        """These settings with ``changes`` (``None`` values included: ``replaced(timeout=None)``)."""
        return dataclasses.replace(self, **changes)


#: The field names of :class:`RunSettings` and of :class:`~phasescrew.model.LoadOptions`.
FIELDS = frozenset(f.name for f in dataclasses.fields(RunSettings))
LOAD_FIELDS = frozenset(f.name for f in dataclasses.fields(LoadOptions))


def run_settings(settings: RunSettings | None, options: LoadOptions | None, keywords: Mapping[str, Any],
                 defaults: Mapping[str, Any] | None = None) -> tuple[RunSettings, LoadOptions]:
    """The entry points' thin front: ``(RunSettings, LoadOptions)`` from ``settings``, ``options`` and the keywords
    of either (each keyword given replaces its field; ``defaults``: the entry point's own defaults, for fields
    that neither ``settings`` nor a keyword sets). An unknown keyword is an
    :class:`~phasescrew.errors.InvalidTypeError` naming it."""
    unknown = set(keywords) - FIELDS - LOAD_FIELDS
    if unknown:
        raise InvalidTypeError(f"unknown keyword argument(s) {', '.join(sorted(unknown))} (settings: "
                               f"{', '.join(sorted(FIELDS))}; load options: {', '.join(sorted(LOAD_FIELDS))})")
    base = settings if settings is not None else RunSettings.of(None, **dict(defaults or {}))
    run = RunSettings.of(base, **{k: v for k, v in keywords.items() if k in FIELDS})
    load = LoadOptions.of(options, **{k: v for k, v in keywords.items() if k in LOAD_FIELDS})
    return run, load
