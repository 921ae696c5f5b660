"""Random URDF trees (hypothesis) against Pinocchio: the Jacobian and every quantity of the registry."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings

import phasescrew as ps
from phasescrew.reference import PinocchioReference
from phasescrew.reference.metrics import draw_states, natural_floor, relative_errors
from phasescrew.reference.quantities import DYNAMICS_NAMES, QUANTITIES
from phasescrew.testing.strategies import chains

TOL = 1e-10
EPS = np.finfo(float).eps


@settings(max_examples=40, deadline=None)
@given(chains(max_joints=8))
def test_random_tree_matches_pinocchio(chain):
    ref = PinocchioReference(chain)
    s = draw_states(chain.dof, 6, seed=chain.dof)
    values = ref.evaluate(s["q"], s["v"], s["a"], s["tau"], quantities=DYNAMICS_NAMES)
    M = values["mass_matrix"]
    scale = np.abs(M).max()
    np.testing.assert_allclose(chain.home_inertias, ref.home_inertias(), rtol=0, atol=1e-12 * max(1, scale))
    inputs = {**s, "p": values["p"]}
    h_tol = max(TOL, 10 * np.linalg.cond(M).max() * EPS)
    for spec in (q for q in QUANTITIES if q.name in DYNAMICS_NAMES):     # frames: tests/engine/test_frames*.py
        ours = getattr(ps, spec.name)(chain, *(inputs[a] for a in spec.arguments))
        err, _ = relative_errors(ours, values[spec.name], natural_floor(spec.name, scale))
        tol = h_tol if spec.needs_regular_mass else TOL
        assert err.max() <= tol, f"{spec.name}: {err.max():.2e} > {tol:.1e}\n{chain.urdf_text}"
