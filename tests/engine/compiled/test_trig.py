"""The compiled kernels' own cosine and sine (:func:`phasescrew.engine.compiled._trig.cos_sin`): within 2 ulp
(absolute 2.3e-16) of the C library's over the reduced range, the library's own values past it and for
non-finite angles, and exact where the angle is 0.

Oracle: ``math.cos`` / ``math.sin`` (the numpy engine's values come from the C library too). The kernel's Python
function is the compiled one's source, run on IEEE doubles the same way (numba compiles it without fast-math)."""

from __future__ import annotations

import math
import warnings

import numpy as np

import phasescrew as ps
from phasescrew.engine.compiled import _trig as fk


def _draws():
    rng = np.random.default_rng(20261224)
    near = np.arange(-400, 401) * (math.pi / 4)                      # the quadrants' edges, where k rounds
    return np.concatenate([rng.uniform(-4.0, 4.0, 6000), rng.uniform(-fk.TRIG_REDUCED_MAX, fk.TRIG_REDUCED_MAX, 3000),
                           near, np.nextafter(near, np.inf), np.nextafter(near, -np.inf), rng.normal(0.0, 1e-8, 200)])


def test_cos_sin_is_within_two_ulp_of_the_c_library():
    for x in _draws().tolist():
        c, s = fk.cos_sin.py_func(x)
        for got, want in ((c, math.cos(x)), (s, math.sin(x))):
            assert abs(got - want) <= max(2.0 * math.ulp(want), 2.3e-16), (x, got, want)


def test_cos_sin_of_zero_is_exact_and_large_angles_are_the_libraries():
    assert fk.cos_sin.py_func(0.0) == (1.0, 0.0)
    for x in (fk.TRIG_REDUCED_MAX, -3.0e7, 1e300):
        assert fk.cos_sin.py_func(x) == (math.cos(x), math.sin(x))


def test_a_non_finite_angle_gives_non_finite_poses_for_its_state_alone():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        chain = ps.load_robot("ur5")
    q = np.random.default_rng(5).uniform(-3.0, 3.0, (4, 6))
    q[1, 2], q[2, 0] = np.inf, np.nan
    poses = ps.engine.frame_poses(chain, q, backend="compiled")
    assert np.all(np.isfinite(poses[[0, 3]]))
    for b in (1, 2):
        assert not np.all(np.isfinite(poses[b]))
    np.testing.assert_array_equal(poses[[0, 3]], ps.engine.frame_poses(chain, q[[0, 3]], backend="compiled"))


def test_pi_over_two_splits_into_exact_parts():
    assert fk._P1 + fk._P2 + fk._P3 == math.pi / 2
    for part in (fk._P1, fk._P2):
        m, _ = math.frexp(part)
        assert math.ldexp(m, 27) == math.floor(math.ldexp(m, 27))    # 27 significant bits: k * part exact


def test_the_compiled_cos_sin_with_the_kernels_contraction_is_within_two_ulp_too():
    """The kernels compile with FMA contraction (``fastmath={"contract"}``): the inlined polynomial is evaluated
    with fused multiply-adds there, so its compiled form is checked against the library as well."""
    from numba import njit

    from phasescrew.engine.compiled._state import PASS

    @njit(**PASS)
    def many(xs, out):
        for i in range(xs.shape[0]):
            out[i, 0], out[i, 1] = fk.cos_sin(xs[i])

    xs = np.concatenate([_draws(), [0.0]])
    out = np.empty((xs.size, 2))
    many(xs, out)
    assert tuple(out[-1]) == (1.0, 0.0)
    for x, (c, s) in zip(xs.tolist(), out.tolist()):
        for got, want in ((c, math.cos(x)), (s, math.sin(x))):
            assert abs(got - want) <= max(2.0 * math.ulp(want), 2.3e-16), (x, got, want)
