"""se(3) in the paper's ordering: exponentials, adjoints and brackets (Section 3)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from phasescrew.algebra import screw as sc

finite = st.floats(-3, 3, allow_nan=False, allow_infinity=False)
twist = arrays(np.float64, (6,), elements=finite)
vec = arrays(np.float64, (3,), elements=finite)
angle = st.floats(-np.pi, np.pi, allow_nan=False)
SET = settings(max_examples=60, deadline=None)


def close(a, b, scale=1.0):
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-10 * max(1.0, scale))


def _expm(A, terms=60):
    """Matrix exponential by scaling and squaring of a Taylor series (independent of Rodrigues)."""
    norm = np.abs(A).sum()
    k = max(0, int(np.ceil(np.log2(norm + 1e-300))) + 4)
    B = A / 2**k
    out = np.eye(A.shape[0])
    term = np.eye(A.shape[0])
    for i in range(1, terms):
        term = term @ B / i
        out = out + term
    for _ in range(k):
        out = out @ out
    return out


@SET
@given(twist, angle)
def test_exp_matches_matrix_exponential(s, theta):
    close(sc.exp_matrix(s, theta), _expm(theta * sc.screw_matrix(s)), 1e2)


@SET
@given(twist, angle)
def test_Ad_of_exp_is_exp_of_ad(s, theta):
    """Ad(exp(theta s)) = e^{theta ad(s)} (eq. 26), against the 6x6 matrix exponential."""
    close(sc.exp_ad(s, theta), _expm(theta * sc.ad(s)), 1e3)


@SET
@given(twist, angle)
def test_exp_ad_fixes_its_own_screw(s, theta):
    """e^{theta ad s} s = s."""
    close(sc.exp_ad(s, theta) @ s, s, 1e2)


@SET
@given(twist, twist, twist)
def test_jacobi_identity(a, b, c):
    br = sc.bracket
    close(br(a, br(b, c)) + br(b, br(c, a)) + br(c, br(a, b)), np.zeros(6), 1e2)


@SET
@given(twist, twist)
def test_bracket_is_ad_and_antisymmetric(a, b):
    close(sc.bracket(a, b), sc.ad(a) @ b, 10)
    close(sc.bracket(a, b), -sc.bracket(b, a), 10)


@SET
@given(twist, twist, twist)
def test_cobracket_is_dual_of_bracket(a, b, h):
    """{a, h}^T b = h^T [b, a] and {a, h} = -ad(a)^T h."""
    close(sc.cobracket(a, h) @ b, h @ sc.bracket(b, a), 1e2)
    close(sc.cobracket(a, h), -sc.ad(a).T @ h, 10)


@SET
@given(twist, twist, angle)
def test_Ad_is_a_lie_algebra_homomorphism(a, b, theta):
    """Ad(g)[a, b] = [Ad(g) a, Ad(g) b]."""
    g = sc.exp(np.r_[0.3, -0.2, 0.9, 1.0, 2.0, -0.5], theta)
    A = sc.Ad(*g)
    close(A @ sc.bracket(a, b), sc.bracket(A @ a, A @ b), 1e2)
    close(sc.Ad_inv(*g) @ A, np.eye(6), 10)
    close(sc.act(*g, a), A @ a, 10)


@SET
@given(vec, vec)
def test_revolute_screw_from_ga_is_the_cross_product_form(w, x):
    """s(0) = (L*, L x x) = (w; x x w) (eqs. 20, 23, 24)."""
    close(sc.revolute_screw_ga(w, x), sc.revolute_screw(w, x), 1e2)


@SET
@given(vec, vec, angle, vec)
def test_revolute_exponential_rotates_about_the_axis_point(w, x, theta, y):
    """exp(theta s) for s = (u; x x u) rotates points about the line through x along u."""
    n = np.linalg.norm(w)
    if n < 1e-3:
        return
    u = w / n
    R, p = sc.exp(sc.revolute_screw(u, x), theta)
    close(R @ x + p, x, 10)                              # points on the axis are fixed
    close(R @ u, u, 10)


def test_prismatic_exponential_translates():
    s = sc.prismatic_screw(np.array([0.0, 0.6, 0.8]))
    R, p = sc.exp(s, 2.0)
    close(R, np.eye(3))
    close(p, [0.0, 1.2, 1.6])


def test_batched_exp_and_bracket_broadcast():
    rng = np.random.default_rng(1)
    s = rng.standard_normal((5, 1, 6))
    th = rng.standard_normal((5, 4))
    R, p = sc.exp(s, th)
    assert R.shape == (5, 4, 3, 3)
    assert p.shape == (5, 4, 3)
    R1, p1 = sc.exp(s[3, 0], th[3, 2])
    close(R[3, 2], R1)
    close(p[3, 2], p1)
    assert sc.bracket(s, rng.standard_normal((4, 6))).shape == (5, 4, 6)
