"""``phasescrew.diagnose`` on a free base (and coupled mimic joints): an injected fault is named, with its target, first.

As in ``test_diagnose.py``, every fault is written here, independently of
the diagnosis code: a changed URDF given to the engine (loaded with the same
free base) or the engine's outputs transformed on the 1-DoF joints'
coordinates (``D M D``, ``M + A``, a permutation), the free joint's 6
velocity coordinates left alone. The expected answer is the injected fault's
catalogue id and the joint or link it was put on. Robots: solo12 with
``floating_base=True`` (a quadruped: 7 q / 6 v coordinates of ``root_joint``
and 12 leg joints) and a seeded random tree of the one generator
(:mod:`phasescrew.model.random_urdf`) on a free base, its root link massive,
with inertial rotations everywhere and a joint order that is not the file's;
and a seeded random free tree whose ``<mimic>`` joints are coupled
(``mimic=True``): the variants stay coupled, the coordinate maps act on the
independent joints' coordinates.
"""

from __future__ import annotations

import functools
import types
import warnings
from xml.etree import ElementTree as ET

import numpy as np
import pytest

import phasescrew as ps
from phasescrew import engine
from phasescrew.diagnosis import UNEXPLAINED
from phasescrew.model.random_urdf import NumpyDraw, random_urdf
from phasescrew.reference.quantities import BY_NAME, NAMES

SAMPLES = 12
ROOT = "root_joint"


def _solo_without(link: str) -> str:
    root = ET.fromstring(ps.load_robot("solo12").urdf_text)
    el = _find(root, "link", link)
    el.remove(el.find("inertial"))
    return ET.tostring(root, encoding="unicode")


def _find(root, tag: str, name: str):
    return next(el for el in root if el.tag == tag and el.get("name") == name)


ROBOTS = {
    "solo": lambda: ps.load_robot("solo12").urdf_text,
    "bare_foot": lambda: _solo_without("FL_FOOT"),
    "tree": lambda: random_urdf(NumpyDraw(np.random.default_rng(22)), 6, serial=False, fixed_joints=1,
                                massive_root=True, name="free22"),
    # joint5 mimics joint4 (link5), joint6 mimics joint1 (link6); joint1, joint2, joint4 independent
    "mimic": lambda: random_urdf(NumpyDraw(np.random.default_rng(5)), 6, serial=False,
                                 joint_types=("revolute", "continuous"), mimic=0.4, fixed_joints=1, massive_root=True,
                                 name="mimic5"),
}


def _load(text: str, gravity=(0.0, 0.0, -9.81), mimic: bool = False) -> ps.Chain:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return ps.load_urdf(text, gravity=gravity, floating_base=True, mimic=mimic)


@functools.lru_cache(maxsize=None)
def chain_of(robot: str) -> ps.Chain:
    return _load(ROBOTS[robot](), mimic=robot == "mimic")


def _column(chain, joint: str) -> int:
    return chain.v_index[chain.index(joint)]


def _coords(chain, other, start: str, size: str) -> np.ndarray:
    """Per coordinate of ``chain``, its position in ``other`` (joints matched by name, each slice whole)."""
    out = []
    for n in chain.joint_names:
        j = other.index(n)
        out.extend(range(getattr(other, start)[j], getattr(other, start)[j] + getattr(other, size)[j]))
    return np.array(out)


# --------------------------------------------------------------------------- faults, written here

def _nums(s):
    return np.array([float(x) for x in (s or "0 0 0").split()])


def _fmt(xs) -> str:
    return " ".join(repr(float(x)) for x in xs)


def flip_axis(joint):
    def edit(root):
        ax = _find(root, "joint", joint).find("axis")
        ax.set("xyz", _fmt(-_nums(ax.get("xyz"))))
    return edit


def rpy_ignored(link):
    def edit(root):
        _find(root, "link", link).find("inertial/origin").set("rpy", "0 0 0")
    return edit


def drop_inertial(link):
    def edit(root):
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


def heavier(link, factor):
    def edit(root):
        el = _find(root, "link", link)
        m = el.find("inertial/mass")
        m.set("value", repr(float(m.get("value")) * factor))
        i = el.find("inertial/inertia")
        for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"):
            i.set(k, repr(float(i.get(k)) * factor))
    return edit


def _take(name, x, idx):
    shape = BY_NAME[name].shape
    for ax in [i - len(shape) for i, s in enumerate(shape) if s == "dof"]:
        x = np.take(x, idx, axis=ax)
    return x


def on_variant(edit=None, gravity=(0.0, 0.0, -9.81)):
    """The engine on the URDF changed by ``edit`` (same free base), in the chain's coordinate order."""
    def prepare(chain):
        root = ET.fromstring(chain.urdf_text)
        if edit is not None:
            edit(root)
        variant = _load(ET.tostring(root, encoding="unicode"), gravity, mimic=any(m >= 0 for m in chain.mimic_master))
        return variant, _coords(chain, variant, "q_index", "joint_nq"), _coords(chain, variant, "v_index", "joint_nv")

    def call(name, state, *arrays):
        variant, iq, iv = state
        args = []
        for k, x in zip(BY_NAME[name].arguments, arrays):
            idx = iq if k == "q" else iv
            y = np.empty_like(x)
            y[..., idx] = x
            args.append(y)
        return _take(name, getattr(engine, name)(variant, *args), iv)
    return types.SimpleNamespace(prepare=prepare, **{k: functools.partial(call, k) for k in NAMES})


def outputs(only, **funcs):
    return types.SimpleNamespace(**{k: funcs.get(k, getattr(engine, k)) for k in only})


def projection_flip(chain, *joints):
    """Leg joints' axes reversed in the motion subspace only (the free joint's coordinates untouched)."""
    D = np.ones(chain.dof)
    D[[_column(chain, j) for j in joints]] = -1.0
    return outputs(("mass_matrix", "gravity_torque", "inverse_dynamics", "kinetic_energy", "space_jacobian"),
                   mass_matrix=lambda c, q: D[:, None] * engine.mass_matrix(c, q) * D,
                   gravity_torque=lambda c, q: D * engine.gravity_torque(c, q),
                   inverse_dynamics=lambda c, q, v, a: D * engine.inverse_dynamics(c, q, D * v, D * a),
                   kinetic_energy=lambda c, q, v: engine.kinetic_energy(c, q, D * v),
                   space_jacobian=lambda c, q: engine.space_jacobian(c, q) * D)


def armature(chain, joint, value):
    a = np.zeros(chain.dof)
    a[_column(chain, joint)] = value

    def M(c, q):
        return engine.mass_matrix(c, q) + np.diag(a)
    return outputs(("mass_matrix", "gravity_torque", "inverse_dynamics", "forward_dynamics", "kinetic_energy"),
                   mass_matrix=M,
                   inverse_dynamics=lambda c, q, v, acc: engine.inverse_dynamics(c, q, v, acc) + a * acc,
                   forward_dynamics=lambda c, q, v, t: np.linalg.solve(
                       M(c, q), (t - engine.bias_force(c, q, v))[..., None])[..., 0],
                   kinetic_energy=lambda c, q, v: engine.kinetic_energy(c, q, v) + 0.5 * np.sum(a * v * v, axis=-1))


def swapped(chain, i, j, inputs_too=False):
    """The outputs of 1-DoF joints ``i`` and ``j`` written at each other's place (``inputs_too``: the inputs read
    so too, ``q`` through the joints' configuration columns)."""
    perm, qperm = np.arange(chain.dof), np.arange(chain.nq)
    for p, start in ((perm, chain.v_index), (qperm, chain.q_index)):
        ci, cj = start[chain.index(i)], start[chain.index(j)]
        p[[ci, cj]] = p[[cj, ci]]

    def f(name):
        def g(c, *args):
            if inputs_too:
                args = [x[..., qperm if k == "q" else perm] for k, x in zip(BY_NAME[name].arguments, args)]
            return _take(name, getattr(engine, name)(c, *args), perm)
        return g
    names = ("mass_matrix", "gravity_torque", "inverse_dynamics", "space_jacobian")
    return outputs(names, **{k: f(k) for k in names})


def float32(offset=None):
    """Inputs and outputs rounded to float32; ``offset``: instead, M in double with a constant added to its free
    joint's first entry."""
    def f(name):
        def g(c, *arrays):
            if name == "mass_matrix" and offset is not None:
                out = engine.mass_matrix(c, *arrays)
                out[..., 0, 0] += offset
                return out
            args = [np.asarray(x, dtype=np.float32).astype(float) for x in arrays]
            return np.asarray(getattr(engine, name)(c, *args), dtype=np.float32).astype(float)
        return g
    return outputs(NAMES, **{k: f(k) for k in NAMES})


# --------------------------------------------------------------------------- the cases

def cases():
    solo, tree = chain_of("solo"), chain_of("tree")
    return [
        ("solo12: a knee's axis reversed in the projection", "solo", projection_flip(solo, "FL_KFE"), "axis_sign",
         ("FL_KFE",)),
        ("solo12: two joints reversed in the projection", "solo", projection_flip(solo, "HR_HAA", "HL_KFE"),
         "axis_sign", ("HR_HAA", "HL_KFE")),
        ("tree: a joint reversed in the projection", "tree", projection_flip(tree, "joint3"), "axis_sign",
         ("joint3",)),
        ("tree: a joint reversed in the kinematics", "tree", on_variant(flip_axis("joint2")), "axis_sign",
         ("joint2",)),
        ("solo12: a link without inertial given 1 kg", "bare_foot", on_variant(unit_inertial("FL_FOOT")),
         "missing_inertial", ("FL_FOOT",)),
        ("solo12: a leg's inertial dropped", "solo", on_variant(drop_inertial("HL_LOWER_LEG")), "missing_inertial",
         ("HL_LOWER_LEG",)),
        ("tree: a link's inertial rpy ignored", "tree", on_variant(rpy_ignored("link4")), "inertial_rotation",
         ("link4",)),
        ("tree: the root body's inertial rpy ignored", "tree", on_variant(rpy_ignored("link0")), "inertial_rotation",
         ("link0",)),
        ("solo12: an armature on one joint", "solo", armature(solo, "FR_HFE", 0.02), "armature", ("FR_HFE",)),
        ("solo12: gravity reversed", "solo", on_variant(gravity=(0.0, 0.0, 9.81)), "gravity", ()),
        ("solo12: two joints' outputs swapped", "solo", swapped(solo, "FL_HFE", "HR_KFE"), "joint_order",
         ("FL_HFE", "HR_KFE")),
        ("tree: computed in float32", "tree", float32(), "precision", ()),
        ("mimic: a mimic joint's axis reversed in the kinematics", "mimic", on_variant(flip_axis("joint5")),
         "axis_sign", ("joint5",)),
        ("mimic: a master's axis reversed in the projection", "mimic", projection_flip(chain_of("mimic"), "joint4"),
         "axis_sign", ("joint4",)),
        ("mimic: a mimic body's inertial rpy ignored", "mimic", on_variant(rpy_ignored("link6")), "inertial_rotation",
         ("link6",)),
        ("tree: two joints' inputs and outputs swapped", "tree", swapped(tree, "joint1", "joint4", True),
         "joint_order", ("joint1", "joint4")),
    ]


CASES = cases()


@pytest.mark.parametrize(("label", "robot", "impl", "hypothesis", "target"), CASES, ids=[c[0] for c in CASES])
def test_an_injected_fault_on_a_free_base_is_named_first_with_its_target(label, robot, impl, hypothesis, target):
    d = ps.diagnose(chain_of(robot), impl, samples=SAMPLES)
    assert d.findings, f"{label}: the injected fault made nothing fail"
    for q, entries in d.findings.items():
        top = entries[0]
        assert top["hypothesis"] == hypothesis, (label, q, entries[:2])
        assert top["explains"], (label, q, entries[:2])
        got = top["target"] if isinstance(top["target"], list) else ([top["target"]] if top["target"] else [])
        assert set(got) == set(target), (label, q, top)
        assert top["residual_max_rel_error"] <= 1e-9 or hypothesis == "precision"
        assert ROOT not in got


def test_the_coordinate_maps_say_the_free_joint_is_kept():
    solo = chain_of("solo")
    top = ps.diagnose(solo, projection_flip(solo, "FL_KFE"), samples=SAMPLES).top("mass_matrix")
    assert "`root_joint`'s 6 velocity coordinates kept" in top["evidence"]
    top = ps.diagnose(solo, armature(solo, "FR_HFE", 0.02), samples=SAMPLES).top("mass_matrix")
    assert "`FR_HFE` 0.02 kg m^2" in top["evidence"]
    assert "`root_joint`'s 6 velocity coordinates given none" \
        in top["evidence"]


def test_a_correct_implementation_on_a_free_base_gets_no_diagnosis():
    for robot in ("solo", "tree"):
        r = ps.validate(chain_of(robot), samples=SAMPLES)
        assert r.passed
        assert all(e.diagnosis == () for e in r.quantities.values())
        assert r.diagnostics["diagnosis"] is None
        assert ps.diagnose(chain_of(robot), samples=SAMPLES).findings == {}


def test_a_fault_outside_the_catalogue_on_a_free_base_is_unexplained_and_localized():
    """A lower leg 1.5 times heavier: unexplained; its rows, its leg's and the free joint's deviate."""
    solo = chain_of("solo")
    d = ps.diagnose(solo, on_variant(heavier("FR_LOWER_LEG", 1.5)), samples=SAMPLES)
    assert "mass_matrix" in d.findings
    assert "gravity_torque" in d.findings
    for q, entries in d.findings.items():
        assert entries[0]["hypothesis"] == UNEXPLAINED, (q, entries[:2])
        assert not any(e["explains"] for e in entries)
    loc = d.localization["mass_matrix"]
    # M_ik depends on the bodies below both i and k: the knee, its ancestors in the leg and the free joint
    assert set(loc["deviating"]) == {ROOT, "FR_HAA", "FR_HFE", "FR_KFE"}
    assert loc["first_joint"] == ROOT
    assert loc["deepest_joint"] == "FR_KFE"
    assert set(loc["joint_errors"]) == set(solo.joint_names)           # one entry per joint, the free one too
    assert "deepest `FR_KFE`" in d.findings["mass_matrix"][0]["evidence"]


def test_validate_diagnoses_a_free_base():
    solo = chain_of("solo")
    r = ps.validate(solo, samples=20, implementation=projection_flip(solo, "FL_KFE"))
    assert not any("no diagnosis" in n for n in r.diagnostics["notes"])
    top = r.to_dict()["quantities"]["mass_matrix"]["diagnosis"][0]
    assert top["hypothesis"] == "axis_sign"
    assert top["target"] == "FL_KFE"
    assert top["explains"]
    assert r.diagnostics["diagnosis"]["explained_all"]


def test_coupled_mimic_joints_are_diagnosed():
    mimic = chain_of("mimic")
    assert mimic.mimic_master[mimic.index("joint5")] == mimic.index("joint4")
    assert ps.diagnose(mimic, samples=SAMPLES).findings == {}
    d = ps.diagnose(mimic, on_variant(heavier("link5", 1.5)), samples=SAMPLES)
    assert d.top("mass_matrix")["hypothesis"] == UNEXPLAINED
    loc = d.localization["mass_matrix"]
    # link5 hangs on joint5, which follows joint4: the rows of joint4 (joint5 has none of its own) and the free joint
    assert set(loc["deviating"]) == {ROOT, "joint4"}
    assert loc["deepest_joint"] == "joint4"
    assert "joint5" not in loc["joint_errors"]
    assert "joint4" in loc["joint_errors"]


PLANAR = """<robot name="planar_inside">
  <link name="base"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
    </inertial></link>
  <joint name="slide" type="planar"><parent link="base"/><child link="puck"/><axis xyz="0 0 1"/></joint>
  <link name="puck"><inertial><mass value="0.5"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial></link>
</robot>"""


def test_a_planar_joint_inside_the_tree_is_still_not_diagnosed_and_says_why():
    chain = _load(PLANAR)
    with pytest.raises(ps.PhasescrewError, match="planar or floating joints inside the tree: slide"):
        ps.diagnose(chain, samples=SAMPLES)
    r = ps.validate(chain, samples=SAMPLES, implementation=on_variant(gravity=(0.0, 0.0, 9.81)))
    assert any("no diagnosis of the failing quantities" in n and "slide" in n for n in r.diagnostics["notes"])


def test_float32_is_not_claimed_when_a_failing_quantity_has_a_structured_deviation():
    """float32 outputs, but M exact with a constant offset in its free-joint entry: rounding explains no quantity."""
    tree = chain_of("tree")
    d = ps.diagnose(tree, float32(offset=1e-6 * float(np.max(np.abs(engine.mass_matrix(
        tree, ps.neutral_configuration(tree)[None]))))), samples=SAMPLES)
    assert d.localization["mass_matrix"]["pattern"] == "offset"
    assert len(d.findings) > 1
    for q, entries in d.findings.items():
        assert not any(e["hypothesis"] == "precision" and e["explains"] for e in entries), (q, entries[:2])
