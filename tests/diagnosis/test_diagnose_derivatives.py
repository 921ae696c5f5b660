"""The diagnosis of failing derivative quantities (diagnosis/derivative_diagnosis.py), on injected faults.

Each fault is built from phasescrew's engine (the correct derivatives) by an independent operation -- a
transpose, a term left out, forward differences, a column scaled, the free base's columns reordered or
taken along the world-frame twist by differences -- and validate's diagnosis must name it: the first
entry localises by column, the first hypothesis after it explains the deviation.
"""

from __future__ import annotations

import types
import warnings

import numpy as np
import pytest

import phasescrew as ps
from phasescrew import engine as E
from phasescrew.reference.pinocchio_derivatives import richardson

ns = types.SimpleNamespace


def _diagnosis(robot, impl, name, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ps.URDFWarning)
        e = ps.validate(robot, samples=kw.pop("samples", 6), implementation=impl, **kw).quantities[name]
    assert e.status.value == "failed", (name, e.status, e.reason)
    assert e.diagnosis[0]["hypothesis"] == "localization"
    return e.diagnosis


def _explained_by(diagnosis) -> dict:
    top = diagnosis[1]
    assert top["explains"], diagnosis
    return top


def test_a_transposed_dtau_dq_is_named_transposed():
    impl = ns(dtau_dq=lambda c, q, v, a: np.swapaxes(E.inverse_dynamics_derivatives(c, q, v, a)[0], -1, -2))
    assert _explained_by(_diagnosis("ur5", impl, "dtau_dq"))["hypothesis"] == "transposed"


def test_dtau_dq_without_the_dM_dq_a_term_is_named():
    impl = ns(dtau_dq=lambda c, q, v, a: E.inverse_dynamics_derivatives(c, q, v, np.zeros_like(a))[0])
    assert _explained_by(_diagnosis("ur5", impl, "dtau_dq"))["hypothesis"] == "dropped_dM_dq_term"


def test_dtau_dq_without_the_velocity_terms_is_named():
    impl = ns(dtau_dq=lambda c, q, v, a: E.inverse_dynamics_derivatives(c, q, np.zeros_like(v), a)[0])
    assert _explained_by(_diagnosis("ur5", impl, "dtau_dq"))["hypothesis"] == "dropped_velocity_terms"


def test_undeclared_forward_differences_are_named_with_their_step():
    def dtau_dq(c, q, v, a, h=1e-5):
        f0, eye = E.inverse_dynamics(c, q, v, a), np.eye(c.nv)
        return np.stack([(E.inverse_dynamics(c, E.integrate(c, q, h * eye[k]), v, a) - f0) / h
                         for k in range(c.nv)], axis=-1)
    top = _explained_by(_diagnosis("ur5", ns(dtau_dq=dtau_dq), "dtau_dq"))
    assert top["hypothesis"] == "finite_difference"
    assert top["target"] == "forward, h = 1e-05"


def test_one_scaled_column_is_localised_to_its_joint_and_named_with_its_factor():
    def dg_dq(c, q):
        X = E.gravity_torque_derivative(c, q).copy()
        X[..., 2] *= 1.01
        return X
    d = _diagnosis("ur5", ns(dg_dq=dg_dq), "dg_dq")
    assert d[0]["target"] == ["elbow_joint"]
    top = _explained_by(d)                                 # a scaled column, with its joint and factor
    assert top["hypothesis"] == "scaled_column"
    assert top["target"] == "elbow_joint"
    assert "1.01" in top["evidence"]


def test_free_base_columns_in_pinocchio_order_are_named():
    def dg_dq(c, q):
        X = E.gravity_torque_derivative(c, q)
        return X[..., np.r_[3:6, 0:3, 6:c.nv]]
    top = _explained_by(_diagnosis("solo12", ns(dg_dq=dg_dq), "dg_dq", floating_base=True))
    assert top["hypothesis"] == "base_linear_first"
    assert top["target"] == "free base columns"


def _world_perturbed(chain, q, xi):
    """q with the free base moved by exp(xi) on the left (world frame), xi = (omega; v), small."""
    out = np.array(q, dtype=float)
    w, u = xi[:3], xi[3:]
    angle = np.linalg.norm(w)
    half = np.r_[np.sin(angle / 2) * w / angle, np.cos(angle / 2)] if angle else np.r_[0.0, 0.0, 0.0, 1.0]
    x, y, z, s = half
    Rw = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * s), 2 * (x * z + y * s)],
                   [2 * (x * y + z * s), 1 - 2 * (x * x + z * z), 2 * (y * z - x * s)],
                   [2 * (x * z - y * s), 2 * (y * z + x * s), 1 - 2 * (x * x + y * y)]])
    # exp(xi) T along one column at a time: a pure rotation (p' = Rw p) or a pure translation (p' = p + u)
    out[..., 0:3] = q[..., 0:3] @ Rw.T + u
    qa = q[..., 3:7]
    ax, ay, az, aw = qa[..., 0], qa[..., 1], qa[..., 2], qa[..., 3]
    out[..., 3:7] = np.stack([s * ax + x * aw + y * az - z * ay, s * ay - x * az + y * aw + z * ax,
                              s * az + x * ay - y * ax + z * aw, s * aw - x * ax - y * ay - z * az], axis=-1)
    return out


def test_free_base_columns_along_the_world_frame_twist_are_named():
    def dg_dq(c, q):
        X = E.gravity_torque_derivative(c, q).copy()
        eye = np.eye(6)

        def central(h):
            return np.stack([(E.gravity_torque(c, _world_perturbed(c, q, h * eye[k]))
                              - E.gravity_torque(c, _world_perturbed(c, q, -h * eye[k]))) / (2 * h)
                             for k in range(6)], axis=-1)
        X[..., 0:6] = richardson(central, 1e-2, 4)[0]
        return X
    top = _explained_by(_diagnosis("solo12", ns(dg_dq=dg_dq), "dg_dq", floating_base=True, samples=1))
    assert top["hypothesis"] == "world_frame_tangent"


def test_a_failing_value_propagates_to_its_derivative():
    impl = ns(mass_matrix=lambda c, q: E.mass_matrix(c, q) * (1 + 1e-6),
              dM_dq=lambda c, q: E.mass_matrix_derivative(c, q) * (1 + 1e-6))
    d = _diagnosis("ur5", impl, "dM_dq")
    propagated = [x for x in d if x["hypothesis"] == "propagated"]
    assert propagated
    assert propagated[0]["target"] == "mass_matrix"


@pytest.mark.parametrize("diagnose", [True, False])
def test_passing_derivatives_carry_no_diagnosis(diagnose):
    r = ps.validate("ur5", samples=4, quantities=["dtau_dq", "dM_dq"], diagnose=diagnose)
    assert all(r.quantities[k].diagnosis == () for k in ("dtau_dq", "dM_dq"))
