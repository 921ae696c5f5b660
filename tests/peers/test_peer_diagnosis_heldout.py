"""The diagnosis on robots nobody tuned it on: random trees with one doubtful inertia, through the real peers.

Each robot is a seeded random tree of the one generator
(:mod:`phasescrew.model.random_urdf`) in which one link's inertia is made
doubtful here -- its principal moments breaking the triangle inequality, or
its mass set to 0 with its inertia kept -- on a fixed and on a free base.
PyBullet 3.2.7 and Drake 1.51.1 run through :func:`phasescrew.validate`
unaided (no values handed over); the diagnosis must explain every failing
``mass_matrix`` row and name the doctored link first (the injected link is
the expected answer, never a number of the code under test). The peers'
repairs themselves are shown by hand in ``test_peer_findings.py`` and
``test_peer_floating.py``.
"""

from __future__ import annotations

import warnings
from xml.etree import ElementTree as ET

import numpy as np
import pytest

import phasescrew as ps
from peer_cases import adapter, require_version
from phasescrew.model.random_urdf import NumpyDraw, random_urdf

SAMPLES = 16
VERSIONS = {"pybullet": ("pybullet", "3.2.7"), "drake": ("drake", "1.51.1")}
REPAIRS = {"inertia_zeroed", "inertia_sphere", "mass_default", "inertia_clamped", "inertia_diagonal"}


def doubtful_tree(seed: int, kind: str, free: bool) -> tuple[str, str]:
    """``(urdf, link)``: a random 4-joint tree with ``link``'s inertia made doubtful (``kind``)."""
    rng = np.random.default_rng(seed)
    root = ET.fromstring(random_urdf(NumpyDraw(rng), 4, serial=False, joint_types=("revolute",),
                                     massive_root=free, name=f"doubtful_{seed}"))
    link = f"link{int(rng.integers(1, 5))}"
    el = next(e for e in root if e.tag == "link" and e.get("name") == link)
    if kind == "triangle":           # 0.01 + 0.02 < 0.3: no rigid body has these principal moments
        el.find("inertial/inertia").attrib.update(ixx="0.01", iyy="0.3", izz="0.02", ixy="0", ixz="0", iyz="0")
    else:                            # mass 0, the inertia kept
        el.find("inertial/mass").set("value", "0")
    return ET.tostring(root, encoding="unicode"), link


CASES = [(peer, kind, free, seed) for peer in ("pybullet", "drake") for kind in ("triangle", "massless")
         for free, seed in ((False, 31), (True, 32))]


@pytest.mark.slow
@pytest.mark.parametrize(("peer", "kind", "free", "seed"), CASES,
                         ids=[f"{p}-{k}-{'free' if f else 'fixed'}" for p, k, f, _ in CASES])
def test_the_top_diagnosis_of_a_failing_mass_matrix_explains_it_and_names_the_link(peer, kind, free, seed):
    require_version(*VERSIONS[peer])
    module = adapter(peer)
    text, link = doubtful_tree(seed, kind, free)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")                 # the loader's warning about the link (it is evidence)
        chain = ps.load_urdf(text, floating_base=free)
        report = ps.validate(chain, implementation=module, samples=SAMPLES,
                             quantities=("mass_matrix", "gravity_torque", "inverse_dynamics"))
    mm = report.quantities["mass_matrix"]
    if peer == "pybullet" and kind == "massless":
        assert mm.status.value == "passed"              # PyBullet takes a massless link's inertia as written
        return
    assert mm.status.value == "failed", (peer, kind, free, mm.max_rel_error)
    top = mm.diagnosis[0]
    assert top["explains"], top
    assert top["hypothesis"] in REPAIRS, top
    assert top["target"] == link, top
    assert not top["closest"]
    expected = "inertia_zeroed" if peer == "pybullet" else "inertia_sphere"
    assert top["hypothesis"] == expected, top
    # every reading shown as an explanation of any row is admissible, and every other one is labelled closest
    for q in report.quantities.values():
        for e in q.diagnosis:
            assert e["explains"] != e["closest"] or e["hypothesis"] == "unexplained"
            assert not (e["explains"] and "not physical" in e["evidence"])


@pytest.mark.slow
def test_an_isolated_pybullet_run_quotes_its_own_message_about_the_link():
    """Run in a child process, what PyBullet prints is captured and quoted as evidence for the link it names."""
    require_version(*VERSIONS["pybullet"])
    text, link = doubtful_tree(31, "triangle", False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        report = ps.validate(ps.load_urdf(text), implementation=adapter("pybullet"), samples=SAMPLES, isolate=True,
                             quantities=("mass_matrix",))
    top = report.quantities["mass_matrix"].diagnosis[0]
    assert top["hypothesis"] == "inertia_zeroed"
    assert top["explains"]
    assert top["target"] == link
    assert f"pybullet said: \u201cBad inertia tensor properties, setting inertia to zero for link: {link}\u201d" \
        in top["evidence"]
    assert "a known behaviour of pybullet" in top["evidence"]
    assert "the loader warned" in top["evidence"]
