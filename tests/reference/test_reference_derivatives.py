"""Pinocchio's derivatives in phasescrew's conventions (``PinocchioReference.evaluate``) against differences
of Pinocchio's own values.

The oracle is the reference's *values* (the one path, already checked against the engine and the literal
formulas) differentiated along phasescrew's tangent -- ``phasescrew.integrate(chain, q, eps e_c)``, the
engine's integrate, independent of Pinocchio -- by Richardson-extrapolated central differences
(``richardson`` with the reference's own steps ``Q_STEP``, ``LEVELS``). That the analytical derivatives
(RNEA, ABA, gravity derivatives, dM/dq from RNEA derivatives) agree with these differences to 1e-9 on a
fixed base, a free base (Pinocchio's free-flyer ``(v; omega)`` mapped to ``(omega; v)``), coupled mimic joints
and a tree with planar and floating joints inside checks the conventions, and it is also the measurement
of what the difference scheme achieves: the precision the registry states for ``dpdot_dq``, the one
derivative the reference has to difference. The velocity and momentum derivatives are checked by central
differences in ``v`` and ``p``, which are exact (up to rounding) for the quadratic dependence there.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import phasescrew as ps
from phasescrew.errors import InvalidInputError
from phasescrew.model.random_urdf import NumpyDraw, random_urdf
from phasescrew.reference import PinocchioReference
from phasescrew.reference.pinocchio_derivatives import LEVELS, Q_STEP, richardson
from phasescrew.reference.metrics import draw_states, natural_floor, relative_errors
from phasescrew.reference.quantities import BY_NAME, DERIVATIVE_NAMES

ROBOTS = ("ur5", "panda_mimic", "solo12_free", "random_tree_free")
SAMPLES = 2
TOL = 1e-9
EPS = float(np.finfo(float).eps)
#: the q-derivatives Pinocchio has an algorithm for, and the value each differentiates
ANALYTICAL_Q = {"dtau_dq": "inverse_dynamics", "dg_dq": "gravity_torque", "dM_dq": "mass_matrix",
                "dFD_dq": "forward_dynamics"}

_CASES: dict = {}


def _chain(robot: str) -> ps.Chain:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ps.URDFWarning)
        if robot == "random_tree_free":          # seeded: planar and floating joints inside a free tree
            text = random_urdf(NumpyDraw(np.random.default_rng(4)), 7, serial=False, massive_root=True,
                               joint_types=("revolute", "prismatic", "continuous", "planar", "floating"))
            chain = ps.load_urdf(text, floating_base=True)
            assert {"planar", "floating"} <= set(chain.joint_types[1:])
            return chain
        if robot == "panda_mimic":
            return ps.load_robot("panda", mimic=True)
        if robot == "solo12_free":
            return ps.load_robot("solo12", floating_base=True)
        return ps.load_robot(robot)


def _case(robot: str) -> dict:
    """The chain, its reference, states and every derivative quantity of the reference, once per robot."""
    if robot not in _CASES:
        chain = _chain(robot)
        ref = PinocchioReference(chain)
        s = draw_states(chain, SAMPLES, seed=3)
        values = ref.evaluate(s["q"], s["v"], s["a"], s["tau"], quantities=DERIVATIVE_NAMES)
        M = values["mass_matrix"]
        _CASES[robot] = {"chain": chain, "ref": ref, "s": s, "values": values, "scale": float(np.abs(M).max()),
                         "cond": float(np.linalg.cond(M).max())}
    return _CASES[robot]


def _error(case: dict, name: str, ours) -> float:
    err, _ = relative_errors(ours, case["values"][name], natural_floor(name, case["scale"]))
    return float(err.max())


def _tangent_differences(case: dict, value: str, **states) -> np.ndarray:
    """``d value(integrate(chain, q, eps e_c)) / d eps``, columns ``c`` last, Richardson on Pinocchio's values."""
    chain, ref, q = case["chain"], case["ref"], case["s"]["q"]
    n = chain.nv
    eye = np.eye(n)

    def central(h):
        cols = []
        for c in range(n):
            plus = ps.integrate(chain, q, h * eye[c])
            minus = ps.integrate(chain, q, -h * eye[c])
            f = [ref.evaluate(x, quantities=(value,), **states)[value] for x in (plus, minus)]
            cols.append((f[0] - f[1]) / (2.0 * h))
        return np.stack(cols, axis=-1)

    return richardson(central, Q_STEP, LEVELS)[0]


@pytest.mark.parametrize("robot", ROBOTS)
@pytest.mark.parametrize("name", sorted(ANALYTICAL_Q))
def test_analytical_q_derivative_equals_differences_along_our_tangent(robot, name):
    case = _case(robot)
    s = case["s"]
    states = {"dtau_dq": {"v": s["v"], "a": s["a"]}, "dFD_dq": {"v": s["v"], "tau": s["tau"]}}.get(name, {})
    fd = _tangent_differences(case, ANALYTICAL_Q[name], **states)
    tol = TOL * (max(1.0, case["cond"] / 1e3) if BY_NAME[name].needs_regular_mass else 1.0)
    assert _error(case, name, fd) <= tol


def _linear_differences(case: dict, value: str, wrt: str, **states) -> np.ndarray:
    """Central differences of a value quadratic in ``wrt`` (``v`` or ``p``): exact for any step but rounding."""
    n = case["chain"].nv
    x0 = states.pop(wrt)
    h = max(1.0, float(np.abs(x0).max()))
    cols = []
    for c in range(n):
        step = h * np.eye(n)[c]
        f = [case["ref"].evaluate(case["s"]["q"], quantities=(value,), **states, **{wrt: x0 + sign * step})[value]
             for sign in (1.0, -1.0)]
        cols.append((f[0] - f[1]) / (2.0 * h))
    return np.stack(cols, axis=-1)


@pytest.mark.parametrize("robot", ROBOTS)
def test_dtau_dv_equals_central_differences_in_v(robot):
    case = _case(robot)
    s = case["s"]
    fd = _linear_differences(case, "inverse_dynamics", "v", v=s["v"], a=s["a"])
    assert _error(case, "dtau_dv", fd) <= TOL


@pytest.mark.parametrize("robot", ROBOTS)
def test_dFD_dv_equals_central_differences_in_v(robot):
    case = _case(robot)
    s = case["s"]
    fd = _linear_differences(case, "forward_dynamics", "v", v=s["v"], tau=s["tau"])
    assert _error(case, "dFD_dv", fd) <= max(TOL, 100 * case["cond"] * EPS)


@pytest.mark.parametrize("robot", ROBOTS)
def test_dpdot_dp_equals_central_differences_in_p(robot):
    case = _case(robot)
    s, p = case["s"], case["values"]["p"]
    fd = _linear_differences(case, "momentum_rate", "p", p=p, tau=s["tau"])
    assert _error(case, "dpdot_dp", fd) <= max(TOL, 100 * case["cond"] * EPS)


@pytest.mark.parametrize("robot", ROBOTS)
def test_M_inv_is_the_symmetric_inverse_of_M(robot):
    case = _case(robot)
    Minv, M = case["values"]["M_inv"], case["values"]["mass_matrix"]
    np.testing.assert_array_equal(Minv, np.swapaxes(Minv, -1, -2))      # the lower triangle is filled in
    eye = np.broadcast_to(np.eye(case["chain"].nv), M.shape)
    assert np.abs(Minv @ M - eye).max() <= 10 * case["cond"] * EPS


@pytest.mark.parametrize("robot", ROBOTS)
def test_dpdot_dq_estimate_is_within_its_stated_precision(robot):
    case = _case(robot)
    assert case["values"]["dpdot_dq:precision"] <= BY_NAME["dpdot_dq"].reference_precision


@pytest.mark.parametrize("robot", ROBOTS)
def test_dpdot_dq_equals_differences_along_our_tangent(robot):
    """The reference differences along Pinocchio's integrate; here along ours: the same within the precision."""
    case = _case(robot)
    s, p = case["s"], case["values"]["p"]
    fd = _tangent_differences(case, "momentum_rate", p=p, tau=s["tau"])
    assert _error(case, "dpdot_dq", fd) <= BY_NAME["dpdot_dq"].reference_precision


def test_dpdot_dq_is_minus_the_symmetric_hessian_of_H_on_a_fixed_base():
    """1-DoF joints on a fixed base: dp/dt = tau - dH/dq, so d(dp/dt)/dq at fixed p is -d2H/dq2, symmetric."""
    case = _case("ur5")
    X = case["values"]["dpdot_dq"]
    scale = max(float(np.abs(X).max()), case["scale"])
    assert np.abs(X - np.swapaxes(X, -1, -2)).max() / scale <= BY_NAME["dpdot_dq"].reference_precision


def test_free_base_translation_columns_of_dg_dq_vanish():
    """Uniform gravity: moving the free base along its own axes does not change g (columns 3..5, (omega; v))."""
    case = _case("solo12_free")
    dg = case["values"]["dg_dq"]
    assert np.abs(dg[..., 3:6]).max() <= 1e-12 * case["scale"]
    assert np.abs(dg[..., 0:3]).max() > 1e-3 * case["scale"]        # the rotation columns do not


def test_dM_dq_is_symmetric_in_its_first_two_indices():
    case = _case("random_tree_free")
    dM = case["values"]["dM_dq"]
    np.testing.assert_allclose(dM, np.swapaxes(dM, 1, 2), rtol=0, atol=1e-12 * case["scale"])


def test_unknown_derivative_name_is_a_named_error():
    case = _case("ur5")
    with pytest.raises(InvalidInputError, match="dtau_dx"):
        case["ref"].evaluate(case["s"]["q"], quantities=("dtau_dx",))
