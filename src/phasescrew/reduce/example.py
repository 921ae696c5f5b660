"""One state that shows the disagreement, both values there, and where the expected value comes from.

:func:`example` tries round states first (:data:`LADDER`: every coordinate 0, then 1, then 0.5, ...; the
velocities and accelerations likewise), simplest first, and takes the first at which the implementation's
value differs from Pinocchio's by at least a hundredth (:data:`SHOWS`) of the disagreement's largest error on the random states
(and by more than ten times the tolerance), in the harness's measure (the largest deviation over the
quantity's scale); when no round state does, the worst random state of the comparison.

The expected value is Pinocchio's. When one link moves (one moving joint; the bodies it carries have one
mass between them), it also follows from the URDF by hand (:func:`one_link`): with the joint's axis ``a``
and origin ``o`` in the world, the centre of mass ``c`` and the mass ``m`` of the moving link, its
rotational inertia ``I`` about ``c`` and gravity ``g0``,

* revolute: ``M = a.I a + m |a x (c - o)|^2`` (at any q), ``g = m (a x (c - o)).(-g0)``,
  ``J = (a; o x a)``, ``E_p = -m g0.c``;
* prismatic: ``M = m``, ``g = m a.(-g0)``, ``J = (0; a)``;
* both: ``h = g``, ``tau = M qdd + g``, ``qdd = (tau - g) / M``, ``E_k = M v^2 / 2``, ``p = M v``

(one coordinate: no Coriolis term). The formula's value is used only when it agrees with Pinocchio's to
1e-12; then both are named.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from ..compare.protocol import bind, call
from ..reference import PinocchioReference
from ..reference.quantities import ARGUMENTS
from .document import Document, lump, number_text, transformed

__all__ = ["Example", "example", "one_link", "LADDER", "FORMULA_AGREEMENT"]

#: The round values tried for every coordinate of each state array, simplest first.
LADDER = {"q": (0.0, 1.0, 0.5, -1.0), "v": (0.0, 1.0, -1.0), "a": (0.0, 1.0), "tau": (0.0, 1.0), "p": (0.0, 1.0)}
#: A round state is the example when its deviation is at least this fraction of the largest on the random states.
SHOWS = 0.01
#: The relative agreement between the one-link formula and Pinocchio's value for the formula to be shown.
FORMULA_AGREEMENT = 1e-12


@dataclass(frozen=True)
class Example:
    """``state`` (argument -> ``(dof,)``), ``value`` (the implementation's) and ``expected`` (Pinocchio's), both
    in the chain's joint order; ``error``: the harness's measure there; ``round``: a round state (else the
    worst random one); ``formula``: the one-link derivation of the expected value, lines of text (empty when
    the expected value is Pinocchio's alone)."""

    quantity: str
    state: dict
    value: np.ndarray
    expected: np.ndarray
    error: float
    round: bool
    formula: tuple = ()

    @property
    def source(self) -> str:
        return "formula" if self.formula else "pinocchio"


def _states(dof: int, names) -> list[dict]:
    combos = itertools.product(*[range(len(LADDER[n])) for n in names])
    ordered = sorted(combos, key=lambda c: (sum(c), c))
    return [{n: np.full(dof, LADDER[n][i]) for n, i in zip(names, c)} for c in ordered]


def _value(bound, quantity: str, state: dict, names) -> np.ndarray:
    fn = bound.functions[quantity]
    return call(fn, tuple(np.asarray(state[n])[None, :] for n in names), bound.batched)[0]


def _expected(ref: PinocchioReference, quantity: str, state: dict) -> np.ndarray:
    kw = {k: np.asarray(v)[None, :] for k, v in state.items()}
    q = kw.pop("q")
    return np.asarray(ref.evaluate(q, kw.get("v"), kw.get("a"), kw.get("tau"), p=kw.get("p"),
                                   quantities=(quantity,))[quantity])[0]


def example(chain, text: str, implementation, quantity: str, result, tolerance: float) -> Example:
    """The example of :func:`reduce_robot`'s result: ``result`` is the quantity's
    :class:`~phasescrew.report.result.QuantityResult` on the reduced file (its scale, largest error, worst
    state)."""
    names = ARGUMENTS[quantity]
    ref = PinocchioReference(chain)
    bound = bind(implementation, chain)
    scale = float(result.scale) if result.scale else 1.0
    want = max(10.0 * tolerance, SHOWS * float(result.max_rel_error))
    for state in _states(chain.dof, names):
        try:
            ours, pin = _value(bound, quantity, state, names), _expected(ref, quantity, state)
        except Exception:  # noqa: BLE001 - a state where either side cannot compute is not an example
            continue
        err = float(np.max(np.abs(ours - pin))) / scale if np.all(np.isfinite(ours)) else math.inf
        if err >= want:
            return Example(quantity, state, ours, pin, err, True, one_link(text, quantity, state, pin, chain.gravity))
    w = result.worst_state
    state = {n: np.asarray(w.inputs[n], dtype=float) for n in names}
    ours, pin = np.asarray(w.ours, dtype=float), np.asarray(w.ref, dtype=float)
    err = float(np.max(np.abs(ours - pin))) / scale
    return Example(quantity, state, ours, pin, err, False, one_link(text, quantity, state, pin, chain.gravity))


# --------------------------------------------------------------------------- the one-link formula

def _world(doc: Document, link: str) -> np.ndarray:
    """The pose of ``link``'s frame with every joint at 0."""
    T = np.eye(4)
    j = doc.parent_joint(link)
    while j is not None:
        T = doc.transform(j) @ T
        j = doc.parent_joint(doc.parent_of(j))
    return T


def _axis_rotation(a: np.ndarray, angle: float) -> np.ndarray:
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def _v(x) -> str:
    return "(" + ", ".join(f"{float(c) + 0.0:.6g}" for c in np.asarray(x).ravel()) + ")"


def _inertia_words(I: np.ndarray) -> str:
    I = np.round(np.asarray(I, dtype=float), 12) + 0.0
    if np.all(I == np.diag(np.diag(I))):
        return "diag" + _v(np.diag(I))
    return "[" + "; ".join(", ".join(f"{x:.6g}" for x in row) for row in I) + "]"


def one_link(text: str, quantity: str, state: dict, pinocchio: np.ndarray, gravity) -> tuple:
    """The expected value derived by hand when one link moves (module docstring), as lines of text; ``()`` when
    the file has more, the quantity has no formula here, or the formula does not agree with ``pinocchio``."""
    doc = Document(text)
    moving = doc.moving_joints()
    if len(moving) != 1:
        return ()
    jname = moving[0]
    joint = doc.joints()[jname]
    child = doc.child_of(joint)
    carried = doc.subtree(child)
    bodies = [(n, doc.inertial(n)) for n in carried]
    massive = [n for n, i in bodies if i is not None and (i.mass > 0 or np.any(i.inertia != 0))]
    if len(massive) != 1:
        return ()
    link = massive[0]
    T_child = _world(doc, child)                           # the joint frame at q = 0
    T_rel = np.linalg.inv(T_child) @ _world(doc, link)     # the massive link in the joint frame
    inner = transformed(doc.inertial(link), T_rel)
    lumped = lump([inner])
    if lumped is None:
        return ()
    el = joint.find("axis")
    a = np.array([1.0, 0.0, 0.0]) if el is None else np.array([float(x) for x in el.get("xyz", "1 0 0").split()])
    a = a / np.linalg.norm(a)
    g0 = np.asarray(gravity, dtype=float)
    m, c, I = lumped.mass, lumped.com, lumped.inertia
    R, o = T_child[:3, :3], T_child[:3, 3]
    q = float(state["q"][0])
    kind = doc.kind(joint)
    aw = R @ a
    if kind == "prismatic":
        cw, M, g = o + R @ (c + a * q), m, m * float(aw @ -g0)
        Mtext = f"M = m = {number_text(m)}"
        gtext = f"g = m a.(-g0) = {number_text(m)} * {_v(aw)}.{_v(-g0)}"
        J = np.r_[np.zeros(3), aw]
        Jtext = f"J = (0; a) with a = {_v(aw)}"
    else:
        r = R @ (_axis_rotation(a, q) @ c)                 # from the axis's origin to the centre of mass
        cw = o + r
        arm = np.cross(a, c)
        M = float(a @ I @ a) + m * float(arm @ arm)
        g = m * float(np.cross(aw, r) @ -g0)
        Mtext = (f"M = a.I a + m |a x c|^2 = {float(a @ I @ a):.6g} + {number_text(m)} * {float(arm @ arm):.6g}"
                 f" (in joint `{jname}`'s frame: a = {_v(a)}, c = {_v(c)})")
        gtext = (f"g = m (a x r).(-g0) with a = {_v(aw)}, r = {_v(r)} (joint `{jname}`'s origin to the centre of "
                 f"mass, world frame, at q = {q:g}), -g0 = {_v(-g0)}")
        J = np.r_[aw, np.cross(o, aw)]
        Jtext = f"J = (a; o x a) with a = {_v(aw)}, o = {_v(o)} (joint `{jname}`'s origin, world frame)"
    v = float(state.get("v", [0.0])[0])
    formulas = {
        "mass_matrix": (np.array([[M]]), [Mtext]),
        "gravity_torque": (np.array([g]), [gtext]),
        "bias_force": (np.array([g]), ["h = g (one coordinate: no Coriolis term)", gtext]),
        "inverse_dynamics": (np.array([M * float(state.get("a", [0.0])[0]) + g]), ["tau = M qdd + g", Mtext, gtext]),
        "forward_dynamics": (np.array([(float(state.get("tau", [0.0])[0]) - g) / M]) if M > 0 else None,
                             ["qdd = (tau - g) / M", Mtext, gtext]),
        "kinetic_energy": (np.array(0.5 * M * v * v), ["E_k = M v^2 / 2", Mtext]),
        "potential_energy": (np.array(-m * float(g0 @ cw)), [f"E_p = -m g0.c = -{number_text(m)} * {_v(g0)}.{_v(cw)}"]),
        "momentum": (np.array([M * v]), ["p = M v", Mtext]),
        "space_jacobian": (J.reshape(6, 1), [Jtext]),
    }
    if quantity not in formulas or formulas[quantity][0] is None:
        return ()
    value, lines = formulas[quantity]
    pin = np.asarray(pinocchio, dtype=float)
    if value.shape != pin.shape or not np.all(np.abs(value - pin) <= FORMULA_AGREEMENT * max(1.0, np.max(np.abs(pin)))):
        return ()
    head = (f"one link moves (`{link}`, carried by joint `{jname}`, {kind}; m = {number_text(m)}, "
            f"I about c = {_inertia_words(I)})")
    return (head, *lines, f"= {_v(value)}, as Pinocchio gives")
