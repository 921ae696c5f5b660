"""Checks of eqs. 58-71: the 1-DoF (58-64) and 2-DoF (65-71) examples."""

from __future__ import annotations

import numpy as np

from ...engine import gravity_coscrews
from .. import literal as lit
from ._registry import CHECKS, KP, KS, KV, P_, Check, K, _is, check
from .control import law49, law55, surface_of

# ---- the examples: 1-DoF (58-64) and 2-DoF (65-71)

_one, _two = _is("paper_1dof"), _is("paper_2dof")


@check("58", P_ + " (s_1(0) = (e1e2*; e1e2 x 0) = (e3; 0))", "GA evaluation of the middle expression (paper "
        "basis mapped to the URDF world: e1 = x, e2 = z, e3 = -y), against Pinocchio's Jacobian at q = 0.",
        robots=_one, home=True)
def _eq58s(ctx):
    val = np.broadcast_to(lit.eq58_s1(), (ctx.q.shape[0], 6))
    return val, ctx.pin["J"][:, :, 0], 0.0


@check("58", P_ + " (G_1 = (-m g c(0) x e2; -m g e2))", "Table 1 values, c(0) = l e1, against the engine's "
        "gravity co-screw at q = 0 (Pinocchio has no wrench counterpart).", robots=_one, home=True)
def _eq58g(ctx):
    val = np.broadcast_to(lit.eq58_G1(lit.PAPER_1DOF["l"] * lit.E1), (ctx.q.shape[0], 6))
    return val, gravity_coscrews(ctx.chain, ctx.q)[:, 0], ctx.mass_scale


def _eq58_fn(inverse):
    def fn(ctx):
        mid, right = lit.eq58_momentum_rate(ctx.chain, ctx.q, ctx.p, ctx.tau, inverse=inverse)
        ref = ctx.pdot(ctx.tau)[:, 0]
        return np.stack([mid, right], -1), np.stack([ref, ref], -1), ctx.mass_scale
    return fn


for _inv, _form, _note in [
        ("inv", P_ + " (N_1^-1 P_1)", "Both equalities: the middle and the right side against Pinocchio's pdot."),
        ("pinv", P_ + " (reading: pseudo-inverse N_1^+)", "Both equalities against Pinocchio's pdot."),
        ("twist", "corrected", "N_1^-1 P_1 replaced by V_1 = s_1 thetadot_1 (then [s_1, V_1] = 0 and the "
         "second equality holds); both sides against Pinocchio's pdot.")]:
    CHECKS.append(Check("58", _form, _note, _eq58_fn(_inv), _one))


@check("59", P_, "At the home position, as the text says: tau_1 + G_1^T (e3; 0) with c(0) = l e1, against "
        "Pinocchio's pdot at q = 0.", robots=_one, home=True)
def _eq59(ctx):
    return lit.eq59_momentum_rate(ctx.tau), ctx.pdot(ctx.tau)[:, 0], ctx.mass_scale


@check("60", P_, "At the home position: tau_1 - m g e1 . c(0), against Pinocchio's pdot at q = 0.",
        robots=_one, home=True)
def _eq60(ctx):
    return lit.eq60_momentum_rate(ctx.tau), ctx.pdot(ctx.tau)[:, 0], ctx.mass_scale


@check("61", P_, "Both sides, tau_1 - m g e1 . l(cos th e1 + sin th e2) and tau_1 - m g l cos th, against "
        "Pinocchio's pdot.", robots=_one)
def _eq61(ctx):
    a, b = lit.eq61_momentum_rate(ctx.q, ctx.tau)
    ref = ctx.pdot(ctx.tau)[:, 0]
    return np.stack([a, b], -1), np.stack([ref, ref], -1), ctx.mass_scale


@check("62", P_, "Pinocchio's pdot under the law of eq. 49 (corrected) against both sides, K sign(S) + K_S S - "
        "dH/dp_1 and ... - p/(m l^2) (Table 1).", robots=_one)
def _eq62(ctx):
    a, b = lit.eq62_rhs(ctx.chain, ctx.q, ctx.p, surface_of(ctx), K, KS)
    ref = ctx.pdot(law49(ctx))[:, 0]
    return np.stack([ref, ref], -1), np.stack([a, b], -1), ctx.mass_scale


@check("63", P_, "S_1 = theta_1 + p~_1 against the sliding surface defined under eq. 49, p~_1 + theta~_1 "
        "(theta_1 printed for theta~_1).", robots=_one)
def _eq63a(ctx):
    return lit.eq63_surface(ctx.q, ctx.p, ctx.theta_d, ctx.p_d), surface_of(ctx)[:, 0], 1.0


@check("63", "corrected", "S_1 = theta~_1 + p~_1: the definition under eq. 49 itself (error 0 by construction; "
        "listed so that the correction is explicit).", robots=_one)
def _eq63b(ctx):
    return (ctx.theta_d - ctx.q + ctx.p_d - ctx.p)[:, 0], surface_of(ctx)[:, 0], 1.0


def _eq64_fn(printed):
    def fn(ctx):
        val = lit.eq64_rhs(ctx.q, ctx.v, ctx.p, ctx.theta_d, ctx.p_d, ctx.pdot_d, KP, KV, printed=printed)
        return ctx.pdot(law55(ctx))[:, 0], val, ctx.mass_scale
    return fn


CHECKS.append(Check("64", P_, "Pinocchio's pdot under the law of eq. 55 (corrected) against K_p thetadot_1 + "
                    "K_v p~_1 + pdot_d1 (thetadot printed for theta~).", _eq64_fn(True), _one))
CHECKS.append(Check("64", "corrected", "K_p theta~_1 + K_v p~_1 + pdot_d1.", _eq64_fn(False), _one))


def _eq65_fn(inverse, k):
    def fn(ctx):
        val = lit.eq65_66_momentum_rate(ctx.chain, ctx.q, ctx.p, ctx.tau, inverse=inverse)[:, k]
        return val, ctx.pdot(ctx.tau)[:, k], ctx.mass_scale
    return fn


for _k, _eq in ((0, "65"), (1, "66")):
    for _inv, _form, _note in [
            ("inv", P_ + " (N_i^-1 P_i)", "Term by term as printed, against Pinocchio's pdot."),
            ("pinv", P_ + " (reading: pseudo-inverse N_i^+)", "Against Pinocchio's pdot."),
            ("twist", "corrected", "N_i^-1 P_i replaced by V_i (link twists); against Pinocchio's pdot.")]:
        CHECKS.append(Check(_eq, _form, _note, _eq65_fn(_inv, _k), _two))


def _eq67_fn(k):
    def fn(ctx):
        S = surface_of(ctx)
        rhs = K * np.sign(S[:, k]) + KS * S[:, k] - lit.eq46_velocity(ctx.chain, ctx.q, ctx.p)[:, k]
        return ctx.pdot(law49(ctx))[:, k], rhs, ctx.mass_scale
    return fn


CHECKS.append(Check("67", P_, "Pinocchio's pdot_1 under the law of eq. 49 (corrected) against K_1 sign(S_1) + "
                    "K_S1 S_1 - dH/dp_1.", _eq67_fn(0), _two))
CHECKS.append(Check("68", P_, "Same for pdot_2.", _eq67_fn(1), _two))


@check("69", P_ + " (S_1 = theta_1 + p~_1)", "Against the sliding surface defined under eq. 49 (theta_1 printed "
        "for theta~_1).", robots=_two)
def _eq69a(ctx):
    return lit.eq69_surfaces(ctx.q, ctx.p, ctx.theta_d, ctx.p_d)[:, 0], surface_of(ctx)[:, 0], 1.0


@check("69", P_ + " (S_2 = theta~_2 + p~_2)", "Agrees with the definition under eq. 49.", robots=_two)
def _eq69b(ctx):
    return lit.eq69_surfaces(ctx.q, ctx.p, ctx.theta_d, ctx.p_d)[:, 1], surface_of(ctx)[:, 1], 1.0


@check("69", "corrected", "S_1 = theta~_1 + p~_1 (the definition itself; error 0 by construction).", robots=_two)
def _eq69c(ctx):
    return (ctx.theta_d - ctx.q + ctx.p_d - ctx.p)[:, 0], surface_of(ctx)[:, 0], 1.0


def _eq70_fn(k, printed):
    def fn(ctx):
        val = lit.eq70_71_rhs(ctx.q, ctx.v, ctx.p, ctx.theta_d, ctx.p_d, ctx.pdot_d, KP, KV, printed=printed)[:, k]
        return ctx.pdot(law55(ctx))[:, k], val, ctx.mass_scale
    return fn


CHECKS.append(Check("70", P_, "Pinocchio's pdot_1 under the law of eq. 55 (corrected) against K_p1 theta~_1 + "
                    "K_v1 p~_1 + pdot_d1.", _eq70_fn(0, True), _two))
CHECKS.append(Check("71", P_, "Pinocchio's pdot_2 under the law of eq. 55 (corrected) against K_p2 thetadot_2 + "
                    "K_v2 p~_2 + pdot_d2 (thetadot printed for theta~).", _eq70_fn(1, True), _two))
CHECKS.append(Check("71", "corrected", "K_p2 theta~_2 + K_v2 p~_2 + pdot_d2.", _eq70_fn(1, False), _two))
