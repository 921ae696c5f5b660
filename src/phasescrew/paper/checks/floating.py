"""Checks of eqs. 42-48 on free-base robots: Hamilton's equations on SE(3) x T^n.

On a free base (or a floating or planar joint inside the tree) the
configuration is a group element, not a list of angles: the base has seven
coordinates (position, unit quaternion) and six velocities, the child-frame
twist ``v``, which is no derivative of ``q``. The paper's ``d/dtheta`` has no
meaning for it; the natural one is the *left-trivialised* derivative along
the child-frame motions ``q (+) eps e_c`` (``T exp(eps X_c)``). With ``p = M v``
(body momentum components) Hamilton's equations become the Euler-Poincare /
Lie-Poisson equations

    dq/dt = q (+) v,   v = dH/dp,
    dp/dt = tau - D H + ad*_v p,     (ad*_v p)_c = sum_{b in subtree(j)} P_b^T [V_j - V_parent(j), s_c],

``D_c H = sum_{b in subtree(j)} P_b^T [s_c, V_parent(j)] - G_b^T s_c`` (eq. 47 with
the parent's twist), ``j`` the joint of coordinate ``c``. The printed eq. 47,
read with ``N_i^-1 P_i`` the twist of the coordinate's own body, is
``D H - ad*_v p = g - C^T v``: it still gives ``dp/dt = tau - (47)`` (eq. 48
holds), but it is not the derivative of ``H`` it claims to be. On 1-DoF
joints ``[s_i, s_i] = 0`` makes all of these coincide with the paper's forms.

Every building block comes from Pinocchio (world twists ``V``, world inertias
``N``, Jacobian columns ``s``); references are Pinocchio's ``g - C^T v``,
``tau + C^T v - g``, energies, and the left-trivialised derivative of its
``H`` (``left_dH_dq``: RNEA derivatives in its tangent space). The robots:
:data:`phasescrew.paper.robots.FLOATING_ROBOTS` on a free base and a random
free tree with a planar and a floating joint inside.
"""

from __future__ import annotations

import numpy as np

from ...algebra import screw as sc
from ...reference.pinocchio import PinocchioReference
from .. import literal as lit
from ._registry import P_, check

#: The forms of this module's rows: unique per equation (the verdict's key), "as printed" / "corrected" first.
PF = P_ + " (reading: on a free base)"
CF = "corrected (on SE(3) x T^n)"
from .lagrange import CTv  # noqa: E402 - placed after this module's form names, as written

__all__ = []


def _parts(ctx) -> dict:
    """Pinocchio's V, N per joint, s per column, and the sums over each joint's subtree, cached on ``ctx``."""
    cached = getattr(ctx, "_free_base_parts", None)
    if cached is not None:
        return cached
    c = ctx.chain
    # About the base's position o (the forms do not depend on the point; about the world origin a base
    # 1 km away costs N_i^-1 P_i six digits): twists and screws (w; v - o x w), inertias moved by -o.
    o = ctx.q[:, None, 0:3]
    V, N = np.array(ctx.pin["V"]), np.array(ctx.pin["N"])       # (B, nj, 6), (B, nj, 6, 6)
    V[..., 3:] -= np.cross(o, V[..., :3])
    m = N[..., 3, 3]
    h0 = np.stack([N[..., 2, 4], N[..., 0, 5], N[..., 1, 3]], axis=-1)       # N[:3, 3:] = [h]
    h = h0 - m[..., None] * o
    O = np.broadcast_to(_hat(o), h0.shape[:-1] + (3, 3))
    Io = N[..., :3, :3] + _hat(h0) @ O + O @ _hat(h0) - m[..., None, None] * (O @ O)   # -sum m [r - o][r - o]
    N = np.zeros_like(N)
    N[..., :3, :3], N[..., :3, 3:], N[..., 3:, :3] = Io, _hat(h), -_hat(h)
    N[..., 3:, 3:] = m[..., None, None] * np.eye(3)
    S = np.swapaxes(np.array(ctx.pin["J"]), -1, -2)
    S[..., 3:] -= np.cross(o, S[..., :3])
    P = (N @ V[..., None])[..., 0]
    g = np.asarray(c.gravity, dtype=float)
    G = np.concatenate([np.cross(h, g), m[..., None] * g], axis=-1)
    Psub, Gsub = P.copy(), G.copy()
    for j in range(c.n_joints - 1, -1, -1):
        if c.parents[j] >= 0:
            Psub[:, c.parents[j]] += Psub[:, j]
            Gsub[:, c.parents[j]] += Gsub[:, j]
    joint_of = np.concatenate([[j] * c.joint_nv[j] for j in range(c.n_joints)]).astype(int)
    Vpar = np.stack([V[:, c.parents[j]] if c.parents[j] >= 0 else np.zeros_like(V[:, 0]) for j in joint_of], axis=1)
    out = {"V": V, "N": N, "P": P, "S": S, "joint_of": joint_of,
           "F": Psub[:, joint_of], "Gs": Gsub[:, joint_of], "Vown": V[:, joint_of], "Vpar": Vpar,
           "m": m, "h": h}
    ctx._free_base_parts = out
    return out


def _hat(x) -> np.ndarray:
    return sc.hat(x)


def _sum47(ctx, twist) -> np.ndarray:
    """``sum_{b in subtree(j)} P_b^T [s_c, twist_c] - G_b^T s_c`` per column ``c``, ``(B, nv)``."""
    d = _parts(ctx)
    return np.einsum("bci,bci->bc", d["F"], sc.bracket(d["S"], twist)) - np.einsum("bci,bci->bc", d["Gs"], d["S"])


def _printed_twist(ctx) -> np.ndarray:
    """The printed ``N_i^-1 P_i`` with ``i`` the joint of each coordinate (a linear solve; every body is massive)."""
    d = _parts(ctx)
    P, N = d["P"], d["N"]
    ranks = np.linalg.matrix_rank(N)
    if np.any(ranks < 6):
        raise lit.Undefined("a body inertia N_i is singular, so N_i^-1 does not exist")
    return np.linalg.solve(N, P[..., None])[..., 0][:, d["joint_of"]]


def _coadjoint(ctx) -> np.ndarray:
    """``(ad*_v p)_c = sum_{b in subtree(j)} P_b^T [V_j - V_parent(j), s_c]`` (zero on 1-DoF columns)."""
    d = _parts(ctx)
    return np.einsum("bci,bci->bc", d["F"], sc.bracket(d["Vown"] - d["Vpar"], d["S"]))


def _left_dH(ctx) -> np.ndarray:
    """Pinocchio's left-trivialised ``D H`` at the states (``p = M v``, so ``M^-1 p = v``), cached on ``ctx``."""
    cached = getattr(ctx, "_free_base_left_dH", None)
    if cached is None:
        ref = PinocchioReference(ctx.chain)
        cached = ref.evaluate(ctx.q, ctx.v, quantities=(), extras=("left_dH_dq",), p=ctx.p)["left_dH_dq"]
        ctx._free_base_left_dH = cached
    return cached


def _energies(ctx, sign: float):
    """``(E_k, E_p)`` from Pinocchio's twists and inertias; ``E_p = sum g~^T c~`` with ``g~ = (sign g up; 0)``
    (eqs. 35-37: ``sign = -1`` is the print, ``+1`` the correction; ``up = -gravity / |gravity|``)."""
    d = _parts(ctx)
    V, N = d["V"], d["N"]
    Ek = 0.5 * np.einsum("bji,bji->b", V, (N @ V[..., None])[..., 0])
    g = np.asarray(ctx.chain.gravity, dtype=float)
    gn = float(np.linalg.norm(g))
    up = -g / gn if gn > 0 else np.zeros(3)
    h0 = d["h"] + d["m"][..., None] * ctx.q[:, None, 0:3]     # first moments about the world origin
    Ep = np.sum(h0 @ (sign * gn * up), axis=-1)
    return Ek, Ep


# ---- eq. 42: the Legendre transform with the base's twist

@check("42", PF, "H = sum_c p_c v_c - L with v the base's child-frame twist (p = M v, so sum p v = 2 E_k) "
        "and L of eqs. 35-37 as printed (E_k - E_p with the printed sign of eq. 37): E_k - E_p, against "
        "Pinocchio's kinetic plus potential energy.", floating=True)
def _free42a(ctx):
    Ek, Ep = _energies(ctx, -1.0)
    return np.sum(ctx.p * ctx.v, axis=-1) - (Ek - Ep), ctx.pin["KE"] + ctx.pin["PE"], ctx.mass_scale


@check("42", CF, "the Legendre transform in the body velocity: H = p^T v - L = E_k + E_p "
        "(g~ = (+g e2; 0)); against Pinocchio's kinetic plus potential energy.", floating=True)
def _free42b(ctx):
    Ek, Ep = _energies(ctx, 1.0)
    return np.sum(ctx.p * ctx.v, axis=-1) - (Ek - Ep), ctx.pin["KE"] + ctx.pin["PE"], ctx.mass_scale


# ---- eqs. 43/46: dH/dp

@check("43/46", PF, "dH/dp_i = thetadot_i read literally: the base has 7 coordinates (position, unit "
        "quaternion) and 6 momenta, and its twist is no derivative of q.", floating=True)
def _free43a(ctx):
    raise lit.Undefined("thetadot is not defined for a free base: q has 7 coordinates (position, unit quaternion), "
                        "p 6 (the child-frame twist's duals); dq/dt = q (+) v through the exponential of SE(3)")


@check("43/46", CF, "dH/dp = v, the child-frame twist (dq/dt = q (+) v through the exponential): "
        "complex-step derivative of H(p) = 1/2 p^T M^-1 p + E_p with Pinocchio's M, against the state's v.",
        floating=True)
def _free43b(ctx):
    M = ctx.pin["M"]
    out = np.empty_like(ctx.p)
    h = 1e-30
    for i in range(ctx.p.shape[1]):
        p = ctx.p.astype(complex)
        p[:, i] += 1j * h
        v = np.linalg.solve(M.astype(complex), p[..., None])[..., 0]
        out[:, i] = np.imag(0.5 * np.sum(p * v, axis=-1)) / h
    return out, ctx.v, 1.0


# ---- eq. 44: dH/dq at fixed p = -dL/dq at fixed v

@check("44", PF, "dH/dtheta = -dL/dtheta with eq. 40 literal (V_i the twist of the coordinate's own body), "
        "read as the derivative along the base's motions: against Pinocchio's left-trivialised derivative of H "
        "(RNEA derivatives); it misses the coadjoint term ad*_v p of SE(3).", floating=True)
def _free44a(ctx):
    return _sum47(ctx, _parts(ctx)["Vown"]), _left_dH(ctx), ctx.mass_scale


@check("44", CF, "left-trivialised derivatives, D H at fixed p = -D L at fixed v, "
        "-D_c L = sum_{b in subtree(j)} P_b^T [s_c, V_parent(j)] - G_b^T s_c (eq. 40 with the parent's twist: "
        "moving the base's child frame moves every column of the joint); against Pinocchio's "
        "left-trivialised derivative of H.", floating=True)
def _free44b(ctx):
    return _sum47(ctx, _parts(ctx)["Vpar"]), _left_dH(ctx), ctx.mass_scale


# ---- eq. 45: pdot = tau - dH/dq

@check("45", PF, "pdot = tau - dH/dtheta with dH/dtheta the left-trivialised derivative of H (the only "
        "derivative there is): against Pinocchio's tau + C^T v - g; it misses ad*_v p.", floating=True)
def _free45a(ctx):
    return ctx.tau - _left_dH(ctx), ctx.pdot(ctx.tau), ctx.mass_scale


@check("45", CF, "the Lie-Poisson form pdot = tau - D H + ad*_v p, (ad*_v p)_c = "
        "sum_{b in subtree(j)} P_b^T [V_j - V_parent(j), s_c] (zero on 1-DoF joints); against Pinocchio's "
        "tau + C^T v - g.", floating=True)
def _free45b(ctx):
    return ctx.tau - _left_dH(ctx) + _coadjoint(ctx), ctx.pdot(ctx.tau), ctx.mass_scale


# ---- eqs. 47-48

@check("47", PF, "N_i^-1 P_i by linear solve with i the joint of each coordinate (the base's body for "
        "its six): the sum is D H - ad*_v p = g - C^T v; against Pinocchio's g - C^T v (v = M^-1 p).",
        floating=True)
def _free47a(ctx):
    return _sum47(ctx, _printed_twist(ctx)), ctx.pin["g"] - CTv(ctx), ctx.mass_scale


@check("47", P_ + " (reading: on a free base, N_i^-1 P_i = V_i, the twist of the coordinate's own body)",
        "defined also where a body inertia is singular: D H - ad*_v p = g - C^T v; against Pinocchio's "
        "g - C^T v.", floating=True)
def _free47t(ctx):
    return _sum47(ctx, _parts(ctx)["Vown"]), ctx.pin["g"] - CTv(ctx), ctx.mass_scale


@check("47", P_ + " (reading: on a free base, dH/dtheta as the derivative along the base's motions)",
        "the same sum (N_i^-1 P_i = V_i) against Pinocchio's left-trivialised derivative of H: not a derivative "
        "of H on "
        "SE(3) (off by ad*_v p).",
        floating=True)
def _free47b(ctx):
    return _sum47(ctx, _parts(ctx)["Vown"]), _left_dH(ctx), ctx.mass_scale


@check("47", CF, "the left-trivialised derivative D H = sum_{b in subtree(j)} P_b^T "
        "[s_c, V_parent(j)] - G_b^T s_c; against Pinocchio's left-trivialised derivative of H.", floating=True)
def _free47c(ctx):
    return _sum47(ctx, _parts(ctx)["Vpar"]), _left_dH(ctx), ctx.mass_scale


@check("48", PF, "tau_i + sum_j G_j^T s_i - P_j^T [s_i, N_i^-1 P_i] (i the joint of each coordinate): "
        "holds on SE(3) x T^n as tau - (g - C^T v); against Pinocchio's tau + C^T v - g.", floating=True)
def _free48a(ctx):
    return ctx.tau - _sum47(ctx, _printed_twist(ctx)), ctx.pdot(ctx.tau), ctx.mass_scale


@check("48", P_ + " (reading: on a free base, N_i^-1 P_i = V_i, the twist of the coordinate's own body)",
        "defined also where a body inertia is singular; against Pinocchio's tau + C^T v - g.", floating=True)
def _free48t(ctx):
    return ctx.tau - _sum47(ctx, _parts(ctx)["Vown"]), ctx.pdot(ctx.tau), ctx.mass_scale


@check("48", CF, "tau - D H + ad*_v p with D H = sum P_b^T [s_c, V_parent(j)] - G_b^T s_c "
        "(the same numbers as the print, written as Hamilton's equation on the group); against Pinocchio's "
        "tau + C^T v - g.", floating=True)
def _free48b(ctx):
    return ctx.tau - _sum47(ctx, _parts(ctx)["Vpar"]) + _coadjoint(ctx), ctx.pdot(ctx.tau), ctx.mass_scale
