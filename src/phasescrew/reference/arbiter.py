"""The arbiter beyond float64: each quantity that solves with ``M``, computed in extended precision.

Where an implementation and Pinocchio differ on a quantity that solves
with an ill-conditioned ``M``, both may be off; :func:`extended_values`
computes the answer in ``numpy.longdouble`` (:mod:`.extended`: the paper's
formulation over a wider dtype, 64-bit mantissa on x86-64 Linux), and
:func:`arbitrate` says which side is closer to it. The states' inputs
(``q, v, tau, p``, float64) are exact in longdouble; the model is
phasescrew's float64 record taken as exact (Pinocchio reads the same URDF
numbers; its own composition of the placements may differ from ours in the
last bit, a difference of the data that the arbiter cannot settle: the
verdict needs one side :data:`DECISIVE` times closer than the other).

How each quantity is computed (``v_p = M^-1 p``; solves by Cholesky in longdouble):

* ``forward_dynamics = M^-1 (tau - h)``, ``dH_dp = v_p``, ``M_inv = M^-1``,
  ``hamiltonian = 1/2 p^T v_p + E_p``;
* ``momentum_rate = tau - h(q, v_p) + (dM/dt) v_p`` (``p = M v``:
  ``dp/dt = M a + (dM/dt) v``), ``dH_dq = tau - momentum_rate``;
* ``dFD_dq = -M^-1 dtau/dq`` at ``a = FD``, ``dtau/dq`` exact by forward mode
  through the recursion (:func:`~.extended.inverse_dynamics_dq`);
  ``dFD_dv = -M^-1 dh/dv`` and ``dpdot_dp = d((dM/dt) v - h)/dv M^-1``: the
  functions differentiated are quadratic in ``v`` and solve nothing, so one
  central difference per column is exact at any step (of the size of ``v``:
  the rounding stays that of the values), and the solve is the last step;
* ``dpdot_dq``: ``momentum_rate`` (which is well conditioned: it solves
  only for ``v_p``, whose error ``dH_dq`` weighs by ``dM/dq``) differenced
  along the tangent (a free root turned about its child frame's axes, 1-DoF
  coordinates shifted, all in longdouble) and extrapolated by Richardson
  (:func:`~.derivatives.richardson`, steps :data:`STEP` ``/ 2**l``,
  :data:`LEVELS` levels).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import extended as X
from .pinocchio_derivatives import richardson
from .solve_bounds import SOLVES_M

__all__ = ["ArbiterVerdict", "extended_values", "arbitrate", "DECISIVE", "STEP", "LEVELS", "METHOD"]

#: How much closer one side must be to the extended-precision answer for the arbiter to name it.
DECISIVE = 4.0

#: The first central-difference step (rad or m) and the Richardson levels of the derivative quantities.
STEP = 1e-3
LEVELS = 4

#: What the arbiter computes with, for the reports.
METHOD = (f"phasescrew's formulation (world screws, eqs. 27-41) over numpy.longdouble "
          f"(eps {float(np.finfo(np.longdouble).eps):.2e}), Cholesky solves in the same precision; dtau/dq by forward "
          "mode, derivatives in v and p by exact differences of quadratics, dpdot_dq by Richardson differences")


@dataclass(frozen=True)
class ArbiterVerdict:
    """Which side is closer to the extended-precision answer on a quantity's worst states.

    ``pinocchio_error`` and ``implementation_error``: the largest deviation from it over ``states``,
    relative to the quantity's scale; ``closer``: ``"pinocchio"``, ``"implementation"`` or ``"neither"``
    (within :data:`DECISIVE` of each other); ``reason`` when it could not be computed.
    """

    quantity: str
    states: tuple = ()
    pinocchio_error: float | None = None
    implementation_error: float | None = None
    closer: str | None = None
    method: str = METHOD
    reason: str | None = None

    @property
    def sentence(self) -> str:
        if self.reason:
            return f"no arbiter beyond float64: {self.reason}"
        assert self.pinocchio_error is not None
        assert self.implementation_error is not None
        where = f"on state{'s' if len(self.states) > 1 else ''} {', '.join(map(str, self.states))}"
        errs = (f"Pinocchio is {self.pinocchio_error:.1e} from it, the implementation "
                f"{self.implementation_error:.1e}")
        if self.closer == "pinocchio":
            return f"computed in extended precision {where}, Pinocchio is closer: {errs}"
        if self.closer == "implementation":
            return (f"computed in extended precision {where}, the implementation is closer and Pinocchio is the "
                    f"less accurate: {errs}")
        return f"computed in extended precision {where}, neither is decisively closer: {errs}"

    def to_dict(self) -> dict:
        return {"quantity": self.quantity, "states": list(self.states), "pinocchio_error": self.pinocchio_error,
                "implementation_error": self.implementation_error, "closer": self.closer, "method": self.method,
                "reason": self.reason, "sentence": self.sentence}


_MODELS: dict = {}


def _model(chain) -> X.ExtendedModel:
    """:func:`~.extended.extended_model` of ``chain``, kept per URDF text and joints (a chain never changes)."""
    key = (chain.urdf_sha256, chain.joint_names, chain.floating_base)
    if key not in _MODELS:
        _MODELS.clear()
        _MODELS[key] = X.extended_model(chain)
    return _MODELS[key]


def _values(chain, q, p, tau, base=None) -> dict:
    """The value quantities at ``(q, p, tau)`` in longdouble: ``M``, ``v_p``, ``momentum_rate``, ``E_p``."""
    kin = X.kinematics(chain, q, dtype=X.EXTENDED, base=base, model=_model(chain))
    M, _ = X.mass_and_bias(chain, kin, np.zeros(np.shape(p), dtype=X.EXTENDED))
    vp = X.solve(M, np.asarray(p, dtype=X.EXTENDED))
    _, h = X.mass_and_bias(chain, kin, vp)
    rate = np.asarray(tau, dtype=X.EXTENDED) - h + X.mass_rate_times_v(chain, kin, vp)
    return {"M": M, "v_p": vp, "momentum_rate": rate, "kin": kin}


def _forward(chain, q, v, tau, base=None):
    kin = X.kinematics(chain, q, dtype=X.EXTENDED, base=base, model=_model(chain))
    M, h = X.mass_and_bias(chain, kin, np.asarray(v, dtype=X.EXTENDED))
    return X.solve(M, np.asarray(tau, dtype=X.EXTENDED) - h)


def _rotation(axis: int, angle):
    """``R`` ``(B, 3, 3)`` turning by ``angle`` ``(B,)`` about unit axis ``axis`` (longdouble)."""
    c, s = np.cos(angle), np.sin(angle)
    out = np.broadcast_to(np.eye(3, dtype=X.EXTENDED), angle.shape + (3, 3)).copy()
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    out[:, i, i], out[:, j, j], out[:, i, j], out[:, j, i] = c, c, -s, s
    return out


def _along(chain, q, column: int, h: float):
    """``(q', base')``: the states moved by ``h`` along tangent ``column`` (longdouble, never rounded to float64)."""
    qx = np.asarray(q, dtype=X.EXTENDED).copy()
    base = None
    if chain.joint_types[0] == "floating":
        R = X._quaternion_matrix(qx[:, 3:7])
        base = R
        if column < 3:                                   # the child frame turned about its own axis
            base = R @ _rotation(column, np.full(qx.shape[0], h, dtype=X.EXTENDED))
        elif column < 6:
            return qx, base                              # a translation: nothing here depends on it
    if column >= (6 if base is not None else 0):
        j = next(j for j in range(len(chain.joint_names))
                 if chain.v_index[j] <= column < chain.v_index[j] + chain.joint_nv[j])
        qx[:, chain.q_index[j]] += X.EXTENDED(h)
    return qx, base


def _differences(f, chain, q, n: int):
    """``d f / d q_c`` for every tangent column ``c``: ``(B, ..., n)`` by Richardson-extrapolated central differences."""
    cols = []
    for c in range(n):
        def central(h, c=c):
            qp, bp = _along(chain, q, c, h)
            qm, bm = _along(chain, q, c, -h)
            return (f(qp, bp) - f(qm, bm)) / (2 * X.EXTENDED(h))
        cols.append(richardson(central, STEP, LEVELS)[0])
    return np.stack(cols, axis=-1)


def extended_values(chain, name: str, inputs: dict) -> np.ndarray:
    """``name`` (a quantity of :data:`~.solve_bounds.SOLVES_M`) at the states ``inputs``, in longdouble.

    ``inputs``: ``q, v, tau, p`` ``(B, ...)`` float64 (``p = M_ref v``). Raises ``ValueError`` for a chain
    :func:`~.extended.unsupported` names or a quantity that does not solve with ``M``.
    """
    why = X.unsupported(chain)
    if why:
        raise ValueError(f"the extended-precision dynamics do not model {why}")
    if name not in SOLVES_M:
        raise ValueError(f"{name!r} does not solve with M")
    q, v, tau, p = (np.asarray(inputs[k], dtype=float) for k in ("q", "v", "tau", "p"))
    n = chain.nv
    if name == "forward_dynamics":
        return _forward(chain, q, v, tau)
    if name in ("dFD_dv", "dFD_dq"):
        kin = X.kinematics(chain, q, dtype=X.EXTENDED, model=_model(chain))
        M, h = X.mass_and_bias(chain, kin, np.asarray(v, dtype=X.EXTENDED))
        a = X.solve(M, np.asarray(tau, dtype=X.EXTENDED) - h)
        if name == "dFD_dq":                 # -M^-1 dtau/dq at a = FD, dtau/dq exact (no solve inside)
            return -X.solve(M, X.inverse_dynamics_dq(chain, kin, v, a))
        return -X.solve(M, _in_v(lambda vv: X.mass_and_bias(chain, kin, vv)[1], v, np.ones(len(v))))
    if name == "dpdot_dq":
        return _differences(lambda qq, bb: _values(chain, qq, p, tau, base=bb)["momentum_rate"], chain, q, n)
    if name == "dpdot_dp":                   # d(dp/dt)/dv M^-1; dp/dt - tau = (dM/dt) v - h is quadratic in v
        val = _values(chain, q, p, tau)
        kin = val["kin"]
        G = _in_v(lambda vv: X.mass_rate_times_v(chain, kin, vv) - X.mass_and_bias(chain, kin, vv)[1], val["v_p"],
                  np.max(np.abs(val["v_p"]), axis=-1))
        return np.swapaxes(X.solve(val["M"], np.swapaxes(G, -1, -2)), -1, -2)
    val = _values(chain, q, p, tau)
    if name == "dH_dp":
        return val["v_p"]
    if name == "M_inv":
        return X.solve(val["M"], np.broadcast_to(np.eye(n, dtype=X.EXTENDED), val["M"].shape).copy())
    if name == "momentum_rate":
        return val["momentum_rate"]
    if name == "dH_dq":
        return np.asarray(tau, dtype=X.EXTENDED) - val["momentum_rate"]
    # hamiltonian
    return 0.5 * np.einsum("bi,bi->b", np.asarray(p, dtype=X.EXTENDED), val["v_p"]) + X.potential_energy(
        chain, val["kin"], q, model=_model(chain))


def _in_v(f, v, step) -> np.ndarray:
    """``d f / d v`` ``(B, ..., n)`` of a function quadratic in ``v`` (no solve inside): one central difference per
    column, exact at any step (``step`` ``(B,)``, of the size of ``v``: the rounding stays that of the values)."""
    step = np.where(np.asarray(step, dtype=float) > 0, step, 1.0)
    cols = [(f(v + _unit(v, c, step)) - f(v - _unit(v, c, step))) / (2 * np.asarray(step, dtype=X.EXTENDED)[:, None])
            for c in range(np.shape(v)[-1])]
    return np.stack(cols, axis=-1)


def _unit(x, c: int, h) -> np.ndarray:
    """``h e_c`` per state (``h`` a number or ``(B,)``), longdouble."""
    out = np.zeros(np.shape(x), dtype=X.EXTENDED)
    out[:, c] = np.asarray(h, dtype=X.EXTENDED)
    return out


def arbitrate(chain, name: str, inputs: dict, ours, ref, scale: float, states) -> ArbiterVerdict:
    """Which of ``ours`` and ``ref`` (``(B, ...)`` at the states ``inputs``, the quantity's scale ``scale``) is
    closer to :func:`extended_values`; ``states``: their indices in the draw (for the sentence)."""
    states = tuple(int(s) for s in states)
    try:
        exact = extended_values(chain, name, inputs)
    except (ValueError, np.linalg.LinAlgError, FloatingPointError) as exc:
        return ArbiterVerdict(name, states, reason=str(exc))

    def dist(x) -> float:
        d = np.abs(np.asarray(x, dtype=X.EXTENDED) - exact)
        top = float(np.max(d)) if d.size else 0.0
        return top / scale if scale > 0 else (0.0 if top == 0 else math.inf)
    e_ref, e_ours = dist(ref), dist(ours)
    if not (math.isfinite(e_ref) and math.isfinite(e_ours)):
        closer = "pinocchio" if math.isfinite(e_ref) else ("implementation" if math.isfinite(e_ours) else "neither")
    elif e_ours * DECISIVE < e_ref:
        closer = "implementation"
    elif e_ref * DECISIVE < e_ours:
        closer = "pinocchio"
    else:
        closer = "neither"
    return ArbiterVerdict(name, states, e_ref, e_ours, closer)
