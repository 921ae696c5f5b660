"""The paper's equations evaluated exactly as printed, symbol by symbol (eqs. 20-71, A1-A16).

The engine (:mod:`phasescrew.dynamics`) is built to be right; this module is
built to be *literal*: every function below transcribes one printed formula,
including where the print looks wrong, and takes a ``reading=`` (or similar)
keyword where the print admits more than one. :mod:`phasescrew.verdict`
compares the results with Pinocchio (or with the engine where Pinocchio has no
counterpart) and states a verdict.

Nothing here calls the engine's dynamics: screws come from GA (eqs. 20-24)
applied to the joint axes and positions read from the URDF, the exponentials
``e^{theta ad(s)}`` of eqs. 26 and 32 are generic 6x6 matrix exponentials
(:func:`expm`, scaling and squaring of the Taylor series), inertias are built
from eq. 32's ``N(0)`` and the link parameters (mass, centre of mass,
rotational inertia).

States are 2-D: ``q, v, a, tau, p`` of shape ``(B, dof)`` (B states); the
results are ``(B, dof)``, ``(B, dof, 6)`` or ``(B, dof, 6, 6)``. ``v`` and
``p`` may be complex (the complex-step derivative of eq. 43 uses that).

Where a printed form cannot be evaluated (``N_i^{-1}`` of a singular inertia,
as for the paper's own point masses) the function raises :class:`Undefined`
with the reason: that is a verdict, not an error.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from . import ga
from . import screw as sc
from .chain import Chain, rpy_matrix
from .urdf import parse_urdf

__all__ = [
    "Undefined", "expm", "joint_frames", "ga_screw", "eq20_linear_velocity", "eq23_angular_velocity",
    "eq24_screws", "eq25_home_twists", "eq26_current_screws", "eq27_twists", "eq32_home_inertias",
    "eq32_inertias", "eq33_momenta", "eq34_kinetic_energy", "eq35_kinetic_energy", "gravity_coscrews",
    "eq36_potential_energy", "eqA1_lagrangian", "twist_rates", "eq39_dL_dthetadot_rate", "eq40_dL_dtheta",
    "eq41_torques", "eqA3_twists", "eqA4_momentum", "eqA9_dL_dthetadot_rate", "mass_matrix_A4",
    "eq46_velocity", "eq42_hamiltonian", "eq43_dH_dp", "eq47_dH_dtheta", "eq48_momentum_rate",
    "sliding_surface", "eq49_torque", "eq52_sdot", "eq55_torque", "PAPER_1DOF", "PAPER_2DOF", "E1", "E2", "E3",
    "eq58_s1", "eq58_G1", "eq58_momentum_rate", "eq59_momentum_rate", "eq60_momentum_rate",
    "eq61_momentum_rate", "eq62_rhs", "eq63_surface", "eq64_rhs", "eq65_66_momentum_rate",
    "eq69_surfaces", "eq70_71_rhs",
]


class Undefined(Exception):
    """A printed form that cannot be evaluated on this robot (the reason is the message)."""


# --------------------------------------------------------------------------- generic helpers

def expm(A) -> np.ndarray:
    """Matrix exponential of ``(..., k, k)`` matrices: scaling and squaring of the Taylor series.

    Generic (no Rodrigues formula), so that ``e^{theta ad(s)}`` in eqs. 26 and 32 is
    evaluated as printed. Relative accuracy about 1e-15 times the norm.
    """
    A = np.asarray(A, dtype=float)
    norm = float(np.max(np.sum(np.abs(A), axis=-2))) if A.size else 0.0
    s = max(0, int(math.ceil(math.log2(norm / 0.125)))) if norm > 0.125 else 0
    X = A / 2.0**s
    eye = np.broadcast_to(np.eye(A.shape[-1]), A.shape)
    E = eye.copy()
    term = eye.copy()
    for k in range(1, 19):
        term = term @ X / k
        E = E + term
    for _ in range(s):
        E = E @ E
    return E


def _strict_ancestors(chain: Chain, j: int) -> list[int]:
    """Ancestors of joint j, proximal first (parents have lower indices)."""
    return [i for i in range(j) if chain.ancestor_mask[i, j]]


def _sum_mask(chain: Chain, mode: str) -> np.ndarray:
    """``(dof, dof)`` mask ``[i, j]``: does the paper's ``sum_{j=i}^n`` include j?

    ``"descendants"``: j is i or below i in the tree (the serial chain's j >= i);
    ``"index"``: j >= i by joint index (the print read literally on a tree).
    """
    if mode == "descendants":
        return np.array(chain.ancestor_mask, dtype=float)
    if mode == "index":
        return np.triu(np.ones((chain.dof, chain.dof)))
    raise ValueError(f"unknown sum mode {mode!r}")


def _twist_mask(chain: Chain, mode: str) -> np.ndarray:
    """``[k, j]``: does ``V_j = sum_k s_k thetadot_k`` (eq. 27) include k?

    ``"ancestors"``: k is j or an ancestor of j; ``"index"``: k <= j by index.
    """
    if mode == "ancestors":
        return np.array(chain.ancestor_mask, dtype=float)
    if mode == "index":
        return np.triu(np.ones((chain.dof, chain.dof)))
    raise ValueError(f"unknown twist mode {mode!r}")


def _ein(spec, *ops):
    return np.einsum(spec, *ops)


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


def _L(axis) -> np.ndarray:
    """The rotation generator ``L = w I`` of a unit axis ``w``, so that ``L* = w`` (eqs. 7, 9, 23).

    For the axis e3 this is ``L = e1 e2``, the paper's 1-DoF example.
    """
    return ga.geometric(ga.vector(axis), ga.I)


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

def _exp_factors(chain: Chain, q, sign: float = 1.0) -> np.ndarray:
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
    E = _exp_factors(chain, q)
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


# --------------------------------------------------------------------------- eq. 32: inertias

def _com_and_inertia_about_com(chain: Chain):
    """Centre of mass ``c(0)`` ``(dof, 3)`` and rotational inertia about it ``(dof, 3, 3)`` of each body."""
    m = chain.masses
    h = chain.first_moments
    c = np.where(m[:, None] > 0, h / np.where(m > 0, m, 1.0)[:, None], 0.0)
    Cx = sc.hat(c)
    Ic = chain.rotational_inertias - m[:, None, None] * (np.swapaxes(Cx, -1, -2) @ Cx)
    return c, Ic


def eq32_home_inertias(chain: Chain, *, reading: str = "origin") -> np.ndarray:
    """Eq. 32: ``N(0) = [[I, m C], [m C^T, m I_3]]`` with ``C = [c]`` (so ``C^T = -[c]``), ``(dof, 6, 6)``.

    ``reading="origin"``: ``I`` is the rotational inertia about the world origin
    at home; ``"com"``: ``I`` is the inertia tensor about the centre of mass.
    """
    m = chain.masses
    c, Ic = _com_and_inertia_about_com(chain)
    if reading == "origin":
        Irot = np.array(chain.rotational_inertias)
    elif reading == "com":
        Irot = Ic
    else:
        raise ValueError(f"unknown reading {reading!r}")
    C = sc.hat(c)
    out = np.zeros((chain.dof, 6, 6))
    out[:, :3, :3] = Irot
    out[:, :3, 3:] = m[:, None, None] * C
    out[:, 3:, :3] = m[:, None, None] * np.swapaxes(C, -1, -2)
    out[:, 3:, 3:] = m[:, None, None] * np.eye(3)
    return out


def eq32_inertias(chain: Chain, q, *, home: str = "origin", factors: str = "product") -> np.ndarray:
    """Eq. 32: ``N = e^{-theta_i ad^T(s_i)} N(0) e^{-theta_i ad(s_i)}``, ``(B, dof, 6, 6)``.

    ``factors="product"``: over every ancestor i of j and j itself,
    ``N_j = E^T N_j(0) E`` with ``E = e^{-theta_j ad(s_j(0))} ... e^{-theta_1 ad(s_1(0))}``
    (the left factors ``e^{-theta ad^T}`` then run proximal first);
    ``"own"``: the single factor of joint j. ``home``: the reading of ``N(0)``.
    """
    q = np.asarray(q, dtype=float)
    N0 = eq32_home_inertias(chain, reading=home)
    F = _exp_factors(chain, q, sign=-1.0)          # e^{-theta_i ad(s_i(0))}
    B, n = q.shape
    out = np.empty((B, n, 6, 6))
    for j in range(n):
        chain_ij = _strict_ancestors(chain, j) + [j] if factors == "product" else [j]
        if factors not in ("product", "own"):
            raise ValueError(f"unknown factors {factors!r}")
        E = np.broadcast_to(np.eye(6), (B, 6, 6))
        for i in chain_ij:                          # E = F_j ... F_1: left-multiply, proximal first
            E = F[:, i] @ E
        out[:, j] = np.swapaxes(E, -1, -2) @ N0[j] @ E
    return out


def eq33_momenta(chain: Chain, q, v, *, N=None, V=None) -> np.ndarray:
    """Eq. 33: ``P_j = N_j V_j``, ``(B, dof, 6)``."""
    N = eq32_inertias(chain, q) if N is None else N
    V = eq27_twists(chain, q, v) if V is None else V
    return _ein("bjkl,bjl->bjk", N, V)


def eq34_kinetic_energy(chain: Chain, q, v) -> np.ndarray:
    """Eq. 34: ``E_k = sum_j 1/2 (j_j . w_j + p_j . v_j)`` with ``P_j = (j_j; p_j)``, ``(B,)``."""
    V = eq27_twists(chain, q, v)
    P = eq33_momenta(chain, q, v, V=V)
    return 0.5 * np.sum(np.sum(P[..., :3] * V[..., :3], -1) + np.sum(P[..., 3:] * V[..., 3:], -1), -1)


def eq35_kinetic_energy(chain: Chain, q, v) -> np.ndarray:
    """Eq. 35: ``E_k = sum_j 1/2 V_j^T N_j V_j``, ``(B,)``."""
    V = eq27_twists(chain, q, v)
    N = eq32_inertias(chain, q)
    return 0.5 * _ein("bjk,bjkl,bjl->b", V, N, V)


# --------------------------------------------------------------------------- gravity and potential energy

def _up_and_g(chain: Chain):
    """The paper's ``e2`` (up, against gravity) and ``g = |gravity|``."""
    gvec = np.asarray(chain.gravity, dtype=float)
    g = float(np.linalg.norm(gvec))
    if g == 0.0:
        raise Undefined("gravity is zero: the paper's e2 (up) is undefined")
    return -gvec / g, g


def _first_moments_from_N(N) -> tuple[np.ndarray, np.ndarray]:
    """``m`` and ``m c`` read off ``N = [[., m C], [., m 1]]`` (eq. 32), ``(B, dof)`` and ``(B, dof, 3)``."""
    mC = N[..., :3, 3:]
    mc = np.stack([mC[..., 2, 1], mC[..., 0, 2], mC[..., 1, 0]], axis=-1)
    return N[..., 3, 3], mc


def gravity_coscrews(chain: Chain, q, *, N=None) -> np.ndarray:
    """``G_j = (-m g c_j x e2; -m g e2)``, the gravity co-screw as written after eq. 58, ``(B, dof, 6)``.

    ``c_j`` is the current centre of mass (``m c`` read off ``N_j`` of eq. 32).
    """
    N = eq32_inertias(chain, q) if N is None else N
    e2, g = _up_and_g(chain)
    m, mc = _first_moments_from_N(N)
    return np.concatenate([-g * np.cross(mc, e2), -g * m[..., None] * e2], axis=-1)


def eq36_potential_energy(chain: Chain, q, *, sign: float = -1.0) -> np.ndarray:
    """Eqs. 36-37: ``E_p = sum_j g~^T c~_j`` with ``g~ = (sign g e2; 0)``, ``c~_j = (m_j c_j; m_j)``, ``(B,)``.

    ``sign=-1`` is the print (``g~ = (-g e2; 0)``); ``sign=+1`` the correction.
    """
    N = eq32_inertias(chain, q)
    e2, g = _up_and_g(chain)
    m, mc = _first_moments_from_N(N)
    g_t = np.concatenate([sign * g * e2, [0.0]])
    c_t = np.concatenate([mc, m[..., None]], axis=-1)
    return np.sum(c_t @ g_t, axis=-1)


def eqA1_lagrangian(chain: Chain, q, v, *, sign: float = -1.0) -> np.ndarray:
    """Eq. A1: ``L = sum_j 1/2 V_j^T N_j V_j - g~^T c~_j`` (``sign`` as in :func:`eq36_potential_energy`)."""
    return eq35_kinetic_energy(chain, q, v) - eq36_potential_energy(chain, q, sign=sign)


# --------------------------------------------------------------------------- eqs. 39-41, A4, A9

def twist_rates(chain: Chain, q, v, a, *, S=None, V=None) -> np.ndarray:
    """``dV_j/dt = sum_k (s_k thetaddot_k + [V_k, s_k] thetadot_k)`` over the ancestors k of j, ``(B, dof, 6)``.

    Uses the paper's ``d/dt s_k = ad(V_k) s_k`` (eqs. A6-A7).
    """
    S = eq26_current_screws(chain, q) if S is None else S
    V = eq27_twists(chain, q, v, screws=S) if V is None else V
    terms = S * np.asarray(a)[..., None] + sc.bracket(V, S) * np.asarray(v)[..., None]
    return _ein("kj,bkc->bjc", _twist_mask(chain, "ancestors"), terms)


def _kin(chain: Chain, q, v, a=None):
    S = eq26_current_screws(chain, q)
    V = eq27_twists(chain, q, v, screws=S)
    N = eq32_inertias(chain, q)
    dV = None if a is None else twist_rates(chain, q, v, a, S=S, V=V)
    return S, V, N, dV


def _pair_brackets(X, Y) -> np.ndarray:
    """``[X_i, Y_j]`` for every pair, ``(B, n, n, 6)``."""
    return sc.bracket(X[:, :, None, :], Y[:, None, :, :])


def eq39_dL_dthetadot_rate(chain: Chain, q, v, a, *, mode: str = "descendants") -> np.ndarray:
    """Eq. 39: ``sum_{j=i}^n s_i^T N_j dV_j + V_j^T N_j [s_i, V_j] + V_j^T N_j [V_i, s_i]``, ``(B, dof)``."""
    S, V, N, dV = _kin(chain, q, v, a)
    NV = _ein("bjkl,bjl->bjk", N, V)
    t1 = _ein("bik,bjkl,bjl->bij", S, N, dV)
    t2 = _ein("bjk,bijk->bij", NV, _pair_brackets(S, V))
    t3 = _ein("bjk,bik->bij", NV, sc.bracket(V, S))
    return np.sum((t1 + t2 + t3) * _sum_mask(chain, mode), axis=-1)


def eqA9_dL_dthetadot_rate(chain: Chain, q, v, a) -> np.ndarray:
    """Eq. A9: ``sum_{j=i}^n dV_j^T N_j s_i + V_j^T N_j [s_i, V_j] + V_j^T N_j [V_i, s_i]``, ``(B, dof)``."""
    S, V, N, dV = _kin(chain, q, v, a)
    NV = _ein("bjkl,bjl->bjk", N, V)
    t1 = _ein("bjk,bjkl,bil->bij", dV, N, S)
    t2 = _ein("bjk,bijk->bij", NV, _pair_brackets(S, V))
    t3 = _ein("bjk,bik->bij", NV, sc.bracket(V, S))
    return np.sum((t1 + t2 + t3) * _sum_mask(chain, "descendants"), axis=-1)


def eq40_dL_dtheta(chain: Chain, q, v, *, mode: str = "descendants") -> np.ndarray:
    """Eq. 40 (= A15): ``sum_{j=i}^n G_j^T s_i - V_j^T N_j [s_i, V_i]``, ``(B, dof)``."""
    S, V, N, _ = _kin(chain, q, v)
    G = gravity_coscrews(chain, q, N=N)
    NV = _ein("bjkl,bjl->bjk", N, V)
    t = _ein("bjk,bik->bij", G, S) - _ein("bjk,bik->bij", NV, sc.bracket(S, V))
    return np.sum(t * _sum_mask(chain, mode), axis=-1)


def eq41_torques(chain: Chain, q, v, a, *, mode: str = "descendants") -> np.ndarray:
    """Eq. 41 (= A16): ``tau_i = sum_{j=i}^n dV_j^T N_j s_i + V_j^T N_j [s_i, V_j] - G_j^T s_i``, ``(B, dof)``."""
    S, V, N, dV = _kin(chain, q, v, a)
    G = gravity_coscrews(chain, q, N=N)
    NV = _ein("bjkl,bjl->bjk", N, V)
    t = (_ein("bjk,bjkl,bil->bij", dV, N, S) + _ein("bjk,bijk->bij", NV, _pair_brackets(S, V))
         - _ein("bjk,bik->bij", G, S))
    return np.sum(t * _sum_mask(chain, mode), axis=-1)


def eqA4_momentum(chain: Chain, q, v, *, twists: str = "eq27") -> np.ndarray:
    """Eq. A4: ``dL/dthetadot_i = sum_{j=i}^n s_i^T N_j V_j``, ``(B, dof)``.

    ``twists="eq27"``: ``V_j`` the twist of link j (eq. 27); ``"A3"``: ``V_j = s_j thetadot_j`` as A3 writes.
    """
    S = eq26_current_screws(chain, q)
    N = eq32_inertias(chain, q)
    if twists == "eq27":
        V = eq27_twists(chain, q, v, screws=S)
    elif twists == "A3":
        V = S * np.asarray(v)[..., None]
    else:
        raise ValueError(f"unknown twists {twists!r}")
    t = _ein("bik,bjkl,bjl->bij", S, N, V)
    return np.sum(t * _sum_mask(chain, "descendants"), axis=-1)


# --------------------------------------------------------------------------- Hamilton's equations (42-48)

def mass_matrix_A4(chain: Chain, q) -> np.ndarray:
    """The matrix of the linear map ``thetadot -> p`` of eq. A4, ``(B, dof, dof)``."""
    q = np.asarray(q, dtype=float)
    B, n = q.shape
    S = eq26_current_screws(chain, q)
    N = eq32_inertias(chain, q)
    # V_j for the unit rate of joint k is s_k if k is j or an ancestor of j.
    anc = np.array(chain.ancestor_mask, dtype=float)
    NS = _ein("bjkl,bml->bjmk", N, S)                       # N_j s_m
    t = _ein("bik,bjmk->bijm", S, NS)                      # s_i^T N_j s_m
    desc = _sum_mask(chain, "descendants")
    return _ein("bijm,ij,mj->bim", t, desc, anc)


def eq46_velocity(chain: Chain, q, p) -> np.ndarray:
    """``thetadot = dH/dp`` (eqs. 43, 46): the solution of eq. A4 ``p = M thetadot`` for ``thetadot``."""
    M = mass_matrix_A4(chain, q)
    return np.linalg.solve(M, np.asarray(p)[..., None])[..., 0]


def eq42_hamiltonian(chain: Chain, q, p, *, sign: float = -1.0) -> np.ndarray:
    """Eq. 42: ``H = sum_i p_i thetadot_i - L(theta, thetadot)`` with ``thetadot`` from eq. 46 and L of eq. A1."""
    v = eq46_velocity(chain, q, p)
    return np.sum(np.asarray(p) * v, axis=-1) - eqA1_lagrangian(chain, q, v, sign=sign)


def eq43_dH_dp(chain: Chain, q, p, *, h: float = 1e-30) -> np.ndarray:
    """Eq. 43: ``dH/dp_i`` of eq. 42 by the complex-step derivative ``Im H(p + i h e_i) / h``, ``(B, dof)``."""
    q = np.asarray(q, dtype=float)
    p = np.asarray(p, dtype=float)
    out = np.empty_like(p)
    for i in range(chain.dof):
        dp = np.zeros_like(p, dtype=complex)
        dp[:, i] = 1j * h
        out[:, i] = np.imag(eq42_hamiltonian(chain, q, p + dp)) / h
    return out


def _rank_check(N, chain: Chain) -> None:
    ranks = np.linalg.matrix_rank(N)
    bad = [j for j in range(chain.dof) if np.any(ranks[..., j] < 6)]
    if bad:
        j = bad[0]
        r = int(np.min(ranks[..., j]))
        names = ", ".join(chain.joint_names[k] for k in bad)
        raise Undefined(f"N_i is singular for the bodies of {names} (N_{j + 1} has rank {r} < 6"
                        f"{': point mass' if r == 3 else ''}), so N_i^-1 does not exist")


def _n_inv_p(chain: Chain, N, P, V, inverse: str) -> np.ndarray:
    """The printed ``N_i^{-1} P_i``: ``"inv"`` (as printed), ``"pinv"`` (Moore-Penrose) or ``"twist"`` (``V_i``)."""
    if inverse == "inv":
        _rank_check(N, chain)
        return np.linalg.solve(N, P[..., None])[..., 0]
    if inverse == "pinv":
        return _ein("bjkl,bjl->bjk", np.linalg.pinv(N), P)
    if inverse == "twist":
        return V
    raise ValueError(f"unknown inverse {inverse!r}")


def _phase(chain: Chain, q, p):
    v = eq46_velocity(chain, q, p)
    S = eq26_current_screws(chain, q)
    V = eq27_twists(chain, q, v, screws=S)
    N = eq32_inertias(chain, q)
    P = _ein("bjkl,bjl->bjk", N, V)
    G = gravity_coscrews(chain, q, N=N)
    return v, S, V, N, P, G


def _hamilton_terms(chain: Chain, q, p, *, inverse: str, bracket_index: str = "i", order: str = "s,X"):
    """``sum_j P_j^T [., .]`` and ``sum_j G_j^T s_i`` pieces of eqs. 47-55, each ``(B, dof, dof)`` per (i, j)."""
    v, S, V, N, P, G = _phase(chain, q, p)
    X = _n_inv_p(chain, N, P, V, inverse)
    if bracket_index == "i":
        br = sc.bracket(S, X) if order == "s,X" else sc.bracket(X, S)          # (B, i, 6)
        PB = _ein("bjk,bik->bij", P, br)
    elif bracket_index == "j":
        br = _pair_brackets(S, X) if order == "s,X" else -_pair_brackets(S, X)  # [s_i, X_j]
        PB = _ein("bjk,bijk->bij", P, br)
    else:
        raise ValueError(f"unknown bracket_index {bracket_index!r}")
    GS = _ein("bjk,bik->bij", G, S)
    return v, PB, GS


def eq47_dH_dtheta(chain: Chain, q, p, *, inverse: str = "inv", g_sum: str = "all",
                   bracket_index: str = "i") -> np.ndarray:
    """Eq. 47 (= A17): ``dH/dtheta_i = sum_{j=i}^n P_j^T [s_i, N_i^{-1} P_i] - G_j^T s_i``, ``(B, dof)``.

    ``inverse``: ``"inv"`` as printed (raises :class:`Undefined` for singular N_i),
    ``"pinv"`` the pseudo-inverse reading, ``"twist"`` the correction ``V_i``.
    ``g_sum="all"``: the sum covers the G term; ``"own"``: only ``G_i^T s_i``.
    ``bracket_index="j"`` reads ``N_j^{-1} P_j`` inside the sum.
    """
    _, PB, GS = _hamilton_terms(chain, q, p, inverse=inverse, bracket_index=bracket_index)
    desc = _sum_mask(chain, "descendants")
    gterm = np.sum(GS * desc, -1) if g_sum == "all" else np.einsum("bii->bi", GS)
    return np.sum(PB * desc, -1) - gterm


def eq48_momentum_rate(chain: Chain, q, p, tau, *, inverse: str = "inv", g_sum: str = "all",
                       bracket_index: str = "i") -> np.ndarray:
    """Eq. 48 (= A18): ``pdot_i = tau_i + sum_{j=i}^n G_j^T s_i - P_j^T [s_i, N_i^{-1} P_i]``, ``(B, dof)``."""
    _, PB, GS = _hamilton_terms(chain, q, p, inverse=inverse, bracket_index=bracket_index)
    desc = _sum_mask(chain, "descendants")
    gterm = np.sum(GS * desc, -1) if g_sum == "all" else np.einsum("bii->bi", GS)
    return np.asarray(tau) + gterm - np.sum(PB * desc, -1)


# --------------------------------------------------------------------------- Theorems 1 and 2 (49-57)

def sliding_surface(q, p, theta_d, p_d) -> np.ndarray:
    """``S_i = p~_i + theta~_i`` with ``p~ = p_d - p``, ``theta~ = theta_d - theta`` (text under eq. 49)."""
    return (np.asarray(p_d) - np.asarray(p)) + (np.asarray(theta_d) - np.asarray(q))


def _law_tail(chain: Chain, q, p, *, inverse: str, grouping: str):
    """The printed tail ``- sum_{j=i}^n P_j^T [N_i^{-1} P_i, s_i] - G_j^T s_i`` of eqs. 49, 52, 55.

    ``grouping="separate"``: ``- sum_j P_j^T[.] - sum_j G_j^T s_i`` (each term
    subtracted); ``"one_sum"``: ``- sum_j (P_j^T[.] - G_j^T s_i)``, the
    grouping of eq. 47. Returns ``(thetadot, tail)``.
    """
    v, PB, GS = _hamilton_terms(chain, q, p, inverse=inverse, order="X,s")
    desc = _sum_mask(chain, "descendants")
    pb, gs = np.sum(PB * desc, -1), np.sum(GS * desc, -1)
    if grouping == "separate":
        return v, -pb - gs
    if grouping == "one_sum":
        return v, -(pb - gs)
    raise ValueError(f"unknown grouping {grouping!r}")


def eq49_torque(chain: Chain, q, p, theta_d, p_d, K, KS, *, inverse: str = "inv",
                grouping: str = "separate") -> np.ndarray:
    """Eq. 49 (Theorem 1): ``tau_i = K_i sign(S_i) + K_Si S_i - dH/dp_i - sum_j P_j^T [N_i^{-1} P_i, s_i] - G_j^T s_i``."""
    S = sliding_surface(q, p, theta_d, p_d)
    v, tail = _law_tail(chain, q, p, inverse=inverse, grouping=grouping)
    return np.asarray(K) * np.sign(S) + np.asarray(KS) * S - v + tail


def eq52_sdot(chain: Chain, q, p, tau, *, inverse: str = "inv", grouping: str = "separate") -> np.ndarray:
    """Eq. 52: ``dS_i/dt = -tau_i - sum_j P_j^T [N_i^{-1} P_i, s_i] - G_j^T s_i - dH/dp_i`` (constant targets)."""
    v, tail = _law_tail(chain, q, p, inverse=inverse, grouping=grouping)
    return -np.asarray(tau) + tail - v


def eq55_torque(chain: Chain, q, p, theta_d, p_d, pdot_d, Kp, Kv, *, inverse: str = "inv",
                grouping: str = "separate") -> np.ndarray:
    """Eq. 55 (Theorem 2): ``tau_i = K_pi theta~_i + K_vi p~_i + pdot_di - sum_j P_j^T [N_i^{-1} P_i, s_i] - G_j^T s_i``."""
    _, tail = _law_tail(chain, q, p, inverse=inverse, grouping=grouping)
    th = np.asarray(theta_d) - np.asarray(q)
    pt = np.asarray(p_d) - np.asarray(p)
    return np.asarray(Kp) * th + np.asarray(Kv) * pt + np.asarray(pdot_d) + tail


# --------------------------------------------------------------------------- the examples (58-71)

#: Table 1 (Section 5.1) and Table 3 (Section 5.2).
PAPER_1DOF = {"m": 0.25, "l": 0.5, "g": 9.81}
PAPER_2DOF = {"m1": 0.25, "m2": 0.25, "l1": 2.0, "l2": 2.0, "g": 9.81}
#: The paper's basis in the URDF world of ``robots/paper_*.urdf`` (robots/README.md).
E1 = np.array([1.0, 0.0, 0.0])
E2 = np.array([0.0, 0.0, 1.0])
E3 = np.array([0.0, -1.0, 0.0])


def _paper_vector(x) -> np.ndarray:
    """Components on the paper's (e1, e2, e3) -> URDF world components."""
    x = np.asarray(x, dtype=float)
    return x[..., 0, None] * E1 + x[..., 1, None] * E2 + x[..., 2, None] * E3


def eq58_s1() -> np.ndarray:
    """Text under eq. 58: ``s_1(0) = (L*; L x x) = (e1e2*; e1e2 x 0) = (e3; 0)`` in GA, as URDF-world ``(6,)``.

    Returns the GA evaluation of the middle expression (``L = e1 e2`` of the
    paper's plane, ``x = 0``) mapped to the world; the caller compares it with
    the printed result ``(e3; 0)`` and with Pinocchio.
    """
    L = ga.bivector([0.0, 0.0, 1.0])                  # e1 e2 in the paper's own (e1, e2, e3)
    w = ga.vector_part(ga.dual(L))
    v = ga.vector_part(ga.commutator(L, ga.vector([0.0, 0.0, 0.0])))
    return np.concatenate([_paper_vector(w), _paper_vector(v)])


def eq58_G1(c0) -> np.ndarray:
    """Text under eq. 58: ``G_1 = (-m g c(0) x e2; -m g e2)`` (Table 1), ``c0`` ``(..., 3)`` world -> ``(..., 6)``."""
    m, g = PAPER_1DOF["m"], PAPER_1DOF["g"]
    c0 = np.asarray(c0, dtype=float)
    return np.concatenate([-m * g * np.cross(c0, E2), np.broadcast_to(-m * g * E2, c0.shape)], axis=-1)


def eq58_momentum_rate(chain: Chain, q, p, tau, *, inverse: str = "inv") -> tuple[np.ndarray, np.ndarray]:
    """Eq. 58 on the 1-DoF robot: the middle ``tau_1 + G_1^T s_1 - P_1^T[s_1, N_1^{-1} P_1]`` and the right ``tau_1 + G_1^T s_1``."""
    v, S, V, N, P, G = _phase(chain, q, p)
    X = _n_inv_p(chain, N, P, V, inverse)
    tau = np.asarray(tau)
    gs = np.sum(G[:, 0] * S[:, 0], -1)
    middle = tau[:, 0] + gs - np.sum(P[:, 0] * sc.bracket(S[:, 0], X[:, 0]), -1)
    return middle, tau[:, 0] + gs


def eq59_momentum_rate(tau) -> np.ndarray:
    """Eq. 59 (at the home position): ``pdot_1 = tau_1 + G_1^T (e3; 0)`` with ``c(0) = l e1``, ``(B,)``."""
    G1 = eq58_G1(PAPER_1DOF["l"] * E1)
    s1 = np.concatenate([E3, np.zeros(3)])
    return np.asarray(tau)[:, 0] + G1 @ s1


def eq60_momentum_rate(tau) -> np.ndarray:
    """Eq. 60 (at the home position): ``pdot_1 = tau_1 - m g e1 . c(0)``, ``(B,)``."""
    m, g, l = PAPER_1DOF["m"], PAPER_1DOF["g"], PAPER_1DOF["l"]
    return np.asarray(tau)[:, 0] - m * g * (E1 @ (l * E1))


def eq61_momentum_rate(q, tau) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 61: ``tau_1 - m g e1 . l(cos th e1 + sin th e2)`` and ``tau_1 - m g l cos th``, each ``(B,)``."""
    m, g, l = PAPER_1DOF["m"], PAPER_1DOF["g"], PAPER_1DOF["l"]
    th = np.asarray(q)[:, 0]
    c = l * (np.cos(th)[:, None] * E1 + np.sin(th)[:, None] * E2)
    tau1 = np.asarray(tau)[:, 0]
    return tau1 - m * g * (c @ E1), tau1 - m * g * l * np.cos(th)


def eq62_rhs(chain: Chain, q, p, S, K, KS) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 62: ``K_1 sign(S_1) + K_S1 S_1 - dH/dp_1`` and ``... - p/(m l^2)`` (Table 1), each ``(B,)``."""
    m, l = PAPER_1DOF["m"], PAPER_1DOF["l"]
    S1 = np.asarray(S)[:, 0]
    base = K * np.sign(S1) + KS * S1
    return base - eq46_velocity(chain, q, p)[:, 0], base - np.asarray(p)[:, 0] / (m * l**2)


def eq63_surface(q, p, theta_d, p_d) -> np.ndarray:
    """Eq. 63 as printed: ``S_1 = theta_1 + p~_1``, ``(B,)``."""
    return np.asarray(q)[:, 0] + (np.asarray(p_d) - np.asarray(p))[:, 0]


def eq64_rhs(q, v, p, theta_d, p_d, pdot_d, Kp, Kv, *, printed: bool = True) -> np.ndarray:
    """Eq. 64: ``K_p1 thetadot_1 + K_v1 p~_1 + pdot_d1`` (printed) or with ``theta~_1`` (``printed=False``), ``(B,)``."""
    first = np.asarray(v)[:, 0] if printed else (np.asarray(theta_d) - np.asarray(q))[:, 0]
    return Kp * first + Kv * (np.asarray(p_d) - np.asarray(p))[:, 0] + np.asarray(pdot_d)[:, 0]


def eq65_66_momentum_rate(chain: Chain, q, p, tau, *, inverse: str = "inv") -> np.ndarray:
    """Eqs. 65-66 on the 2-DoF robot, term by term as printed, ``(B, 2)``.

    ``pdot_1 = tau_1 + G_1^T s_1 + G_2^T s_1 - P_1^T[s_1, N_1^{-1}P_1] - P_2^T[s_1, N_1^{-1}P_1]``,
    ``pdot_2 = tau_2 + G_2^T s_2 - P_2^T[s_2, N_2^{-1}P_2]``.
    """
    v, S, V, N, P, G = _phase(chain, q, p)
    X = _n_inv_p(chain, N, P, V, inverse)
    tau = np.asarray(tau)
    dot = lambda a, b: np.sum(a * b, -1)  # noqa: E731
    b1 = sc.bracket(S[:, 0], X[:, 0])
    b2 = sc.bracket(S[:, 1], X[:, 1])
    p1 = tau[:, 0] + dot(G[:, 0], S[:, 0]) + dot(G[:, 1], S[:, 0]) - dot(P[:, 0], b1) - dot(P[:, 1], b1)
    p2 = tau[:, 1] + dot(G[:, 1], S[:, 1]) - dot(P[:, 1], b2)
    return np.stack([p1, p2], axis=-1)


def eq69_surfaces(q, p, theta_d, p_d) -> np.ndarray:
    """Eq. 69 as printed: ``S_1 = theta_1 + p~_1``, ``S_2 = theta~_2 + p~_2``, ``(B, 2)``."""
    q, p, theta_d, p_d = (np.asarray(x) for x in (q, p, theta_d, p_d))
    return np.stack([q[:, 0] + (p_d - p)[:, 0], (theta_d - q)[:, 1] + (p_d - p)[:, 1]], axis=-1)


def eq70_71_rhs(q, v, p, theta_d, p_d, pdot_d, Kp, Kv, *, printed: bool = True) -> np.ndarray:
    """Eqs. 70-71: ``K_p1 theta~_1 + K_v1 p~_1 + pdot_d1`` and ``K_p2 thetadot_2 + K_v2 p~_2 + pdot_d2`` (printed), ``(B, 2)``.

    ``printed=False`` puts ``theta~_2`` in eq. 71.
    """
    q, v, p, theta_d, p_d, pdot_d = (np.asarray(x) for x in (q, v, p, theta_d, p_d, pdot_d))
    r1 = Kp * (theta_d - q)[:, 0] + Kv * (p_d - p)[:, 0] + pdot_d[:, 0]
    first = v[:, 1] if printed else (theta_d - q)[:, 1]
    r2 = Kp * first + Kv * (p_d - p)[:, 1] + pdot_d[:, 1]
    return np.stack([r1, r2], axis=-1)


# --------------------------------------------------------------------------- eqs. 21-22, 28, 38

def rotor_rates(axes, theta, thetadot) -> tuple[np.ndarray, np.ndarray]:
    """The paper's rotor derivatives (before eq. 18): ``dR/dt = -thetadot/2 L R``, ``dR~/dt = thetadot/2 L R~``.

    ``axes (dof, 3)``, ``theta, thetadot (B, dof)`` -> two ``(B, dof, 8)`` multivectors.
    """
    L = _L(axes)[None]                                        # (1, dof, 8)
    R = ga.rotor(L, theta)                                    # (B, dof, 8)
    td = np.asarray(thetadot)[..., None]
    return -0.5 * td * ga.geometric(L, R), 0.5 * td * ga.geometric(L, ga.reverse(R))


def eq21_sum(axes, theta, thetadot) -> np.ndarray:
    """Eq. 21: ``d/dt(R) R~ + R d/dt(R~)`` with the paper's rotor derivatives, ``(B, dof, 8)`` (claimed 0)."""
    L = _L(axes)[None]
    R = ga.rotor(L, theta)
    dR, dRt = rotor_rates(axes, theta, thetadot)
    return ga.geometric(dR, ga.reverse(R)) + ga.geometric(R, dRt)


def eq22_terms(axes, thetadot, *, printed: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 22 at the identity: the two terms of eq. 21. ``printed``: ``L thetadot`` and ``-L thetadot``."""
    L = _L(axes)[None]
    td = np.asarray(thetadot)[..., None]
    if printed:
        return L * td, -L * td
    return -0.5 * L * td, 0.5 * L * td


def eq28_evaluation(P, s1, s2, a, b) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 28 with the evaluation map of eq. 30: ``F(a s1 + b s2)`` and ``a F(s1) + b F(s2)``, ``F(s) = P^T s``."""
    a = np.asarray(a)[..., None]
    b = np.asarray(b)[..., None]
    lhs = np.einsum("...k,...k->...", P, a * s1 + b * s2)
    rhs = a[..., 0] * np.einsum("...k,...k->...", P, s1) + b[..., 0] * np.einsum("...k,...k->...", P, s2)
    return lhs, rhs


def dL_dtheta_numeric(chain: Chain, q, v, *, sign: float = -1.0, h: float = 1e-3) -> np.ndarray:
    """``dL/dtheta`` of eq. A1's Lagrangian (``sign`` as in :func:`eq36_potential_energy`) at fixed thetadot.

    Fourth-order central differences (steps ``h``, ``2h``: truncation ``O(h^4)``, rounding ``~eps |L| / h``),
    independent of the closed form of eq. 40. ``(B, dof)``.
    """
    q = np.asarray(q, dtype=float)
    out = np.empty_like(q)
    for i in range(chain.dof):
        e = np.zeros(chain.dof)
        e[i] = h
        f = [eqA1_lagrangian(chain, q + k * e, v, sign=sign) for k in (2, 1, -1, -2)]
        out[:, i] = (-f[0] + 8 * f[1] - 8 * f[2] + f[3]) / (12 * h)
    return out


def eq38_torques(chain: Chain, q, v, a, *, sign: float = -1.0) -> np.ndarray:
    """Eq. 38, the Euler-Lagrange equation, with eq. A1's Lagrangian: ``tau = d/dt(dL/dthetadot) - dL/dtheta``.

    ``d/dt(dL/dthetadot)`` from eq. 39 (it does not involve ``E_p``), ``dL/dtheta`` by
    :func:`dL_dtheta_numeric` of the Lagrangian with the printed (``sign=-1``) or corrected
    (``sign=+1``) potential energy. ``(B, dof)``.
    """
    return eq39_dL_dthetadot_rate(chain, q, v, a) - dL_dtheta_numeric(chain, q, v, sign=sign)
