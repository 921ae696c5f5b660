"""Checks of the linearised Hamilton's equations (eqs. 46, 48; issue 19): the flow Jacobian of the uncontrolled robot.

The flow ``(theta, p) -> (theta_dot, p_dot) = (M^-1 p, tau - dH/dtheta)`` (eqs. 46, 48) is Hamiltonian, so
its Jacobian ``A`` is a Hamiltonian matrix on a fixed base of 1-DoF joints (canonical coordinates):
``J A`` symmetric, ``J = [[0, 1], [-1, 0]]`` (``J A = -d2H/dx2``). Two rows per robot, on the first
:data:`STATES` states of the verdict: ``J A`` against its transpose with ``A`` the engine's
``phase_flow_jacobian`` (the screw recursions), and that ``A`` against Pinocchio's, assembled from the
reference's derivatives (``M_inv``, ``dM_dq`` for ``d theta_dot / d theta = -M^-1 (dM/dtheta) v``,
``dpdot_dq``, ``dpdot_dp``: :mod:`phasescrew.reference.pinocchio_derivatives`). The uncontrolled robot: ``tau = 0``
(a constant torque does not enter ``A``).
"""

from __future__ import annotations

import numpy as np

from ... import engine as dyn
from ...reference.pinocchio import PinocchioReference
from ._registry import check

#: States of the verdict's draw used by these rows (Pinocchio's ``dpdot_dq`` is Richardson differences).
STATES = 16


def _first(ctx):
    n = min(STATES, ctx.q.shape[0])
    return ctx.q[:n], ctx.p[:n]


def _engine_A(ctx) -> np.ndarray:
    q, p = _first(ctx)
    return dyn.phase_flow_jacobian(ctx.chain, q, p, np.zeros_like(p))


def _pinocchio_A(ctx) -> np.ndarray:
    """Pinocchio's ``[[-M^-1 (dM/dtheta . v), M^-1], [dpdot_dq, dpdot_dp]]`` at the first states."""
    if "_pinocchio_flow_jacobian" not in vars(ctx):           # once per context (both rows' robot)
        q, p = _first(ctx)
        d = PinocchioReference(ctx.chain).evaluate(q, tau=np.zeros_like(p), p=p,
                                                   quantities=("M_inv", "dM_dq", "dpdot_dq", "dpdot_dp"))
        v = (d["M_inv"] @ p[..., None])[..., 0]
        dMv = np.einsum("bijk,bj->bik", d["dM_dq"], v)          # column k: (dM/dtheta_k) v
        top = np.concatenate([-d["M_inv"] @ dMv, d["M_inv"]], axis=-1)
        ctx._pinocchio_flow_jacobian = np.concatenate([top, np.concatenate([d["dpdot_dq"], d["dpdot_dp"]], axis=-1)],
                                                      axis=-2)
    return ctx._pinocchio_flow_jacobian


def _J(n: int) -> np.ndarray:
    return np.block([[np.zeros((n, n)), np.eye(n)], [-np.eye(n), np.zeros((n, n))]])


def _scale(ctx, A) -> float:
    return max(float(np.max(np.abs(A))), ctx.mass_scale, 1.0)


@check("46-48 linearised", "as printed (reading: the flow Jacobian A of Hamilton's equations is a Hamiltonian "
       "matrix, J A symmetric)",
       "A = d(theta_dot, p_dot)/d(theta, p) of the uncontrolled robot (tau = 0) from the engine's "
       "phase_flow_jacobian (screw recursions: dM/dtheta_k through the Lie bracket [s_k, s], d pdot/dtheta at "
       "fixed p, M^-1), on the first 16 states; J A against (J A)^T, J = [[0, 1], [-1, 0]]. Fixed bases of 1-DoF "
       "joints (canonical coordinates).")
def _hamiltonian_matrix(ctx):
    A = _engine_A(ctx)
    JA = _J(ctx.chain.nv) @ A
    return JA, np.swapaxes(JA, -1, -2), _scale(ctx, A)


@check("46-48 linearised", "as printed (reading: the engine's flow Jacobian A equals Pinocchio's)",
       "The engine's A against Pinocchio's: computeABADerivatives' M^-1, dM/dq from computeRNEADerivatives at "
       "v = 0 (for d theta_dot/d theta = -M^-1 (dM/dtheta) v), d pdot/dp composed from RNEA derivatives and the "
       "Coriolis matrix, d pdot/dtheta by Richardson differences of Pinocchio's dp/dt (precision 1e-9, the "
       "tolerance); first 16 states.")
def _flow_jacobian_against_pinocchio(ctx):
    A = _engine_A(ctx)
    return A, _pinocchio_A(ctx), _scale(ctx, A)
