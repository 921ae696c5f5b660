"""The compiled forward dynamics by the articulated-body algorithm (:func:`phasescrew.engine.compiled._passes.aba_pass`).

``forward_dynamics`` solves eq. 41 for the acceleration, ``a = M^-1 (tau - C v - g)``. The kernel computes it
by ABA (O(nv) per state) or by the RNEA bias, M and the tree's LTDL factors (the kernel's ``aba`` flag); the
numpy engine by ``numpy.linalg.solve``. On seeded random MJCF trees with ball, hinge and slide joints (free
roots and fixed ones) and random URDF trees with planar and floating joints, at seeded states:

* ABA agrees with the LTDL path and with the numpy engine within ``max(1e-13, 10 cond(M) eps)`` (two
  backward-stable solves of the same system differ by up to ``cond(M)`` times the rounding of M);
* ``tau = M a + C v + g`` holds for ABA's ``a``: the numpy engine's inverse dynamics (eq. 41) at ``(q, v, a)``
  gives ``tau`` back, within the same bound times the scale of ``M a``.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import phasescrew as ps
from phasescrew.engine.compiled import api as compiled_api
from phasescrew.model.random_mjcf import random_mjcf
from phasescrew.model.random_urdf import NumpyDraw, random_urdf
from phasescrew.reference.metrics import draw_states

EPS = float(np.finfo(float).eps)
STATES = 6


def _mjcf_tree(seed: int, free: bool):
    return ps.load_mjcf(random_mjcf(NumpyDraw(np.random.default_rng(seed)), 4, free=free, name=f"aba_mjcf_{seed}"))


def _urdf_tree(seed: int):
    text = random_urdf(NumpyDraw(np.random.default_rng(seed)), 5, joint_types=("revolute", "prismatic", "planar",
                                                                               "floating"),
                       massive_root=True, name=f"aba_urdf_{seed}")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return ps.load_urdf(text, floating_base=True)


#: Seeds whose 4-body MJCF trees hold ball joints and a free joint (root or inner), and ball joints only.
FREE_SEEDS, BALL_SEEDS = (6, 19, 36), (2, 20)
TREES = [pytest.param(lambda s=s: _mjcf_tree(s, True), id=f"mjcf-ball-free-{s}") for s in FREE_SEEDS]
TREES += [pytest.param(lambda s=s: _mjcf_tree(s, False), id=f"mjcf-ball-{s}") for s in BALL_SEEDS]
TREES += [pytest.param(lambda s=s: _urdf_tree(s), id=f"urdf-planar-floating-{s}") for s in (6, 7)]


def _kernel_fd(chain, s, aba: bool):
    return compiled_api.forward_dynamics(chain, s["q"], s["v"], s["tau"], aba=aba)


def _bound(chain, s):
    M = ps.mass_matrix(chain, s["q"], backend="numpy")
    return max(1e-13, 10 * float(np.max(np.linalg.cond(M))) * EPS), M


def _relative(x, ref):
    return float(np.max(np.abs(x - ref) / np.maximum(np.abs(ref).max(axis=-1, keepdims=True), 1.0)))


@pytest.mark.parametrize("make", TREES)
def test_aba_matches_ltdl_path_and_numpy_engine_on_trees_with_ball_and_free_joints(make):
    chain = make()
    s = draw_states(chain, STATES, seed=chain.nv)
    tol, _ = _bound(chain, s)
    aba = _kernel_fd(chain, s, True)
    ltdl = _kernel_fd(chain, s, False)
    ref = ps.forward_dynamics(chain, s["q"], s["v"], s["tau"], backend="numpy")
    assert _relative(aba, ltdl) <= tol, f"{chain.name}: ABA vs LTDL"
    assert _relative(aba, ref) <= tol, f"{chain.name}: ABA vs numpy"


@pytest.mark.parametrize("make", TREES)
def test_aba_acceleration_gives_tau_back_through_inverse_dynamics(make):
    chain = make()
    s = draw_states(chain, STATES, seed=chain.nv + 100)
    tol, M = _bound(chain, s)
    a = _kernel_fd(chain, s, True)
    tau = ps.inverse_dynamics(chain, s["q"], s["v"], a, backend="numpy")
    scale = np.maximum(np.abs(np.einsum("bij,bj->bi", M, a)).max(axis=-1), np.abs(s["tau"]).max(axis=-1))
    err = float(np.max(np.abs(tau - s["tau"]).max(axis=-1) / np.maximum(scale, 1.0)))
    assert err <= tol, f"{chain.name}: |ID(q, v, ABA(q, v, tau)) - tau| {err:.1e} > {tol:.1e}"


@pytest.mark.parametrize(("seed", "free"), [(s, True) for s in FREE_SEEDS] + [(s, False) for s in BALL_SEEDS])
def test_the_mjcf_trees_hold_the_joints_they_are_chosen_for(seed, free):
    types = _mjcf_tree(seed, free).joint_types
    assert types.count("spherical") >= 1
    assert ("floating" in types) == free


@pytest.mark.parametrize("make", TREES)
def test_hamiltons_equations_by_the_aba_solve_match_the_ltdl_solve_and_the_numpy_engine(make):
    """``v = M^-1 p`` by ABA at zero velocity and gravity (the Hamiltonian kernel's ``SOLVE_ABA``): ``dH/dp``
    is ``v``, and ``dH/dq``, ``dp/dt`` and ``H`` built on it agree with the LTDL solve's and numpy's."""
    chain = make()
    s = draw_states(chain, STATES, seed=chain.nv + 200)
    tol, _ = _bound(chain, s)
    p = ps.momentum(chain, s["q"], s["v"], backend="numpy")
    assert _relative(compiled_api.dH_dp(chain, s["q"], p, aba=True), s["v"]) <= tol, f"{chain.name}: M^-1 M v != v"
    for name, args in (("dH_dp", (p,)), ("dH_dq", (p,)), ("momentum_rate", (p, s["tau"])), ("hamiltonian", (p,))):
        aba = getattr(compiled_api, name)(chain, s["q"], *args, aba=True)
        ltdl = getattr(compiled_api, name)(chain, s["q"], *args, aba=False)
        ref = getattr(ps, name)(chain, s["q"], *args, backend="numpy")
        if aba.ndim == 1:
            aba, ltdl, ref = aba[:, None], ltdl[:, None], ref[:, None]
        assert _relative(aba, ltdl) <= tol, f"{chain.name}: {name} ABA vs LTDL"
        assert _relative(aba, ref) <= tol, f"{chain.name}: {name} ABA vs numpy"
