"""Where a comparison's two sides come from: the implementation's values (:class:`ValueSource`) and Pinocchio's
(:func:`reference_values`), each switch and retry written once.

A :class:`ValueSource` gives an implementation's values of some quantities on some states: an array per
quantity, or the :class:`~phasescrew.report.result.QuantityResult` that says why there is none (its error, a
skip). Three kinds, chosen once per run by :func:`value_source`:

* :class:`GivenValues`: arrays computed elsewhere (``values=`` of :func:`~.comparison.run_comparison` and
  :func:`~phasescrew.diagnose`), sliced to the states asked for;
* :class:`InProcess`: the implementation bound to the chain here (:func:`~.protocol.bind`), each quantity by
  :func:`~.values.quantity_value`; what it logs while it computes is collected (``listen``: evidence for the
  diagnosis, :func:`~phasescrew.report.messages.capture_messages`);
* :class:`Isolated`: the same in child processes (:func:`~.isolate.isolated_values`), within the run's time
  limit: the first call has the whole ``timeout``, the later ones what is left of it; the messages name the
  run's limit; what the children print is collected.

The comparison run (:mod:`.comparison`: the chunks, the derivatives, the differences of an implementation's own
values, :mod:`.own_values`) and the importer-bug corpus (:mod:`phasescrew.corpus`) ask a source and never
switch on the kind themselves.

:func:`reference_values` is the reference side's one retry: when Pinocchio's ``M`` is numerically singular at
some state (``LinAlgError``), the quantities that solve with it are skipped with :data:`SINGULAR_REFERENCE`, a
note says so, and the states are evaluated once more without them.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable, Sequence
from contextlib import AbstractContextManager
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from ..model.record import Chain
from ..report.messages import capture_messages
from .protocol import Bound, bind
from .values import quantity_value

__all__ = ["ValueSource", "GivenValues", "InProcess", "Isolated", "value_source", "reference_values",
           "SINGULAR_REFERENCE", "Value"]

#: Why the quantities that solve with ``M`` are skipped when Pinocchio's solve of ``M v = p`` fails.
SINGULAR_REFERENCE = "Pinocchio's mass matrix is numerically singular at some state"

#: One quantity's value from a source: its array, or the result saying why there is none.
Value = Any
#: ``pin(names)``: a context manager within which phasescrew's engine computes ``names`` on the engine the run pinned
#: for them (:func:`.comparison.engine_backends`); ``None``: nothing pinned.
Pin = Callable[[Sequence[str]], AbstractContextManager[Any]]


def _pinned(pin: Pin | None, names: Sequence[str]) -> AbstractContextManager[Any]:
    return contextlib.nullcontext() if pin is None else pin(names)


class ValueSource(Protocol):
    """The implementation's side of a comparison (module docstring)."""

    #: what an isolated implementation printed on its stdout and stderr while it computed (a note of the report)
    printed: list[str]
    #: what an implementation in process logged at WARNING and above while it computed its values (``listen``)
    messages: list[str]

    def values(self, names: Sequence[str], inputs: dict, *, listen: bool = False,
               extended: bool = False) -> dict[str, Value]:
        """Each quantity of ``names`` on the states ``inputs`` (``q, v, a, tau, p`` and the ``frames``): an array or
        a :class:`~phasescrew.report.result.QuantityResult`. ``listen``: collect what the implementation logs
        (in process) into :attr:`messages`; what an isolated one prints is always collected (:attr:`printed`).
        ``extended``: a value shaped for ``nv + 6`` coordinates comes back as :class:`~.values.ExtraBase`
        (:func:`~.values.quantity_value`, in process and in a child process alike)."""
        ...


@dataclass
class GivenValues:
    """Values computed elsewhere: quantity -> ``(samples, ...)`` array on the run's states (one chunk)."""

    given: dict[str, np.ndarray]
    messages: list[str] = field(default_factory=list)
    printed: list[str] = field(default_factory=list)

    def values(self, names: Sequence[str], inputs: dict, *, listen: bool = False,
               extended: bool = False) -> dict[str, Value]:
        n = int(inputs["q"].shape[0])
        return {k: np.asarray(self.given[k], dtype=float)[:n] for k in names if k in self.given}


@dataclass
class InProcess:
    """The implementation bound to the chain in this process; ``pin``: each quantity computed within ``pin((k,))``."""

    bound: Bound
    chain: Chain
    messages: list[str] = field(default_factory=list)
    printed: list[str] = field(default_factory=list)
    pin: Pin | None = None

    def values(self, names: Sequence[str], inputs: dict, *, listen: bool = False,
               extended: bool = False) -> dict[str, Value]:
        def each() -> dict[str, Value]:
            out = {}
            for k in names:
                with _pinned(self.pin, (k,)):
                    out[k] = quantity_value(self.bound, k, self.chain, inputs, extended=extended)
            return out
        if not listen:
            return each()
        with capture_messages() as logged:     # what it logs (Drake's parser warnings): evidence
            out = each()
        self.messages.extend(logged)
        return out


@dataclass
class Isolated:
    """The implementation in child processes, ``timeout`` seconds (``None``: no limit) for the whole run; ``pin``:
    each call's quantities computed within ``pin(names)`` (the child inherits the engine's setting)."""

    implementation: Any
    chain: Chain
    timeout: float | None = None
    messages: list[str] = field(default_factory=list)
    printed: list[str] = field(default_factory=list)
    deadline: float | None = None
    started: bool = False
    pin: Pin | None = None

    def __post_init__(self) -> None:
        if self.timeout is not None and self.deadline is None:
            self.deadline = time.monotonic() + float(self.timeout)

    def values(self, names: Sequence[str], inputs: dict, *, listen: bool = False,
               extended: bool = False) -> dict[str, Value]:
        from .isolate import isolated_values
        left = self.timeout
        if self.started and self.deadline is not None:
            left = max(1e-3, self.deadline - time.monotonic())
        self.started = True
        with _pinned(self.pin, names):
            return isolated_values(self.implementation, self.chain, list(names), inputs, timeout=left,
                                   printed=self.printed, limit=self.timeout, extended=extended)


def value_source(implementation: Any, chain: Chain, *, values: dict[str, np.ndarray] | None = None,
                 isolate: bool = False, timeout: float | None = None,
                 pin: Pin | None = None) -> GivenValues | InProcess | Isolated:
    """The source of a run: the ``values`` given, else the implementation in child processes (``isolate``,
    ``timeout`` seconds for the run) or bound here (:func:`~.protocol.bind`; its failure to bind raises); ``pin``:
    the engine pinned per quantity (:data:`Pin`)."""
    if values is not None:
        return GivenValues(values)
    if isolate:
        return Isolated(implementation, chain, timeout, pin=pin)
    return InProcess(bind(implementation, chain), chain, pin=pin)


def reference_values(evaluate: Callable[[list[str]], dict], names: Sequence[str], solving: Sequence[str], *,
                     skipped: dict[str, str], notes: list[str], said: Sequence[str] | None = None
                     ) -> tuple[dict, list[str]]:
    """``(evaluate(names), names)``; when Pinocchio's ``M`` is numerically singular at some state
    (``LinAlgError``), each of ``solving`` is skipped (``skipped[k] = SINGULAR_REFERENCE``), a note names
    ``said`` (default ``solving``), and ``evaluate`` runs once more on the names left: ``(its values, those
    names)``."""
    try:
        return evaluate(list(names)), list(names)
    except np.linalg.LinAlgError:
        for k in solving:
            skipped[k] = SINGULAR_REFERENCE
        notes.append(SINGULAR_REFERENCE + ": " + ", ".join(solving if said is None else said) + " are skipped")
        left = [k for k in names if k not in solving]
        return evaluate(left), left
