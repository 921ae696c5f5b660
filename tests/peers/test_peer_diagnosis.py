"""``phasescrew.diagnose`` on the real peers finds, unaided, the causes found by hand in the peer findings.

Each case is a fact about one version of the peer (skipped on another): the
peer's values on a robot (computed once through the session's prepared
models, then handed to :func:`phasescrew.diagnose` as ``values``: the peer is
not run again), and the cause the diagnosis must put first for every failing
quantity -- the catalogue id and the joints or links it names. The expected
causes are the ones shown by hand on minimal URDFs (``data/``,
``test_peer_findings.py``, ``/work/notes/peers_findings.md``); where the
diagnosis refines one (Robotics Toolbox's link fixed between two joints:
the joints after it lose its offset, which explains M and g at once), the
refinement is stated in the case. The adapters' ``KNOWN_BEHAVIOURS`` are
evidence (the implementation is handed to the diagnosis with its values):
a reading the peer is known for ranks before an indistinguishable one.
"""

from __future__ import annotations

import numpy as np
import pytest

import phasescrew as ps
from peer_cases import load, require_version
from phasescrew.reference.metrics import draw_states
from phasescrew.reference.quantities import ARGUMENTS

SAMPLES = 8

VERSIONS = {"rtb": ("roboticstoolbox-python", "1.5.0"), "pybullet": ("pybullet", "3.2.7"),
            "urdf2casadi": ("urdf2casadi", "1.0.0")}

# (peer, robot, {quantity or "*": (hypothesis, target names)}, words the top evidence must contain)
CASES = [
    ("rtb", "paper_2dof", {"*": ("axis_sign", {"theta1", "theta2"})}, "negative joint axes"),
    ("rtb", "finger_edu", {"*": ("axis_sign", {"finger_base_to_upper_joint"})}, "in the dynamics only"),
    ("rtb", "kinova", {"*": ("fixed_bodies", {"j2s6s200_link_finger_1", "j2s6s200_link_finger_2"})},
     "end of the previous one's branch"),
    ("rtb", "z1", {"*": ("fixed_bodies", {"jointGripper"})}, "skipping the fixed joint(s) `gripperStator`"),
    ("rtb", "panda", {"*": ("fixed_bodies+axis_sign", {"panda_finger_joint1", "panda_finger_joint2"})},
     "placed from their moving bodies' frames"),
    ("rtb", "two_fixed_siblings.urdf", {"*": ("fixed_bodies", {"t2"})}, "hung one on the other"),
    ("rtb", "fixed_between.urdf", {"*": ("fixed_bodies", {"j2"})}, "skipping the fixed joint(s) `weld`"),
    # one joint: its axis reversed in the dynamics and gravity reversed give the same outputs; the adapter's
    # KNOWN_BEHAVIOURS (rne ignores a negative axis) is the evidence that ranks the axis first
    ("rtb", "flip_axis.urdf", {"*": ("axis_sign", {"j1"})}, "a known behaviour of rtb"),
    ("pybullet", "xarm7", {"mass_matrix": ("missing_inertial", {"link_eef"}),
                           "gravity_torque": ("missing_inertial", {"link_eef"}),
                           "space_jacobian": ("precision", set())}, "1 kg and unit inertia"),
    ("pybullet", "massless_moving_link.urdf", {"*": ("missing_inertial", {"arm"})}, "1 kg and unit inertia"),
    ("urdf2casadi", "z1", {"*": ("fixed_bodies", {"gripperStator"})}, "has the name of its child link"),
    ("urdf2casadi", "joint_named_like_link.urdf", {"*": ("fixed_bodies", {"mid"})}, "counted twice"),
    ("urdf2casadi", "inertial_rpy.urdf", {"*": ("inertial_rotation", {"arm", "tip"})}, "inertial rpy is ignored"),
]


def _values(module, state, chain):
    st = draw_states(chain.dof, SAMPLES, 0)
    out = {}
    for k in ("mass_matrix", "gravity_torque", "bias_force", "inverse_dynamics", "forward_dynamics",
              "space_jacobian"):
        try:
            out[k] = np.asarray(getattr(module, k)(state, *(st[a] for a in ARGUMENTS[k])), dtype=float)
        except Exception:  # noqa: BLE001 - a quantity the peer cannot compute (rtb's accel on 1 dof) is left out
            continue
    return out


@pytest.mark.parametrize(("peer", "robot", "expected", "words"), CASES, ids=[f"{c[0]}-{c[1]}" for c in CASES])
def test_the_diagnosis_finds_the_peers_cause(prepared, peer, robot, expected, words):
    require_version(*VERSIONS[peer])
    module, state = prepared(peer, robot)
    chain = load(robot)
    d = ps.diagnose(chain, module, values=_values(module, state, chain), samples=SAMPLES)
    assert d.findings, f"{peer} agrees with Pinocchio on {robot}"
    for q, entries in d.findings.items():
        if q not in expected and "*" not in expected:
            continue
        hypothesis, target = expected.get(q, expected.get("*"))
        top = entries[0]
        got = top["target"] if isinstance(top["target"], list) else ([top["target"]] if top["target"] else [])
        assert top["explains"], (q, top)
        assert top["hypothesis"] == hypothesis, (q, top)
        assert set(got) == target, (q, top)
    assert any(words in e[0]["evidence"] for e in d.findings.values()), [e[0]["evidence"] for e in d.findings.values()]
