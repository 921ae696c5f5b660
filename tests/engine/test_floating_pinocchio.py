"""Free bases, planar and floating joints, coupled mimic joints: every quantity against Pinocchio.

Error measure and tolerances as in ``test_dynamics_pinocchio.py``: per state
``max |ours - ref|`` over the largest ``|ref|`` of the quantity over the
states (floored at its natural scale); 1e-10, and ``max(1e-10, 10 cond(M)
eps)`` for the quantities that solve ``M v = p``. The reference is
Pinocchio's free-flyer model (``floating_base=True``) and, for ``mimic=True``,
its uncoupled model with the coupling matrix ``S`` (``M -> S^T M S``), which is
cross-checked here against Pinocchio's own ``mimic=True`` model on the
algorithms that support it. States on a free base alternate near the origin
and 10 m to 1 km away (:func:`phasescrew.reference.draw_states`).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given, settings

import phasescrew as ps
from phasescrew.reference import PinocchioReference
from phasescrew.reference.metrics import draw_states, natural_floor, relative_errors
from phasescrew.reference.quantities import NAMES, QUANTITIES
from phasescrew.testing.strategies import ALL_JOINT_TYPES, chains

from phasescrew.engine import BACKENDS
from robot_cases import assert_engine_matches

pin = pytest.importorskip("pinocchio")

TOL = 1e-10
EPS = np.finfo(float).eps


@pytest.mark.parametrize("quantity", NAMES)
@pytest.mark.parametrize("backend", BACKENDS)
def test_free_base_robot_matches_pinocchio_free_flyer(floating_case, quantity, backend):
    assert floating_case.chain.joint_names[0] == "root_joint"
    assert_engine_matches(floating_case, quantity, backend)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("quantity", NAMES)
def test_coupled_mimic_robot_matches_pinocchio_with_the_coupling_matrix(mimic_case, quantity, backend):
    assert_engine_matches(mimic_case, quantity, backend)


def _pin_mimic_model(chain):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            return pin.buildModelFromXML(chain.urdf_text, mimic=True)
        except Exception as exc:  # noqa: BLE001 - Pinocchio raises several kinds
            pytest.skip(f"{chain.name}: Pinocchio's mimic=True loader refuses it: {exc}")


def test_coupling_matrix_reference_agrees_with_pinocchio_mimic_model(mimic_case):
    """Pinocchio's own ``mimic=True`` model (crba, rnea, nonLinearEffects, gravity, centroidal momentum,
    Jacobians) against the reference path's uncoupled model with ``S``; 1e-12 of each quantity's scale.

    Not its Coriolis matrix: Pinocchio 4.1's ``computeCoriolisMatrix`` on a ``mimic=True`` model breaks
    both of its identities (``C v = nonLinearEffects - g`` and ``dM/dt = C + C^T``; off by about 1e-2 of
    their scale on panda), see :func:`test_coupled_coriolis_reference_satisfies_its_identities`.
    """
    chain, ref = mimic_case.chain, mimic_case.ref
    if not chain.has_mimic:
        pytest.skip(f"{chain.name}: its <mimic> tags sit on fixed joints: nothing is coupled")
    model = _pin_mimic_model(chain)
    model.gravity.linear = np.asarray(chain.gravity, dtype=float)
    data = model.createData()
    assert model.nv == chain.nv
    perm = np.empty(chain.nv, dtype=int)
    for j, name in enumerate(chain.joint_names):
        if chain.mimic_master[j] < 0:
            perm[chain.v_index[j]] = model.idx_vs[model.getJointId(name)]
    q, v, a = mimic_case.q[:4], mimic_case.v[:4], mimic_case.a[:4]
    values = ref.evaluate(q, v, a, quantities=("mass_matrix", "gravity_torque", "bias_force",
                                               "inverse_dynamics", "space_jacobian", "total_momentum"))
    for b in range(q.shape[0]):
        qm = np.zeros(model.nq)
        for j, name in enumerate(chain.joint_names):
            if chain.mimic_master[j] >= 0:
                continue
            jid = model.getJointId(name)
            iq, x = model.idx_qs[jid], q[b, chain.q_index[j]]
            if model.nqs[jid] == 2:
                qm[iq], qm[iq + 1] = np.cos(x), np.sin(x)
            else:
                qm[iq] = x
        vm, am = np.zeros(model.nv), np.zeros(model.nv)
        vm[perm], am[perm] = v[b], a[b]
        M = np.triu(pin.crba(model, data, qm))
        M = (M + np.triu(M, 1).T)[np.ix_(perm, perm)]
        got = {
            "mass_matrix": M,
            "gravity_torque": pin.computeGeneralizedGravity(model, data, qm)[perm],
            "bias_force": pin.nonLinearEffects(model, data, qm, vm)[perm],
            "inverse_dynamics": pin.rnea(model, data, qm, vm, am)[perm],
        }
        # The mimic model's Jacobian has a column per joint (nvExtended), a mimic's already scaled by its
        # multiplier: J S adds it to its master's.
        J_ext = pin.computeJointJacobians(model, data, qm)[np.r_[3:6, 0:3]]
        J = np.zeros((6, chain.nv))
        for j, name in enumerate(chain.joint_names):
            col = J_ext[:, model.idx_vExtendeds[model.getJointId(name)]]
            m = chain.mimic_master[j]
            if m >= 0:
                J[:, chain.v_index[m]] += col
            else:
                J[:, chain.v_index[j]] += col
        got["space_jacobian"] = J
        h = pin.computeCentroidalMomentum(model, data, qm, vm)
        got["total_momentum"] = np.concatenate([h.angular + np.cross(data.com[0], h.linear), h.linear])
        for k, x in got.items():
            scale = max(1.0, np.abs(values[k]).max())
            assert np.abs(x - values[k][b]).max() <= 1e-12 * scale, f"{chain.name}: {k} at state {b}"


def test_coupled_coriolis_reference_satisfies_its_identities(mimic_case):
    """The reference's ``S^T C_u S``: ``C v = h - g`` (Pinocchio's bias and gravity) and ``dM/dt = C + C^T``
    by central differences of Pinocchio's M along ``q + t v``."""
    chain, ref = mimic_case.chain, mimic_case.ref
    if not chain.has_mimic:
        pytest.skip(f"{chain.name}: its <mimic> tags sit on fixed joints: nothing is coupled")
    q, v = mimic_case.q[:3], mimic_case.v[:3]
    values = ref.evaluate(q, v, quantities=("coriolis_matrix", "bias_force", "gravity_torque"))
    C = values["coriolis_matrix"]
    h = 1e-6
    Mdot = (ref.mass_matrix(q + h * v) - ref.mass_matrix(q - h * v)) / (2 * h)
    scale = np.abs(values["mass_matrix"]).max() * max(1.0, np.abs(v).max()) ** 2
    assert np.abs((C @ v[..., None])[..., 0] - (values["bias_force"] - values["gravity_torque"])).max() <= 1e-12 * scale
    assert np.abs(Mdot - C - np.swapaxes(C, -1, -2)).max() <= 1e-7 * scale


# --------------------------------------------------------------------------- random trees

def _assert_all_quantities(chain):
    """Every quantity on 6 states; the (q, p) ones only where Pinocchio's M is regular (shrunk examples
    line axes up: a massless link between two parallel joints makes M singular)."""
    ref = PinocchioReference(chain)
    s = draw_states(chain, 6, seed=chain.nv)
    try:
        values = ref.evaluate(s["q"], s["v"], s["a"], s["tau"])
    except np.linalg.LinAlgError:
        values = ref.evaluate(s["q"], s["v"], s["a"], s["tau"],
                              quantities=[q.name for q in QUANTITIES if not q.needs_regular_mass])
    M = values["mass_matrix"]
    scale = np.abs(M).max()
    if not chain.has_mimic:                   # a mimic joint's home is its offset, not the URDF's zero
        np.testing.assert_allclose(chain.home_inertias, ref.home_inertias(), rtol=0, atol=1e-12 * max(1, scale))
    inputs = {**s, "p": values["p"]}
    h_tol = max(TOL, 10 * np.linalg.cond(M).max() * EPS)
    for spec in QUANTITIES:
        if spec.name not in values:
            continue
        ours = getattr(ps, spec.name)(chain, *(inputs[a] for a in spec.arguments))
        err, _ = relative_errors(ours, values[spec.name], natural_floor(spec.name, scale))
        tol = h_tol if spec.needs_regular_mass else TOL
        assert err.max() <= tol, f"{spec.name}: {err.max():.2e} > {tol:.1e}\n{chain.urdf_text}"


@settings(max_examples=25, deadline=None)
@given(chains(max_joints=7, joint_types=ALL_JOINT_TYPES, floating_base=None))
def test_random_tree_with_free_root_planar_and_floating_joints_matches_pinocchio(chain):
    _assert_all_quantities(chain)


@settings(max_examples=15, deadline=None)
@given(chains(max_joints=7, joint_types=ALL_JOINT_TYPES, floating_base=None, mimic=True))
def test_random_tree_with_coupled_mimic_joints_matches_pinocchio(chain):
    _assert_all_quantities(chain)


# --------------------------------------------------------------------------- far from the origin

@pytest.mark.parametrize("name", ["solo12", "talos_reduced"])
@pytest.mark.parametrize("distance", [1e3, 1e5])
def test_mass_matrix_of_a_base_1km_and_100km_away_matches_pinocchio_crba(name, distance):
    """Pinocchio's CRBA at the true far state (its local frames do not lose digits), 1e-12 of max|M|."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ps.URDFWarning)
        chain = ps.load_robot(name, floating_base=True)
    ref = PinocchioReference(chain)
    s = draw_states(chain, 4, seed=5)
    q = s["q"].copy()
    direction = np.array([0.6, -0.48, 0.64])
    q[:, 0:3] = distance * direction + q[:, 0:3] * 1e-3
    ours = ps.mass_matrix(chain, q)
    M = np.empty_like(ours)
    for b in range(q.shape[0]):
        Mp = np.triu(pin.crba(ref.model, ref.data, ref.to_pin_q(q[b])))
        M[b] = ref.from_pin_mat(Mp + np.triu(Mp, 1).T)
    assert np.abs(ours - M).max() <= 1e-12 * np.abs(M).max()


def test_integrate_matches_pinocchio_integrate():
    """``q (+) v`` through the exponentials of SE(3) (floating) and SE(2) (planar), Pinocchio's ``integrate``."""
    from phasescrew.model.random_urdf import NumpyDraw, random_urdf
    text = random_urdf(NumpyDraw(np.random.default_rng(4)), 8, joint_types=("revolute", "continuous", "prismatic",
                       "planar", "floating"), massive_root=True)
    chain = ps.load_urdf(text, floating_base=True)
    assert {"planar", "floating", "continuous"} <= set(chain.joint_types)
    ref = PinocchioReference(chain)
    s = draw_states(chain, 5, seed=2)
    ours = ps.integrate(chain, s["q"], 0.7 * s["v"])
    for b in range(5):
        expected = pin.integrate(ref.model, ref.to_pin_q(s["q"][b]), ref.to_pin_v(0.7 * s["v"][b]))
        np.testing.assert_allclose(ref.to_pin_q(ours[b]), expected, rtol=0, atol=1e-12 * max(1, np.abs(expected).max()))


@pytest.mark.parametrize(("name", "options"), [("solo12", {"floating_base": True}), ("ur5", {}),
                                          ("panda", {"mimic": True})])
def test_pinocchio_left_trivialised_derivative_is_dH_dq_plus_the_coadjoint_term(name, options):
    """Pinocchio's ``-1/2 v^T (D M) v + g`` (RNEA derivatives, tangent at q) equals ``dH_dq + ad*_v p``:
    the coadjoint term of the free base only (zero on 1-DoF joints); 1e-12 of its scale."""
    from floating_cases import coadjoint as _coadjoint
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ps.URDFWarning)
        chain = ps.load_robot(name, **options)
    ref = PinocchioReference(chain)
    s = draw_states(chain, 4, seed=1)
    out = ref.evaluate(s["q"], s["v"], quantities=(), extras=("left_dH_dq",))
    p = out["p"]
    ours = ps.dH_dq(chain, s["q"], p) + np.array([_coadjoint(chain, s["v"][b], p[b]) for b in range(4)])
    assert np.abs(ours - out["left_dH_dq"]).max() <= 1e-12 * np.abs(out["left_dH_dq"]).max()
