"""The numerical bound of the paper's verdict (phasescrew.paper.bound)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import phasescrew as ps
from phasescrew.paper import bound


@pytest.mark.parametrize(("c", "k"), [(3.0, 1.5), (0.7, 0.0), (40.0, 2.25)])
def test_fit_recovers_known_power_law(c, k):
    """Synthetic points err = c n^k eps exactly: the fit must return c and k to rounding."""
    n = np.array(bound.N_VALUES, dtype=float)
    f = bound.fit_power_law(n, c * n**k * bound.EPS)
    assert abs(f["k"] - k) <= 1e-12
    assert abs(f["c"] / c - 1) <= 1e-12
    assert abs(f["c_bound"] / c - 1) <= 1e-12
    assert f["points"] == list(bound.N_VALUES)
    assert f["excluded"] == []


def test_fit_bound_constant_covers_every_point_and_skips_zeros():
    """With scatter the least-squares line has points above it; c_bound puts all on or below."""
    rng = np.random.default_rng(0)
    n = np.array(bound.N_VALUES, dtype=float)
    err = 2.0 * n**1.2 * bound.EPS * np.exp(rng.normal(0, 0.5, n.size))
    err[0] = 0.0
    f = bound.fit_power_law(n, err)
    assert f["excluded"] == [1]
    used = err > 0
    assert np.all(err[used] <= f["c_bound"] * n[used] ** f["k"] * bound.EPS * (1 + 1e-12))
    assert np.any(err[used] > f["c"] * n[used] ** f["k"] * bound.EPS)
    assert f["c_bound"] >= f["c"]
    with pytest.raises(ValueError, match="at least two points with a nonzero error"):
        bound.fit_power_law([1, 2], [0.0, 1e-16])


def test_random_serial_chain_is_serial_regular_and_seeded():
    text = bound.random_serial_urdf(12, np.random.default_rng([0, 12, 0]))
    assert text == bound.random_serial_urdf(12, np.random.default_rng([0, 12, 0]))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        chain = ps.load_urdf(text)
    assert chain.dof == 12
    assert chain.is_serial
    assert not chain.singular_joints
    q = np.random.default_rng(1).uniform(-np.pi, np.pi, (8, 12))
    assert np.all(np.linalg.eigvalsh(ps.mass_matrix(chain, q)) > 0)


def test_quick_bound_run(tmp_path):
    """Quick run (n <= 16): files written, every quantity measured, fits stated. The engine's
    documented agreement with Pinocchio (~1e-15..1e-12 relative on every example-robot-data arm)
    gives the 1e-12 tolerance for M, g and tau; p_dot solves with M and may reach cond(M) eps,
    so it is held to 1e-9 (cond(M) < 1e5 for these chains, checked)."""
    res = bound.run_bound(tmp_path, seed=0, quick=True)
    assert res["figures"] == ["bound.png"]
    assert (tmp_path / "bound.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert {(r["n"], r["quantity"]) for r in res["bounds"]} == {
        (n, q) for n in (1, 2, 4, 8, 16) for q in bound.QUANTITIES}
    for r in res["bounds"]:
        assert np.isfinite(r["max_rel_error"])
        assert r["max_rel_error"] >= 0
        assert r["cond_M_max"] < 1e5
        limit = 1e-9 if r["quantity"] == "momentum_rate" else 1e-12
        assert r["max_rel_error"] <= limit
    for q in bound.QUANTITIES:
        f = res["fit"][q]
        assert np.isfinite(f["c"])
        assert np.isfinite(f["k"])
        assert f["statement"].startswith("error <=")
