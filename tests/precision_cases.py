"""Robots for the precision tests: two parallel joint axes 1e-5 m apart, with their dynamics in closed form.

The arm moves in the horizontal plane; its mass matrix is intrinsically ill-conditioned (``det M ~ m2 d^2``:
cond(M) ~ 1e9). :func:`closed_form` evaluates ``M``, ``h`` and every quantity that solves with ``M`` in mpmath:
the oracle of ``tests/reference/test_arbiter.py``, and :class:`ClosedForm`, an implementation more accurate than
Pinocchio's float64 (the closed form at 30 digits, rounded to float64).
"""

from __future__ import annotations

import warnings

import mpmath
import numpy as np

import phasescrew as ps

#: The robot's numbers (SI): the axes' distance, then mass, centre-of-mass offset and z inertia of each link.
D = 1e-5
M1, C1, I1 = 1e-3, D / 2, 1e-9
M2, C2, I2 = 1.0, 0.5, 0.02
STATES = 6

#: The quantities where Pinocchio is off (the others solve nothing, or Pinocchio's solve is exact here).
OFF = ("M_inv", "dFD_dq", "dFD_dv", "dH_dp")
CHECKED = ("forward_dynamics", "dH_dp", "hamiltonian", "dH_dq", "momentum_rate", "M_inv", "dFD_dq", "dFD_dv",
           "dpdot_dp", "dpdot_dq")


def _inertial(m, c, i) -> str:
    return (f'<inertial><origin xyz="{c!r} 0 0"/><mass value="{m!r}"/><inertia ixx="{i!r}" ixy="0" ixz="0" '
            f'iyy="{i!r}" iyz="0" izz="{i!r}"/></inertial>')


URDF = f"""<robot name="twin_axes"><link name="base"/>
<link name="l1">{_inertial(M1, C1, I1)}</link><link name="l2">{_inertial(M2, C2, I2)}</link>
<joint name="j1" type="continuous"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/></joint>
<joint name="j2" type="continuous"><parent link="l1"/><child link="l2"/><origin xyz="{D!r} 0 0"/>
<axis xyz="0 0 1"/></joint></robot>"""


def twin_axes():
    """The robot of :data:`URDF` (its light first link's warnings silenced)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return ps.load_urdf(URDF)


def closed_form(q, v, tau, p, digits: int) -> dict:
    """Every solve quantity at one state, from the planar two-link arm's closed form in mpmath (``digits`` digits).

    With ``k = m2 d c2``, ``c, s = cos q2, sin q2`` (gravity along the axes: ``g = 0``, ``E_p = 0``)::

        M = [[I1 + m1 c1^2 + I2 + m2 (d^2 + c2^2) + 2 k c,  I2 + m2 c2^2 + k c], [., I2 + m2 c2^2]]
        h = (-k s (2 v1 v2 + v2^2), k s v1^2)

    and only ``q2`` moves ``M``: ``dM/dq2 = -k s [[2, 1], [1, 0]]``, ``d2M/dq2^2 = -k c [[2, 1], [1, 0]]``.
    """
    with mpmath.workdps(digits):
        m1, c1, i1, m2, c2, i2, d = (mpmath.mpf(x) for x in (M1, C1, I1, M2, C2, I2, D))
        q2 = mpmath.mpf(q[1])
        v1, v2 = (mpmath.mpf(x) for x in v)
        k, c, s = m2 * d * c2, mpmath.cos(q2), mpmath.sin(q2)
        shape = mpmath.matrix([[2, 1], [1, 0]])
        M = mpmath.matrix([[i1 + m1 * c1 ** 2 + i2 + m2 * (d ** 2 + c2 ** 2) + 2 * k * c, i2 + m2 * c2 ** 2 + k * c],
                           [i2 + m2 * c2 ** 2 + k * c, i2 + m2 * c2 ** 2]])
        dM, d2M = -k * s * shape, -k * c * shape
        Mi = M ** -1
        tau_m, p_m = mpmath.matrix([mpmath.mpf(x) for x in tau]), mpmath.matrix([mpmath.mpf(x) for x in p])
        h = mpmath.matrix([-k * s * (2 * v1 * v2 + v2 ** 2), k * s * v1 ** 2])
        a = Mi * (tau_m - h)
        dh_dq2 = mpmath.matrix([-k * c * (2 * v1 * v2 + v2 ** 2), k * c * v1 ** 2])
        dh_dv = mpmath.matrix([[-2 * k * s * v2, -2 * k * s * (v1 + v2)], [2 * k * s * v1, 0]])
        vp = Mi * p_m
        half = (vp.T * dM * vp)[0] / 2                    # dH/dq2 = -1/2 v^T dM v
        dH_dq = mpmath.matrix([0, -half])
        row = (dM * vp).T * Mi                            # d(1/2 v^T dM v)/dp = (dM v)^T M^-1
        dv_dq2 = -Mi * dM * vp
        out = {"mass_matrix": M, "forward_dynamics": a, "dH_dp": vp, "hamiltonian": mpmath.matrix([(p_m.T * vp)[0] / 2]),
               "dH_dq": dH_dq, "momentum_rate": tau_m - dH_dq, "M_inv": Mi,
               "dFD_dq": mpmath.matrix([[0, x] for x in -Mi * (dM * a + dh_dq2)]), "dFD_dv": -Mi * dh_dv,
               "dpdot_dp": mpmath.matrix([[0, 0], [row[0], row[1]]]),
               "dpdot_dq": mpmath.matrix([[0, 0], [0, (vp.T * d2M * vp)[0] / 2 + (vp.T * dM * dv_dq2)[0]]])}
        return {name: np.array(x.tolist(), dtype=float).reshape(x.rows, x.cols) for name, x in out.items()}


def _shaped(name: str, x: np.ndarray) -> np.ndarray:
    return x[:, 0] if name in ("forward_dynamics", "dH_dp", "dH_dq", "momentum_rate") else (
        x[0, 0] if name == "hamiltonian" else x)


def oracle(name: str, inputs: dict, digits: int = 50) -> np.ndarray:
    return np.stack([_shaped(name, closed_form(*(inputs[a][s] for a in ("q", "v", "tau", "p")), digits)[name])
                     for s in range(inputs["q"].shape[0])])


class ClosedForm:
    """The twin-axes arm from its closed form in mpmath (30 digits), rounded to float64: more accurate than
    Pinocchio's float64 on every solve quantity."""

    derivative_method = "analytical"

    @staticmethod
    def _at(name, q, v=None, tau=None, p=None):
        zero = np.zeros_like(q)
        states = {"q": q, "v": zero if v is None else v, "tau": zero if tau is None else tau,
                  "p": zero if p is None else p}
        return oracle(name, states, digits=30)

    def mass_matrix(self, chain, q):
        return self._at("mass_matrix", q)

    def forward_dynamics(self, chain, q, v, tau):
        return self._at("forward_dynamics", q, v, tau)

    def dH_dp(self, chain, q, p):
        return self._at("dH_dp", q, p=p)

    def M_inv(self, chain, q):
        return self._at("M_inv", q)

    def dFD_dq(self, chain, q, v, tau):
        return self._at("dFD_dq", q, v, tau)

    def dFD_dv(self, chain, q, v, tau):
        return self._at("dFD_dv", q, v, tau)
