"""The precision band of the solve quantities is the componentwise error bound of each state's solve, in the verdict
and in the diagnosis's ``precision`` hypothesis: float32 rounding passes at its precision, a 0.1 fault does not.

solo12 on its free base (cond(M) up to 3.5e4 on these states): the normwise band ``cond(M) dof eps`` of float32 is
of the order of the values themselves. The float32 implementation here rounds Pinocchio's ``M`` and ``tau - h`` to
float32 and solves in float32 (numpy), as an engine computing in float32 would; the faulty one adds a seeded error of
0.1 of the scale to Pinocchio's forward dynamics.
"""

from __future__ import annotations

import numpy as np
import pytest

import phasescrew as ps
from phasescrew.reference import PinocchioReference
from phasescrew.reference.precision import machine_epsilon, precision_band, solve_error

SAMPLES = 8


def test_the_componentwise_solve_bound_ignores_a_condition_the_solution_does_not_feel():
    M = np.diag([1.0, 1e-6])                       # cond = 1e6
    assert solve_error(M, np.array([1.0, 0.0])) == pytest.approx(2.0)          # |M^-1| (|M||x| + |Mx|)
    assert solve_error(M, np.array([0.0, 1.0])) == pytest.approx(2.0)
    x = np.array([1.0, 1.0])
    assert solve_error(M[None], x[None])[0] == pytest.approx(2.0)
    assert np.isinf(solve_error(np.zeros((1, 2, 2)), x[None])[0])


@pytest.fixture(scope="module")
def solo():
    return ps.load_robot("solo12", floating_base=True)


class _Float32:
    DTYPE = "float32"

    @staticmethod
    def mass_matrix(chain, q):
        M = PinocchioReference(chain).evaluate(q, quantities=("mass_matrix",))["mass_matrix"]
        return M.astype(np.float32).astype(float)

    @staticmethod
    def forward_dynamics(chain, q, v, tau):
        r = PinocchioReference(chain).evaluate(q, v, quantities=("mass_matrix", "bias_force"))
        M32 = r["mass_matrix"].astype(np.float32)
        b32 = (tau - r["bias_force"]).astype(np.float32)
        return np.linalg.solve(M32, b32[..., None])[..., 0].astype(float)


def _noisy_forward_dynamics(seed: int, amplitude: float):
    """Pinocchio's forward dynamics plus a seeded uniform error of ``amplitude`` times the values' scale."""
    def forward_dynamics(chain, q, v, tau):
        fd = PinocchioReference(chain).evaluate(q, v, tau=tau, quantities=("forward_dynamics",))["forward_dynamics"]
        noise = np.random.default_rng(seed).uniform(-1.0, 1.0, fd.shape)
        return fd + amplitude * np.max(np.abs(fd)) * noise
    return staticmethod(forward_dynamics)


class _Fault:
    DTYPE = "float32"
    mass_matrix = staticmethod(_Float32.mass_matrix)
    forward_dynamics = _noisy_forward_dynamics(7, 0.1)


def _check(solo, impl):
    return ps.validate(solo, implementation=impl, samples=SAMPLES, quantities=("mass_matrix", "forward_dynamics"),
                       diagnose=False).quantities["forward_dynamics"]


def test_float32_forward_dynamics_passes_at_precision_within_a_band_far_below_the_normwise_one(solo):
    r = _check(solo, _Float32)
    assert r.status.value == "passed"
    assert r.agrees_at_precision
    assert r.solve_bound.beyond_bound == 0
    normwise = 3e4 * precision_band("float32", "mass_matrix", solo.nv)            # cond(M) dof eps
    assert r.precision_tolerance < 1e-3 < normwise
    assert r.precision_tolerance >= 10 * solo.nv * machine_epsilon("float32")


def test_a_forward_dynamics_fault_of_a_tenth_does_not_agree_at_precision(solo):
    r = _check(solo, _Fault)
    assert 0.05 < r.max_rel_error
    assert not r.agrees_at_precision


class _Undeclared:
    """``_Float32`` without its ``DTYPE``: judged at float64 it fails, and computing in float32 is the hypothesis."""

    mass_matrix = staticmethod(_Float32.mass_matrix)
    forward_dynamics = staticmethod(_Float32.forward_dynamics)


def test_the_diagnosis_explains_float32_forward_dynamics_by_precision_and_not_the_fault(solo):
    top = ps.diagnose(solo, _Undeclared, samples=SAMPLES, quantities=("mass_matrix", "forward_dynamics"),
                      time_budget=20).top("forward_dynamics")
    assert top["hypothesis"] == "precision"
    assert top["explains"]
    declared = ps.diagnose(solo, _Float32, samples=SAMPLES, quantities=("mass_matrix", "forward_dynamics"),
                           time_budget=20)
    assert declared.top("forward_dynamics") is None       # it passes at its precision: nothing to diagnose
    d = ps.diagnose(solo, _Fault, samples=SAMPLES, quantities=("mass_matrix", "forward_dynamics"), time_budget=20)
    assert not any(e["hypothesis"] == "precision" and e["explains"] for e in d["forward_dynamics"])


class _NoisyUndeclared:
    """No ``DTYPE`` (so the diagnosis tries float32), its forward dynamics Pinocchio's plus a seeded error of 0.3 of
    the scale: on the twin-axes arm (cond(M) ~ 1e9) float32's solve band exceeds the values' scale."""

    mass_matrix = staticmethod(_Float32.mass_matrix)
    forward_dynamics = _noisy_forward_dynamics(11, 0.3)


def test_a_band_of_the_whole_scale_explains_nothing_and_the_report_does_not_call_it_rounding():
    from precision_cases import twin_axes
    report = ps.validate(twin_axes(), implementation=_NoisyUndeclared, samples=SAMPLES,
                         quantities=["mass_matrix", "forward_dynamics"])
    fd = report.quantities["forward_dynamics"]
    assert fd.status.value == "failed"
    explaining = [d for d in fd.diagnosis if d["explains"]]
    assert not any(d["hypothesis"] == "precision" for d in explaining), explaining
    assert "rounding level" not in (fd.diagnosis[0]["evidence"] if fd.diagnosis else "")
