"""The engine's derivatives against Pinocchio's analytical ones, through the one reference path.

``PinocchioReference.evaluate(..., quantities=DERIVATIVE_NAMES)``: ``computeRNEADerivatives``,
``computeGeneralizedGravityDerivatives``, ``computeABADerivatives`` (and the ``dM/dq`` and ``dpdot`` the
reference composes or differentiates), mapped to phasescrew's conventions (tangent columns, free flyer
angular first, mimic coupling). Errors are the registry's (``relative_errors`` over ``natural_floor``).
Tolerances: 1e-9 relative; the solve quantities (``dFD_dq``, ``dFD_dv``, ``M_inv``, ``dpdot_dp``) within
``cond(M)`` times that; ``dpdot_dq`` (Richardson differences of Pinocchio's ``momentum_rate``: Pinocchio
has no algorithm) within the reference's stated precision.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import phasescrew as ps
from phasescrew import engine as E
from phasescrew.model.random_urdf import NumpyDraw, random_urdf
from phasescrew.reference import PinocchioReference
from phasescrew.reference.metrics import draw_states, natural_floor, relative_errors
from phasescrew.reference.quantities import BY_NAME

ROBOTS = {"ur5": {}, "panda_mimic": {"mimic": True}, "solo12": {"floating_base": True}, "talos_reduced": {},
          "random_free_tree": {"floating_base": True}}
NAMES = ("dtau_dq", "dtau_dv", "dg_dq", "dM_dq", "dFD_dq", "dFD_dv", "M_inv", "dpdot_dq", "dpdot_dp")
TOL = 1e-9
SOLVES = ("dFD_dq", "dFD_dv", "M_inv", "dpdot_dp")
EPS = np.finfo(float).eps


def _ours(chain, s, p):
    dq, dv = E.inverse_dynamics_derivatives(chain, s["q"], s["v"], s["a"])
    fq, fv, Minv = E.forward_dynamics_derivatives(chain, s["q"], s["v"], s["tau"])
    pq, pp = E.momentum_rate_derivatives(chain, s["q"], p, s["tau"])
    return {"dtau_dq": dq, "dtau_dv": dv, "dg_dq": E.gravity_torque_derivative(chain, s["q"]),
            "dM_dq": E.mass_matrix_derivative(chain, s["q"]), "dFD_dq": fq, "dFD_dv": fv, "M_inv": Minv,
            "dpdot_dq": pq, "dpdot_dp": pp}


_CASES: dict = {}


def _case(robot):
    """``(ours, Pinocchio's, max|M|, cond(M))`` of 3 states of ``robot``, computed once."""
    if robot not in _CASES:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ps.URDFWarning)
            if robot == "random_free_tree":     # a seeded tree with planar and floating joints inside
                text = random_urdf(NumpyDraw(np.random.default_rng(4)), 7, serial=False, massive_root=True,
                                   joint_types=("revolute", "prismatic", "continuous", "planar", "floating"))
                chain = ps.load_urdf(text, **ROBOTS[robot])
                assert {"planar", "floating"} <= set(chain.joint_types[1:])
            else:
                chain = ps.load_robot(robot.removesuffix("_mimic"), **ROBOTS[robot])
        s = draw_states(chain, 3, seed=5)
        ref = PinocchioReference(chain).evaluate(s["q"], s["v"], s["a"], s["tau"], quantities=NAMES)
        M = ref["mass_matrix"]
        _CASES[robot] = (_ours(chain, s, ref["p"]), ref, float(np.abs(M).max()), float(np.linalg.cond(M).max()))
    return _CASES[robot]


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("robot", sorted(ROBOTS))
def test_engine_derivative_matches_pinocchio(robot, name):
    ours, ref, scale, cond = _case(robot)
    err, _ = relative_errors(ours[name], ref[name], natural_floor(name, scale))
    tol = max(TOL, 10 * cond * EPS) if name in SOLVES else TOL
    if name == "dpdot_dq":
        tol = max(tol, getattr(BY_NAME[name], "reference_precision", None) or TOL)
    assert err.max() <= tol, f"{robot} {name}: {err.max():.2e} > {tol:.1e}"
