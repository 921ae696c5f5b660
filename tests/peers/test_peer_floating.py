"""The peers on a free base (``floating_base=True``): each adapter's change of coordinates, against Pinocchio's
free-flyer model, and what each peer does differently, with the evidence.

Robots: ``data/free_tree.urdf`` (a small random tree whose root carries an offset, rotated inertial and a
welded link: it exercises every part of the conversion, PyBullet's inertial base frame included) and solo12.
States: :func:`phasescrew.reference.draw_states` (uniform quaternions; the odd states 10 m to 1 km from the
origin), four per robot. The write-up is ``/work/notes/readme_peers_floating.md``.
"""

from __future__ import annotations

import functools
import warnings

import numpy as np
import pytest

import phasescrew as ps
from peer_cases import DATA, TOLERANCE, adapter, relative_error, require_version
from phasescrew.peers import PeerUnsupported
from phasescrew.peers._floating import adjoint, matrix_quaternion
from phasescrew.reference import PinocchioReference
from phasescrew.reference.metrics import draw_states

STATES = 4
SEED = 7
QUANTITIES = ("mass_matrix", "gravity_torque", "bias_force", "inverse_dynamics", "forward_dynamics",
              "kinetic_energy", "potential_energy", "space_jacobian", "coriolis_matrix")
ARGS = {"mass_matrix": "q", "gravity_torque": "q", "bias_force": "qv", "inverse_dynamics": "qva",
        "forward_dynamics": "qvt", "kinetic_energy": "qv", "potential_energy": "q", "space_jacobian": "q",
        "coriolis_matrix": "qv"}
DYNAMICS = ("mass_matrix", "gravity_torque", "bias_force", "inverse_dynamics", "forward_dynamics")

#: per peer, the quantities that agree with Pinocchio's free-flyer model on the free tree
AGREES = {
    "drake": DYNAMICS + ("kinetic_energy", "potential_energy", "space_jacobian"),
    "mujoco": DYNAMICS + ("kinetic_energy", "potential_energy", "space_jacobian"),
    "idyntree": DYNAMICS + ("space_jacobian",),
    "adam": DYNAMICS + ("space_jacobian",),
    "pybullet": ("mass_matrix",),
}


def _load(robot: str, **options):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if robot.endswith(".urdf"):
            return ps.load_urdf(DATA / robot, floating_base=True, **options)
        return ps.load_robot(robot, floating_base=True, **options)


@functools.lru_cache(maxsize=None)
def case(robot: str):
    """``(chain, states, Pinocchio's free-flyer values)``, once per session."""
    chain = _load(robot)
    st = draw_states(chain, STATES, SEED)
    st = {"q": st["q"], "v": st["v"], "a": st["a"], "t": st["tau"]}
    ref = PinocchioReference(chain).evaluate(st["q"], st["v"], st["a"], st["t"], quantities=list(QUANTITIES))
    return chain, st, ref


@pytest.fixture(scope="module")
def floating():
    """``floating(peer, robot) -> (adapter, state)``, prepared once per module."""
    cache: dict = {}

    def get(peer: str, robot: str):
        if (peer, robot) not in cache:
            module = adapter(peer)
            cache[peer, robot] = (module, module.prepare(case(robot)[0]))
        return cache[peer, robot]
    return get


def _call(module, state, quantity, st):
    return np.asarray(getattr(module, quantity)(state, *(st[c] for c in ARGS[quantity])))


@pytest.mark.parametrize(("peer", "quantity"), [(p, k) for p, ks in AGREES.items() for k in ks])
def test_free_base_adapter_agrees_with_pinocchio_free_flyer_on_the_free_tree(floating, peer, quantity):
    module, state = floating(peer, "free_tree.urdf")
    chain, st, ref = case("free_tree.urdf")
    out = _call(module, state, quantity, st)
    assert out.shape == ref[quantity].shape
    err = relative_error(out, ref[quantity])
    assert err <= TOLERANCE, f"{peer} {quantity} on the free tree: {err:.3e}"


@pytest.mark.parametrize("peer", ["drake", "mujoco"])
def test_drake_and_mujoco_agree_on_solo12_free_base(floating, peer):
    module, state = floating(peer, "solo12")
    chain, st, ref = case("solo12")
    assert chain.nq == 19
    assert chain.nv == 18
    for quantity in DYNAMICS:
        err = relative_error(_call(module, state, quantity, st), ref[quantity])
        assert err <= TOLERANCE, f"{peer} {quantity} on solo12: {err:.3e}"


def test_pybullet_jacobian_on_a_free_base_agrees_to_single_precision(floating):
    # getLinkState's float32 link poses enter the Jacobian's reference point, as on a fixed base
    module, state = floating("pybullet", "free_tree.urdf")
    chain, st, ref = case("free_tree.urdf")
    assert relative_error(_call(module, state, "space_jacobian", st), ref["space_jacobian"]) <= 1e-6


# --------------------------------------------------------------------------- PyBullet 3.2.7

def _identity_base(state, q):
    """``q`` with the root pose that puts PyBullet's base (inertial) frame at the world's identity."""
    q = np.array(q, dtype=float)
    R0, p0 = state.base.offset[:3, :3], state.base.offset[:3, 3]
    q[:, 3:7] = matrix_quaternion(R0.T)
    q[:, :3] = -(R0.T @ p0)
    return q


def test_pybullet_free_base_agrees_when_its_base_frame_is_at_the_identity(floating):
    module, state = floating("pybullet", "free_tree.urdf")
    chain, st, _ = case("free_tree.urdf")
    st = dict(st, q=_identity_base(state, st["q"]))
    ref = PinocchioReference(chain).evaluate(st["q"], st["v"], st["a"], st["t"], quantities=list(DYNAMICS))
    for quantity in DYNAMICS:
        assert relative_error(_call(module, state, quantity, st), ref[quantity]) <= 1e-12, quantity


def _rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def _zyx(R):
    """Euler angles ``(yaw, pitch, roll)`` with ``R = Rz(yaw) Ry(pitch) Rx(roll)`` (away from pitch = +-pi/2)."""
    return np.arctan2(R[1, 0], R[0, 0]), -np.arcsin(R[2, 0]), np.arctan2(R[2, 1], R[2, 2])


def _as_pybullet_reads_it(state, q, v, a):
    """Our state as PyBullet's floating-base inverse dynamics reads what the adapter passes.

    1. PyBullet turns the quaternion into ``getEulerZYX`` angles (``R = Rz Ry Rx``), but
       ``btInverseDynamics``' floating joint composes them as ``Rx(roll) Ry(pitch) Rz(yaw)``;
    2. its root body's velocity is the velocity it is given rotated by that orientation,
       ``R v`` (``m_body_vel = m_parent_vel_rel``), while the acceleration it is given is read in the
       base frame (``m_body_acc = m_body_T_parent * m_parent_acc_rel``), as the classical acceleration.
    """
    base = state.base.at(q)
    yaw, pitch, roll = _zyx(base.RF)
    R_read = _rx(roll) @ _ry(pitch) @ _rz(yaw)
    X, R0, p0 = base.X, base.offset[:3, :3], base.offset[:3, 3]
    w, v_lin = np.split(X @ v[:6], 2)
    w_dot, v_dot = np.split(X @ a[:6], 2)
    v_read = R_read @ v_lin
    a_read = v_dot + np.cross(w, v_lin) - np.cross(w, v_read)       # classical acceleration, then spatial
    q2, v2, a2 = q.copy(), v.copy(), a.copy()
    R_root = R_read @ R0.T
    q2[3:7] = matrix_quaternion(R_root)
    q2[:3] = base.pF - R_root @ p0
    v2[:6] = np.linalg.solve(X, np.r_[w, v_read])
    a2[:6] = np.linalg.solve(X, np.r_[w_dot, a_read])
    return q2, v2, a2


def test_pybullet_floating_inverse_dynamics_composes_the_euler_angles_in_the_wrong_order():
    require_version("pybullet", "3.2.7")
    pb = adapter("pybullet")
    chain, st, ref = case("free_tree.urdf")
    state = pb.prepare(chain)
    q, v, a = st["q"], st["v"], st["a"]
    read = [_as_pybullet_reads_it(state, q[b], v[b], a[b]) for b in range(len(q))]
    Q, V, A = (np.array(x) for x in zip(*read))
    pin = PinocchioReference(chain)
    as_read = pin.evaluate(Q, V, A, A, quantities=["inverse_dynamics", "gravity_torque"])
    ours_id, ours_g = pb.inverse_dynamics(state, q, v, a), pb.gravity_torque(state, q)
    assert relative_error(ours_id, as_read["inverse_dynamics"]) <= 1e-12
    assert relative_error(ours_g, as_read["gravity_torque"]) <= 1e-12        # the orientation alone
    assert relative_error(ours_id, ref["inverse_dynamics"]) >= 1e-2
    assert relative_error(ours_g, ref["gravity_torque"]) >= 1e-2
    # the two orders agree for a rotation about one axis: the error comes from composing different ones
    R = _rz(0.4) @ _ry(-0.3) @ _rx(1.1)
    assert np.abs(R - _rx(1.1) @ _ry(-0.3) @ _rz(0.4)).max() > 0.1


def test_pybullet_cannot_float_a_root_link_without_mass():
    module = adapter("pybullet")
    with pytest.raises(PeerUnsupported, match="zero mass static"):
        module.prepare(_load_robot_free("ur5"))          # ur5's root link 'world' has no inertial


# --------------------------------------------------------------------------- iDynTree 15.1.0

def test_idyntree_free_base_coriolis_matrix_is_not_pinocchios_and_breaks_mdot_identity(floating):
    # C nu = h - g holds, but C + C^T (= its own massMatrixDerivative output) is not the time derivative of its
    # mass matrix in the base rows and columns; its joint block is right.
    require_version("idyntree", "15.1.0")
    module, state = floating("idyntree", "free_tree.urdf")
    chain, st, ref = case("free_tree.urdf")
    q, v = st["q"][:2], st["v"][:2]
    C = module.coriolis_matrix(state, q, v)
    h, g = module.bias_force(state, q, v), module.gravity_torque(state, q)
    assert relative_error(np.einsum("bij,bj->bi", C, v), h - g) <= 1e-12
    assert relative_error(C, ref["coriolis_matrix"][:2]) >= 1e-2
    eps = 1e-6
    for b in range(2):
        Mp = module.mass_matrix(state, ps.integrate(chain, q[b], eps * v[b])[None])[0]
        Mm = module.mass_matrix(state, ps.integrate(chain, q[b], -eps * v[b])[None])[0]
        Mdot = (Mp - Mm) / (2 * eps)
        off = np.abs(C[b] + C[b].T - Mdot)
        assert off[:6].max() >= 1e-2 * np.abs(Mdot).max()                # base rows: not dM/dt
        assert off[6:, 6:].max() <= 1e-7 * np.abs(Mdot).max()            # joint block: dM/dt (finite differences)
        Cp = ref["coriolis_matrix"][b]
        assert np.abs(Cp + Cp.T - Mdot).max() <= 1e-7 * np.abs(Mdot).max()    # Pinocchio's: dM/dt


# --------------------------------------------------------------------------- Drake 1.51.1

def _water_sphere(mass: float) -> float:
    """The principal moment of a solid sphere of density 1000 kg/m^3 and the given mass, ``2/5 m r^2``."""
    r = (3.0 * mass / (4.0 * np.pi * 1000.0)) ** (1.0 / 3.0)
    return 0.4 * mass * r * r


def test_drake_replaces_an_invalid_rotational_inertia_by_a_sphere_of_water():
    # Drake warns that the inertia "did not pass the test CouldBePhysicallyValid()" and uses a solid sphere of the
    # link's mass and density 1000 kg/m^3 about the same centre of mass. On a free base this reaches the root's
    # inertia, which a fixed base never sees (go1, hyq, b1 carry rank-one 1e-6 placeholders there).
    require_version("drake", "1.51.1")
    drake = adapter("drake")
    path = DATA / "invalid_inertias.urdf"
    text = path.read_text()
    chain = _load("invalid_inertias.urdf")
    q = draw_states(chain, STATES, SEED)["q"]
    state = drake.prepare(chain)
    body, arm = _water_sphere(2.0), _water_sphere(1.0)
    spheres = text.replace('ixx="0.1" ixy="0.1" ixz="0.1" iyy="0.1" iyz="0.1" izz="0.1"',
                           f'ixx="{body!r}" ixy="0" ixz="0" iyy="{body!r}" iyz="0" izz="{body!r}"')
    spheres = spheres.replace('ixx="0.01" ixy="0" ixz="0" iyy="0.08" iyz="0" izz="0.02"',
                              f'ixx="{arm!r}" ixy="0" ixz="0" iyy="{arm!r}" iyz="0" izz="{arm!r}"')
    assert spheres.count("izz=") == 2
    assert spheres != text
    M = drake.mass_matrix(state, q)
    as_written = PinocchioReference(chain).mass_matrix(q)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")                      # the loader's note on the inertias
        as_drake_reads_it = PinocchioReference(ps.load_urdf(spheres, floating_base=True)).mass_matrix(q)
    assert relative_error(M, as_drake_reads_it) <= 1e-12
    assert relative_error(M, as_written) >= 1e-2


# --------------------------------------------------------------------------- what the adapters refuse

def _load_robot_free(name: str, **options):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return ps.load_robot(name, floating_base=True, **options)


def test_drake_cannot_float_a_root_link_named_world():
    module = adapter("drake")
    with pytest.raises(PeerUnsupported, match="world body"):
        module.prepare(_load_robot_free("ur5"))


@pytest.mark.parametrize("peer", ["rtb", "urdf2casadi", "modern_robotics"])
def test_peers_without_floating_base_dynamics_skip_a_free_base(peer):
    module = adapter(peer)
    with pytest.raises(PeerUnsupported, match="no floating-base dynamics"):
        module.prepare(case("free_tree.urdf")[0])


@pytest.mark.parametrize("peer", ["drake", "mujoco", "pybullet", "idyntree", "adam", "rtb", "urdf2casadi",
                                  "modern_robotics"])
def test_every_adapter_skips_mimic_coupled_joints(peer):
    module = adapter(peer)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        chain = ps.load_robot("panda", mimic=True)
    with pytest.raises(PeerUnsupported, match="coupled coordinates") as info:
        module.prepare(chain)
    assert "panda_finger_joint2" in info.value.reason


def _vee(W):
    return np.array([W[2, 1], W[0, 2], W[1, 0]])


@pytest.mark.parametrize(("components", "classical"), [(("w_world", "v_world"), False), (("v_world", "w_body"), False),
                                                  (("v_body", "w_body"), False), (("w_body", "v_body"), True)])
def test_free_base_velocity_map_is_the_derivative_of_the_peer_frame_pose(components, classical):
    """``nu_b = B v_b`` are the velocity components of the peer's base frame (finite differences of its pose
    along ``q (+) t v``), and ``T' v`` is the derivative of ``B v`` at fixed ``v`` (plus ``w x v`` when classical)."""
    from phasescrew.peers._floating import FreeBase, quaternion_matrix
    chain = case("free_tree.urdf")[0]
    rng = np.random.default_rng(3)
    offset = np.eye(4)
    offset[:3, :3] = quaternion_matrix(rng.standard_normal(4))
    offset[:3, 3] = rng.uniform(-0.5, 0.5, 3)
    n = chain.nv
    base = FreeBase(chain, components, range(6), range(6, n), n, offset=offset, classical=classical)
    q, v = case("free_tree.urdf")[1]["q"][1], case("free_tree.urdf")[1]["v"][1]
    eps = 1e-6
    poses = [base.at(ps.integrate(chain, q, s * eps * v)).pose_F() for s in (-1, 1)]
    dH = (poses[1] - poses[0]) / (2 * eps)
    H = base.at(q).pose_F()
    R = H[:3, :3]
    expect = {"w_world": _vee(dH[:3, :3] @ R.T), "w_body": _vee(R.T @ dH[:3, :3]),
              "v_world": dH[:3, 3], "v_body": R.T @ dH[:3, 3]}
    nu = base.velocity(v)
    for k, c in enumerate(components):
        assert np.abs(nu[3 * k:3 * k + 3] - expect[c]).max() <= 1e-8 * max(1.0, np.abs(v).max()), c
    Bv = [base.at(ps.integrate(chain, q, s * eps * v)).velocity(v)[:6] for s in (-1, 1)]
    rate = (Bv[1] - Bv[0]) / (2 * eps)
    if classical:
        w_F, v_F = np.split(base.at(q).X @ v[:6], 2)
        rate[3:] += np.cross(w_F, v_F)
    assert np.abs(base.at(q).rate(v)[:6] - rate).max() <= 1e-7 * max(1.0, np.abs(v).max() ** 2)
    # and the inverse maps: T^-1 (T a + T' v - T' v) = a, T^T (T^-T tau) = tau
    a, tau = rng.standard_normal(n), rng.standard_normal(n)
    assert np.abs(base.from_acceleration(v, base.acceleration(v, a)) - a).max() <= 1e-12
    assert np.abs(base.force(base.force_to_peer(tau)) - tau).max() <= 1e-12
    assert np.allclose(adjoint(np.linalg.inv(offset)) @ adjoint(offset), np.eye(6), atol=1e-12)
