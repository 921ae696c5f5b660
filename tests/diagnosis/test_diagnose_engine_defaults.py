"""The diagnosis names the model defaults of the learning-era engines: a free base added, a joint damping (or a
default armature on every joint), a fixed body fused with a wrongly rotated inertia, the free base's velocity
representation.

Every faulty implementation is written here, independently of the diagnosis: Pinocchio's values on a free-flyer
model of a fixed arm (``pinocchio`` directly), the engine's outputs with a damping term, a URDF whose fixed body's
inertia is rotated by hand, Pinocchio's values (through the reference layer) mapped by a velocity transform that
Pinocchio's ``SE3.actInv`` builds. The expected answer is the injected fault's catalogue id; the same robot with a
correct implementation gets no finding.
"""

from __future__ import annotations

import types
import warnings

import numpy as np
import pinocchio as pin
import pytest

import phasescrew as ps
from phasescrew import engine
from phasescrew.diagnosis import REGISTRY
from phasescrew.model.random_urdf import NumpyDraw, random_urdf
from phasescrew.reference import PinocchioReference

SAMPLES = 8


def _load(text: str, **kw) -> ps.Chain:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return ps.load_urdf(text, **kw)


@pytest.fixture(scope="module")
def arm():
    return _load(random_urdf(NumpyDraw(np.random.default_rng(31)), 3, serial=True, joint_types=("revolute",)))


def test_the_four_hypotheses_are_registered_with_what_they_change():
    for h in ("floating_base", "damping", "fused_inertia", "velocity_representation"):
        assert REGISTRY[h].description
        assert REGISTRY[h].effects
    assert REGISTRY["damping"].effects == {"forward_dynamics", "inverse_dynamics", "bias_force"}


# ----------------------------------------------------------------------------------------------- a free base added

@pytest.fixture(scope="module")
def heavy_root():
    """A fixed arm whose root link has a mass (floated, a massless root would make M singular)."""
    return _load(random_urdf(NumpyDraw(np.random.default_rng(31)), 3, serial=True, joint_types=("revolute",),
                             massive_root=True))


def _free_flyer_impl(chain):
    """Pinocchio's free-flyer model of the fixed arm (base first), the base at the identity pose, at rest."""
    model = pin.buildModelFromXML(chain.urdf_text, pin.JointModelFreeFlyer())
    model.gravity.linear = np.asarray(chain.gravity, dtype=float)
    data = model.createData()
    assert [model.names[i] for i in range(2, model.njoints)] == list(chain.joint_names)
    base_q = np.array([0, 0, 0, 0, 0, 0, 1.0])
    z = np.zeros(6)

    def each(fn):
        return lambda c, *xs: np.stack([fn(*row) for row in zip(*xs)])

    def M(q):
        Mf = pin.crba(model, data, np.r_[base_q, q])
        return np.triu(Mf) + np.triu(Mf, 1).T

    return types.SimpleNamespace(
        mass_matrix=each(M),
        gravity_torque=each(lambda q: pin.computeGeneralizedGravity(model, data, np.r_[base_q, q]).copy()),
        inverse_dynamics=each(lambda q, v, a: pin.rnea(model, data, np.r_[base_q, q], np.r_[z, v], np.r_[z, a]).copy()),
        forward_dynamics=each(lambda q, v, t: pin.aba(model, data, np.r_[base_q, q], np.r_[z, v], np.r_[z, t]).copy()))


def test_a_free_base_added_is_compared_on_its_fixed_base_block_and_named(heavy_root):
    arm = heavy_root
    impl = _free_flyer_impl(arm)
    rep = ps.validate(arm, implementation=impl, samples=SAMPLES, diagnose=False)
    for k in ("mass_matrix", "gravity_torque", "inverse_dynamics"):
        r = rep.quantities[k]
        assert r.status.value == "failed"
        assert "adds 6 free-base coordinates" in r.reason
        assert r.max_rel_error < 1e-12
        assert not r.agrees_at_precision
    assert rep.quantities["forward_dynamics"].max_rel_error > 1e-3       # the base is free to move there
    d = ps.diagnose(arm, impl, samples=SAMPLES)
    for k in ("mass_matrix", "gravity_torque", "inverse_dynamics", "forward_dynamics"):
        top = d.top(k)
        assert top["hypothesis"] == "floating_base", (k, top)
        assert top["explains"], (k, top)
    assert f"{arm.dof + 6} velocity coordinates" in d.top("mass_matrix")["evidence"]


def test_outputs_of_mixed_shapes_stay_shape_errors(arm):
    impl = _free_flyer_impl(arm)
    impl.gravity_torque = engine.gravity_torque
    rep = ps.validate(arm, implementation=impl, samples=SAMPLES, quantities=("mass_matrix", "gravity_torque"),
                      diagnose=False)
    assert rep.quantities["mass_matrix"].status.value == "error"
    assert "returned shape" in rep.quantities["mass_matrix"].reason


def test_a_correct_implementation_gets_no_diagnosis(arm):
    assert not ps.diagnose(arm, engine, samples=SAMPLES).findings


# ----------------------------------------------------------------------------------------------- damping, armature

def _damped(chain, d, in_inverse):
    d = np.asarray(d, dtype=float)

    def fd(c, q, v, tau):
        M = engine.mass_matrix(c, q)
        return engine.forward_dynamics(c, q, v, tau) - np.linalg.solve(M, (d * v)[..., None])[..., 0]

    def tau(c, q, v, a):
        return engine.inverse_dynamics(c, q, v, a) + (d * v if in_inverse else 0.0)
    return types.SimpleNamespace(mass_matrix=engine.mass_matrix, inverse_dynamics=tau, forward_dynamics=fd)


def test_a_damping_in_the_forward_dynamics_is_fitted_and_named(arm):
    d = ps.diagnose(arm, _damped(arm, [0.3, 0.05, 0.2], False), samples=SAMPLES)
    top = d.top("forward_dynamics")
    assert top["hypothesis"] == "damping"
    assert top["explains"]
    assert "forward dynamics only" in top["evidence"]
    assert all(f"{x:.4g}" in top["evidence"] for x in (0.3, 0.05, 0.2))
    assert "inverse_dynamics" not in d.findings


def test_a_default_damping_in_both_dynamics_is_one_value_at_every_joint(arm):
    d = ps.diagnose(arm, _damped(arm, [0.1] * arm.dof, True), samples=SAMPLES)
    for k in ("forward_dynamics", "inverse_dynamics"):
        top = d.top(k)
        assert top["hypothesis"] == "damping", (k, top)
        assert top["explains"], (k, top)
        assert "one value, 0.1 N m s/rad, at every joint" in top["evidence"]


def test_a_negative_damping_never_explains(arm):
    top = ps.diagnose(arm, _damped(arm, [0.0, -0.2, 0.0], False), samples=SAMPLES).top("forward_dynamics")
    assert top["hypothesis"] == "unexplained"


def test_a_default_armature_on_every_joint_is_one_value(arm):
    impl = types.SimpleNamespace(mass_matrix=lambda c, q: engine.mass_matrix(c, q) + 0.1 * np.eye(arm.dof),
                                 gravity_torque=engine.gravity_torque)
    top = ps.diagnose(arm, impl, samples=SAMPLES).top("mass_matrix")
    assert top["hypothesis"] == "armature"
    assert top["explains"]
    assert "one value, 0.1, at every joint" in top["evidence"]


def test_a_combination_is_listed_only_for_the_quantities_each_of_its_parts_can_change(arm):
    """M off by a change no hypothesis makes, FD by a damping: M's closest entries never hold a combination with a
    part that cannot change M (gravity, damping), which would leave M as its other parts do."""
    D = np.array([0.3, 0.05, 0.2])
    E = np.zeros((3, 3))
    E[0, 0], E[1, 2], E[2, 1] = 0.05, 0.02, 0.02

    def fd(c, q, v, tau):
        M = engine.mass_matrix(c, q)
        return engine.forward_dynamics(c, q, v, tau) - np.linalg.solve(M, (D * v)[..., None])[..., 0]
    impl = types.SimpleNamespace(mass_matrix=lambda c, q: engine.mass_matrix(c, q) + E, forward_dynamics=fd)
    d = ps.diagnose(arm, impl, samples=SAMPLES)
    assert d.top("forward_dynamics")["hypothesis"] == "damping"
    listed = [e["hypothesis"] for e in d.findings["mass_matrix"][1:]]
    assert listed                                                   # closest entries, the first says unexplained
    for h in listed:
        assert all("mass_matrix" in REGISTRY[part].effects for part in h.split("+")), h


# ----------------------------------------------------------------------------------------------- a fused fixed body

RPY = (0.4, -0.7, 1.1)
INERTIA = np.array([[0.02, 0.001, 0.0], [0.001, 0.05, 0.002], [0.0, 0.002, 0.03]])


def _rpy(r, p, y):
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def _tool_urdf(I):
    i = {"ixx": I[0, 0], "ixy": I[0, 1], "ixz": I[0, 2], "iyy": I[1, 1], "iyz": I[1, 2], "izz": I[2, 2]}
    inertia = " ".join(f'{k}="{float(v)!r}"' for k, v in i.items())
    return f"""<robot name="fused">
  <link name="base"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.1"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <link name="l1"><inertial><origin xyz="0.1 0 0"/><mass value="1"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.015"/></inertial></link>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.3 0 0"/>
    <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <link name="l2"><inertial><origin xyz="0.15 0 0"/><mass value="0.8"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.005"/></inertial></link>
  <joint name="mount" type="fixed"><parent link="l2"/><child link="tool"/>
    <origin xyz="0.3 0 0" rpy="{RPY[0]} {RPY[1]} {RPY[2]}"/></joint>
  <link name="tool"><inertial><origin xyz="0.05 0.02 0"/><mass value="1.5"/><inertia {inertia}/></inertial></link>
</robot>"""


def test_a_fixed_body_fused_with_the_symmetric_part_of_R_I_is_named():
    chain = _load(_tool_urdf(INERTIA))
    R = _rpy(*RPY)
    wrong = 0.5 * (R @ INERTIA + (R @ INERTIA).T)        # what the importer puts in l2's frame
    faulty = _load(_tool_urdf(R.T @ wrong @ R))           # ... written in the tool's own frame
    impl = types.SimpleNamespace(mass_matrix=lambda c, q: engine.mass_matrix(faulty, q),
                                 gravity_torque=lambda c, q: engine.gravity_torque(faulty, q))
    d = ps.diagnose(chain, impl, samples=SAMPLES)
    top = d.top("mass_matrix")
    assert top["hypothesis"] == "fused_inertia"
    assert top["explains"]
    assert top["target"] == "tool"
    assert "symmetric part of R I" in top["evidence"]
    assert not ps.diagnose(chain, engine, samples=SAMPLES).findings


# ----------------------------------------------------------------------------------------------- base velocity

@pytest.fixture(scope="module")
def free():
    return _load(random_urdf(NumpyDraw(np.random.default_rng(32)), 3, serial=True, joint_types=("revolute",),
                             massive_root=True), floating_base=True)


def _body_from(representation, q7):
    """``T`` with ``v_body = T nu`` (angular first), built from Pinocchio's SE3 of the base pose."""
    oMb = pin.XYZQUATToSE3(q7)
    T = np.zeros((6, 6))
    for c in range(6):
        e = np.zeros(6)
        e[c] = 1.0
        w, lin = e[:3], e[3:]
        if representation == "inertial":
            m = oMb.actInv(pin.Motion(lin, w))            # a world twist seen in the body
        else:                                             # mixed: (w_world, dp/dt) rotated into the body
            m = pin.Motion(oMb.rotation.T @ lin, oMb.rotation.T @ w)
        T[:, c] = np.r_[m.angular, m.linear]
    return T


@pytest.mark.parametrize("representation", ["mixed", "inertial"])
def test_a_free_base_in_another_velocity_representation_is_named(free, representation):
    ref = PinocchioReference(free)

    def full(q):
        out = []
        for row in q:
            T = np.eye(free.dof)
            T[:6, :6] = _body_from(representation, row[:7])
            out.append(T)
        return np.stack(out)

    def M(c, q):
        T = full(q)
        return np.swapaxes(T, -1, -2) @ ref.evaluate(q, quantities=("mass_matrix",))["mass_matrix"] @ T

    def g(c, q):
        T = full(q)
        return (np.swapaxes(T, -1, -2) @ ref.evaluate(q, quantities=("gravity_torque",))["gravity_torque"][..., None])[..., 0]

    d = ps.diagnose(free, types.SimpleNamespace(mass_matrix=M, gravity_torque=g), samples=SAMPLES)
    for k in ("mass_matrix", "gravity_torque"):
        top = d.top(k)
        assert top["hypothesis"] == "velocity_representation", (k, top)
        assert top["explains"], (k, top)
        assert f"{representation} representation" in top["evidence"]
    assert not ps.diagnose(free, engine, samples=SAMPLES).findings
