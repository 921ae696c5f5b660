"""Checks of eqs. 42-48: Hamilton's equations (states (q, p), p = M v from Pinocchio)."""

from __future__ import annotations

from .. import literal as lit
from ._registry import CHECKS, P_, Check, check
from .lagrange import CTv, Mdot_v

# ---- eqs. 42-48: Hamilton's equations (states (q, p), p = M v from Pinocchio)

@check("42", P_, "H = sum p_i thetadot_i - L with L of eqs. 35-37 as printed: E_k - E_p instead of E_k + E_p; "
        "against Pinocchio's kinetic plus potential energy.")
def _eq42a(ctx):
    return lit.eq42_hamiltonian(ctx.chain, ctx.q, ctx.p), ctx.pin["KE"] + ctx.pin["PE"], ctx.mass_scale


@check("42", "corrected", "The Legendre transform itself is right: with g~ = (+g e2; 0) in L, H = E_k + E_p.")
def _eq42b(ctx):
    return lit.eq42_hamiltonian(ctx.chain, ctx.q, ctx.p, sign=1.0), ctx.pin["KE"] + ctx.pin["PE"], ctx.mass_scale


@check("43/46", P_, "dH/dp_i of eq. 42 by complex-step differentiation (thetadot = M^-1 p from eq. A4), against "
        "the state's velocity thetadot (p = M thetadot with Pinocchio's M).")
def _eq43(ctx):
    return lit.eq43_dH_dp(ctx.chain, ctx.q, ctx.p), ctx.v, 1.0


@check("44", P_, "dH/dtheta = -dL/dtheta with eq. 40 literal, against Pinocchio's g - C^T v at fixed p.")
def _eq44(ctx):
    return -lit.eq40_dL_dtheta(ctx.chain, ctx.q, ctx.v), ctx.pin["g"] - CTv(ctx), ctx.mass_scale


@check("45", P_, "pdot = tau - dH/dtheta with dH/dtheta = -(eq. 40), against d(M v)/dt = M a + dM/dt v with "
        "a from Pinocchio's ABA (forward dynamics).")
def _eq45(ctx):
    val = ctx.tau + lit.eq40_dL_dtheta(ctx.chain, ctx.q, ctx.v)
    ref = (ctx.pin["M"] @ ctx.pin["aba"][..., None])[..., 0] + Mdot_v(ctx)
    return val, ref, ctx.mass_scale


_H_FORMS = [
    ("inv", "all", "i", P_ + " (N_i^-1 P_i)",
     "N_i^-1 by linear solve; defined when every body inertia N_i is invertible (real links), then "
     "N_i^-1 P_i = V_i. The paper's point masses have rank-3 N_i."),
    ("pinv", "all", "i", P_ + " (reading: N_i^-1 as the pseudo-inverse N_i^+)",
     "N_i^+ P_i is V_i projected on the range of N_i; for a point mass it drops the rotation about the "
     "mass's own centre, which the bracket with s_i does not ignore."),
    ("twist", "own", "i", P_ + " (reading: the sum covers only the P term; -G_i^T s_i alone)",
     "With V_i for N_i^-1 P_i; the gravity of the descendants of i is then missing."),
    ("twist", "all", "j", P_ + " (reading: N_j^-1 P_j inside the sum)",
     "With V_j for N_j^-1 P_j (index j instead of i)."),
    ("twist", "all", "i", "corrected",
     "N_i^-1 P_i replaced by V_i, the twist of link i (= N_i^-1 P_i whenever N_i is invertible), "
     "both terms summed over the descendants j of i."),
]


def _make_h_checks():
    for inverse, g_sum, bidx, form, note in _H_FORMS:
        def f47(ctx, inverse=inverse, g_sum=g_sum, bidx=bidx):
            val = lit.eq47_dH_dtheta(ctx.chain, ctx.q, ctx.p, inverse=inverse, g_sum=g_sum, bracket_index=bidx)
            return val, ctx.pin["g"] - CTv(ctx), ctx.mass_scale

        def f48(ctx, inverse=inverse, g_sum=g_sum, bidx=bidx):
            val = lit.eq48_momentum_rate(ctx.chain, ctx.q, ctx.p, ctx.tau, inverse=inverse, g_sum=g_sum,
                                         bracket_index=bidx)
            return val, ctx.pdot(ctx.tau), ctx.mass_scale
        CHECKS.append(Check("47", form, note + " Against Pinocchio's g - C^T v (v = M^-1 p).", f47))
        CHECKS.append(Check("48", form, note + " Against Pinocchio's tau + C^T v - g.", f48))


_make_h_checks()
