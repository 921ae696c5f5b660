"""One quantity of an implementation bound to a chain: its value, or the result that says why there is none.

Shared by the in-process run (:func:`.comparison.run_comparison`) and
the isolated one (:func:`.isolate.isolated_values`, in a child process).
"""

from __future__ import annotations

from ..errors import InvalidInputError
from ..model.chain import Chain
from ..reference.quantities import BY_NAME
from .protocol import ARGUMENTS, call, exception_text
from .result import QuantityResult, Status

__all__ = ["quantity_value"]


def quantity_value(bound, name: str, chain: Chain, inputs: dict):
    """One quantity of a bound implementation (:func:`~.protocol.bind`): an array, or a ready result."""
    if bound.unsupported is not None:
        return QuantityResult(Status.SKIPPED, reason=f"the implementation cannot represent this robot: "
                                                     f"{bound.unsupported}")
    if name not in bound.functions:
        return QuantityResult(Status.SKIPPED, reason=f"the implementation has no {name}")
    expected = BY_NAME[name].result_shape(inputs["q"].shape[0], chain.dof)
    try:
        value = call(bound.functions[name], tuple(inputs[a] for a in ARGUMENTS[name]), bound.batched)
        if value.shape != expected:
            raise InvalidInputError(f"returned shape {value.shape}, expected {expected}")
    except NotImplementedError as exc:
        return QuantityResult(Status.SKIPPED, reason=f"the implementation cannot compute it here: "
                                                     f"{' '.join(str(exc).split()) or 'not implemented'}")
    except (Exception, SystemExit) as exc:  # noqa: BLE001 - the implementation's failure is a result, not a crash
        return QuantityResult(Status.ERROR, reason=exception_text(exc))
    return value
