"""The per-state bound of the solve quantities holds, and is not loose, against an independent 50-digit oracle.

On the twin-axes arm of ``tests/precision_cases.py`` (cond(M) ~ 1e9) Pinocchio's float64 ``M_inv``, ``dFD_dq``,
``dFD_dv`` and ``dH_dp`` are off by 2e-8 .. 1.3e-7 of their scale (measured against the closed form in mpmath).
The bound of each state (``solve_factor * c_s``) must cover that error, and be within 300 times of it at the
state nearest its limit (measured: 5e-3 .. 1.8e-2 of the bound; before the sign-keeping propagation and the
body-level rounding of ``d(M x)/dq``, ``dFD_dq`` used 6e-4 of it here, and 5e-6 on iCub).
"""

from __future__ import annotations

import numpy as np
import pytest
from precision_cases import OFF, STATES, oracle, twin_axes

from phasescrew.reference import PinocchioReference
from phasescrew.reference.metrics import draw_states
from phasescrew.reference.precision import SAFETY, machine_epsilon, solve_factor
from phasescrew.reference.solve_bounds import SOLVES_M, bound_coefficients, recursion_depth, state_coefficients


@pytest.fixture(scope="module")
def twin():
    chain = twin_axes()
    reference = PinocchioReference(chain)
    states = draw_states(chain, STATES, seed=5)
    ref = reference.evaluate(states["q"], states["v"], states["a"], states["tau"],
                             quantities=("mass_matrix",) + OFF)
    ref.update(reference.evaluate(states["q"], p=ref["p"], quantities=("dH_dp",)))
    return chain, reference, {**states, "p": ref["p"]}, ref


@pytest.mark.parametrize("name", OFF)
def test_each_states_bound_covers_pinocchios_float64_error_and_is_within_300_times_of_it(twin, name):
    chain, reference, inputs, ref = twin
    bound = solve_factor(chain, "float64") * state_coefficients(chain, reference, name, inputs, ref,
                                                                np.arange(STATES))
    error = np.max(np.abs(ref[name] - oracle(name, inputs)).reshape(STATES, -1), axis=1)
    assert np.all(error <= bound), (error / bound)
    assert np.max(error / bound) > 1 / 300, (error / bound)


def test_the_constant_is_the_recursion_depth_not_the_coordinates():
    tree = type("Tree", (), {"parents": (-1, 0, 1, 0, 3, 0), "joint_nv": (6, 1, 1, 1, 1, 1), "dof": 11})
    assert recursion_depth(tree) == 8                     # the free root's 6, then two joints down one branch
    serial = type("Serial", (), {"parents": (-1, 0, 1), "joint_nv": (1, 1, 1), "dof": 3})
    assert recursion_depth(serial) == 3
    assert solve_factor(tree, "float32") == SAFETY * 8 * machine_epsilon("float32")


def test_a_singular_mass_matrix_has_an_infinite_bound_and_the_others_stay_finite():
    M = np.stack([np.eye(2), np.zeros((2, 2))])
    x = np.ones((2, 2))
    inputs = {"v": x, "p": x, "tau": x, "q": x}
    for name in ("forward_dynamics", "dH_dp", "M_inv", "hamiltonian"):
        value = x if name != "M_inv" else M
        c = bound_coefficients(name, M, value[:, 0] if name == "hamiltonian" else value, inputs)
        assert np.isfinite(c[0]), name
        assert np.isinf(c[1]), name
    assert set(SOLVES_M) >= set(OFF)
