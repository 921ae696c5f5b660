"""Magnitude checks: the bounds within which a URDF's numbers make dynamics that doubles can carry.

Every number is finite once parsed; that is not enough. ``mass="1e300"`` or
``xyz="1e160 0 0"`` are finite, yet the mass matrix about the world origin
multiplies a mass by up to four lengths (eq. 32 moved to the world origin:
``I_o = I_c + m (|c|^2 1 - c c^T)``, then ``s^T N s`` with ``|s| ~ |c|``) and
overflows, or keeps no digit of the smaller terms. Two levels of checks,
each either a refusal (:class:`~phasescrew.errors.URDFValueError`) or a doubt
(:class:`~phasescrew.URDFWarning`, an error in strict mode):

Per number (:func:`magnitude_problem`, called by the parser, whose messages
name file, line, element and attribute), for the numbers that enter the
physics: masses, the six inertia entries, the ``xyz`` (m) and ``rpy`` (rad)
of joint and inertial origins:

* refused: a magnitude over :data:`REFUSE_ABOVE` = 1e50 (its sixth power,
  1e300, is near the largest double, 1.8e308: a single link would overflow
  the quantities built from it);
* doubtful: a mass over :data:`MAX_MASS` = 1e9 kg (heavier than any moving
  machine: the largest excavators are about 1.4e7 kg), an inertia entry
  over :data:`MAX_INERTIA` = ``MAX_MASS * MAX_LENGTH**2`` = 1e17 kg m^2, a
  length over :data:`MAX_LENGTH` = 1e4 m, an angle over :data:`MAX_ANGLE` =
  1e6 rad. 10 km is beyond any machine built. Where the robot is no longer
  costs digits: a root joint more than 1 m from the world origin is its
  subtree's reference point (:mod:`phasescrew.model.record`), and the mass
  matrix of UR5 and Panda behind a fixed joint 1 km, 100 km or 10,000 km
  away agrees with Pinocchio's ``crba`` to 1.4e-15, as at the origin (about
  the world origin, eqs. 24 and 32 had spent half the digits of a double:
  ``2e-15 R^2`` relative: 2e-9 at 1 km, 3e-5 at 100 km, 0.2 at 10,000 km).
  A robot's own extent still does: lever arms of ``r`` metres from a root's
  reference point cost about ``2e-15 r^2``. An angle over 1e6 rad is not
  written by any exporter and keeps under 1e-10 rad of precision.

Tiny non-zero values are neither refused nor doubtful, down to subnormal
ones (``5e-324``): real files write rounding noise such as
``ixz="2.41e-35"`` or ``xyz="2.67e-51 0 0"`` (example-robot-data's iCub),
random robots drawn by hypothesis write ``rpy="0 0 2.2e-313"``, and a
product that underflows to zero only loses a term that was negligible. The joint axis is normalised (its magnitude
does not enter the physics; a non-unit axis is warned about already), the
limits, effort, velocity, damping and friction are not used by the dynamics
and are only checked to be finite; so are the ``<mimic>`` numbers when the
mimic joints stay independent (``mimic=False``). With ``mimic=True`` they
enter the physics (a coupled joint's column is ``multiplier`` times its
master's, so ``M`` grows with its square): a multiplier is refused over
:data:`REFUSE_ABOVE` and doubtful over :data:`MAX_RATIO` = 1e6, an offset
bounded as an angle (revolute, continuous) or a length (prismatic), and the
multiplier composed along a chain of mimics is refused over
:data:`REFUSE_ABOVE` too.

Composed (:func:`check_chain`, called once per :func:`~phasescrew.model.build.build_chain`):
bounds over every state whose angles are anything and whose translations
(prismatic, planar and floating joints, the free base) are at most
:data:`MAX_LENGTH`:
with ``S_l = max(1, r_l)``, ``r_l`` the largest distance of link ``l``'s
centre of mass from the base, every entry of the mass matrix is at most
``sum_l (sum |I_l| + 4 m_l S_l^2)`` and every entry of the gravity torque
at most ``2 |g| sum_l m_l S_l`` (``|s| <= S`` for every unit screw of a joint
within ``S`` of the base). A bound over :data:`SCALE_LIMIT` = 1e250 is
refused (58 orders of magnitude below overflow, left for velocities,
accelerations and ``cond(M)`` in the quantities built from ``M``). Doubtful:
a robot whose total mass is over :data:`MAX_MASS` or, not zero, under
:data:`MIN_MASS` = 1e-9 kg (a microgram: masses in the wrong unit?), or
whose links reach, at the home state, farther than :data:`MAX_LENGTH` from
the base. There is no lower bound on lengths: joints written at one point
with rounding noise (a spherical wrist) are common, and a tiny robot is
computable; products that underflow are negligible next to the rest of the
model, or, when every number is tiny, give a tiny (still finite and
positive semi-definite) mass matrix.

Together: a URDF that loads without a warning gives, at every state whose
translations are at most :data:`MAX_LENGTH`, a finite and symmetric mass
matrix and a finite gravity torque; the mass matrix is positive
semi-definite up to the rounding of its formula about the reference points
(about ``2e-15 r^2`` of its scale, ``r`` the bodies' distance from their
root's reference point) and
up to the inertia tolerance of :mod:`phasescrew.model.urdf` (a principal
moment down to ``-1e-4`` of the trace loads silently, as rounding of the
written decimals).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import warnings

from ..errors import InvalidInputError, URDFValueError, URDFWarning

__all__ = ["MAX_LENGTH", "MAX_MASS", "MAX_INERTIA", "MAX_ANGLE", "MIN_MASS", "MAX_RATIO", "REFUSE_ABOVE",
           "SCALE_LIMIT", "magnitude_problem", "check_chain", "checked"]

MAX_LENGTH = 1e4                     # m
MAX_MASS = 1e9                       # kg
MAX_INERTIA = MAX_MASS * MAX_LENGTH**2   # kg m^2
MAX_ANGLE = 1e6                      # rad
MIN_MASS = 1e-9                      # kg, the whole robot's mass (composed check only)
MAX_RATIO = 1e6                      # a <mimic> multiplier (mimic=True): no gearing couples joints that strongly
REFUSE_ABOVE = 1e50
SCALE_LIMIT = 1e250
#: quantity -> (unit, doubtful above)
_BOUNDS = {"mass": ("kg", MAX_MASS), "inertia": ("kg m^2", MAX_INERTIA), "length": ("m", MAX_LENGTH),
           "angle": ("rad", MAX_ANGLE), "ratio": ("(a ratio)", MAX_RATIO)}
#: joint types that translate (a displacement up to MAX_LENGTH is assumed for the composed bounds)
_TRANSLATING = ("prismatic", "planar", "floating")


def magnitude_problem(quantity: str, values) -> tuple[bool, str] | None:
    """``(refused, reason)`` for the worst of ``values`` (floats of one attribute), or ``None`` when all are fine.

    ``quantity`` is ``"mass"``, ``"inertia"``, ``"length"``, ``"angle"`` or ``"ratio"``;
    the bounds are the module's.
    """
    unit, doubtful = _BOUNDS[quantity]
    big = max(abs(v) for v in values)
    if big > REFUSE_ABOVE:
        return True, (f"{big:g} {unit} is over {REFUSE_ABOVE:g}: numbers too large (the products the dynamics "
                      "forms would overflow)")
    if big > doubtful:
        return False, f"{big:g} {unit} is over {doubtful:g} {unit}: doubtful ({_WHY[quantity]})"
    return None


_WHY = {"mass": "no robot is that heavy", "inertia": "no robot is that large", "length": "no robot is that large",
        "angle": "no exporter writes such angles", "ratio": "no gearing couples joints that strongly"}


def _reach(model) -> tuple[dict, dict]:
    """Per link: the largest distance of its frame from the base, at home and over the states (translations)."""
    children = model.children()
    home, moving = {model.root: 0.0}, {model.root: 0.0}
    stack = [model.root]
    while stack:
        link = stack.pop()
        for joint in children[link]:
            step = math.hypot(*joint.xyz)
            home[joint.child] = home[link] + step
            moving[joint.child] = moving[link] + step + (MAX_LENGTH if joint.type in _TRANSLATING else 0.0)
            stack.append(joint.child)
    return home, moving


def check_chain(model, chain, *, strict: bool = False):
    """The composed checks (module doc) of ``chain``, built from the parsed ``model``.

    Raises :class:`~phasescrew.errors.URDFValueError` when the bounds of the mass
    matrix or the gravity torque pass :data:`SCALE_LIMIT` (naming the link
    that contributes most), :class:`~phasescrew.errors.InvalidInputError` when only
    the chain's gravity makes them pass it. Returns ``chain``, with the
    doubts added to its ``diagnostics`` (each also issued as a
    :class:`~phasescrew.URDFWarning`; errors in strict mode).
    """
    home, moving = _reach(model)
    if getattr(chain, "floating_base", False):       # the free base translates every link
        moving = {name: r + MAX_LENGTH for name, r in moving.items()}
    bound_m = bound_g = total = size = 0.0
    worst, worst_part = None, -1.0
    for name, link in model.links.items():     # Python floats: overflow gives inf, never a numpy warning
        if not link.has_inertial or name not in home:
            continue
        com = math.hypot(*link.com_xyz)
        size = max(size, home[name] + com)
        s = max(1.0, moving[name] + com)
        part = sum(abs(x) for row in link.inertia for x in row) + 4.0 * link.mass * s * s
        bound_m += part
        bound_g += 2.0 * link.mass * s
        total += link.mass
        if part > worst_part:
            worst, worst_part = link, part
    size = max([size] + [home[j.child] for j in model.joints.values() if j.child in home])
    gravity = math.hypot(*(float(x) for x in chain.gravity))
    where = {"file": model.file, "line": getattr(worst, "line", None), "element": "link",
             "name": getattr(worst, "name", None)}
    if bound_m > SCALE_LIMIT or bound_g > SCALE_LIMIT:
        raise URDFValueError(f"numbers too large together: the mass matrix could reach {bound_m:.3g} and the gravity "
                             f"torque {bound_g:.3g} per m/s^2 (over {SCALE_LIMIT:g}, where the dynamics overflows); "
                             "this link contributes most", **where)
    if bound_g * gravity > SCALE_LIMIT:
        raise InvalidInputError(f"gravity of magnitude {gravity:g} m/s^2 makes robot {chain.name!r}'s gravity torque "
                                f"reach {bound_g * gravity:.3g}, over {SCALE_LIMIT:g}")
    doubts = []                 # what the per-number doubts (same cause, already said) do not cover
    heaviest = max((link.mass for link in model.links.values()), default=0.0)
    longest = max((abs(x) for j in model.joints.values() for x in j.xyz), default=0.0)
    if (total > MAX_MASS and heaviest <= MAX_MASS) or 0.0 < total < MIN_MASS:
        doubts.append(f"the robot's total mass {total:g} kg is outside [{MIN_MASS:g}, {MAX_MASS:g}] kg: doubtful "
                      "(masses in the wrong unit?)")
    if size > MAX_LENGTH and longest <= MAX_LENGTH and all(
            abs(x) <= MAX_LENGTH for link in model.links.values() for x in link.com_xyz):
        doubts.append(f"the robot's links reach {size:g} m from the base, over {MAX_LENGTH:g} m: doubtful")
    if not doubts:
        return chain
    messages = []
    for reason in doubts:
        err = URDFValueError(reason, file=model.file, element="robot", name=model.name)
        if strict:
            raise URDFValueError(reason + " (strict mode)", file=model.file, element="robot", name=model.name)
        messages.append(str(err))
        warnings.warn(str(err), URDFWarning, stacklevel=4)
    return dataclasses.replace(chain, diagnostics=tuple(chain.diagnostics) + tuple(messages))


def checked(build):
    """Decorate ``build_chain(model, ..., strict=...)`` with :func:`check_chain` of what it returns."""
    @functools.wraps(build)
    def wrapper(model, *args, **kwargs):
        return check_chain(model, build(model, *args, **kwargs), strict=bool(kwargs.get("strict", False)))
    return wrapper
