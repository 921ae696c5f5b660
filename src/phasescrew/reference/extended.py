"""The dynamics in extended precision (``numpy.longdouble``): the arbiter beyond float64, and the rounding scales.

A compact product-of-exponentials implementation of the paper's formulation
(world screws and world inertias at the origin, eqs. 27, 32-41), generic
over the floating-point dtype: run over ``numpy.longdouble`` (the x87 80-bit
format on x86-64 Linux: ``eps = 1.08e-19``, 2048 times finer than float64)
it is the arbiter of :mod:`.arbiter`; run over float64 with absolute values
(:func:`rounding_scales`) it gives the entrywise magnitudes of the sums that
form ``M`` and ``h``, the scale of their rounding in the bounds of
:mod:`.solve_bounds`.

Per state and column ``c`` (joint ``j``): the pose ``g_j = g_parent exp(xi_j q_j)``
(a 1-DoF joint; a free root ``g = F T(x) R(quat) F^-1`` with ``F`` its joint
frame), the world screw ``s_c = Ad_{g_j} xi_c`` (a free root's six columns are
its child frame's unit twists), the world inertia ``N_j = Ad_{g_j}^-T N_j(0)
Ad_{g_j}^-1``; then ``M_ik = sum_{j below i and k} s_i^T N_j s_k`` (eq. 35),
the bias ``h = C v + g`` by the recursion of eqs. 38-41 in the world frame
(``V_j = sum s_c v_c``, ``A_j = sum (s_c a_c + V_j x s_c v_c) - (0; g)``,
``F_j = N_j A_j + V_j x* N_j V_j``, ``tau_c = s_c^T sum_{j below} F_j``), and
``dM/dt`` along ``v`` (``s_c' = V_j x s_c``, ``N_j' = -ad_{V_j}^T N_j - N_j
ad_{V_j}``) for ``dp/dt = tau - h + (dM/dt) v``.

The model (:func:`extended_model`) is composed again from the URDF's numbers
(float64, as both Pinocchio and phasescrew parse them) in the wider dtype:
phasescrew's record keeps world inertias about the origin in float64, which
loses ``eps m |c|^2`` of a light link's inertia (1e-10 of a 1e-10 kg m^2
wrist 0.8 m from the origin), a perturbation of the robot that no precision
of the arithmetic would undo. Chains with planar
joints, floating joints below the root or coupled mimic joints are not
supported (:func:`unsupported` says why).
"""

from __future__ import annotations

import numpy as np

__all__ = ["EXTENDED", "unsupported", "ExtendedModel", "extended_model", "Kinematics", "kinematics", "mass_and_bias", "mass_rate_times_v",
           "potential_energy", "solve", "rounding_scales"]

#: The wider dtype the arbiter computes in.
EXTENDED = np.longdouble


def unsupported(chain) -> str | None:
    """Why :func:`kinematics` cannot model ``chain`` (``None`` when it can)."""
    if getattr(chain, "has_mimic", False):
        return "coupled mimic joints"
    for j, t in enumerate(chain.joint_types):
        if t == "planar" or (t == "floating" and (j != 0 or chain.parents[0] >= 0)):
            return f"a {t} joint ({chain.joint_names[j]}) that is not the root"
    if float(np.finfo(EXTENDED).eps) >= float(np.finfo(np.float64).eps):
        return "numpy.longdouble is no wider than float64 on this platform"
    return None


class ExtendedModel:
    """The record's home data in ``dtype``: ``home_screws`` ``(nv, 6)``, ``masses``, ``first_moments``,
    ``rotational_inertias`` (world frame at home, about the origin) and ``joint_frames`` ``(nj, 4, 4)``."""

    def __init__(self, home_screws, masses, first_moments, rotational_inertias, joint_frames) -> None:
        self.home_screws, self.masses, self.first_moments = home_screws, masses, first_moments
        self.rotational_inertias, self.joint_frames = rotational_inertias, joint_frames


def _rpy(rpy, dtype):
    r, p, y = (dtype(a) for a in rpy)
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr], [-sp, cp * sr, cp * cr]], dtype=dtype)


def extended_model(chain, dtype=EXTENDED) -> ExtendedModel:
    """The chain's bodies composed from its URDF text in ``dtype`` (the walk of :func:`~phasescrew.model.build.build_chain`:
    fixed joints merged into bodies, revolute screws ``(axis; p x axis)``, prismatic ``(0; axis)``, a free root's
    six unit twists); ``ValueError`` when the chain has no URDF text or its joints differ from the text's."""
    import warnings

    from ..model.urdf import parse_urdf
    if not chain.urdf_text:
        raise ValueError("the chain has no URDF text to compose its bodies from")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = parse_urdf(chain.urdf_text)
    index = {name: j for j, name in enumerate(chain.joint_names)}
    nj = len(chain.joint_names)
    screws = np.zeros((chain.nv, 6), dtype=dtype)
    m = np.zeros(nj, dtype=dtype)
    h = np.zeros((nj, 3), dtype=dtype)
    Io = np.zeros((nj, 3, 3), dtype=dtype)
    frames = np.broadcast_to(np.eye(4, dtype=dtype), (nj, 4, 4)).copy()
    children = model.children()
    root = 0 if chain.floating_base else -1
    if chain.floating_base:
        screws[0:6] = np.eye(6, dtype=dtype)
    stack = [(model.root, np.eye(3, dtype=dtype), np.zeros(3, dtype=dtype), root)]
    while stack:
        name, R, p, body = stack.pop()
        link = model.links[name]
        if body >= 0 and link.has_inertial:
            c = R @ np.asarray(link.com_xyz, dtype=dtype) + p
            Rc = R @ _rpy(link.com_rpy, dtype)
            mass = dtype(link.mass)
            m[body] += mass
            h[body] += mass * c
            Io[body] += Rc @ np.asarray(link.inertia, dtype=dtype) @ Rc.T + mass * (c @ c * np.eye(3, dtype=dtype)
                                                                                    - np.outer(c, c))
        for joint in children[name]:
            Rj = R @ _rpy(joint.rpy, dtype)
            pj = R @ np.asarray(joint.xyz, dtype=dtype) + p
            child = body
            if joint.type != "fixed":
                if joint.name not in index or joint.type not in ("revolute", "continuous", "prismatic"):
                    raise ValueError(f"joint {joint.name!r} ({joint.type}) is not one the extended model composes")
                child = index[joint.name]
                axis = Rj @ np.asarray(joint.axis, dtype=dtype)
                axis = axis / np.sqrt(axis @ axis)
                c0 = chain.v_index[child]
                screws[c0] = np.concatenate([np.zeros(3, dtype=dtype), axis]) if joint.type == "prismatic" \
                    else np.concatenate([axis, np.cross(pj, axis)])
                frames[child, :3, :3], frames[child, :3, 3] = Rj, pj
            stack.append((joint.child, Rj, pj, child))
    return ExtendedModel(screws, m, h, Io, frames)


def _skew(w):
    """``[w]`` ``(..., 3, 3)`` of ``w`` ``(..., 3)``."""
    z = np.zeros_like(w[..., 0])
    return np.stack([np.stack([z, -w[..., 2], w[..., 1]], -1), np.stack([w[..., 2], z, -w[..., 0]], -1),
                     np.stack([-w[..., 1], w[..., 0], z], -1)], -2)


def _exp(xi, theta):
    """``exp([xi] theta)`` as ``(R, p)`` for a screw ``xi = (w; v)`` (any ``|w|``; ``w = 0``: a translation)."""
    w, v = xi[:3], xi[3:]
    alpha = np.sqrt(np.sum(w * w))
    B = theta.shape[0]
    if alpha == 0:
        return np.broadcast_to(np.eye(3, dtype=theta.dtype), (B, 3, 3)).copy(), v[None, :] * theta[:, None]
    u, vv, t = w / alpha, v / alpha, alpha * theta
    U = _skew(u)
    s, c = np.sin(t)[:, None, None], np.cos(t)[:, None, None]
    R = np.eye(3, dtype=theta.dtype) + s * U + (1 - c) * (U @ U)
    p = np.einsum("bij,j->bi", np.eye(3, dtype=theta.dtype) - R, np.cross(u, vv)) + (u * (u @ vv))[None] * t[:, None]
    return R, p


def _adjoint(R, p):
    """``Ad_g`` ``(B, 6, 6)`` for twists ``(w; v)``: ``[[R, 0], [[p] R, R]]``."""
    B = R.shape[0]
    out = np.zeros((B, 6, 6), dtype=R.dtype)
    out[:, :3, :3] = R
    out[:, 3:, 3:] = R
    out[:, 3:, :3] = _skew(p) @ R
    return out


def _inverse_adjoint(R, p):
    Rt = np.swapaxes(R, -1, -2)
    return _adjoint(Rt, -np.einsum("bij,bj->bi", Rt, p))


def _ad(V):
    """``ad_V`` ``(B, 6, 6)``: ``V x`` on twists, ``[[w], 0], [[v], [w]]``."""
    out = np.zeros(V.shape[:-1] + (6, 6), dtype=V.dtype)
    W, U = _skew(V[..., :3]), _skew(V[..., 3:])
    out[..., :3, :3] = W
    out[..., 3:, 3:] = W
    out[..., 3:, :3] = U
    return out


class Kinematics:
    """Per state (``B``): ``screws`` ``(B, nv, 6)`` (column ``c``'s world screw), ``inertias`` ``(B, nj, 6, 6)``
    (body ``j``'s world inertia at the origin), ``poses`` (``R`` ``(B, nj, 3, 3)``, ``p`` ``(B, nj, 3)``), and the
    chain's structure: ``body`` (column -> joint), ``below`` ``(nj, nj)`` (``below[i, j]``: ``j`` in ``i``'s subtree)."""

    def __init__(self, screws, inertias, R, p, body, below) -> None:
        self.screws, self.inertias, self.R, self.p, self.body, self.below = screws, inertias, R, p, body, below


def _structure(chain):
    nj = len(chain.joint_names)
    body = np.concatenate([[j] * int(chain.joint_nv[j]) for j in range(nj)]).astype(int)
    below = np.eye(nj, dtype=bool)
    for j in range(nj):
        k = chain.parents[j]
        while k >= 0:
            below[k, j] = True
            k = chain.parents[k]
    return body, below


def _home_inertia(chain, j, dtype):
    m = dtype(chain.masses[j])
    h = np.asarray(chain.first_moments[j], dtype=dtype)
    N = np.zeros((6, 6), dtype=dtype)
    N[:3, :3] = np.asarray(chain.rotational_inertias[j], dtype=dtype)
    N[:3, 3:] = _skew(h)
    N[3:, :3] = -_skew(h)
    N[3:, 3:] = m * np.eye(3, dtype=dtype)
    return N


def _quaternion_matrix(quat):
    """``R`` ``(B, 3, 3)`` of ``(qx, qy, qz, qw)``, normalised."""
    quat = quat / np.sqrt(np.sum(quat * quat, axis=-1, keepdims=True))
    x, y, z, w = (quat[:, i] for i in range(4))
    return np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
                     np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
                     np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1)], -2)


def kinematics(chain, q, dtype=EXTENDED, base=None, model: ExtendedModel | None = None) -> Kinematics:
    """The world screws, inertias and poses at the states ``q`` ``(B, nq)``, computed in ``dtype``.

    A free root is put at the origin of its joint frame (its orientation kept): nothing but the potential
    energy depends on where the robot is (:func:`potential_energy` adds it back), and a root far from the
    origin would cost the world-frame sums ``eps |x|^2`` of precision (Pinocchio's reference does the same).
    ``base``: the free root's orientation ``R`` ``(B, 3, 3)`` in its joint frame, given instead of
    ``q[:, 3:7]`` (the arbiter turns it along the tangent without rounding to float64). ``model``: the bodies
    (default: the chain's float64 record).
    """
    src = model if model is not None else chain
    q = np.asarray(q, dtype=dtype).reshape(-1, chain.nq)
    B, nj = q.shape[0], len(chain.joint_names)
    body, below = _structure(chain)
    screws = np.zeros((B, chain.nv, 6), dtype=dtype)
    inertias = np.zeros((B, nj, 6, 6), dtype=dtype)
    Rs = np.zeros((B, nj, 3, 3), dtype=dtype)
    ps = np.zeros((B, nj, 3), dtype=dtype)
    home = np.asarray(src.home_screws, dtype=dtype)
    for j in range(nj):
        c0, qi = chain.v_index[j], chain.q_index[j]
        k = chain.parents[j]
        Rp = Rs[:, k] if k >= 0 else np.broadcast_to(np.eye(3, dtype=dtype), (B, 3, 3))
        pp = ps[:, k] if k >= 0 else np.zeros((B, 3), dtype=dtype)
        if chain.joint_types[j] == "floating":
            F = np.asarray(src.joint_frames[j], dtype=dtype)
            Rl = base if base is not None else _quaternion_matrix(q[:, qi + 3:qi + 7])
            pl = np.zeros((B, 3), dtype=dtype)         # at the origin: the dynamics do not depend on where it is
            Rc = F[:3, :3] @ Rl                        # the child frame in the world, then g = F J F^-1
            pc = np.einsum("ij,bj->bi", F[:3, :3], pl) + F[:3, 3]
            R = Rc @ F[:3, :3].T
            p = pc - np.einsum("bij,j->bi", R, F[:3, 3])
            screws[:, c0:c0 + 6] = np.einsum("bij,cj->bci", _adjoint(Rc, pc), np.eye(6, dtype=dtype))
        else:
            Rj, pj = _exp(home[c0], q[:, qi])
            R = Rp @ Rj
            p = np.einsum("bij,bj->bi", Rp, pj) + pp
            screws[:, c0] = np.einsum("bij,j->bi", _adjoint(Rp, pp), home[c0])
        Rs[:, j], ps[:, j] = R, p
        Ai = _inverse_adjoint(R, p)
        inertias[:, j] = np.swapaxes(Ai, -1, -2) @ _home_inertia(src, j, dtype) @ Ai
    return Kinematics(screws, inertias, Rs, ps, body, below)


def _composite(kin: Kinematics) -> np.ndarray:
    """``N^c_j = sum of N over j's subtree`` ``(B, nj, 6, 6)``."""
    return np.einsum("ij,bjkl->bikl", kin.below.astype(kin.inertias.dtype), kin.inertias)


def mass_and_bias(chain, kin: Kinematics, v, a=None):
    """``(M, tau)`` at the states: ``M`` ``(B, nv, nv)`` and ``tau = M a + h`` (``h`` when ``a`` is ``None``)."""
    dtype = kin.screws.dtype
    v = np.asarray(v, dtype=dtype)
    B, n = v.shape
    S, body = kin.screws, kin.body
    Nc = _composite(kin)
    M = np.zeros((B, n, n), dtype=dtype)
    for i in range(n):
        for k in range(i, n):
            bi, bk = body[i], body[k]
            deep = bk if kin.below[bi, bk] else (bi if kin.below[bk, bi] else -1)
            if deep >= 0:
                M[:, i, k] = M[:, k, i] = np.einsum("bi,bij,bj->b", S[:, i], Nc[:, deep], S[:, k])
    nj = kin.inertias.shape[1]
    V = np.zeros((B, nj, 6), dtype=dtype)
    A = np.zeros((B, nj, 6), dtype=dtype)
    acc = np.zeros((B, n), dtype=dtype) if a is None else np.asarray(a, dtype=dtype)
    gravity = np.zeros(6, dtype=dtype)
    gravity[3:] = np.asarray(chain.gravity, dtype=dtype)
    for j in range(nj):
        k = chain.parents[j]
        cols = np.flatnonzero(body == j)
        V[:, j] = (V[:, k] if k >= 0 else 0) + np.einsum("bci,bc->bi", S[:, cols], v[:, cols])
        Vs = np.einsum("bij,bcj->bci", _ad(V[:, j]), S[:, cols])           # V_j x s_c
        A[:, j] = ((A[:, k] if k >= 0 else -gravity) + np.einsum("bci,bc->bi", S[:, cols], acc[:, cols])
                   + np.einsum("bci,bc->bi", Vs, v[:, cols]))
    NV = np.einsum("bjkl,bjl->bjk", kin.inertias, V)
    F = np.einsum("bjkl,bjl->bjk", kin.inertias, A) - np.einsum("bjlk,bjl->bjk", _ad(V), NV)
    Fc = np.einsum("ij,bjk->bik", kin.below.astype(dtype), F)
    tau = np.einsum("bck,bck->bc", S, Fc[:, body])
    return M, tau


def mass_rate_times_v(chain, kin: Kinematics, v) -> np.ndarray:
    """``(dM/dt) v`` ``(B, nv)`` along ``q' = v`` (``s_c' = V_j x s_c``, ``N_j' = -ad^T N - N ad``)."""
    dtype = kin.screws.dtype
    v = np.asarray(v, dtype=dtype)
    B, n = v.shape
    S, body, nj = kin.screws, kin.body, kin.inertias.shape[1]
    V = np.zeros((B, nj, 6), dtype=dtype)
    for j in range(nj):
        k = chain.parents[j]
        cols = np.flatnonzero(body == j)
        V[:, j] = (V[:, k] if k >= 0 else 0) + np.einsum("bci,bc->bi", S[:, cols], v[:, cols])
    Sd = np.einsum("bcij,bcj->bci", _ad(V[:, body]), S)
    adV = _ad(V)
    Nd = -np.swapaxes(adV, -1, -2) @ kin.inertias - kin.inertias @ adV
    below = kin.below.astype(dtype)
    Nc, Ndc = np.einsum("ij,bjkl->bikl", below, kin.inertias), np.einsum("ij,bjkl->bikl", below, Nd)
    out = np.zeros((B, n), dtype=dtype)
    for i in range(n):
        for k in range(n):
            bi, bk = body[i], body[k]
            deep = bk if kin.below[bi, bk] else (bi if kin.below[bk, bi] else -1)
            if deep < 0:
                continue
            Md = (np.einsum("bi,bij,bj->b", Sd[:, i], Nc[:, deep], S[:, k])
                  + np.einsum("bi,bij,bj->b", S[:, i], Ndc[:, deep], S[:, k])
                  + np.einsum("bi,bij,bj->b", S[:, i], Nc[:, deep], Sd[:, k]))
            out[:, i] += Md * v[:, k]
    return out


def potential_energy(chain, kin: Kinematics, q, model: ExtendedModel | None = None) -> np.ndarray:
    """``E_p = -sum_j m_j g . c_j`` ``(B,)`` (``c_j = g_j c_j(0)``; a free root's position in ``q`` added back)."""
    dtype = kin.R.dtype
    src = model if model is not None else chain
    g = np.asarray(chain.gravity, dtype=dtype)
    m = np.asarray(src.masses, dtype=dtype)
    h0 = np.asarray(src.first_moments, dtype=dtype)                 # m c(0)
    mc = np.einsum("bjik,jk->bji", kin.R, h0) + m[None, :, None] * kin.p
    out = -np.einsum("bji,i->b", mc, g)
    if chain.joint_types and chain.joint_types[0] == "floating":
        F = np.asarray(src.joint_frames[0], dtype=dtype)
        shift = np.einsum("ij,bj->bi", F[:3, :3], np.asarray(q, dtype=dtype).reshape(-1, chain.nq)[:, :3])
        out = out - np.sum(m) * np.einsum("bi,i->b", shift, g)
    return out


def solve(M, b) -> np.ndarray:
    """``M^-1 b`` by Cholesky in ``M``'s dtype (numpy's linalg has no longdouble); ``b`` ``(B, n)`` or ``(B, n, m)``."""
    n = M.shape[-1]
    L = np.zeros_like(M)
    for j in range(n):
        d = M[:, j, j] - np.sum(L[:, j, :j] ** 2, axis=-1)
        L[:, j, j] = np.sqrt(d)
        for i in range(j + 1, n):
            L[:, i, j] = (M[:, i, j] - np.sum(L[:, i, :j] * L[:, j, :j], axis=-1)) / L[:, j, j]
    vec = b.ndim == 2
    y = (b[..., None] if vec else b).astype(M.dtype).copy()
    for i in range(n):
        y[:, i] = (y[:, i] - np.einsum("bk,bkm->bm", L[:, i, :i], y[:, :i])) / L[:, i, i][:, None]
    for i in reversed(range(n)):
        y[:, i] = (y[:, i] - np.einsum("bk,bkm->bm", L[:, i + 1:, i], y[:, i + 1:])) / L[:, i, i][:, None]
    return y[..., 0] if vec else y


def rounding_scales(chain, q, v, a) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(M_bar, h_bar, lever)``: the entrywise magnitudes ``sum |s_i|^T |N_j| |s_k|`` of the sums that form ``M``
    (``(B, nv, nv)``) and of the recursion that forms ``tau = M a + h`` (``(B, nv)``), in the world frame at the
    origin, and ``lever`` ``(B, nv)``, each column's largest screw entry ``max |s_l|`` (``|d M_bar / dq_l| <= 2
    lever_l M_bar``: how fast that scale turns). A sum of terms rounds to ``eps`` times the sum of their
    magnitudes; these are that scale."""
    kin = kinematics(chain, q, dtype=np.float64)
    absolute = Kinematics(np.abs(kin.screws), np.abs(kin.inertias), kin.R, kin.p, kin.body, kin.below)
    M_bar, _ = mass_and_bias(chain, absolute, np.zeros_like(np.asarray(v, dtype=float)))
    _, t_bar = _absolute_bias(chain, kin, v, a)
    return M_bar, t_bar, np.max(np.abs(kin.screws), axis=-1)


def _absolute_bias(chain, kin: Kinematics, v, a):
    """The recursion of :func:`mass_and_bias` on the magnitudes of every factor (``|ad_V|``, ``|N|``, ``|s|``)."""
    v, a = np.abs(np.asarray(v, dtype=float)), np.abs(np.asarray(a, dtype=float))
    B, n = v.shape
    S, body, nj = np.abs(kin.screws), kin.body, kin.inertias.shape[1]
    V = np.zeros((B, nj, 6))
    A = np.zeros((B, nj, 6))
    gravity = np.zeros(6)
    gravity[3:] = np.abs(np.asarray(chain.gravity, dtype=float))
    for j in range(nj):
        k = chain.parents[j]
        cols = np.flatnonzero(body == j)
        V[:, j] = (V[:, k] if k >= 0 else 0) + np.einsum("bci,bc->bi", S[:, cols], v[:, cols])
        Vs = np.einsum("bij,bcj->bci", np.abs(_ad(V[:, j])), S[:, cols])
        A[:, j] = ((A[:, k] if k >= 0 else gravity) + np.einsum("bci,bc->bi", S[:, cols], a[:, cols])
                   + np.einsum("bci,bc->bi", Vs, v[:, cols]))
    N = np.abs(kin.inertias)
    F = np.einsum("bjkl,bjl->bjk", N, A) + np.einsum("bjlk,bjl->bjk", np.abs(_ad(V)),
                                                     np.einsum("bjkl,bjl->bjk", N, V))
    Fc = np.einsum("ij,bjk->bik", kin.below.astype(float), F)
    return None, np.einsum("bck,bck->bc", S, Fc[:, body])


def inverse_dynamics_dq(chain, kin: Kinematics, v, a) -> np.ndarray:
    """``d tau(q, v, a) / dq`` ``(B, nv, nv)`` along the tangent, exactly (forward-mode through the recursion).

    Along tangent column ``l`` each body below it turns with the twist ``W = s_l``: ``s_c' = W x s_c``,
    ``N' = -ad_W^T N - N ad_W``, and the recursion of :func:`mass_and_bias` is differentiated term by term
    (``v``, ``a`` fixed).
    """
    dtype = kin.screws.dtype
    v, a = np.asarray(v, dtype=dtype), np.asarray(a, dtype=dtype)
    B, n = v.shape
    S, body, nj = kin.screws, kin.body, kin.inertias.shape[1]
    gravity = np.zeros(6, dtype=dtype)
    gravity[3:] = np.asarray(chain.gravity, dtype=dtype)
    below = kin.below.astype(dtype)
    out = np.zeros((B, n, n), dtype=dtype)
    for col in range(n):
        moved = kin.below[body[col]]                                     # the bodies that column turns
        W = S[:, col]
        Sd = np.where(moved[body][None, :, None], np.einsum("bij,bcj->bci", _ad(W), S), 0)
        adW = _ad(W)[:, None]
        Nd = np.where(moved[None, :, None, None], -np.swapaxes(adW, -1, -2) @ kin.inertias - kin.inertias @ adW, 0)
        V = np.zeros((B, nj, 6), dtype=dtype)
        Vd, A, Ad = np.zeros_like(V), np.zeros_like(V), np.zeros_like(V)
        for j in range(nj):
            k = chain.parents[j]
            cols = np.flatnonzero(body == j)
            s, sd, vc, ac = S[:, cols], Sd[:, cols], v[:, cols], a[:, cols]
            V[:, j] = (V[:, k] if k >= 0 else 0) + np.einsum("bci,bc->bi", s, vc)
            Vd[:, j] = (Vd[:, k] if k >= 0 else 0) + np.einsum("bci,bc->bi", sd, vc)
            adV, adVd = _ad(V[:, j]), _ad(Vd[:, j])
            A[:, j] = ((A[:, k] if k >= 0 else -gravity) + np.einsum("bci,bc->bi", s, ac)
                       + np.einsum("bij,bcj,bc->bi", adV, s, vc))
            Ad[:, j] = ((Ad[:, k] if k >= 0 else 0) + np.einsum("bci,bc->bi", sd, ac)
                        + np.einsum("bij,bcj,bc->bi", adVd, s, vc) + np.einsum("bij,bcj,bc->bi", adV, sd, vc))
        N = kin.inertias
        NV = np.einsum("bjkl,bjl->bjk", N, V)
        dNV = np.einsum("bjkl,bjl->bjk", Nd, V) + np.einsum("bjkl,bjl->bjk", N, Vd)
        adV, adVd = _ad(V), _ad(Vd)
        F = np.einsum("bjkl,bjl->bjk", N, A) - np.einsum("bjlk,bjl->bjk", adV, NV)
        Fd = (np.einsum("bjkl,bjl->bjk", Nd, A) + np.einsum("bjkl,bjl->bjk", N, Ad)
              - np.einsum("bjlk,bjl->bjk", adVd, NV) - np.einsum("bjlk,bjl->bjk", adV, dNV))
        Fc, Fcd = np.einsum("ij,bjk->bik", below, F), np.einsum("ij,bjk->bik", below, Fd)
        out[:, :, col] = np.einsum("bck,bck->bc", Sd, Fc[:, body]) + np.einsum("bck,bck->bc", S, Fcd[:, body])
    return out
