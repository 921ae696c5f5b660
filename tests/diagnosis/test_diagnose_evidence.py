"""The diagnosis weighs evidence besides the outputs, and never explains with a value that is not physical.

Faults are injected into phasescrew's engine here (its outputs changed, or a
URDF variant written with ElementTree); the expected answer is the injected
fault, never a number computed by the diagnosis. Evidence: the loader's
warning about a link, a message the implementation logs, a known behaviour
it declares (``KNOWN_BEHAVIOURS``). Inadmissible fits: a negative rotor
inertia, a gravity of no standard magnitude.
"""

from __future__ import annotations

import json
import logging
import types
import warnings
from xml.etree import ElementTree as ET

import numpy as np
import pytest

import phasescrew as ps
from phasescrew import engine
from phasescrew.report import render
from phasescrew.diagnosis import REGISTRY, render_text
from phasescrew.model.random_urdf import NumpyDraw, random_urdf

SAMPLES = 12

ONE_NEGATIVE_AXIS = """<robot name="negative_hinge">
  <link name="base"/>
  <joint name="hinge" type="revolute"><parent link="base"/><child link="arm"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 -1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <link name="arm"><inertial><origin xyz="0.3 0 0.05" rpy="0 0 0"/><mass value="1.2"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.015"/></inertial></link>
</robot>
"""


def _load(text: str, **kw) -> ps.Chain:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return ps.load_urdf(text, **kw)


@pytest.fixture(scope="module")
def serial():
    return _load(random_urdf(NumpyDraw(np.random.default_rng(21)), 4, serial=True, joint_types=("revolute",)))


@pytest.fixture(scope="module")
def triangle():
    """A random tree whose ``link3`` breaks the triangle inequality (0.01 + 0.02 < 0.3): the loader warns."""
    root = ET.fromstring(random_urdf(NumpyDraw(np.random.default_rng(22)), 4, serial=False,
                                     joint_types=("revolute",)))
    link = next(el for el in root if el.tag == "link" and el.get("name") == "link3")
    link.find("inertial/inertia").attrib.update(ixx="0.01", iyy="0.3", izz="0.02", ixy="0", ixz="0", iyz="0")
    return _load(ET.tostring(root, encoding="unicode"))


def _zeroed(chain, link):
    root = ET.fromstring(chain.urdf_text)
    el = next(e for e in root if e.tag == "link" and e.get("name") == link)
    el.find("inertial/inertia").attrib.update(ixx="0", iyy="0", izz="0", ixy="0", ixz="0", iyz="0")
    variant = _load(ET.tostring(root, encoding="unicode"))
    assert variant.joint_names == chain.joint_names
    return variant


def test_a_negative_armature_never_explains(serial):
    a = np.zeros(serial.dof)
    a[1] = -0.05                                   # a "rotor inertia" taken off the diagonal: no physical rotor
    impl = types.SimpleNamespace(mass_matrix=lambda c, q: engine.mass_matrix(c, q) + np.diag(a),
                                 gravity_torque=engine.gravity_torque)
    d = ps.diagnose(serial, impl, samples=SAMPLES)
    entries = d["mass_matrix"]
    assert entries[0]["hypothesis"] == "unexplained"
    assert not entries[0]["explains"]
    assert not any(e["explains"] for e in entries)
    fitted = [e for e in entries if e["hypothesis"] == "armature"]
    assert fitted
    assert fitted[0]["closest"]
    assert fitted[0]["residual_max_rel_error"] <= 1e-12
    assert "not physical" in fitted[0]["evidence"]
    assert "closest, does not explain" in fitted[0]["evidence"]
    assert "closest, does not explain" in entries[0]["evidence"]


def test_a_positive_armature_still_explains(serial):
    a = np.zeros(serial.dof)
    a[2] = 0.05
    impl = types.SimpleNamespace(mass_matrix=lambda c, q: engine.mass_matrix(c, q) + np.diag(a),
                                 gravity_torque=engine.gravity_torque)
    top = ps.diagnose(serial, impl, samples=SAMPLES).top("mass_matrix")
    assert top["hypothesis"] == "armature"
    assert top["explains"]
    assert top["target"] == serial.joint_names[2]


def test_gravity_of_no_standard_magnitude_never_explains(serial):
    impl = types.SimpleNamespace(mass_matrix=engine.mass_matrix,
                                 gravity_torque=lambda c, q: 1.2998949 * engine.gravity_torque(c, q))
    d = ps.diagnose(serial, impl, samples=SAMPLES)
    entries = d["gravity_torque"]
    assert entries[0]["hypothesis"] == "unexplained"
    assert not any(e["explains"] for e in entries)
    scaled = [e for e in entries if e["hypothesis"] == "gravity" and "scaled by" in e["evidence"]]
    assert scaled
    assert scaled[0]["closest"]
    assert "none of the standard magnitudes" in scaled[0]["evidence"]


def test_gravity_of_a_standard_magnitude_explains(serial):
    impl = types.SimpleNamespace(mass_matrix=engine.mass_matrix,
                                 gravity_torque=lambda c, q: (9.80665 / 9.81) * engine.gravity_torque(c, q))
    top = ps.diagnose(serial, impl, samples=SAMPLES).top("gravity_torque")
    assert top["hypothesis"] == "gravity"
    assert top["explains"]
    assert "9.80665" in top["evidence"]


def test_the_loader_warning_is_quoted_in_the_evidence(triangle):
    variant = _zeroed(triangle, "link3")
    impl = types.SimpleNamespace(mass_matrix=lambda c, q: engine.mass_matrix(variant, q))
    top = ps.diagnose(triangle, impl, samples=SAMPLES).top("mass_matrix")
    assert top["hypothesis"] == "inertia_zeroed"
    assert top["explains"]
    assert top["target"] == "link3"
    assert "the loader warned" in top["evidence"]
    assert "triangle inequality" in top["evidence"]


def test_a_valid_inertia_is_not_repaired(serial):
    """The repairs are proposed only for the links the evidence flags: an inertia zeroed on a valid link is not
    named as a repair (the peers repair invalid inertias only)."""
    variant = _zeroed(serial, "link2")
    impl = types.SimpleNamespace(mass_matrix=lambda c, q: engine.mass_matrix(variant, q))
    d = ps.diagnose(serial, impl, samples=SAMPLES)
    repairs = {k for k, h in REGISTRY.items() if h.inertia_repair}
    assert not any(e["hypothesis"] in repairs for e in d["mass_matrix"])


def test_a_logged_message_naming_the_link_is_quoted(triangle):
    variant = _zeroed(triangle, "link3")

    def mass_matrix(c, q):
        logging.getLogger("a_peer").warning("Bad inertia tensor properties, setting inertia to zero for link: link3")
        return engine.mass_matrix(variant, q)
    d = ps.diagnose(triangle, types.SimpleNamespace(mass_matrix=mass_matrix), samples=SAMPLES)
    top = d.top("mass_matrix")
    assert top["hypothesis"] == "inertia_zeroed"
    assert top["explains"]
    assert "setting inertia to zero for link: link3" in top["evidence"]


def _dynamics_lose_the_negative_axis(known=None):
    """The hinge's axis reversed in its motion subspace only (``g -> D g``, ``M -> D M D``, ``D = -1``), as Robotics
    Toolbox's rne does with a negative axis: on one joint, the same outputs as gravity reversed."""
    ns = types.SimpleNamespace(gravity_torque=lambda c, q: -engine.gravity_torque(c, q),
                               mass_matrix=engine.mass_matrix)
    if known is not None:
        ns.KNOWN_BEHAVIOURS = known
    return ns


def test_without_evidence_the_simpler_reading_of_indistinguishable_ones_comes_first():
    top = ps.diagnose(_load(ONE_NEGATIVE_AXIS), _dynamics_lose_the_negative_axis(), samples=SAMPLES).top(
        "gravity_torque")
    assert top["hypothesis"] == "gravity"
    assert top["explains"]
    assert "cannot tell it from: axis_sign" in top["evidence"]


def test_a_known_behaviour_of_the_implementation_ranks_its_reading_first():
    impl = _dynamics_lose_the_negative_axis({"axis_sign": "its dynamics ignore the sign of a negative joint axis"})
    top = ps.diagnose(_load(ONE_NEGATIVE_AXIS), impl, samples=SAMPLES).top("gravity_torque")
    assert top["hypothesis"] == "axis_sign"
    assert top["explains"]
    assert top["target"] == "hinge"
    assert "a known behaviour of" in top["evidence"]
    assert "negative joint axis" in top["evidence"]


def test_every_renderer_labels_the_closest_readings(serial):
    a = np.zeros(serial.dof)
    a[1] = -0.05
    impl = types.SimpleNamespace(mass_matrix=lambda c, q: engine.mass_matrix(c, q) + np.diag(a))
    d = ps.diagnose(serial, impl, samples=SAMPLES)
    assert "closest, does not explain" in render_text(d)
    report = ps.validate(serial, implementation=impl, samples=SAMPLES)
    entries = report.quantities["mass_matrix"].diagnosis
    assert entries[0]["hypothesis"] == "unexplained"
    assert all(e["closest"] for e in entries[1:])
    for text in (render.to_markdown(report), render.to_html(report)):
        assert "closest, does not explain" in text
    doc = json.loads(render.to_json(report))
    assert all(e["closest"] for e in doc["quantities"]["mass_matrix"]["diagnosis"][1:])
