"""The compiled backend against the numpy engine (the readable statement of the formulas), on every robot.

Every robot of the registry that the Pinocchio comparisons use (the same
fixtures and seeded states: fixed base, free base with bases up to 1 km
away, coupled mimic joints) and random hypothesis trees with free roots,
planar and floating joints inside and mimic joints. Error measure: the
project's (:func:`~phasescrew.reference.metrics.relative_errors` with the
quantity's natural floor), the numpy engine's value as the reference.

* The direct quantities agree within 1e-13. The two engines evaluate the
  same formulas in different orders (fused per-state loops, batched numpy
  passes), so their results differ by rounding only.
* The quantities that solve ``M x = y`` (the registry's ``needs_regular_mass``)
  agree within ``max(1e-13, 10 cond(M) eps)``, the conditioning bound the
  Pinocchio comparisons use: the numpy engine solves with LAPACK's LU, the
  kernels with the tree's LTDL factorisation (``forward_dynamics`` on deep
  trees by the articulated-body algorithm), and two backward-stable solves
  of the same system differ by up to ``cond(M)`` times the rounding of M.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings

import phasescrew as ps
from phasescrew.reference.metrics import draw_states, relative_errors
from phasescrew.testing.strategies import ALL_JOINT_TYPES, chains

from compiled_cases import FUNCTIONS, spec as _spec

TOL = 1e-13
EPS = float(np.finfo(float).eps)
def _check(chain, inputs, name, cond=None, scale=None):
    arguments, floor, solves = _spec(name)
    if solves and chain.singular_joints:
        pytest.skip(f"{chain.name}: M is singular: {name} solves M v = p")
    args = [inputs[a] for a in arguments]
    ref = getattr(ps, name)(chain, *args, backend="numpy")
    ours = getattr(ps, name)(chain, *args, backend="compiled")
    assert ours.shape == ref.shape
    assert ours.dtype == np.float64
    if scale is None:
        scale = float(np.max(np.abs(ps.mass_matrix(chain, inputs["q"], backend="numpy"))))
    err, _ = relative_errors(ours, ref, scale if floor == "mass" else 1.0)
    tol = TOL
    if solves:
        if cond is None:
            cond = float(np.max(np.linalg.cond(ps.mass_matrix(chain, inputs["q"], backend="numpy"))))
        tol = max(TOL, 10 * cond * EPS)
    assert err.max() <= tol, f"{chain.name}: {name} compiled vs numpy {err.max():.2e} > {tol:.1e}"


def _case_check(case, name):
    """``_check`` on a robot fixture: M's scale and condition number from its (cached) Pinocchio values, the
    condition number only for the quantities that solve with M."""
    _check(case.chain, case.inputs(), name, case.cond if _spec(name)[2] else None, case.mass_scale)


@pytest.mark.parametrize("name", FUNCTIONS)
def test_compiled_matches_numpy_engine_on_every_robot(robot_case, name):
    _case_check(robot_case, name)


@pytest.mark.parametrize("name", FUNCTIONS)
def test_compiled_matches_numpy_engine_on_every_free_base_robot(floating_case, name):
    _case_check(floating_case, name)


@pytest.mark.parametrize("name", FUNCTIONS)
def test_compiled_matches_numpy_engine_on_every_mimic_robot(mimic_case, name):
    _case_check(mimic_case, name)


def _tree_inputs(chain):
    s = draw_states(chain, 5, seed=chain.nv)
    s["p"] = ps.momentum(chain, s["q"], s["v"], backend="numpy")
    return s


@settings(max_examples=25, deadline=None)
@given(chains(max_joints=7, joint_types=ALL_JOINT_TYPES, floating_base=None))
def test_compiled_matches_numpy_engine_on_random_trees_with_multi_dof_joints(chain):
    inputs = _tree_inputs(chain)
    for name in FUNCTIONS:
        if not (_spec(name)[2] and chain.singular_joints):
            _check(chain, inputs, name)


@settings(max_examples=15, deadline=None)
@given(chains(max_joints=7, joint_types=ALL_JOINT_TYPES, floating_base=None, mimic=True))
def test_compiled_matches_numpy_engine_on_random_trees_with_mimic_joints(chain):
    inputs = _tree_inputs(chain)
    for name in FUNCTIONS:
        if not (_spec(name)[2] and chain.singular_joints):
            _check(chain, inputs, name)
