"""The compiled kernels' cosine and sine of the joint angles (numba): :func:`cos_sin`.

Every compiled pass that places the joints (:func:`._state.joint_cos_sin`, read by the dynamics' kinematics
pass and by the frame kernels alike) takes a joint's ``(cos, sin)`` from here, so that the dynamics and the
frames of one state are built from the same rotations, bit for bit.

Why not ``math.cos`` / ``math.sin``: numba calls the C library's functions, two calls per joint that the
compiler cannot overlap with the chain of frames (each frame waits on its parent's). Inlined, the polynomial
below overlaps with the other joints' arithmetic: the kinematics pass of tiago_dual (101 joints) took
7.5 µs per state with the library's calls and 5.1 µs with this one, each joint's pair taken before the chain
of frames (:func:`._passes.kinematics`); on a 7-joint arm the two are the same. Within 2 ulp of the library
(tested), its values past :data:`TRIG_REDUCED_MAX` and for non-finite angles.
"""

from __future__ import annotations

import math
from decimal import Decimal, localcontext

from numba import njit

__all__ = ["TRIG_REDUCED_MAX", "cos_sin"]

#: :data:`._state.HELPER`'s options, written out here: ``_state`` imports this module.
_HELPER = dict(cache=True, inline="always", _nrt=False, error_model="numpy", fastmath={"contract"})


def _pi_over_two_parts() -> tuple[float, float, float]:
    """``pi / 2`` as three doubles of 27 significant bits each (the last one rounded), from 60 digits: ``k``
    times either of the first two is exact for ``|k| < 2^26``."""
    with localcontext() as ctx:
        ctx.prec = 70
        rest = Decimal("1.570796326794896619231321691639751442098584699687552910487472296")
        parts = []
        for _ in range(2):
            m, e = math.frexp(float(rest))
            head = math.ldexp(math.floor(math.ldexp(m, 27)), e - 27)
            parts.append(head)
            rest -= Decimal(head)
        return parts[0], parts[1], float(rest)


_P1, _P2, _P3 = _pi_over_two_parts()
_TWO_OVER_PI = 2.0 / math.pi
#: Past this ``|x|`` (and for non-finite ``x``) :func:`cos_sin` is ``math.cos``, ``math.sin``: the reduction by
#: ``pi / 2`` in three parts stays exact while ``k = x 2/pi`` is far below ``2^26``.
TRIG_REDUCED_MAX = 1.0e5


@njit(**_HELPER)
def cos_sin(x):
    """``(cos x, sin x)``: ``x = k pi/2 + r`` (``|r| <= pi/4``, ``pi/2`` in three parts: :func:`_pi_over_two_parts`),
    Taylor polynomials of ``r`` (``sin`` to ``r^17``, ``cos`` to ``r^18``: truncation below 1e-19, ``cos`` near 1
    as ``w + ((1 - w) - r^2/2 + ...)``, ``w = 1 - r^2/2``), then the quadrant ``k mod 4`` without a branch.

    Within 2 ulp of ``math.cos`` / ``math.sin`` (tested); exact at 0; ``|x| >= TRIG_REDUCED_MAX`` or non-finite:
    the library's values."""
    if not abs(x) < TRIG_REDUCED_MAX:
        return math.cos(x), math.sin(x)
    k = math.floor(x * _TWO_OVER_PI + 0.5)
    r = ((x - k * _P1) - k * _P2) - k * _P3
    z = r * r
    ps = -1.0 / 6.0 + z * (1.0 / 120.0 + z * (-1.0 / 5040.0 + z * (1.0 / 362880.0 + z * (
        -1.0 / 39916800.0 + z * (1.0 / 6227020800.0 + z * (-1.0 / 1307674368000.0 + z * (1.0 / 355687428096000.0)))))))
    sn = r + r * z * ps
    pc = 1.0 / 24.0 + z * (-1.0 / 720.0 + z * (1.0 / 40320.0 + z * (-1.0 / 3628800.0 + z * (
        1.0 / 479001600.0 + z * (-1.0 / 87178291200.0 + z * (1.0 / 20922789888000.0 + z * (
            -1.0 / 6402373705728000.0)))))))
    hz = 0.5 * z
    w = 1.0 - hz
    cn = w + (((1.0 - w) - hz) + z * z * pc)
    quadrant = int(k) & 3
    swap = float(quadrant & 1)
    sign = 1.0 - 2.0 * float(quadrant >> 1)
    return sign * (cn * (1.0 - swap) - sn * swap), sign * (sn * (1.0 - swap) + cn * swap)
