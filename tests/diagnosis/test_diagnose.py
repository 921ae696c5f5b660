"""``phasescrew.diagnose``: a fault injected into phasescrew's engine is named, with its target, first.

Every fault below is written here, independently of the diagnosis code: a
changed URDF given to the engine (the edit made with ElementTree in this
file: an axis negated, an inertial rotation dropped, a body re-hung, ...)
or the engine's outputs transformed (``D M D``, ``M + A``, ``E_p + c``, a
permutation, float32 rounding). The expected answer is the fault that was
injected -- its catalogue id and the joint or link it was put on -- never a
number computed by the code under test. Robots: seeded random serial chains
and trees of the one generator (:mod:`phasescrew.model.random_urdf`), and a
small tree with fixed bodies between, beside and below its joints.
"""

from __future__ import annotations

import functools
import math
import types
import warnings
from xml.etree import ElementTree as ET

import numpy as np
import pytest

import phasescrew as ps
from phasescrew import engine
from phasescrew.diagnosis import HYPOTHESES, UNEXPLAINED
from phasescrew.model.random_urdf import NumpyDraw, random_urdf
from phasescrew.reference.quantities import BY_NAME, NAMES

SAMPLES = 12

WELDED = """<robot name="welded">
  <link name="base"/>
  <joint name="w_base" type="fixed"><parent link="base"/><child link="pedestal"/>
    <origin xyz="0.1 0 0.3" rpy="0 0 0"/></joint>
  <link name="pedestal"><inertial><origin xyz="0 0 0.05"/><mass value="2"/>
    <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.04"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="pedestal"/><child link="arm"/>
    <origin xyz="0 0 0.2" rpy="0.3 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <link name="arm"><inertial><origin xyz="0.25 0.01 0" rpy="0.2 0.1 0"/><mass value="1.5"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.06"/></inertial></link>
  <joint name="w_mid" type="fixed"><parent link="arm"/><child link="mid"/>
    <origin xyz="0.5 0 0.05" rpy="0 0.4 0"/></joint>
  <link name="mid"><inertial><origin xyz="0.1 0 0.02"/><mass value="0.7"/>
    <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.006" iyz="0" izz="0.005"/></inertial></link>
  <joint name="j2" type="revolute"><parent link="mid"/><child link="fore"/>
    <origin xyz="0.2 0 0" rpy="0 0 0.5"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <link name="fore"><inertial><origin xyz="0.2 0 0.01" rpy="0 0 0.3"/><mass value="1.1"/>
    <inertia ixx="0.003" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.021"/></inertial></link>
  <joint name="w_a" type="fixed"><parent link="fore"/><child link="toolA"/><origin xyz="0.4 0.05 0"/></joint>
  <link name="toolA"><inertial><origin xyz="0.03 0 0"/><mass value="0.3"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/></inertial></link>
  <joint name="w_a_tip" type="fixed"><parent link="toolA"/><child link="toolA_tip"/><origin xyz="0.1 0 0.02"/></joint>
  <link name="toolA_tip"><inertial><origin xyz="0.01 0 0"/><mass value="0.2"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <joint name="w_b" type="fixed"><parent link="fore"/><child link="toolB"/><origin xyz="0.4 -0.05 0.03"/></joint>
  <link name="toolB"><inertial><origin xyz="0.02 0.01 0"/><mass value="0.4"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.003"/></inertial></link>
  <joint name="w_flange" type="fixed"><parent link="fore"/><child link="flange"/><origin xyz="0.3 0 -0.05"/></joint>
  <link name="flange"/>
  <joint name="j3" type="revolute"><parent link="fore"/><child link="finger"/>
    <origin xyz="0.35 0 0.04" rpy="0 0.2 0"/><axis xyz="1 0 0"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <link name="finger"><inertial><origin xyz="0.05 0 0"/><mass value="0.25"/>
    <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0009" iyz="0" izz="0.001"/></inertial></link>
</robot>
"""


def _robot(seed: int, n: int, serial: bool) -> str:
    return random_urdf(NumpyDraw(np.random.default_rng(seed)), n, serial=serial, fixed_joints=1, name=f"r{seed}")


ROBOTS = {"serial": _robot(11, 5, True), "tree": _robot(12, 6, False), "welded": WELDED}


def _load(text: str, gravity=(0.0, 0.0, -9.81)) -> ps.Chain:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return ps.load_urdf(text, gravity=gravity)


@functools.lru_cache(maxsize=None)
def chain_of(robot: str) -> ps.Chain:
    return _load(ROBOTS[robot])


# --------------------------------------------------------------------------- faults, written here

def _find(root, tag: str, name: str):
    return next(el for el in root if el.tag == tag and el.get("name") == name)


def _nums(s: str | None) -> np.ndarray:
    return np.array([float(x) for x in (s or "0 0 0").split()])


def _fmt(xs) -> str:
    return " ".join(repr(float(x)) for x in xs)


def _rot(rpy) -> np.ndarray:
    r, p, y = rpy
    rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
    return rx, ry, rz


def _inertia(link_el) -> np.ndarray:
    i = link_el.find("inertial/inertia").attrib
    return np.array([[float(i["ixx"]), float(i["ixy"]), float(i["ixz"])],
                     [float(i["ixy"]), float(i["iyy"]), float(i["iyz"])],
                     [float(i["ixz"]), float(i["iyz"]), float(i["izz"])]])


def _write_inertia(link_el, I, rpy=(0, 0, 0)) -> None:
    link_el.find("inertial/origin").set("rpy", _fmt(rpy))
    el = link_el.find("inertial/inertia")
    for k, (a, b) in {"ixx": (0, 0), "ixy": (0, 1), "ixz": (0, 2), "iyy": (1, 1), "iyz": (1, 2), "izz": (2, 2)}.items():
        el.set(k, repr(float(I[a, b])))


def _doubtful() -> str:
    """A random tree whose ``link2`` breaks the triangle inequality (principal moments 0.01, 0.02, 0.3, written with
    products of inertia) and whose ``link4`` has mass 0 and a non-zero inertia: the loader flags both."""
    root = ET.fromstring(random_urdf(NumpyDraw(np.random.default_rng(13)), 5, serial=False, joint_types=("revolute",),
                                     name="doubtful"))
    rx, ry, rz = _rot((0.3, -0.2, 0.5))
    R = rz @ ry @ rx
    el = _find(root, "link", "link2")
    _write_inertia(el, R @ np.diag([0.01, 0.02, 0.3]) @ R.T, _nums(el.find("inertial/origin").get("rpy")))
    _find(root, "link", "link4").find("inertial/mass").set("value", "0")
    return ET.tostring(root, encoding="unicode")


ROBOTS["doubtful"] = _doubtful()


def _mass(link_el) -> float:
    return float(link_el.find("inertial/mass").get("value"))


def zero_inertia(link):
    def edit(root):
        el = _find(root, "link", link)
        _write_inertia(el, np.zeros((3, 3)), _nums(el.find("inertial/origin").get("rpy")))
    return edit


def water_sphere(link):
    """A solid sphere of density 1000 kg/m^3 of the link's mass (1 kg, the mass set to it, where it is 0)."""
    def edit(root):
        el = _find(root, "link", link)
        m = _mass(el) or 1.0
        r = (3 * m / (4 * math.pi * 1000.0)) ** (1 / 3)
        el.find("inertial/mass").set("value", repr(m))
        _write_inertia(el, 0.4 * m * r * r * np.eye(3), _nums(el.find("inertial/origin").get("rpy")))
    return edit


def set_mass(link, m):
    def edit(root):
        _find(root, "link", link).find("inertial/mass").set("value", repr(float(m)))
    return edit


def clamp_moments(link):
    """The largest principal moment lowered to the sum of the other two (the principal axes kept)."""
    def edit(root):
        el = _find(root, "link", link)
        lam, R = np.linalg.eigh(_inertia(el))
        lam = np.array([lam[0], lam[1], lam[0] + lam[1]])
        _write_inertia(el, R @ np.diag(lam) @ R.T, _nums(el.find("inertial/origin").get("rpy")))
    return edit


def drop_products(link):
    def edit(root):
        el = _find(root, "link", link)
        _write_inertia(el, np.diag(np.diag(_inertia(el))), _nums(el.find("inertial/origin").get("rpy")))
    return edit


def flip_axis(joint):
    def edit(root):
        ax = _find(root, "joint", joint).find("axis")
        ax.set("xyz", _fmt(-_nums(ax.get("xyz"))))
    return edit


def inertial_rpy(link, how):
    """``how``: "ignored" (rpy 0) or "transposed" (R^T I R written in the link frame)."""
    def edit(root):
        el = _find(root, "link", link)
        rpy = _nums(el.find("inertial/origin").get("rpy"))
        rx, ry, rz = _rot(rpy)
        R = rz @ ry @ rx
        I = _inertia(el)
        _write_inertia(el, I if how == "ignored" else R.T @ I @ R)
    return edit


def parallel_axis(link, sign):
    """The rotational inertia moved by ``sign`` times the parallel-axis term (in the link frame)."""
    def edit(root):
        el = _find(root, "link", link)
        origin = el.find("inertial/origin")
        rx, ry, rz = _rot(_nums(origin.get("rpy")))
        R = rz @ ry @ rx
        c = _nums(origin.get("xyz"))
        m = float(el.find("inertial/mass").get("value"))
        _write_inertia(el, R @ _inertia(el) @ R.T + sign * m * (c @ c * np.eye(3) - np.outer(c, c)))
    return edit


def drop_inertials(*links):
    def edit(root):
        for link in links:
            el = _find(root, "link", link)
            el.remove(el.find("inertial"))
    return edit


def unit_inertial(link):
    def edit(root):
        el = _find(root, "link", link)
        ET.SubElement(el, "inertial").extend([ET.Element("origin", xyz="0 0 0", rpy="0 0 0"),
                                              ET.Element("mass", value="1"),
                                              ET.Element("inertia", ixx="1", ixy="0", ixz="0", iyy="1", iyz="0",
                                                         izz="1")])
    return edit


def reparent(joint, parent):
    def edit(root):
        _find(root, "joint", joint).find("parent").set("link", parent)
    return edit


def skip_fixed(joint, fixed):
    """``joint`` placed from the frame before fixed joint ``fixed`` (pure-translation-free: composes R, p)."""
    def edit(root):
        j, w = _find(root, "joint", joint), _find(root, "joint", fixed)
        wo, jo = w.find("origin"), j.find("origin")
        rx, ry, rz = _rot(_nums(wo.get("rpy")))
        Rw = rz @ ry @ rx
        pw = _nums(wo.get("xyz"))
        # new origin T' = T_w^-1 T_j, written as two fixed rotations would be; here T_j's rotation is about z only
        rj = _nums(jo.get("rpy"))
        assert rj[0] == rj[1] == 0
        rx2, ry2, rz2 = _rot(rj)
        R = Rw.T @ rz2
        jo.set("xyz", _fmt(Rw.T @ (_nums(jo.get("xyz")) - pw)))
        # R = Ry(-0.4) Rz(0.5): insert a massless link so each rotation stays a plain rpy
        pitch = -_nums(wo.get("rpy"))[1]
        assert np.allclose(R, _rot((0, pitch, 0))[1] @ rz2)
        parent = j.find("parent").get("link")
        ET.SubElement(root, "link", name="skip_frame")
        extra = ET.SubElement(root, "joint", name="skip_joint", type="fixed")
        ET.SubElement(extra, "parent", link=parent)
        ET.SubElement(extra, "child", link="skip_frame")
        ET.SubElement(extra, "origin", xyz=jo.get("xyz"), rpy=_fmt((0, pitch, 0)))
        j.find("parent").set("link", "skip_frame")
        jo.set("xyz", "0 0 0")
    return edit


def repeat_fixed(fixed):
    """The fixed joint and its child link once more after themselves (what hung below moves along)."""
    def edit(root):
        w = _find(root, "joint", fixed)
        child = w.find("child").get("link")
        for el in root:
            if el.tag == "joint" and el.find("parent").get("link") == child:
                el.find("parent").set("link", child + "_again")
        copy_link = ET.fromstring(ET.tostring(_find(root, "link", child)))
        copy_link.set("name", child + "_again")
        copy_joint = ET.fromstring(ET.tostring(w))
        copy_joint.set("name", fixed + "_again")
        copy_joint.find("parent").set("link", child)
        copy_joint.find("child").set("link", child + "_again")
        root.extend([copy_link, copy_joint])
    return edit


def rpy_moving_axes(joint):
    """The joint origin's rpy applied as Rx(r) Ry(p) Rz(y), spelled with two extra massless frames."""
    def edit(root):
        j = _find(root, "joint", joint)
        o = j.find("origin")
        r, p, y = _nums(o.get("rpy"))
        parent = j.find("parent").get("link")
        for name, rpy, xyz in (("mv_a", (r, 0, 0), o.get("xyz")), ("mv_b", (0, p, 0), "0 0 0")):
            ET.SubElement(root, "link", name=name)
            extra = ET.SubElement(root, "joint", name=f"{name}_joint", type="fixed")
            ET.SubElement(extra, "parent", link=parent)
            ET.SubElement(extra, "child", link=name)
            ET.SubElement(extra, "origin", xyz=xyz, rpy=_fmt(rpy))
            parent = name
        j.find("parent").set("link", parent)
        o.set("xyz", "0 0 0")
        o.set("rpy", _fmt((0, 0, y)))
    return edit


def _dof_axes(name):
    shape = BY_NAME[name].shape
    return [i - len(shape) for i, s in enumerate(shape) if s == "dof"]


def _to_chain_order(name, x, idx):
    for ax in _dof_axes(name):
        x = np.take(x, idx, axis=ax)
    return x


def on_variant(edit=None, gravity=(0.0, 0.0, -9.81)):
    """The engine on the URDF changed by ``edit`` (and/or with another gravity), in the chain's joint order."""
    def prepare(chain):
        root = ET.fromstring(chain.urdf_text)
        if edit is not None:
            edit(root)
        variant = _load(ET.tostring(root, encoding="unicode"), gravity)
        return variant, np.array([variant.index(n) for n in chain.joint_names])

    def call(name, state, *arrays):
        variant, idx = state
        args = []
        for x in arrays:
            y = np.empty_like(x)
            y[..., idx] = x
            args.append(y)
        return _to_chain_order(name, getattr(engine, name)(variant, *args), idx)
    return types.SimpleNamespace(prepare=prepare, **{k: functools.partial(call, k) for k in NAMES})


def outputs(only=NAMES, **funcs):
    """The engine's functions (only ``only``), some replaced."""
    return types.SimpleNamespace(**{k: funcs.get(k, getattr(engine, k)) for k in only})


def signs(dof, *joints):
    d = np.ones(dof)
    d[list(joints)] = -1.0
    return d


def projection_flip(dof, *joints, jacobian=True):
    """Joints' axes reversed in the motion subspace only: M -> D M D, g -> D g, tau -> D tau(q, D v, D a), ..."""
    D = signs(dof, *joints)
    funcs = dict(
        mass_matrix=lambda c, q: D[:, None] * engine.mass_matrix(c, q) * D,
        gravity_torque=lambda c, q: D * engine.gravity_torque(c, q),
        inverse_dynamics=lambda c, q, v, a: D * engine.inverse_dynamics(c, q, D * v, D * a),
        bias_force=lambda c, q, v: D * engine.bias_force(c, q, D * v),
        forward_dynamics=lambda c, q, v, t: D * engine.forward_dynamics(c, q, D * v, D * t),
        kinetic_energy=lambda c, q, v: engine.kinetic_energy(c, q, D * v))
    if jacobian:
        funcs["space_jacobian"] = lambda c, q: engine.space_jacobian(c, q) * D
    return outputs(tuple(funcs) + (() if jacobian else ("space_jacobian",)), **funcs)


def armature(a):
    a = np.asarray(a, dtype=float)

    def M(c, q):
        return engine.mass_matrix(c, q) + np.diag(a)
    return outputs(("mass_matrix", "gravity_torque", "inverse_dynamics", "bias_force", "forward_dynamics",
                    "kinetic_energy"),
                   mass_matrix=M,
                   inverse_dynamics=lambda c, q, v, acc: engine.inverse_dynamics(c, q, v, acc) + a * acc,
                   forward_dynamics=lambda c, q, v, t: np.linalg.solve(
                       M(c, q), (t - engine.bias_force(c, q, v))[..., None])[..., 0],
                   kinetic_energy=lambda c, q, v: engine.kinetic_energy(c, q, v) + 0.5 * np.sum(a * v * v, axis=-1))


def energy_offset(c0):
    return outputs(("mass_matrix", "gravity_torque", "potential_energy", "hamiltonian"),
                   potential_energy=lambda c, q: engine.potential_energy(c, q) + c0,
                   hamiltonian=lambda c, q, p: engine.hamiltonian(c, q, p) + c0)


def swapped(dof, i, j, inputs_too):
    perm = np.arange(dof)
    perm[[i, j]] = perm[[j, i]]

    def f(name):
        def g(c, q, *rest):
            args = [x[..., perm] for x in (q,) + rest] if inputs_too else (q,) + rest
            return _to_chain_order(name, getattr(engine, name)(c, *args), perm)
        return g
    names = ("mass_matrix", "gravity_torque", "inverse_dynamics", "space_jacobian")
    return outputs(names, **{k: f(k) for k in names})


def float32():
    def f(name):
        def g(c, *arrays):
            args = [np.asarray(x, dtype=np.float32).astype(float) for x in arrays]
            return np.asarray(getattr(engine, name)(c, *args), dtype=np.float32).astype(float)
        return g
    return outputs(NAMES, **{k: f(k) for k in NAMES})


# --------------------------------------------------------------------------- the cases

def _j(robot, *idx):
    names = chain_of(robot).joint_names
    return tuple(names[i] for i in idx)


def _links_with_inertial_rpy(robot):
    root = ET.fromstring(ROBOTS[robot])
    return [el.get("name") for el in root if el.tag == "link" and el.find("inertial") is not None
            and np.any(_nums(el.find("inertial/origin").get("rpy")))]


def _pedestal_energy():
    # pedestal: 2 kg at (0.1, 0, 0.3) + (0, 0, 0.05) under g = (0, 0, -9.81): E = m g z
    return 2.0 * 9.81 * 0.35


def cases():
    s, t = chain_of("serial"), chain_of("tree")
    out = [
        ("armature at joints 2, 4", "serial", armature([0, 0.05, 0, 0.2, 0][: s.dof]), "armature", _j("serial", 1, 3)),
        ("armature at a tree joint", "tree", armature(0.1 * (np.arange(t.dof) == 2)), "armature", _j("tree", 2)),
        ("axis reversed in the projection", "serial", projection_flip(s.dof, 2), "axis_sign", _j("serial", 2)),
        ("axis reversed in the projection (tree)", "tree", projection_flip(t.dof, 3), "axis_sign", _j("tree", 3)),
        ("axis reversed in the dynamics only", "tree", projection_flip(t.dof, 1, jacobian=False), "axis_sign",
         _j("tree", 1)),
        ("axis reversed in the kinematics", "serial", on_variant(flip_axis(s.joint_names[1])), "axis_sign",
         _j("serial", 1)),
        ("axis reversed in the kinematics (tree)", "tree", on_variant(flip_axis(t.joint_names[4])), "axis_sign",
         _j("tree", 4)),
        ("inertial rpy ignored", "serial", on_variant(inertial_rpy(s.link_names[2], "ignored")), "inertial_rotation",
         (s.link_names[2],)),
        ("inertial rotation transposed (tree)", "tree", on_variant(inertial_rpy(t.link_names[3], "transposed")),
         "inertial_rotation", (t.link_names[3],)),
        ("inertia read about the link origin", "serial", on_variant(parallel_axis(s.link_names[1], -1)),
         "inertia_frame", (s.link_names[1],)),
        ("inertia shifted twice (tree)", "tree", on_variant(parallel_axis(t.link_names[4], +1)), "inertia_frame",
         (t.link_names[4],)),
        ("a link without inertial given 1 kg", "welded", on_variant(unit_inertial("flange")), "missing_inertial",
         ("flange",)),
        ("an inertial dropped (tree)", "tree", on_variant(drop_inertials(t.link_names[2])), "missing_inertial",
         (t.link_names[2],)),
        ("fixed bodies dropped", "welded", on_variant(drop_inertials("mid", "toolA", "toolA_tip", "toolB")),
         "fixed_bodies", ("mid", "toolA", "toolA_tip", "toolB")),
        ("fixed sibling hung on its sibling", "welded", on_variant(reparent("w_b", "toolA")), "fixed_bodies",
         ("toolB",)),
        ("fixed sibling hung on the end of the branch", "welded", on_variant(reparent("w_b", "toolA_tip")),
         "fixed_bodies", ("toolB",)),
        ("joint placed skipping a fixed joint", "welded", on_variant(skip_fixed("j2", "w_mid")), "fixed_bodies",
         ("j2",)),
        ("fixed segment counted twice", "welded", on_variant(repeat_fixed("w_mid")), "fixed_bodies", ("w_mid",)),
        ("joint rpy about moving axes", "serial", on_variant(rpy_moving_axes(s.joint_names[2])), "joint_origin",
         _j("serial", 2)),
        ("joint rpy about moving axes (tree)", "tree", on_variant(rpy_moving_axes(t.joint_names[1])), "joint_origin",
         _j("tree", 1)),
        ("potential energy offset", "serial", energy_offset(1.25), "energy_zero", ()),
        ("root-fixed body counted in the potential energy", "welded", energy_offset(_pedestal_energy()),
         "energy_zero", ("pedestal",)),
        ("gravity reversed (tree)", "tree", on_variant(gravity=(0.0, 0.0, 9.81)), "gravity", ()),
        ("gravity 9.80665", "serial", on_variant(gravity=(0.0, 0.0, -9.80665)), "gravity", ()),
        ("outputs of two joints swapped", "serial", swapped(s.dof, 0, 2, False), "joint_order", _j("serial", 0, 2)),
        ("inputs and outputs swapped (tree)", "tree", swapped(t.dof, 1, 4, True), "joint_order", _j("tree", 1, 4)),
        ("computed in float32", "serial", float32(), "precision", ()),
        ("an inertia breaking the triangle inequality zeroed", "doubtful", on_variant(zero_inertia("link2")),
         "inertia_zeroed", ("link2",)),
        ("an invalid inertia replaced by a sphere of water", "doubtful", on_variant(water_sphere("link2")),
         "inertia_sphere", ("link2",)),
        ("a massless link with inertia made a 1 kg sphere of water", "doubtful", on_variant(water_sphere("link4")),
         "inertia_sphere", ("link4",)),
        ("a massless link with inertia given 1 kg", "doubtful", on_variant(set_mass("link4", 1.0)), "mass_default",
         ("link4",)),
        ("a massless link with inertia given a mass of 0.37 kg", "doubtful", on_variant(set_mass("link4", 0.37)),
         "mass_default", ("link4",)),
        ("an invalid inertia clamped to the triangle inequality", "doubtful", on_variant(clamp_moments("link2")),
         "inertia_clamped", ("link2",)),
        ("an invalid inertia's products dropped", "doubtful", on_variant(drop_products("link2")), "inertia_diagonal",
         ("link2",)),
    ]
    return out


CASES = cases()


#: Hypotheses whose injected faults are in tests/diagnosis/test_diagnose_engine_defaults.py (a free-flyer model, a free
#: base) and tests/diagnosis/test_diagnose_importers.py (the importer bugs).
ELSEWHERE = {"floating_base", "damping", "fused_inertia", "velocity_representation", "joint_rpy_ignored",
             "axis_unnormalised", "mass_unit", "inertia_permuted", "com_frame", "joint_frozen", "joint_type",
             "axis_cardinal", "coriolis_factorization", "coriolis_scale"}


def test_the_cases_cover_the_catalogue():
    assert {c[3] for c in CASES} | ELSEWHERE == set(HYPOTHESES)


@pytest.mark.parametrize(("label", "robot", "impl", "hypothesis", "target"), CASES, ids=[c[0] for c in CASES])
def test_an_injected_fault_is_named_first_with_its_target(label, robot, impl, hypothesis, target):
    d = ps.diagnose(chain_of(robot), impl, samples=SAMPLES)
    assert d.findings, f"{label}: the injected fault made nothing fail"
    for q, entries in d.findings.items():
        top = entries[0]
        assert top["hypothesis"] == hypothesis, (label, q, entries[:2])
        assert top["explains"], (label, q, entries[:2])
        got = top["target"] if isinstance(top["target"], list) else ([top["target"]] if top["target"] else [])
        assert set(got) == set(target), (label, q, top)
        assert set(top) == {"hypothesis", "target", "residual_max_rel_error", "explains", "closest", "evidence"}
        assert top["closest"] is False
        assert top["residual_max_rel_error"] <= 1e-9 or hypothesis == "precision"


def test_a_correct_implementation_gets_no_diagnosis():
    for robot in ROBOTS:
        r = ps.validate(chain_of(robot), samples=SAMPLES)
        assert r.passed
        assert all(e.diagnosis == () for e in r.quantities.values())
        assert r.diagnostics["diagnosis"] is None
        assert ps.diagnose(chain_of(robot), samples=SAMPLES).findings == {}


def _heavier(link, factor):
    def edit(root):
        el = _find(root, "link", link)
        m = el.find("inertial/mass")
        m.set("value", repr(float(m.get("value")) * factor))
        _write_inertia(el, factor * _inertia(el), _nums(el.find("inertial/origin").get("rpy")))
    return edit


def test_a_fault_outside_the_catalogue_is_unexplained_and_localized():
    """One link 1.5 times heavier: every quantity it changes is unexplained; the rows point at its joint."""
    s = chain_of("serial")
    link = s.link_names[2]          # the body of the third joint
    d = ps.diagnose(s, on_variant(_heavier(link, 1.5)), samples=SAMPLES)
    assert "mass_matrix" in d.findings
    assert "gravity_torque" in d.findings
    for q, entries in d.findings.items():
        assert entries[0]["hypothesis"] == UNEXPLAINED, (q, entries[:2])
        assert not any(e["explains"] for e in entries)
    loc = d.localization["mass_matrix"]
    # M_ik depends on the bodies below both i and k: the rows of the third joint and its ancestors deviate
    assert loc["deviating"] == list(s.joint_names[:3])
    assert loc["deepest_joint"] == s.joint_names[2]
    assert f"deepest `{s.joint_names[2]}`" in d.findings["mass_matrix"][0]["evidence"]
    assert d.findings["mass_matrix"][0]["target"] == list(s.joint_names[:3])


def test_the_cause_that_explains_more_quantities_ranks_first():
    """Every axis reversed in the projection negates g like reversed gravity; only it also explains tau."""
    t = chain_of("tree")
    d = ps.diagnose(t, projection_flip(t.dof, *range(t.dof)), samples=SAMPLES)
    g = d["gravity_torque"]
    assert g[0]["hypothesis"] == "axis_sign"
    assert g[0]["explains"]
    gravity = [e for e in g if e["hypothesis"] == "gravity"]
    assert gravity
    assert gravity[0]["explains"]
    assert d["inverse_dynamics"][0]["hypothesis"] == "axis_sign"
    assert not any(e["hypothesis"] == "gravity" and e["explains"] for e in d["inverse_dynamics"])


def test_two_faults_are_found_together():
    """Two links' inertial rotations ignored: no single hypothesis explains it, the pair does."""
    s = chain_of("serial")
    a, b = _links_with_inertial_rpy("serial")[1], _links_with_inertial_rpy("serial")[3]

    def both(root):
        inertial_rpy(a, "ignored")(root)
        inertial_rpy(b, "ignored")(root)
    d = ps.diagnose(s, on_variant(both), samples=SAMPLES)
    top = d.top("mass_matrix")
    assert top["hypothesis"] == "inertial_rotation"
    assert top["explains"]
    assert set(top["target"]) == {a, b}
    assert d.search["combinations_tried"] >= 1


def test_two_different_faults_combine():
    s = chain_of("serial")
    link = s.link_names[2]

    class Both:
        batched = True

        def __init__(self, chain):
            self.inner = on_variant(drop_inertials(link))
            self.state = self.inner.prepare(chain)
            self.D = signs(chain.dof, 1)

        def mass_matrix(self, chain, q):
            return self.D[:, None] * self.inner.mass_matrix(self.state, q) * self.D

        def gravity_torque(self, chain, q):
            return self.D * self.inner.gravity_torque(self.state, q)

        def inverse_dynamics(self, chain, q, v, a):
            return self.D * self.inner.inverse_dynamics(self.state, q, self.D * v, self.D * a)
    d = ps.diagnose(s, Both, samples=SAMPLES)
    top = d.top("mass_matrix")
    assert top["explains"], top
    assert set(top["hypothesis"].split("+")) == {"axis_sign", "missing_inertial"}, top
    assert set(top["target"]) == {s.joint_names[1], link}


def test_the_search_says_when_it_gives_up():
    s = chain_of("serial")
    d = ps.diagnose(s, on_variant(_heavier(s.link_names[2], 1.5)), samples=SAMPLES, time_budget=0.0)
    assert "time budget" in d.search["stopped"]
    assert "time budget" in d.findings["mass_matrix"][0]["evidence"]
    full = ps.diagnose(s, on_variant(_heavier(s.link_names[2], 1.5)), samples=SAMPLES)
    assert "no single hypothesis and no combination" in full.search["stopped"]


def test_validate_fills_the_diagnosis_of_failing_quantities_only():
    t = chain_of("tree")
    r = ps.validate(t, samples=40, implementation=on_variant(gravity=(0.0, 0.0, 9.81)))
    d = r.to_dict()
    assert r.quantities["mass_matrix"].passed
    assert d["quantities"]["mass_matrix"]["diagnosis"] == []
    top = d["quantities"]["gravity_torque"]["diagnosis"][0]
    assert top["hypothesis"] == "gravity"
    assert top["explains"]
    assert top["target"] is None
    assert "agrees with Pinocchio to" in top["evidence"]
    assert "gravity is reversed" in top["evidence"]
    assert r.diagnostics["diagnosis"]["explained_all"]
    off = ps.validate(t, samples=40, implementation=on_variant(gravity=(0.0, 0.0, 9.81)), diagnose=False)
    assert off.quantities["gravity_torque"].diagnosis == ()
    assert off.diagnostics["diagnosis"] is None


def test_given_values_are_diagnosed_without_the_implementation():
    from phasescrew.reference.metrics import draw_states
    t = chain_of("tree")
    st = draw_states(t.dof, SAMPLES, 0)
    flipped = _load(t.urdf_text, gravity=(0.0, 0.0, 9.81))
    values = {"gravity_torque": engine.gravity_torque(flipped, st["q"]),
              "mass_matrix": engine.mass_matrix(flipped, st["q"])}
    d = ps.diagnose(t, values=values, samples=SAMPLES)
    assert d.top("gravity_torque")["hypothesis"] == "gravity"
    assert d.implementation == "given values"
    with pytest.raises(ps.PhasescrewError, match="shape"):
        ps.diagnose(t, values={"mass_matrix": values["mass_matrix"][:3]}, samples=SAMPLES)
