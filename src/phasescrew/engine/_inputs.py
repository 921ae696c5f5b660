"""What the engine accepts as a state array, and what it does with non-finite numbers.

A state array (``q``, ``v``, ``a``, ``p``, ``tau``) is anything
:func:`numpy.asarray` makes into real numbers: floats, integers, booleans,
or objects that ``float()`` converts. Complex input is an
:class:`~phasescrew.errors.InvalidInputError`, even with a zero imaginary part:
numpy would silently drop the imaginary part (with only a
``ComplexWarning``), and complex-step differentiation, the usual reason to
pass one, is not supported. Strings, bytes, dates and other non-numeric
dtypes are refused too (numpy would parse ``"1.5"``).

Refused, with an :class:`~phasescrew.InvalidInputError` naming the argument
(:func:`check_call`, run by every public engine function before any work):
a first argument that is not a :class:`~phasescrew.Chain`; a ragged nested
list (numpy's "inhomogeneous shape" ``ValueError``); ``None`` anywhere in a
list (numpy would make it NaN silently); state arrays whose leading (batch)
axes do not broadcast against each other (``q`` ``(3, nq)`` with ``v``
``(4, nv)``). A last axis of the wrong length names the robot and the sizes
it has (:mod:`phasescrew.engine.numpy._batch`).

Non-finite numbers (NaN, +-inf) are not refused: every state is computed
independently, so a non-finite state gives non-finite outputs for that
state only, and the other states' outputs are exactly those they have
alone, in both backends and for every function (the solves of the numpy
engine included: :func:`phasescrew.engine.numpy._ops.solve_states`). Infinite
inputs may make numpy issue ``RuntimeWarning``s ("invalid value encountered
in ..."). ``validate`` draws finite states itself and
counts, and names, the states where an implementation's output is not
finite.

An ``out=`` array (both backends) must be a writeable C-contiguous float64
array of the result's shape that does not overlap the inputs
(:func:`check_out`); a result computed elsewhere is copied into it
(:func:`into_out`).
"""

from __future__ import annotations

import numpy as np

from ..errors import InvalidInputError

__all__ = ["real_states", "check_call", "check_out", "into_out"]


def real_states(a, what: str = "state array") -> np.ndarray:
    """``a`` as a float64 array; :class:`~phasescrew.InvalidInputError` for complex, non-numeric, ragged or
    ``None``-holding input (``what`` names the argument in the message)."""
    if a is None:
        raise InvalidInputError(f"{what} is None: pass an array of real numbers")
    try:
        arr = np.asarray(a)
    except ValueError as exc:                 # a ragged nested list
        raise InvalidInputError(f"{what} is not a rectangular array of numbers (rows of different lengths?): "
                                f"{exc}") from None
    kind = arr.dtype.kind
    if kind == "O" and any(x is None for x in arr.flat):
        raise InvalidInputError(f"{what} holds None: pass real numbers (numpy would make it NaN silently)")
    if kind in "biuf":
        return arr.astype(float, copy=False)
    if kind == "c":
        raise InvalidInputError(f"{what} is complex ({arr.dtype}): phasescrew's dynamics take real states "
                                "(numpy would drop the imaginary part silently); pass .real if that is meant")
    if kind == "O":
        try:
            return arr.astype(float)
        except (TypeError, ValueError) as exc:
            raise InvalidInputError(f"{what} holds objects that are not real numbers: {exc}") from None
    raise InvalidInputError(f"{what} must hold real numbers, not {arr.dtype} values")


def check_call(function: str, names, chain, arrays) -> list:
    """The checks of every public engine function before its work: ``chain`` a :class:`~phasescrew.Chain`,
    each state array real (:func:`real_states`, named by ``names``), their leading axes broadcastable.

    Returns the arrays as float64 arrays (the functions then convert nothing again).
    """
    from ..model.record import Chain
    if not isinstance(chain, Chain):
        raise InvalidInputError(f"{function}: the first argument must be a phasescrew Chain (phasescrew.load_robot, "
                                f"phasescrew.load_urdf), got {type(chain).__name__}")
    out = [real_states(a, f"{function}: {name}") for name, a in zip(names, arrays)]
    leads = [a.shape[:-1] for a in out if a.ndim >= 1]
    if all(x == leads[0] for x in leads):               # the usual call: equal leading axes, nothing to broadcast
        return out
    try:
        np.broadcast_shapes(*(a.shape[:-1] for a in out if a.ndim >= 1))
    except ValueError:
        shapes = ", ".join(f"{name} {a.shape}" for name, a in zip(names, out))
        raise InvalidInputError(f"{function}: the leading (batch) axes of the state arrays do not broadcast "
                                f"against each other: {shapes}") from None
    return out


def check_out(chain, out, shape, inputs) -> np.ndarray:
    """``out`` if it can take a result of ``shape`` (writeable, C-contiguous float64) without overlapping ``inputs``."""
    if not (isinstance(out, np.ndarray) and out.shape == shape and out.dtype == np.float64
            and out.flags.c_contiguous and out.flags.writeable):
        if not isinstance(out, np.ndarray):
            got = type(out).__name__
        else:
            wrong = ([f"shape {out.shape}"] if out.shape != shape else []) + \
                ([f"dtype {out.dtype}"] if out.dtype != np.float64 else []) + \
                ([] if out.flags.c_contiguous else ["not C-contiguous (np.empty(shape), not np.empty_like)"]) + \
                ([] if out.flags.writeable else ["read-only"])
            got = ", ".join(wrong)
        raise InvalidInputError(f"robot {chain.name!r}: out must be a writeable C-contiguous float64 array of shape "
                                f"{shape}, got {got}")
    if any(np.may_share_memory(out, a) for a in inputs):
        raise InvalidInputError(f"robot {chain.name!r}: out must not overlap the input arrays")
    return out


def into_out(chain, result, out, inputs=()) -> np.ndarray:
    """``result`` (computed elsewhere: the numpy engine, a mimic mapping) copied into ``out`` if given, which
    must not overlap ``inputs`` (as for the compiled kernels: an ``out`` that is an input is refused)."""
    if out is None:
        return result
    check_out(chain, out, result.shape, inputs)
    np.copyto(out, result)
    return out
