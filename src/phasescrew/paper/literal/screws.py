"""Printed forms of Sections 3.1-3.2: screws from GA (eqs. 20-24) and velocity kinematics (eqs. 25-27, A3)."""

from __future__ import annotations

import warnings

import numpy as np

from ...algebra import ga
from ...algebra import screw as sc
from ...model.record import Chain
from ...model.frames import rpy_matrix
from ...model.urdf import parse_urdf
from ._common import _ein, _strict_ancestors, _twist_mask, expm

# --------------------------------------------------------------------------- eqs. 20-24: screws from GA

_FRAMES: dict = {}


def joint_frames(chain: Chain) -> tuple[np.ndarray, np.ndarray]:
    """Unit axes ``(dof, 3)`` and axis points ``x`` ``(dof, 3)`` of the moving joints at home, world frame.

    Read from the chain's URDF text by walking the joint origins (URDF ``rpy``
    fixed axes X-Y-Z): "in each DoF, it is only necessary to record the Lie
    algebra element and its Cartesian position" (text after eq. 24).
    """
    key = (chain.urdf_sha256, chain.joint_names)
    if key in _FRAMES:
        axes, points = _FRAMES[key]
        return axes.copy(), points.copy()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")          # the chain's loader already reported them
        model = parse_urdf(chain.urdf_text)
    children = model.children()
    axes = np.zeros((chain.dof, 3))
    points = np.zeros((chain.dof, 3))
    stack = [(model.root, np.eye(3), np.zeros(3))]
    while stack:
        link, R, p = stack.pop()
        for joint in children[link]:
            Rj = R @ rpy_matrix(joint.rpy)
            pj = R @ np.asarray(joint.xyz, dtype=float) + p
            if joint.type != "fixed" and joint.name in chain.joint_names:
                k = chain.index(joint.name)
                a = Rj @ np.asarray(joint.axis, dtype=float)
                axes[k] = a / np.linalg.norm(a)
                points[k] = pj
            stack.append((joint.child, Rj, pj))
    if chain.urdf_sha256:
        _FRAMES[key] = (axes.copy(), points.copy())
    return axes, points


def rotation_generator(axis) -> np.ndarray:
    """The rotation generator ``L = w I`` of a unit axis ``w``, so that ``L* = w`` (eqs. 7, 9, 23).

    For the axis e3 this is ``L = e1 e2``, the paper's 1-DoF example.
    """
    return ga.geometric(ga.vector(axis), ga.I)


_L = rotation_generator      # the paper's symbol, as this package's modules write it


def ga_screw(axis, point, thetadot=None) -> np.ndarray:
    """Eq. 24: ``s(0) = (L*; L x x) thetadot`` with ``L* = L I^{-1}`` (eq. 9) and ``x`` the commutator (eq. 10).

    ``thetadot=None`` omits the trailing factor (the screw itself). ``(..., 3) -> (..., 6)``.
    """
    L = _L(axis)
    w = ga.vector_part(ga.dual(L))                                  # eq. 23: L*
    v = ga.vector_part(ga.commutator(L, ga.vector(point)))          # eq. 20: L x x
    s = np.concatenate([w, v], axis=-1)
    if thetadot is not None:
        s = s * np.asarray(thetadot)[..., None]
    return s


def eq20_linear_velocity(axes, points, thetadot) -> np.ndarray:
    """Eq. 20: ``v(0) = (L x x) thetadot`` per joint, ``(B, dof, 3)``."""
    v = ga.vector_part(ga.commutator(_L(axes), ga.vector(points)))   # (dof, 3)
    return v[None] * np.asarray(thetadot)[..., None]


def eq23_angular_velocity(axes, thetadot) -> np.ndarray:
    """Eq. 23: ``w(0) = L* thetadot`` per joint, ``(B, dof, 3)``."""
    w = ga.vector_part(ga.dual(_L(axes)))
    return w[None] * np.asarray(thetadot)[..., None]


def _home_screws(chain: Chain) -> np.ndarray:
    """``s_j(0)`` ``(dof, 6)``: eq. 24 for revolute/continuous joints, ``(0; axis)`` for prismatic ones."""
    axes, points = joint_frames(chain)
    out = ga_screw(axes, points)
    for j, t in enumerate(chain.joint_types):
        if t == "prismatic":
            out[j] = np.concatenate([np.zeros(3), axes[j]])
    return out


def eq24_screws(chain: Chain, v=None) -> np.ndarray:
    """Home screws by eq. 24; with ``v`` (``(B, dof)``) the printed trailing ``thetadot`` is kept: ``(B, dof, 6)``."""
    s0 = _home_screws(chain)
    if v is None:
        return s0
    return s0[None] * np.asarray(v)[..., None]


def eq25_home_twists(chain: Chain, v, *, mode: str = "ancestors") -> np.ndarray:
    """Eq. 25: ``V_n(0) = sum_{j=1}^n s_j(0) thetadot_j`` for every link n, ``(B, dof, 6)``."""
    s0 = _home_screws(chain)
    mask = _twist_mask(chain, mode)
    return _ein("kj,bk,kc->bjc", mask, np.asarray(v), s0)


# --------------------------------------------------------------------------- eq. 26: current screws

def exp_factors(chain: Chain, q, sign: float = 1.0) -> np.ndarray:
    """``e^{sign theta_i ad(s_i(0))}`` for every joint, ``(B, dof, 6, 6)``."""
    s0 = _home_screws(chain)
    A = sign * np.asarray(q, dtype=float)[..., None, None] * sc.ad(s0)[None]
    return expm(A)


def eq26_current_screws(chain: Chain, q, v=None, *, reading: str = "product") -> np.ndarray:
    """Eq. 26: ``s_j = e^{theta_i ad(s_i)} s_j(0) thetadot``, ``(B, dof, 6)``.

    Readings of the single printed factor:

    * ``"product"``: the product over the ancestors i of j, proximal first,
      ``e^{theta_1 ad(s_1(0))} ... e^{theta_{j-1} ad(s_{j-1}(0))} s_j(0)``;
    * ``"product_distal_first"``: the same factors in the reverse order;
    * ``"parent"``: the single factor with i the parent of j (i = j - 1 on a serial chain);
    * ``"trailing_thetadot"``: ``"product"`` times the printed trailing
      ``thetadot_j`` (needs ``v``).
    """
    q = np.asarray(q, dtype=float)
    s0 = _home_screws(chain)
    E = exp_factors(chain, q)
    B, n = q.shape
    out = np.empty((B, n, 6))
    for j in range(n):
        anc = _strict_ancestors(chain, j)
        x = np.broadcast_to(s0[j], (B, 6))
        if reading in ("product", "trailing_thetadot"):
            order = anc[::-1]                  # apply the distal factor first: E_1 (E_2 (... s_j(0)))
        elif reading == "product_distal_first":
            order = anc
        elif reading == "parent":
            order = anc[-1:]
        else:
            raise ValueError(f"unknown reading {reading!r}")
        for i in order:
            x = _ein("bkl,bl->bk", E[:, i], x)
        out[:, j] = x
    if reading == "trailing_thetadot":
        if v is None:
            raise ValueError("reading 'trailing_thetadot' needs v")
        out = out * np.asarray(v)[..., None]
    return out


def eq27_twists(chain: Chain, q, v, *, mode: str = "ancestors", screws=None) -> np.ndarray:
    """Eq. 27: ``V_n = sum_{j=1}^n s_j thetadot_j`` for every link n, ``(B, dof, 6)``.

    ``mode="ancestors"`` sums the joints between the base and link n (the
    serial chain's 1..n); ``"index"`` sums joints 1..n by index (the print on a tree).
    """
    S = eq26_current_screws(chain, q) if screws is None else screws
    return _ein("kj,bk,bkc->bjc", _twist_mask(chain, mode), np.asarray(v), S)


def eqA3_twists(chain: Chain, q, v) -> np.ndarray:
    """Eq. A3: ``V_j = s_j thetadot_j``, ``(B, dof, 6)``."""
    return eq26_current_screws(chain, q) * np.asarray(v)[..., None]
