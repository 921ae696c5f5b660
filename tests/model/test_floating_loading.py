"""Loading free bases, planar and floating joints and mimic joints; linear loading of huge trees."""

from __future__ import annotations

import subprocess
import sys
import textwrap
import warnings

import numpy as np
import pytest

import phasescrew as ps
from phasescrew.errors import InvalidInputError, URDFStructureError, URDFUnsafeError, URDFUnsupportedError
from phasescrew.model import build as build_module
from phasescrew.model import frames as chain_module

LINK = ('<link name="{0}"><inertial><origin xyz="0.1 0 0"/><mass value="1"/>'
        '<inertia ixx="0.1" iyy="0.2" izz="0.3" ixy="0" ixz="0" iyz="0"/></inertial></link>')


def robot(*joints: str, links=("a", "b", "c", "d")) -> str:
    return '<robot name="t">' + "".join(LINK.format(n) for n in links) + "".join(joints) + "</robot>"


def joint(name, jtype, parent, child, extra="") -> str:
    return (f'<joint name="{name}" type="{jtype}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="0 0.2 0" rpy="0.1 0 0"/>{extra}</joint>')


REV = '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>'


def test_floating_base_adds_a_free_root_joint_named_like_pinocchios():
    c = ps.load_urdf(robot(joint("j1", "revolute", "a", "b", REV), joint("j2", "prismatic", "b", "c", REV),
                           links=("a", "b", "c")), floating_base=True)
    assert c.joint_names == ("root_joint", "j1", "j2")
    assert c.joint_types[0] == "floating"
    assert (c.nq, c.nv, c.dof) == (9, 8, 8)
    assert c.joint_nq == (7, 1, 1)
    assert c.joint_nv == (6, 1, 1)
    assert c.q_index == (0, 7, 8)
    assert c.v_index == (0, 6, 7)
    assert c.floating_base
    assert c.link_names[0] == "a"
    assert c.parents == (-1, 0, 1)
    assert c.masses[0] == 1.0                                 # the root link is the free joint's body
    np.testing.assert_array_equal(c.home_screws[:6], np.eye(6))     # unit twists at the world origin
    assert np.isnan(c.lower[:7]).all()
    assert c.lower[7] == -1.0
    np.testing.assert_array_equal(ps.neutral_configuration(c), [0, 0, 0, 0, 0, 0, 1, 0, 0])


def test_robot_without_moving_joints_becomes_a_free_body():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ps.URDFWarning)
        c = ps.load_robot("quadrotor_base", floating_base=True)
    assert c.joint_names == ("root_joint",)
    assert (c.nq, c.nv) == (7, 6)
    assert np.linalg.eigvalsh(ps.mass_matrix(c, ps.neutral_configuration(c))).min() > 0


def test_a_joint_already_named_root_joint_is_refused_with_floating_base():
    text = robot(joint("root_joint", "revolute", "a", "b", REV), links=("a", "b"))
    assert ps.load_urdf(text).joint_names == ("root_joint",)
    with pytest.raises(URDFStructureError, match="root_joint.*already has a joint of that name"):
        ps.load_urdf(text, floating_base=True)


def test_planar_and_floating_joints_inside_the_tree():
    c = ps.load_urdf(robot(joint("p", "planar", "a", "b", '<axis xyz="0 0 1"/>'), joint("f", "floating", "b", "c"),
                           joint("r", "revolute", "c", "d", REV)))
    assert c.joint_types == ("planar", "floating", "revolute")
    assert (c.nq, c.nv, c.n_columns) == (11, 10, 10)
    assert c.q_index == (0, 3, 10)
    assert c.v_index == (0, 3, 9)
    R, p = c.joint_frames[0][:3, :3], c.joint_frames[0][:3, 3]
    np.testing.assert_allclose(c.home_screws[0], np.r_[0, 0, 0, R[:, 0]])        # (0; e_x) of the plane frame
    np.testing.assert_allclose(c.home_screws[2], np.r_[R[:, 2], np.cross(p, R[:, 2])])
    assert c.has_multi_dof_joints
    assert not c.is_one_dof


@pytest.mark.parametrize(('axis', 'warned'), [('<axis xyz="0 0 1"/>', False), ('<axis xyz="0 1 0"/>', True), ("", True)])
def test_a_planar_axis_other_than_z_warns_that_pinocchio_ignores_it(axis, warned):
    text = robot(joint("p", "planar", "a", "b", axis), links=("a", "b"))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        c = ps.load_urdf(text)
    said = [str(w.message) for w in caught if issubclass(w.category, ps.URDFWarning)]
    assert bool(said) == warned, said
    if warned:
        assert "<joint name='p'>" in said[0]
        assert "Pinocchio ignores the axis" in said[0]
        with pytest.raises(ps.URDFError, match="strict mode"):
            ps.load_urdf(text, strict=True)
        normal = (0.0, 1.0, 0.0) if axis else (1.0, 0.0, 0.0)
        np.testing.assert_allclose(c.joint_frames[0][:3, :3] @ [0, 0, 1],
                                   chain_module.rpy_matrix((0.1, 0, 0)) @ normal, atol=1e-15)


def test_plane_frame_is_the_smallest_rotation_taking_z_to_the_axis():
    for n in ([0, 0, 1], [0, 0, -1], [1, 0, 0], [0.6, 0, 0.8], [0.36, -0.48, 0.8]):
        R = chain_module.plane_frame(np.array(n, float) / np.linalg.norm(n))
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-15)
        np.testing.assert_allclose(R[:, 2], np.array(n) / np.linalg.norm(n), atol=1e-15)
        assert np.linalg.det(R) == pytest.approx(1.0)


# --------------------------------------------------------------------------- mimic joints

def test_mimic_true_couples_the_panda_fingers():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        c = ps.load_robot("panda", mimic=True)
    assert not [w for w in caught if "treated as an independent joint" in str(w.message)]
    f1, f2 = c.index("panda_finger_joint1"), c.index("panda_finger_joint2")
    assert (c.nq, c.nv, c.n_joints, c.n_columns) == (8, 8, 9, 9)
    assert c.mimic_master[f2] == f1
    assert c.joint_nq[f2] == 0
    assert c.joint_nv[f2] == 0
    assert c.mimic_multiplier[f2] == 1.0
    assert c.mimic_offset[f2] == 0.0
    with pytest.warns(ps.URDFWarning, match="treated as an independent joint"):
        assert ps.load_robot("panda").nq == 9                # the default stays independent (Pinocchio's)


def test_mimics_of_mimics_compose_and_cycles_are_refused():
    def mim(master, a, b):
        return f'<mimic joint="{master}" multiplier="{a}" offset="{b}"/>'
    text = robot(joint("j1", "revolute", "a", "b", REV), joint("j2", "revolute", "b", "c", REV + mim("j1", 2, 0.5)),
                 joint("j3", "revolute", "c", "d", REV + mim("j2", -3, 0.25)))
    c = ps.load_urdf(text, mimic=True)
    assert c.mimic_master == (-1, 0, 0)
    assert c.nq == 1
    assert c.mimic_multiplier[2] == -6.0
    assert c.mimic_offset[2] == -3 * 0.5 + 0.25
    cycle = robot(joint("j1", "revolute", "a", "b", REV + mim("j2", 1, 0)),
                  joint("j2", "revolute", "b", "c", REV + mim("j1", 1, 0)), links=("a", "b", "c"))
    with pytest.raises(URDFStructureError, match="form a cycle"):
        ps.load_urdf(cycle, mimic=True)
    with pytest.warns(ps.URDFWarning):
        assert ps.load_urdf(cycle).nq == 2                   # independent by default: no cycle to speak of


def test_mimic_of_a_planar_joint_is_unsupported_and_a_fixed_master_leaves_it_independent():
    planar = robot(joint("p", "planar", "a", "b", '<axis xyz="0 0 1"/>'),
                   joint("j", "revolute", "b", "c", REV + '<mimic joint="p"/>'), links=("a", "b", "c"))
    with pytest.raises(URDFUnsupportedError, match="'p' is planar"):
        ps.load_urdf(planar, mimic=True)
    fixed = robot(joint("f", "fixed", "a", "b"), joint("j", "revolute", "b", "c", REV + '<mimic joint="f"/>'),
                  links=("a", "b", "c"))
    with pytest.warns(ps.URDFWarning, match="fixed joint 'f'"):
        assert ps.load_urdf(fixed, mimic=True).nq == 1
    on_fixed = robot(joint("j", "revolute", "a", "b", REV), joint("f", "fixed", "b", "c", '<mimic joint="j"/>'),
                     links=("a", "b", "c"))
    assert ps.load_urdf(on_fixed, mimic=True).mimic_master == (-1,)          # talos: a tag on a fixed joint


def test_load_robot_and_resolve_robot_take_the_options():
    c = ps.load_robot("solo12", floating_base=True)
    assert c.floating_base
    assert c.nq == 19
    from phasescrew.model.registry import resolve_robot
    assert resolve_robot(c, floating_base=True) is c
    with pytest.raises(InvalidInputError, match="fixed base"):
        resolve_robot(ps.load_robot("solo12"), floating_base=True)


# --------------------------------------------------------------------------- linear in the joints

def test_ancestor_queries_walk_the_parent_array():
    from phasescrew.model.random_urdf import NumpyDraw, random_urdf
    c = ps.load_urdf(random_urdf(NumpyDraw(np.random.default_rng(2)), 12, serial=False))
    anc = c.ancestor_mask
    for i in range(c.n_joints):
        assert c.subtree(i) == tuple(np.flatnonzero(anc[i]))
        assert set(c.ancestors(i)) == set(np.flatnonzero(anc[:, i]))
        for k in range(c.n_joints):
            assert c.is_ancestor(i, k) == anc[i, k]
    assert not any(isinstance(v, np.ndarray) and v.ndim == 2 and v.shape[0] == v.shape[1] == c.n_joints
                   for v in vars(c).values())


def test_more_joints_than_the_cap_is_refused_naming_it(monkeypatch):
    monkeypatch.setattr(build_module, "MAX_JOINTS", 2)        # the cap build_chain reads
    with pytest.raises(URDFUnsafeError, match=r"3 joints, over the cap of 2 \(MAX_JOINTS\)"):
        ps.load_urdf(robot(joint("j1", "revolute", "a", "b", REV), joint("j2", "revolute", "b", "c", REV),
                           joint("j3", "revolute", "c", "d", REV)))


_BIG = textwrap.dedent('''
    import resource, sys
    import numpy as np
    import phasescrew as ps
    n, star = int(sys.argv[1]), sys.argv[2] == "star"
    link = ('<link name="l{0}"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0"'
            ' iyz="0"/></inertial></link>')
    joint = ('<joint name="j{0}" type="revolute"><parent link="l{1}"/><child link="l{0}"/><origin xyz="0.01 0 0"/>'
             '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>')
    parts = ['<robot name="big">', '<link name="l0"/>']
    for i in range(1, n + 1):
        parts += [link.format(i), joint.format(i, 0 if star else i - 1)]
    chain = ps.load_urdf("\\n".join(parts + ["</robot>"]))
    g = ps.gravity_torque(chain, np.zeros((2, chain.dof)))
    assert chain.dof == n and g.shape == (2, n) and np.isfinite(g).all()
    print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024)
''')


@pytest.mark.slow
@pytest.mark.parametrize(('n', 'shape'), [(8_000, "serial")])
def test_huge_trees_load_and_compute_gravity_within_2_gib(n, shape, compiled_kernels):
    """Loading and gravity are linear in the joints: peak resident memory of a fresh process under 2 GiB.

    The 40,000-joint star is the memory test of the reliability suite (under a 2 GiB address-space limit, which
    is the stronger claim); this one keeps the deep serial chain."""
    out = subprocess.run([sys.executable, "-c", _BIG, str(n), shape], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    peak = int(out.stdout.split()[-1])
    assert peak < 2 * 2**30, f"peak resident memory {peak / 2**20:.0f} MiB"
