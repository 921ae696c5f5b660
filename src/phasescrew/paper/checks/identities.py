"""Checks of eqs. 21-22 (the rotor identity behind eq. 23), 28 (linearity of co-screws), 38 (Euler-Lagrange)."""

from __future__ import annotations

import numpy as np

from ...algebra import ga
from .. import literal as lit
from ..literal.screws import rotation_generator as _L
from ._registry import P_, _has_revolute, _revolute, check

# ---- eqs. 21-22 (the rotor identity behind eq. 23), 28 (linearity of co-screws), 38 (Euler-Lagrange)

@check("21", P_, "d/dt(R) R~ + R d/dt(R~) with the paper's dR/dt = -thetadot/2 L R, dR~/dt = thetadot/2 L R~ "
        "(L the generator of each revolute joint's axis, theta, thetadot of the state), against 0; "
        "scale max|thetadot|.", robots=_has_revolute)
def _eq21(ctx):
    axes, _ = lit.joint_frames(ctx.chain)
    r = _revolute(ctx.chain)
    val = lit.eq21_sum(axes[r], ctx.q[:, r], ctx.v[:, r])
    return val, np.zeros_like(val), float(np.max(np.abs(ctx.v[:, r])))


@check("21", P_ + " (reading: the rotor derivatives stated before eq. 18)",
        "dR/dt = -thetadot/2 L R against the derivative of the rotor's closed form cos(theta/2) - "
        "sin(theta/2) L (Definition 3) times thetadot.", robots=_has_revolute)
def _eq21b(ctx):
    axes, _ = lit.joint_frames(ctx.chain)
    r = _revolute(ctx.chain)
    th, td = ctx.q[:, r], ctx.v[:, r]
    L = _L(axes[r])[None]
    dR, _ = lit.rotor_rates(axes[r], th, td)
    ref = td[..., None] * (ga.scalar(-0.5 * np.sin(th / 2)) - 0.5 * np.cos(th / 2)[..., None] * L)
    return dR, ref, 0.0


@check("22", P_, "L thetadot - L thetadot = 0: the claimed sum (0 = 0, trivially).", robots=_has_revolute)
def _eq22(ctx):
    axes, _ = lit.joint_frames(ctx.chain)
    r = _revolute(ctx.chain)
    t1, t2 = lit.eq22_terms(axes[r], ctx.v[:, r])
    return t1 + t2, np.zeros_like(t1), float(np.max(np.abs(ctx.v[:, r])))


@check("22", P_ + " (reading: the printed terms are those of eq. 21 at the identity)",
        "The two terms of eq. 21 at R = 1 are -thetadot/2 L and +thetadot/2 L: the print's L thetadot and "
        "-L thetadot have the wrong factor (1 for -1/2) and sign; against eq. 21 evaluated at theta = 0.",
        robots=_has_revolute)
def _eq22b(ctx):
    axes, _ = lit.joint_frames(ctx.chain)
    r = _revolute(ctx.chain)
    t1, t2 = lit.eq22_terms(axes[r], ctx.v[:, r])
    d1, d2 = lit.rotor_rates(axes[r], np.zeros_like(ctx.q[:, r]), ctx.v[:, r])
    return np.concatenate([t1, t2], -1), np.concatenate([d1, d2], -1), 0.0


@check("22", "corrected", "-thetadot/2 L + thetadot/2 L = 0: the terms of eq. 21 at the identity, each against "
        "eq. 21's term evaluated at theta = 0.", robots=_has_revolute)
def _eq22c(ctx):
    axes, _ = lit.joint_frames(ctx.chain)
    r = _revolute(ctx.chain)
    t1, t2 = lit.eq22_terms(axes[r], ctx.v[:, r], printed=False)
    d1, d2 = lit.rotor_rates(axes[r], np.zeros_like(ctx.q[:, r]), ctx.v[:, r])
    return np.concatenate([t1, t2], -1), np.concatenate([d1, d2], -1), 0.0


@check("28", P_, "F(a s1 + b s2) = a F(s1) + b F(s2) for the evaluation map F(s) = P^T s (eq. 30), with P the "
        "momentum co-screw of the last link (eq. 33), s1, s2 the current screws of the first and last joint, "
        "a, b the state's accelerations of those joints; both sides computed, compared with each other.")
def _eq28(ctx):
    c = ctx.chain
    S = lit.eq26_current_screws(c, ctx.q)
    V = lit.eq27_twists(c, ctx.q, ctx.v)
    P = lit.eq33_momenta(c, ctx.q, ctx.v, V=V)[:, -1]
    lhs, rhs = lit.eq28_evaluation(P, S[:, 0], S[:, -1], ctx.a[:, 0], ctx.a[:, -1])
    return lhs, rhs, ctx.mass_scale


@check("38", P_ + " (reading: L of eq. A1 with eqs. 35-37 as printed)",
        "tau = d/dt(dL/dthetadot) - dL/dtheta, d/dt(dL/dthetadot) from eq. 39, dL/dtheta of the printed "
        "Lagrangian by 4th-order central differences (h = 1e-3); against Pinocchio's RNEA. The Euler-Lagrange "
        "equation is right; the printed E_p flips the sign of the gravity torque.")
def _eq38a(ctx):
    return lit.eq38_torques(ctx.chain, ctx.q, ctx.v, ctx.a), ctx.pin["rnea"], ctx.mass_scale


@check("38", "corrected", "The same with g~ = (+g e2; 0) in L (the corrected eq. 36-37); against Pinocchio's RNEA "
        "(finite-difference error ~1e-11 relative).")
def _eq38b(ctx):
    return lit.eq38_torques(ctx.chain, ctx.q, ctx.v, ctx.a, sign=1.0), ctx.pin["rnea"], ctx.mass_scale
