"""Checks of eqs. 49-57: the control laws and their closed loops (paper gains, random constant targets)."""

from __future__ import annotations

import numpy as np

from .. import literal as lit
from ._registry import CHECKS, KP, KS, KV, P_, Check, K, check

# ---- eqs. 49-57: the control laws and their closed loops (paper gains, random constant targets)

_LAW_FORMS = [
    ("inv", "separate", P_ + " (reading: sum_j (-P_j^T[N_i^-1 P_i, s_i] - G_j^T s_i), both terms subtracted)",
     "Both terms summed over j and subtracted; the tail is then -(dH/dtheta_i) of eq. 47 up to the sign of "
     "the bracket, and the law cancels the dynamics. Undefined for singular N_i (the paper's point masses)."),
    ("inv", "one_sum", P_ + " (reading: -sum_j (P_j^T[N_i^-1 P_i, s_i] - G_j^T s_i), the grouping of eq. 47)",
     "Read with eq. 47's grouping the gravity term enters with the wrong sign (gravity doubled instead of "
     "cancelled). Undefined for singular N_i."),
    ("pinv", "separate", P_ + " (reading: pseudo-inverse N_i^+, both terms subtracted)", "See eq. 47."),
    ("twist", "separate", "corrected",
     "N_i^-1 P_i replaced by V_i; sum_j (-P_j^T[V_i, s_i] - G_j^T s_i) over the descendants j of i."),
]


def _sdot_true(ctx, tau):
    """dS/dt = -pdot - thetadot for constant targets (Pinocchio's pdot)."""
    return -ctx.pdot(tau) - ctx.v


def _make_law_checks():
    for inverse, grouping, form, note in _LAW_FORMS:
        def f49(ctx, inverse=inverse, grouping=grouping):
            tau = lit.eq49_torque(ctx.chain, ctx.q, ctx.p, ctx.theta_d, ctx.p_d, K, KS, inverse=inverse,
                                  grouping=grouping)
            S = lit.sliding_surface(ctx.q, ctx.p, ctx.theta_d, ctx.p_d)
            return _sdot_true(ctx, tau), -K * np.sign(S) - KS * S, ctx.mass_scale

        def f52(ctx, inverse=inverse, grouping=grouping):
            val = lit.eq52_sdot(ctx.chain, ctx.q, ctx.p, ctx.tau, inverse=inverse, grouping=grouping)
            return val, _sdot_true(ctx, ctx.tau), ctx.mass_scale

        def f55(ctx, inverse=inverse, grouping=grouping):
            tau = lit.eq55_torque(ctx.chain, ctx.q, ctx.p, ctx.theta_d, ctx.p_d, ctx.pdot_d, KP, KV,
                                  inverse=inverse, grouping=grouping)
            ref = KP * (ctx.theta_d - ctx.q) + KV * (ctx.p_d - ctx.p) + ctx.pdot_d
            return ctx.pdot(tau), ref, ctx.mass_scale
        CHECKS.append(Check("49", form, note + " Law applied to Pinocchio's dynamics (K = 1, K_S = 10, random "
                            "constant targets); the resulting dS/dt = -pdot - thetadot against the closed loop "
                            "the proof needs, -K sign(S) - K_S S.", f49))
        CHECKS.append(Check("52", form, note + " Printed dS/dt for a random torque, against -pdot - thetadot "
                            "(Pinocchio).", f52))
        CHECKS.append(Check("55", form, note + " Law applied to Pinocchio's dynamics (K_p = K_v = 25, random "
                            "targets and pdot_d); pdot against K_p theta~ + K_v p~ + pdot_d (the closed loop of "
                            "the proof).", f55))


_make_law_checks()


def law49(ctx):
    return lit.eq49_torque(ctx.chain, ctx.q, ctx.p, ctx.theta_d, ctx.p_d, K, KS, inverse="twist")


def law55(ctx):
    return lit.eq55_torque(ctx.chain, ctx.q, ctx.p, ctx.theta_d, ctx.p_d, ctx.pdot_d, KP, KV, inverse="twist")


def surface_of(ctx):
    return lit.sliding_surface(ctx.q, ctx.p, ctx.theta_d, ctx.p_d)


@check("51", P_, "The print's V(S-dot_i) = S_i x- S-dot_i, read literally: V of eq. 50 evaluated at S-dot is "
        "1/2 S-dot^2, not S S-dot (S-dot for the law of eq. 49 corrected).")
def _eq51a(ctx):
    S = surface_of(ctx)
    Sd = _sdot_true(ctx, law49(ctx))
    return 0.5 * Sd * Sd, S * Sd, ctx.mass_scale**2


@check("51", "corrected", "dV/dt = S_i S-dot_i: the derivative of V = 1/2 S^2 along S-dot, by complex step "
        "(V(S + i h S-dot)), against S S-dot.")
def _eq51b(ctx):
    S = surface_of(ctx)
    Sd = _sdot_true(ctx, law49(ctx))
    h = 1e-30
    return np.imag(0.5 * (S + 1j * h * Sd) ** 2) / h, S * Sd, ctx.mass_scale**2


@check("53", P_, "The print's left side V(S_i) = 1/2 S^2 against -K|S| - K_S S^2.")
def _eq53a(ctx):
    S = surface_of(ctx)
    return 0.5 * S * S, -K * np.abs(S) - KS * S * S, ctx.mass_scale**2


@check("53", "corrected", "dV/dt = S S-dot with S-dot from Pinocchio's dynamics under the law of eq. 49 "
        "(corrected), against -K|S| - K_S S^2.")
def _eq53b(ctx):
    S = surface_of(ctx)
    return S * _sdot_true(ctx, law49(ctx)), -K * np.abs(S) - KS * S * S, ctx.mass_scale**2


@check("54", P_, "p~_i (not its derivative) against dH/dp_i - K sign(S_i) - K_S S_i, under the law of eq. 49 "
        "(corrected).")
def _eq54a(ctx):
    S = surface_of(ctx)
    return ctx.p_d - ctx.p, ctx.v - K * np.sign(S) - KS * S, ctx.mass_scale


@check("54", "corrected", "d p~_i/dt = -pdot_i (Pinocchio, law of eq. 49 corrected) against "
        "dH/dp_i - K sign(S_i) - K_S S_i.")
def _eq54b(ctx):
    S = surface_of(ctx)
    return -ctx.pdot(law49(ctx)), ctx.v - K * np.sign(S) - KS * S, ctx.mass_scale


def _ptilde_dot_55(ctx):
    return ctx.pdot_d - ctx.pdot(law55(ctx))


@check("56", P_, "K_p theta~ + K_v p~ + p~ (no dot on the last p~) against 0, under the law of eq. 55 "
        "(corrected); scale: max |K_p theta~ + K_v p~|.")
def _eq56a(ctx):
    th, pt = ctx.theta_d - ctx.q, ctx.p_d - ctx.p
    lhs = KP * th + KV * pt + pt
    return lhs, np.zeros_like(lhs), float(np.max(np.abs(KP * th + KV * pt)))


@check("56", "corrected", "K_p theta~ + K_v p~ + d p~/dt = 0 with d p~/dt from Pinocchio's dynamics under the law "
        "of eq. 55 (corrected); scale: max |K_p theta~ + K_v p~|.")
def _eq56b(ctx):
    th, pt = ctx.theta_d - ctx.q, ctx.p_d - ctx.p
    lhs = KP * th + KV * pt + _ptilde_dot_55(ctx)
    return lhs, np.zeros_like(lhs), float(np.max(np.abs(KP * th + KV * pt)))


@check("57", P_, "d p~/dt (Pinocchio, law of eq. 55 corrected) against -K_p theta~ - K_v p~. (Only the algebra: "
        "theta~ and p~ are not a linear system unless M is constant, see the controllers' verdict.)")
def _eq57(ctx):
    return _ptilde_dot_55(ctx), -KP * (ctx.theta_d - ctx.q) - KV * (ctx.p_d - ctx.p), ctx.mass_scale
