"""validate on the derivative quantities: the engine against Pinocchio's derivatives, faults, finite differences.

Acceptance of issue 19 (items 2-3): every derivative quantity of phasescrew's engine (through the registry
names the harness binds to its tuple functions) within 1e-9 relative of Pinocchio on every robot of the
registry that Pinocchio loads, fixed base and free base, with coupled mimic joints where the URDF has
them, and on seeded random trees with planar and floating joints; the solve quantities (``dFD_dq``,
``dFD_dv``, ``M_inv``, ``dpdot_dp``) within ``max(1e-9, 10 cond(M) eps)``, the condition-scaled tolerance the
other solve quantities use; ``dpdot_dq`` within the reference's stated precision. The verdict fields:
a faulty derivative fails while its values pass; a finite-difference implementation is judged in the
band its step allows (and fails the 1e-9 analytical verdict); derivatives with respect to quaternion
coordinates are a named error unless declared, then mapped.
"""

from __future__ import annotations

import types
import warnings

import numpy as np
import pytest

import phasescrew as ps
from phasescrew import engine
from phasescrew.errors import ImplementationError, InvalidInputError, PinocchioError, URDFError
from phasescrew.compare.derivative_checks import fd_band
from phasescrew.model.random_urdf import NumpyDraw, random_urdf
from phasescrew.reference.quantities import BY_NAME, DERIVATIVE_NAMES

from robot_cases import all_robot_names, mimic_robot_names

TOL = 1e-9
EPS = float(np.finfo(float).eps)
SOLVES = ("dFD_dq", "dFD_dv", "M_inv", "dpdot_dp")
SAMPLES = 2          # even states near the origin, odd ones far (free bases)
LARGE = 40           # robots with more coordinates: one state (their Richardson reference costs seconds per state)

_REPORTS: dict = {}


def _report(name: str, base: str):
    key = (name, base)
    if key not in _REPORTS:
        kw = {"floating": {"floating_base": True}, "fixed": {}, "mimic": {"mimic": True}}[base]
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", ps.URDFWarning)
                chain = ps.load_robot(name, **kw)
                _REPORTS[key] = ps.validate(chain, samples=SAMPLES, quantities=DERIVATIVE_NAMES, diagnose=False,
                                            derivative_samples=1 if chain.nv > LARGE else SAMPLES)
        except (PinocchioError, InvalidInputError, URDFError) as exc:   # a refused file (ours or Pinocchio's);
            _REPORTS[key] = " ".join(str(exc).split())                  # no moving joint
    report = _REPORTS[key]
    if isinstance(report, str):
        pytest.skip(report)
    return report


def _tolerance(report, quantity: str) -> float:
    if quantity in SOLVES:
        return max(TOL, 10 * report.diagnostics["max_condition_number"] * EPS)
    return max(TOL, BY_NAME[quantity].reference_precision or 0.0)


def _check(report, quantity: str) -> None:
    e = report.quantities[quantity]
    if e.status.value == "skipped":
        assert BY_NAME[quantity].needs_regular_mass, e.reason
        assert "singular" in e.reason, e.reason
        pytest.skip(f"{report.name}: {e.reason}")
    assert e.status.value in ("passed", "failed"), e.reason
    assert e.non_finite_states == 0
    assert e.max_rel_error <= _tolerance(report, quantity), (report.name, quantity, e.max_rel_error)


CASES = ([(n, "fixed") for n in all_robot_names()] + [(n, "floating") for n in all_robot_names()]
         + [(n, "mimic") for n in mimic_robot_names()])


@pytest.mark.slow
@pytest.mark.parametrize("quantity", DERIVATIVE_NAMES)
@pytest.mark.parametrize(("name", "base"), CASES, ids=[f"{n}-{b}" for n, b in CASES])
def test_engine_derivative_matches_pinocchio(name, base, quantity):
    _check(_report(name, base), quantity)


def _random_chain(seed: int, floating_base: bool) -> ps.Chain:
    text = random_urdf(NumpyDraw(np.random.default_rng(seed)), 7, serial=False, massive_root=True,
                       joint_types=("revolute", "prismatic", "continuous", "planar", "floating"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ps.URDFWarning)
        return ps.load_urdf(text, floating_base=floating_base)


@pytest.mark.parametrize(("seed", "floating_base"), [(4, True), (4, False), (9, True)])
def test_engine_derivatives_match_pinocchio_on_random_trees_with_planar_and_floating_joints(seed, floating_base):
    chain = _random_chain(seed, floating_base)
    assert {"planar", "floating"} <= set(chain.joint_types[1:] if floating_base else chain.joint_types)
    report = ps.validate(chain, samples=3, quantities=DERIVATIVE_NAMES, diagnose=False)
    for k in DERIVATIVE_NAMES:
        e = report.quantities[k]
        assert e.status.value == "passed" or e.max_rel_error <= _tolerance(report, k), (k, e.reason, e.max_rel_error)


# --------------------------------------------------------------------------- verdict fields, faults

def _namespace(**functions):
    return types.SimpleNamespace(**functions)


def test_report_records_method_basis_tolerance_and_states():
    report = ps.validate("ur5", samples=12, derivative_samples=5)
    assert report.settings["derivative_samples"] == 5
    for k in DERIVATIVE_NAMES:
        d = report.quantities[k].to_dict()
        assert d["method"] == "analytical", d
        assert d["states"] == 5, d
        if k != "dpdot_dq":
            assert d["verdict_basis"] == "tolerance"
            assert d["tolerance"] == report.settings["tolerance"]
    assert report.quantities["dpdot_dq"].verdict_basis.startswith("reference precision")
    assert report.quantities["dpdot_dq"].tolerance == BY_NAME["dpdot_dq"].reference_precision
    assert "method" not in report.quantities["mass_matrix"].to_dict()     # value quantities unchanged


def test_a_transposed_dtau_dq_fails_while_inverse_dynamics_passes():
    def dtau_dq(chain, q, v, a):
        return np.swapaxes(engine.inverse_dynamics_derivatives(chain, q, v, a)[0], -1, -2)
    impl = _namespace(inverse_dynamics=engine.inverse_dynamics, dtau_dq=dtau_dq)
    report = ps.validate("ur5", samples=8, implementation=impl, diagnose=False)
    assert report.quantities["inverse_dynamics"].status.value == "passed"
    assert report.quantities["dtau_dq"].status.value == "failed"
    assert report.quantities["dtau_dq"].max_rel_error > 1e-3


def test_a_dtau_dq_without_the_dM_dq_a_term_fails():
    def dtau_dq(chain, q, v, a):         # the derivative at a = 0: the dM/dq a term dropped
        return engine.inverse_dynamics_derivatives(chain, q, v, np.zeros_like(a))[0]
    report = ps.validate("ur5", samples=8, implementation=_namespace(dtau_dq=dtau_dq), diagnose=False)
    assert report.quantities["dtau_dq"].status.value == "failed"
    assert "dtau_dv" not in report.quantities          # not provided, not asked for: not listed


def _forward_dtau_dq(step: float):
    """dtau/dq by forward differences of the engine's inverse dynamics along integrate, step ``step``."""
    def dtau_dq(chain, q, v, a):
        f0 = engine.inverse_dynamics(chain, q, v, a)
        eye = np.eye(chain.nv)
        cols = [(engine.inverse_dynamics(chain, engine.integrate(chain, q, step * eye[c]), v, a) - f0) / step
                for c in range(chain.nv)]
        return np.stack(cols, axis=-1)
    return dtau_dq


def test_finite_differences_are_judged_in_the_band_of_their_step():
    impl = _namespace(dtau_dq=_forward_dtau_dq(1e-6), derivative_method="finite_difference", derivative_step=1e-6)
    e = ps.validate("ur5", samples=8, implementation=impl, diagnose=False).quantities["dtau_dq"]
    assert e.method == "finite_difference"
    assert e.verdict_basis.startswith("finite-difference band")
    assert e.tolerance == fd_band(1e-6, "forward"), e.max_rel_error
    assert e.status.value == "passed", e.max_rel_error
    assert e.max_rel_error > TOL           # the same values fail the analytical verdict:
    analytical = _namespace(dtau_dq=_forward_dtau_dq(1e-6))
    assert ps.validate("ur5", samples=8, implementation=analytical,
                       diagnose=False).quantities["dtau_dq"].status.value == "failed"


def test_a_step_larger_than_declared_fails_its_band():
    impl = _namespace(dtau_dq=_forward_dtau_dq(1e-2), derivative_method={"dtau_dq": "finite_difference"},
                      derivative_step=1e-6)
    e = ps.validate("ur5", samples=8, implementation=impl, diagnose=False).quantities["dtau_dq"]
    assert e.method == "finite_difference"
    assert e.status.value == "failed"


def test_an_unknown_derivative_method_is_a_named_error():
    impl = _namespace(dtau_dq=_forward_dtau_dq(1e-6), derivative_method="symbolic")
    with pytest.raises(ImplementationError, match="derivative_method 'symbolic'"):
        ps.validate("ur5", samples=4, implementation=impl, diagnose=False)


def _dg_dq_in_q_coordinates(chain, q):
    """dg/dq with one column per coordinate of q (quaternion coordinates), central differences, h = 1e-5."""
    h = 1e-5
    eye = np.eye(chain.nq)
    return np.stack([(engine.gravity_torque(chain, q + h * eye[c]) - engine.gravity_torque(chain, q - h * eye[c]))
                     / (2 * h) for c in range(chain.nq)], axis=-1)


def test_quaternion_coordinate_derivatives_are_a_named_error_unless_declared():
    impl = _namespace(dg_dq=_dg_dq_in_q_coordinates)
    e = ps.validate("solo12", floating_base=True, samples=4, implementation=impl, diagnose=False).quantities["dg_dq"]
    assert e.status.value == "error"
    assert "quaternion coordinates" in e.reason
    assert "derivative_coordinates" in e.reason


def test_declared_quaternion_coordinate_derivatives_are_mapped_through_integrate():
    impl = _namespace(dg_dq=_dg_dq_in_q_coordinates, derivative_coordinates="q",
                      derivative_method="finite_difference", derivative_step=1e-5, derivative_scheme="central")
    e = ps.validate("solo12", floating_base=True, samples=4, implementation=impl, diagnose=False).quantities["dg_dq"]
    assert e.status.value == "passed", (e.reason, e.max_rel_error)
