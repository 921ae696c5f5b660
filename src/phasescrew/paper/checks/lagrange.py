"""Checks of eqs. 39-41, A4, A9, A15: the Euler-Lagrange terms."""

from __future__ import annotations

import numpy as np

from .. import literal as lit
from ._registry import P_, _tree, check

# ---- eqs. 39-41, A4, A9, A15: Euler-Lagrange terms

def Mdot_v(ctx):
    C = ctx.pin["C"]
    return ((C + np.swapaxes(C, -1, -2)) @ ctx.v[..., None])[..., 0]


def CTv(ctx):
    return (np.swapaxes(ctx.pin["C"], -1, -2) @ ctx.v[..., None])[..., 0]


@check("39", P_, "d/dt(dL/dthetadot_i) with dV_j/dt = sum_k s_k a_k + [V_k, s_k] v_k (eq. A7's d s/dt = "
        "ad(V) s), sum over the descendants j of i; against M a + dM/dt v from Pinocchio (dM/dt = C + C^T).")
def _eq39(ctx):
    ref = (ctx.pin["M"] @ ctx.a[..., None])[..., 0] + Mdot_v(ctx)
    return lit.eq39_dL_dthetadot_rate(ctx.chain, ctx.q, ctx.v, ctx.a), ref, ctx.mass_scale


@check("A9", P_, "Same as eq. 39 with dV_j^T N_j s_i; against M a + dM/dt v (Pinocchio).")
def _eqA9(ctx):
    ref = (ctx.pin["M"] @ ctx.a[..., None])[..., 0] + Mdot_v(ctx)
    return lit.eqA9_dL_dthetadot_rate(ctx.chain, ctx.q, ctx.v, ctx.a), ref, ctx.mass_scale


@check("40", P_, "sum_j G_j^T s_i - V_j^T N_j [s_i, V_i] (V_i the twist of link i, j over the descendants of i), "
        "against dL/dtheta = C^T v - g of Pinocchio (L = E_k - E_p with Pinocchio's E_p, not the printed eq. 36).")
def _eq40(ctx):
    return lit.eq40_dL_dtheta(ctx.chain, ctx.q, ctx.v), CTv(ctx) - ctx.pin["g"], ctx.mass_scale


@check("40", P_ + " (reading: L built with eqs. 35-37 as printed)",
        "The printed E_p has the wrong sign, so dL/dtheta of the printed L is C^T v + g: eq. 40 does not "
        "follow from eq. 36-37 as printed.")
def _eq40b(ctx):
    return lit.eq40_dL_dtheta(ctx.chain, ctx.q, ctx.v), CTv(ctx) + ctx.pin["g"], ctx.mass_scale


@check("A15", P_, "Same as eq. 40; against C^T v - g (Pinocchio).")
def _eqA15(ctx):
    return lit.eq40_dL_dtheta(ctx.chain, ctx.q, ctx.v), CTv(ctx) - ctx.pin["g"], ctx.mass_scale


@check("41", P_, "tau_i = sum_j dV_j^T N_j s_i + V_j^T N_j [s_i, V_j] - G_j^T s_i (j over the descendants of i), "
        "against Pinocchio's RNEA.")
def _eq41(ctx):
    return lit.eq41_torques(ctx.chain, ctx.q, ctx.v, ctx.a), ctx.pin["rnea"], ctx.mass_scale


@check("41", P_ + " (reading: j = i..n by joint index, on a tree)",
        "On a tree the joints numbered after i include other branches.", robots=_tree)
def _eq41i(ctx):
    return lit.eq41_torques(ctx.chain, ctx.q, ctx.v, ctx.a, mode="index"), ctx.pin["rnea"], ctx.mass_scale


@check("A4", P_, "p_i = sum_j s_i^T N_j V_j with V_j the twist of link j (eq. 27), against M v (Pinocchio's CRBA).")
def _eqA4(ctx):
    return lit.eqA4_momentum(ctx.chain, ctx.q, ctx.v), ctx.p, ctx.mass_scale


@check("A4", P_ + " (reading: V_j = s_j thetadot_j of eq. A3)", "With A3's twists the momentum misses the "
        "contributions of the ancestors' rates.")
def _eqA4b(ctx):
    return lit.eqA4_momentum(ctx.chain, ctx.q, ctx.v, twists="A3"), ctx.p, ctx.mass_scale
