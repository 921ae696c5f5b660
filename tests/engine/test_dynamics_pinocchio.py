"""Every quantity of the engine against Pinocchio, on every robot of the registry.

Error measure (:mod:`phasescrew.reference.metrics`): per state, ``max |ours - ref|``
divided by the largest ``|ref|`` of that quantity over the states (floored at
the quantity's natural scale, ``max|M|`` times unit rates, which only matters
for a quantity that vanishes by symmetry). Tolerance 1e-10.

The quantities that solve ``M v = p`` (the registry's ``needs_regular_mass``)
have a forward error bounded by ``cond(M) eps`` whatever the implementation
(Pinocchio's own ``computeMinverse`` misses by 5e-10 on icub, cond 2.4e8):
their tolerance is ``max(1e-10, 10 cond(M) eps)``, ``cond(M)`` measured on
the states. The reference values are Pinocchio's, through the same path as
:func:`phasescrew.validate` (``PinocchioReference.evaluate``).
"""

from __future__ import annotations

import numpy as np
import pytest

import phasescrew as ps
from phasescrew.reference.quantities import DYNAMICS_NAMES

from phasescrew.engine import BACKENDS
from robot_cases import assert_engine_matches


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("quantity", DYNAMICS_NAMES)
def test_engine_matches_pinocchio(robot_case, quantity, backend):
    assert_engine_matches(robot_case, quantity, backend)


@pytest.mark.parametrize("name", ["romeo", "romeo_laas_small"])
def test_singular_mass_matrix_raises_naming_joints(name):
    """romeo's massless subtrees make M singular: every (q, p) function refuses, naming the joints."""
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ps.URDFWarning)
        chain = ps.load_robot(name)
    assert chain.singular_joints, f"{name}: expected a massless subtree"
    rng = np.random.default_rng(3)
    q, v, tau = (rng.standard_normal((4, chain.dof)) for _ in range(3))
    M = ps.mass_matrix(chain, q)
    assert np.linalg.matrix_rank(M[0]) < chain.dof          # genuinely singular
    p = ps.momentum(chain, q, v)
    for fn, args in ((ps.dH_dp, (p,)), (ps.dH_dq, (p,)), (ps.hamiltonian, (p,)), (ps.momentum_rate, (p, tau)),
                     (ps.forward_dynamics, (v, tau))):
        with pytest.raises(ps.SingularMassMatrixError) as info:
            fn(chain, q, *args)
        assert chain.singular_joints[0] in str(info.value)
        assert isinstance(info.value, ValueError)
