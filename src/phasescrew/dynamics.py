"""The engine: the paper's screw / co-screw dynamics, batched (Sections 3-4).

Every function takes a :class:`~phasescrew.Chain` and states with leading
batch axes: ``q, v, a, p, tau`` of shape ``(..., dof)`` (any number of
leading axes, including none, broadcast against each other). Results are
``(...)``, ``(..., dof)``, ``(..., dof, dof)``, ``(..., dof, 6)`` or
``(..., dof, 6, 6)`` float64.

The paper's sums ``sum_{j=i..n}`` run over the *descendants* of joint ``i``
(itself included), so kinematic trees work; the paper's serial chains are
the special case. Inertias are kept in structured form, mass ``m``, first
moment ``h = m c`` and rotational inertia ``I_o`` about the world origin,

    N = [[I_o, [h]], [-[h], m 1]]      (eq. 32, world frame),

so that singular ``N`` (point masses, massless links) never needs an inverse:
where the paper writes ``N_i^-1 P_i`` the engine uses the twist ``V_i`` it
stands for (:mod:`phasescrew.literal` evaluates the printed forms).

Large batches are processed in chunks so that the peak memory stays bounded
(about :data:`CHUNK_BYTES` of temporaries per call).
"""

from __future__ import annotations

import numpy as np

from . import screw as sc
from .chain import Chain, spatial_inertia
from .errors import SingularMassMatrixError

__all__ = [
    "current_screws", "space_jacobian", "link_poses", "link_twists", "link_inertias",
    "momentum_coscrews", "gravity_coscrews", "mass_matrix", "gravity_torque", "coriolis_matrix",
    "inverse_dynamics", "kinetic_energy", "potential_energy", "momentum", "hamiltonian",
    "dH_dp", "dH_dq", "momentum_rate", "CHUNK_BYTES",
]

CHUNK_BYTES = 64 * 2**20


# --------------------------------------------------------------------------- batching

def _flatten(chain: Chain, *arrays):
    """Broadcast state arrays ``(..., dof)`` and flatten them to ``(B, dof)``."""
    out = []
    for a in arrays:
        a = np.asarray(a, dtype=float)
        if a.ndim == 0 or a.shape[-1] != chain.dof:
            raise ValueError(f"robot {chain.name!r} has {chain.dof} joints: state arrays must have shape "
                             f"(..., {chain.dof}), got {a.shape}")
        out.append(a)
    lead = np.broadcast_shapes(*(a.shape[:-1] for a in out))
    flat = [np.broadcast_to(a, lead + (chain.dof,)).reshape(-1, chain.dof) for a in out]
    return lead, flat


def _chunk_size(chain: Chain, per_state_doubles: int) -> int:
    return max(16, int(CHUNK_BYTES // (8 * max(1, per_state_doubles))))


def _run(chain: Chain, core, arrays, per_state_doubles: int, tail: tuple[int, ...]):
    lead, flat = _flatten(chain, *arrays)
    B = flat[0].shape[0]
    size = _chunk_size(chain, per_state_doubles)
    if B <= size:
        out = core(chain, *flat)
    else:
        out = np.empty((B,) + tail)
        for start in range(0, B, size):
            sl = slice(start, start + size)
            out[sl] = core(chain, *(f[sl] for f in flat))
    return out.reshape(lead + tail)


# --------------------------------------------------------------------------- kinematics

def _forward(chain: Chain, q: np.ndarray):
    """Current screws ``s_j`` (eq. 26) and body displacements ``g_j = (R_j, p_j)``.

    ``g_j = g_parent exp(s_j(0) q_j)`` (product of exponentials), and
    ``s_j = Ad(g_parent) s_j(0) = prod_{i ancestor of j} e^{q_i ad(s_i(0))} s_j(0)``.
    Shapes ``(B, n, 6)``, ``(B, n, 3, 3)``, ``(B, n, 3)``.
    """
    B, n = q.shape
    S = np.empty((B, n, 6))
    R = np.empty((B, n, 3, 3))
    p = np.empty((B, n, 3))
    home = chain.home_screws
    for j in range(n):
        Re, pe = sc.exp(home[j], q[:, j])
        par = chain.parents[j]
        if par < 0:
            S[:, j] = home[j]
            R[:, j] = Re
            p[:, j] = pe
        else:
            Rp, pp = R[:, par], p[:, par]
            S[:, j] = sc.act(Rp, pp, home[j])
            R[:, j] = Rp @ Re
            p[:, j] = (Rp @ pe[..., None])[..., 0] + pp
    return S, R, p


def _inertias(chain: Chain, R: np.ndarray, p: np.ndarray):
    """Structured world inertias of the bodies at the current pose (eq. 32).

    ``N_j = Ad(g_j)^-T N_j(0) Ad(g_j)^-1``: ``h = R h0 + m p`` and
    ``I_o = R I_o0 R^T + (2 h'.p + m|p|^2) 1 - p h'^T - h' p^T - m p p^T`` with ``h' = R h0``.
    """
    m = chain.masses                                           # (n,)
    h1 = (R @ chain.first_moments[..., None])[..., 0]         # (B, n, 3)
    h = h1 + m[:, None] * p
    Io = R @ chain.rotational_inertias @ np.swapaxes(R, -1, -2)
    dot = np.sum(h1 * p, axis=-1) * 2 + m * np.sum(p * p, axis=-1)
    Io = Io + dot[..., None, None] * np.eye(3)
    ph = p[..., :, None] * h1[..., None, :]
    Io = Io - ph - np.swapaxes(ph, -1, -2) - m[:, None, None] * (p[..., :, None] * p[..., None, :])
    return np.broadcast_to(m, h.shape[:-1]), h, Io


def _apply(m, h, Io, x):
    """``N x`` for structured inertia: ``(I_o w + h x v; m v - h x w)``."""
    w, v = x[..., :3], x[..., 3:]
    ang = (Io @ w[..., None])[..., 0] + np.cross(h, v)
    lin = m[..., None] * v - np.cross(h, w)
    return np.concatenate([ang, lin], axis=-1)


def _composite(chain: Chain, *arrays):
    """Subtree sums ``X^c_i = sum_{j descendant of i} X_j`` along axis 1 (copies)."""
    out = [np.array(a, copy=True) for a in arrays]
    for j in range(chain.dof - 1, -1, -1):
        par = chain.parents[j]
        if par >= 0:
            for a in out:
                a[:, par] += a[:, j]
    return out


def _twists(chain: Chain, S: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``V_j = V_parent + s_j v_j`` (eq. 27 over the ancestors of j), ``(B, n, 6)``."""
    V = S * v[..., None]
    for j in range(chain.dof):
        par = chain.parents[j]
        if par >= 0:
            V[:, j] += V[:, par]
    return V


def _gravity_coscrews(chain: Chain, m, h):
    """``G_j = (c_j x m_j g; m_j g) = (h_j x g; m_j g)``, the wrench of gravity on body j."""
    g = chain.gravity
    return np.concatenate([np.cross(h, g), m[..., None] * g], axis=-1)


def _dot(a, b):
    return np.einsum("...i,...i->...", a, b)


# --------------------------------------------------------------------------- public kinematics

def current_screws(chain: Chain, q) -> np.ndarray:
    """``s_j(q)``, eq. 26: the home screw moved by the exponentials of its ancestors.

    ``(..., dof) -> (..., dof, 6)``, ``(w; v)`` at the world origin.
    """
    return _run(chain, lambda c, q: _forward(c, q)[0], (q,), 30 * chain.dof, (chain.dof, 6))


def space_jacobian(chain: Chain, q) -> np.ndarray:
    """Space Jacobian ``(..., 6, dof)``: columns are the current screws (eqs. 25-27).

    ``V_n = J(q) v`` only for a serial chain's last link; in a tree column
    ``j`` is nonzero for every link (use the ancestor mask to select).
    """
    return np.swapaxes(current_screws(chain, q), -1, -2)


def link_poses(chain: Chain, q) -> tuple[np.ndarray, np.ndarray]:
    """Displacement ``g_j = (R_j, p_j)`` of each body from its home pose, ``(..., dof, 3, 3)`` and ``(..., dof, 3)``."""
    out = _run(chain, lambda c, q: np.concatenate([_forward(c, q)[1].reshape(q.shape[0], c.dof, 9),
                                                   _forward(c, q)[2]], axis=-1),
               (q,), 30 * chain.dof, (chain.dof, 12))
    return out[..., :9].reshape(out.shape[:-1] + (3, 3)), out[..., 9:]


def link_twists(chain: Chain, q, v) -> np.ndarray:
    """``V_j = sum_{k ancestor of j} s_k v_k`` (eq. 27), ``(..., dof, 6)``."""
    def core(c, q, v):
        S, _, _ = _forward(c, q)
        return _twists(c, S, v)
    return _run(chain, core, (q, v), 40 * chain.dof, (chain.dof, 6))


def link_inertias(chain: Chain, q) -> np.ndarray:
    """``N_j(q)`` of eq. 32 in the world frame, ``(..., dof, 6, 6)``."""
    def core(c, q):
        _, R, p = _forward(c, q)
        return spatial_inertia(*_inertias(c, R, p))
    return _run(chain, core, (q,), 90 * chain.dof, (chain.dof, 6, 6))


def momentum_coscrews(chain: Chain, q, v) -> np.ndarray:
    """``P_j = N_j V_j`` (eq. 33), ``(..., dof, 6)`` (angular; linear) about the world origin."""
    def core(c, q, v):
        S, R, p = _forward(c, q)
        return _apply(*_inertias(c, R, p), _twists(c, S, v))
    return _run(chain, core, (q, v), 60 * chain.dof, (chain.dof, 6))


def gravity_coscrews(chain: Chain, q) -> np.ndarray:
    """``G_j = (c_j x m_j g; m_j g)``, the gravity wrench on body j about the origin, ``(..., dof, 6)``."""
    def core(c, q):
        _, R, p = _forward(c, q)
        m, h, _ = _inertias(c, R, p)
        return _gravity_coscrews(c, m, h)
    return _run(chain, core, (q,), 50 * chain.dof, (chain.dof, 6))


# --------------------------------------------------------------------------- dynamics

def _mass_matrix_core(chain: Chain, S, m, h, Io):
    mc, hc, Ic = _composite(chain, m, h, Io)
    Y = _apply(mc, hc, Ic, S)                        # Y_k = N^c_k s_k
    U = S @ np.swapaxes(Y, -1, -2)                   # U_ik = s_i^T N^c_k s_k
    U = np.where(chain.ancestor_mask, U, 0.0)       # keep i ancestor-or-self of k
    return U + np.swapaxes(U, -1, -2) - U * np.eye(chain.dof)


def mass_matrix(chain: Chain, q) -> np.ndarray:
    """M(q), ``(..., dof, dof)``, from the kinetic energy of eqs. 34-35.

    With ``V_j = sum_k s_k v_k`` (eq. 27), ``E_k = 1/2 v^T M v`` gives
    ``M_ik = sum_{j common descendant of i, k} s_i^T N_j s_k = s_i^T N^c_k s_k``
    for ``i`` an ancestor of ``k`` (``N^c`` the composite inertia of the
    subtree), zero for unrelated joints. Symmetric; positive definite unless
    a joint moves a massless subtree.
    """
    def core(c, q):
        S, R, p = _forward(c, q)
        return _mass_matrix_core(c, S, *_inertias(c, R, p))
    n = chain.dof
    return _run(chain, core, (q,), 60 * n + 3 * n * n, (n, n))


def gravity_torque(chain: Chain, q) -> np.ndarray:
    """g(q) in ``tau = M a + C v + g``: ``g_i = -sum_{j >= i} G_j^T s_i`` (eqs. 40-41).

    Equals ``dE_p/dq``; ``(..., dof)``.
    """
    def core(c, q):
        S, R, p = _forward(c, q)
        m, h, _ = _inertias(c, R, p)
        (Gc,) = _composite(c, _gravity_coscrews(c, m, h))
        return -_dot(S, Gc)
    return _run(chain, core, (q,), 50 * chain.dof, (chain.dof,))


def _inverse_dynamics_core(chain: Chain, q, v, a):
    S, R, p = _forward(chain, q)
    m, h, Io = _inertias(chain, R, p)
    V = _twists(chain, S, v)
    # dV_j/dt = dV_parent/dt + s_j a_j + [V_j, s_j] v_j   (d s_j/dt = [V_parent, s_j] = [V_j, s_j])
    A = S * a[..., None] + sc.bracket(V, S) * v[..., None]
    for j in range(chain.dof):
        par = chain.parents[j]
        if par >= 0:
            A[:, j] += A[:, par]
    P = _apply(m, h, Io, V)
    F = _apply(m, h, Io, A) + sc.cobracket(V, P) - _gravity_coscrews(chain, m, h)
    (Fc,) = _composite(chain, F)
    return _dot(S, Fc)


def inverse_dynamics(chain: Chain, q, v, a) -> np.ndarray:
    """tau, eq. 41: ``tau_i = sum_{j >= i} dV_j^T N_j s_i + V_j^T N_j [s_i, V_j] - G_j^T s_i``.

    Evaluated as ``tau_i = s_i^T sum_j (N_j dV_j + {V_j, N_j V_j} - G_j)`` with
    the co-bracket ``{V, P} = -ad(V)^T P``, which is the same sum term by term
    (``V^T N [s, V] = {V, N V}^T s``). ``(..., dof)``.
    """
    return _run(chain, _inverse_dynamics_core, (q, v, a), 100 * chain.dof, (chain.dof,))


def _coriolis_core(chain: Chain, q, v):
    n = chain.dof
    S, R, p = _forward(chain, q)
    m, h, Io = _inertias(chain, R, p)
    V = _twists(chain, S, v)
    Sdot = sc.bracket(V, S)                                   # d s_k / dt
    N = spatial_inertia(m, h, Io)                             # (B, n, 6, 6)
    adV = sc.ad(V)
    crf = -np.swapaxes(adV, -1, -2)                           # V x* = -ad(V)^T
    P = _apply(m, h, Io, V)
    X = np.zeros(P.shape[:-1] + (6, 6))                       # X(P) w = {w, P}
    Ha, Hl = sc.hat(P[..., :3]), sc.hat(P[..., 3:])
    X[..., :3, :3] = -Ha
    X[..., :3, 3:] = -Hl
    X[..., 3:, :3] = -Hl
    Bm = 0.5 * (crf @ N - N @ adV + X)                        # B_j + B_j^T = dN_j/dt
    mc, hc, Ic, Bc = _composite(chain, m, h, Io, Bm)
    Y = _apply(mc, hc, Ic, S)                                 # N^c_i s_i
    F = _apply(mc, hc, Ic, Sdot) + (Bc @ S[..., None])[..., 0]   # N^c_k ds_k + B^c_k s_k
    H = (np.swapaxes(Bc, -1, -2) @ S[..., None])[..., 0]     # B^c_i^T s_i
    upper = S @ np.swapaxes(F, -1, -2)                        # i ancestor-or-self of k
    lower = Y @ np.swapaxes(Sdot, -1, -2) + H @ np.swapaxes(S, -1, -2)   # k strict ancestor of i
    anc = chain.ancestor_mask
    desc = anc.T & ~np.eye(n, dtype=bool)
    return np.where(anc, upper, 0.0) + np.where(desc, lower, 0.0)


def coriolis_matrix(chain: Chain, q, v) -> np.ndarray:
    """C(q, v) with ``dM/dt = C + C^T`` and ``C v`` the velocity terms of eq. 41.

    The Christoffel-consistent factorisation (the one Pinocchio's
    ``computeCoriolisMatrix`` returns): ``C = sum_j J_j^T (N_j dJ_j/dt + B_j J_j)``
    with ``B_j = 1/2 ({V_j, .}N_j - N_j [V_j, .] + {., N_j V_j})``, so that
    ``B_j + B_j^T = dN_j/dt = -ad^T(V_j) N_j - N_j ad(V_j)``; columns of
    ``dJ/dt`` are ``[V_k, s_k]`` (the bracket terms of eq. 39). Accumulated
    over subtrees: ``C_ik = s_i^T (N^c_k ds_k + B^c_k s_k)`` for ``i`` an
    ancestor of ``k``, ``(N^c_i s_i)^T ds_k + (B^c_i^T s_i)^T s_k`` for ``k`` an
    ancestor of ``i``. ``(..., dof, dof)``.
    """
    n = chain.dof
    return _run(chain, _coriolis_core, (q, v), 250 * n + 6 * n * n, (n, n))


def kinetic_energy(chain: Chain, q, v) -> np.ndarray:
    """``E_k = sum_j 1/2 V_j^T N_j V_j`` (eq. 35), ``(...)``."""
    def core(c, q, v):
        S, R, p = _forward(c, q)
        V = _twists(c, S, v)
        return 0.5 * np.sum(_dot(V, _apply(*_inertias(c, R, p), V)), axis=-1)
    return _run(chain, core, (q, v), 60 * chain.dof, ())


def potential_energy(chain: Chain, q) -> np.ndarray:
    """``E_p = -sum_j m_j g . c_j`` (eq. 36 with the sign fixed; Pinocchio's zero), ``(...)``.

    With ``g = (0, 0, -9.81)`` this is ``sum_j m_j 9.81 z_j``. (The paper's
    printed ``g~^T c~`` of eq. 37 has the opposite sign; see :mod:`phasescrew.literal`.)
    """
    def core(c, q):
        _, R, p = _forward(c, q)
        _, h, _ = _inertias(c, R, p)
        return -np.sum(h, axis=1) @ c.gravity
    return _run(chain, core, (q,), 40 * chain.dof, ())


def momentum(chain: Chain, q, v) -> np.ndarray:
    """Generalised momentum ``p_i = dL/dv_i = sum_{j >= i} s_i^T N_j V_j`` (eq. A4, eq. 33), ``= M v``."""
    def core(c, q, v):
        S, R, p = _forward(c, q)
        (Pc,) = _composite(c, _apply(*_inertias(c, R, p), _twists(c, S, v)))
        return _dot(S, Pc)
    return _run(chain, core, (q, v), 60 * chain.dof, (chain.dof,))


def _check_regular(chain: Chain) -> None:
    if chain.singular_joints:
        raise SingularMassMatrixError(chain.singular_joints, chain.name)


def _velocity(chain: Chain, q, p, M=None):
    if M is None:
        S, R, pp = _forward(chain, q)
        M = _mass_matrix_core(chain, S, *_inertias(chain, R, pp))
    return np.linalg.solve(M, p[..., None])[..., 0]


def hamiltonian(chain: Chain, q, p) -> np.ndarray:
    """``H = 1/2 p^T M^-1 p + E_p`` (eq. 42, the Legendre transform of eq. A1), ``(...)``.

    Raises :class:`~phasescrew.SingularMassMatrixError` when M is singular.
    """
    _check_regular(chain)

    def core(c, q, p):
        S, R, pp = _forward(c, q)
        m, h, Io = _inertias(c, R, pp)
        v = _velocity(c, q, p, _mass_matrix_core(c, S, m, h, Io))
        return 0.5 * _dot(p, v) - np.sum(h, axis=1) @ c.gravity
    n = chain.dof
    return _run(chain, core, (q, p), 60 * n + 4 * n * n, ())


def dH_dp(chain: Chain, q, p) -> np.ndarray:
    """``dH/dp = v = M(q)^-1 p`` (eqs. 43, 46), ``(..., dof)``."""
    _check_regular(chain)
    n = chain.dof
    return _run(chain, _velocity, (q, p), 60 * n + 4 * n * n, (n,))


def _dH_dq_core(chain: Chain, q, p):
    S, R, pp = _forward(chain, q)
    m, h, Io = _inertias(chain, R, pp)
    v = _velocity(chain, q, p, _mass_matrix_core(chain, S, m, h, Io))
    V = _twists(chain, S, v)
    Pc, Gc = _composite(chain, _apply(m, h, Io, V), _gravity_coscrews(chain, m, h))
    # eq. 47 with N_i^-1 P_i = V_i:  sum_{j >= i} P_j^T [s_i, V_i] - G_j^T s_i
    return _dot(sc.bracket(S, V), Pc) - _dot(S, Gc)


def dH_dq(chain: Chain, q, p) -> np.ndarray:
    """``dH/dq`` at fixed p, eq. 47: ``sum_{j >= i} P_j^T [s_i, V_i] - G_j^T s_i``.

    ``V_i = M^-1``-determined twist of link i (the paper's ``N_i^-1 P_i``).
    Equals ``g - C^T v``. ``(..., dof)``.
    """
    _check_regular(chain)
    n = chain.dof
    return _run(chain, _dH_dq_core, (q, p), 100 * n + 4 * n * n, (n,))


def momentum_rate(chain: Chain, q, p, tau) -> np.ndarray:
    """``dp/dt = tau - dH/dq`` (eq. 48): ``tau_i + sum_{j >= i} G_j^T s_i - P_j^T [s_i, V_i]``."""
    _check_regular(chain)
    n = chain.dof

    def core(c, q, p, tau):
        return tau - _dH_dq_core(c, q, p)
    return _run(chain, core, (q, p, tau), 100 * n + 4 * n * n, (n,))
