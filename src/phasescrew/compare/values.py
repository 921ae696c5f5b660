"""One quantity of an implementation bound to a chain: its value, or the result that says why there is none.

Shared by the in-process run (:func:`.comparison.run_comparison`) and
the isolated one (:func:`.isolate.isolated_values`, in a child process).

Derivative quantities (the registry's :data:`~phasescrew.contract.quantities.DERIVATIVES`) are
computed on the first ``inputs["derivative_states"]`` states when that entry is present (see
:mod:`.derivative_checks`); phasescrew's engine provides them through its tuple functions
(each the function of its registry name, ``dtau_dq(chain, q, v, a)``, bound by :func:`~.protocol.bind`). An
implementation that declares ``derivative_coordinates = "q"`` (:class:`~phasescrew.contract.Declared`):
``q``-derivatives with ``nq`` columns are mapped to the tangent columns through the Jacobian of
``integrate``, in process and in a child process alike; undeclared, ``nq`` columns are a named error. A frame-level quantity is
computed on the frames ``inputs["frames"]`` (default the chain's :attr:`~phasescrew.Chain.default_frames`), one
call per frame (:func:`~.protocol.bind`).

An implementation's exception is its quantity's ``error``, its message whole
(:func:`~.protocol.exception_text`); a ``SystemError`` raised by C code ("... returned a result with an
exception set", which hides the message) is reported as the exception it wraps, with what the
implementation printed while it ran (PyBullet prints its hint there), and the ``SystemError`` last.
"""

from __future__ import annotations

import contextlib
import functools
import os
import sys
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInputError, SetupError
from ..model.record import Chain
from ..reference import captured_output
from ..contract.quantities import BY_NAME
from .derivative_checks import coordinates_error, to_tangent
from .protocol import ARGUMENTS, Bound, call, exception_text
from ..report.result import QuantityResult, Status, not_offered

__all__ = ["quantity_value", "ExtraBase"]


@dataclass(frozen=True)
class ExtraBase:
    """A value shaped for ``nv + 6`` velocity coordinates (a free base the robot does not have): the comparison
    compares its fixed-base block (:func:`.comparison.run_comparison`)."""

    value: np.ndarray


def quantity_value(bound: Bound, name: str, chain: Chain, inputs: dict, *, extended: bool = False):
    """One quantity of a bound implementation (:func:`~.protocol.bind`): an array, or a ready result.

    ``extended``: a value (not a derivative) shaped for ``nv + 6`` coordinates comes back as :class:`ExtraBase`
    instead of a shape error.
    """
    if bound.unsupported is not None:
        return QuantityResult(Status.SKIPPED, reason=f"the implementation cannot represent this robot: "
                                                     f"{bound.unsupported}")
    if name not in bound.functions:
        return QuantityResult(Status.SKIPPED, reason=not_offered(name))
    spec = BY_NAME[name]
    n = inputs["q"].shape[0]
    if spec.is_derivative and "derivative_states" in inputs:
        n = min(n, int(inputs["derivative_states"]))
    frames = tuple(inputs.get("frames", chain.default_frames))
    expected = spec.result_shape(n, chain.dof, len(frames))
    function = bound.functions[name]
    if spec.per_frame:
        function = functools.partial(function, frames=frames)
    try:
        with _heard() as said:
            try:
                value = call(function, tuple(inputs[a][:n] for a in ARGUMENTS[name]), bound.batched)
            except SystemError as exc:
                raise _CLevel(exc, said) from exc
        if spec.wrt == "q" and bound.declared.derivative_coordinates == "q" and chain.nq != chain.nv and value.shape[-1:] == (chain.nq,):
            value = to_tangent(name, value, chain, inputs["q"][:n])
        if extended and not spec.is_derivative and value.shape != expected \
                and value.shape == spec.result_shape(n, chain.dof + 6, len(frames)):
            return ExtraBase(value)
        if value.shape != expected:
            said = coordinates_error(name, value.shape, chain) if spec.is_derivative else None
            raise InvalidInputError(said or f"returned shape {value.shape}, expected {expected}")
    except NotImplementedError as exc:
        return QuantityResult(Status.SKIPPED, reason=f"the implementation cannot compute it here: "
                                                     f"{' '.join(str(exc).split()) or 'not implemented'}")
    except SetupError:                      # the machine's problem (an unusable kernel cache): the run's, exit 2
        raise
    except _CLevel as exc:
        return QuantityResult(Status.ERROR, reason=exc.text())
    except (Exception, SystemExit) as exc:  # noqa: BLE001 - the implementation's failure is a result, not a crash
        return QuantityResult(Status.ERROR, reason=exception_text(exc))
    return value


class _CLevel(Exception):
    """A ``SystemError`` raised by C code, with what the implementation printed while it ran."""

    def __init__(self, exc: SystemError, said: list) -> None:
        super().__init__(str(exc))
        self.exc, self.said = exc, said

    def text(self) -> str:
        """The peer's own message, whole: the exception the ``SystemError`` wraps (its cause), then what it
        printed; the ``SystemError``'s own words last."""
        inner = self.exc.__cause__ or self.exc.__context__
        lines = [" ".join(line.split()) for chunk in self.said for line in chunk.splitlines() if line.strip()]
        parts = [exception_text(inner)] if inner is not None else []
        if lines:
            parts.append("it printed: " + " | ".join(lines))
        parts.append(f"reported by C code as {exception_text(self.exc)}")
        return "; ".join(parts)


@contextlib.contextmanager
def _heard():
    """What the implementation prints on the C-level stdout and stderr while it computes, also passed on (so
    that an outer capture, an isolated child's log, still receives it)."""
    said: list = []
    try:
        with captured_output() as said:
            try:
                yield said
            finally:
                for stream in (sys.stdout, sys.stderr):
                    with contextlib.suppress(Exception):
                        stream.flush()
    finally:
        text = "".join(said)
        if text.strip():
            with contextlib.suppress(OSError):
                os.write(1, text.encode("utf-8", "replace"))
