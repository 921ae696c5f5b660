"""Every URDF example-robot-data ships (and robots/) against the loader: loads, warns or refuses as documented.

Lenient mode: every file loads (warnings allowed), except the xacro wrapper
``ur_description/ur3``, refused with "run xacro first". Every warning is of
one of the listed categories, issued once, names the file, the element and
its name, and is kept in ``Chain.diagnostics``. Strict mode: a file without
warnings loads; a file with warnings fails on its first warning, nothing
else. Known doubtful files named in the issue are spot-checked.
"""

from __future__ import annotations

import functools
import warnings

import pytest

import phasescrew as ps
from phasescrew.reference.loader_notes import pinocchio_notes

XACRO_WRAPPER = "ur_description/ur3"
STRICT = " (strict mode)"
#: the loader's warning categories (README) -> a phrase every message of the category holds
CATEGORIES = {
    "inertia not PSD": "not positive semi-definite",
    "inertia triangle inequality": "breaks the triangle inequality",
    "massless subtree": "move a massless subtree",
    "non-unit axis": "is not a unit vector",
    "no <limit>": "joint without <limit>",
    "mimic independent": "treated as an independent joint",
    "mimic of a missing joint": "which does not exist: ignored",
    "doubtful magnitude": ": doubtful",
}


def categories(message: str) -> set[str]:
    return {cat for cat, phrase in CATEGORIES.items() if phrase in message}


ROBOTS = [n for n in ps.robot_names() if n != XACRO_WRAPPER]


@functools.lru_cache(maxsize=None)
def lenient(name: str):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        chain = ps.load_urdf(ps.robot_path(name))
    return chain, tuple(str(w.message) for w in caught if issubclass(w.category, ps.URDFWarning))


def test_the_set_is_the_installed_one():
    assert XACRO_WRAPPER in ps.robot_names()
    assert len(ROBOTS) >= 70


@pytest.mark.parametrize("name", ROBOTS)
def test_loads_lenient_with_categorised_warnings(name):
    chain, msgs = lenient(name)
    path = str(ps.robot_path(name))
    assert msgs == chain.diagnostics                 # kept, in order
    assert len(set(msgs)) == len(msgs)                # each issued once
    for m in msgs:
        assert categories(m), m                       # one of the listed categories, nothing else
        assert m.startswith(path + ":"), m
        assert "name=" in m, m
        assert "<link " in m or "<joint " in m, m


@pytest.mark.parametrize("name", ROBOTS)
def test_strict_fails_exactly_on_the_first_warning(name):
    chain, msgs = lenient(name)
    if not msgs:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            strict = ps.load_urdf(ps.robot_path(name), strict=True)
        assert strict.joint_names == chain.joint_names
        return
    with pytest.raises(ps.URDFError) as info:
        ps.load_urdf(ps.robot_path(name), strict=True)
    err = info.value
    assert err.reason.endswith(STRICT)
    assert str(err).replace(STRICT, "") == msgs[0]
    assert categories(str(err)) == categories(msgs[0])


def test_xacro_wrapper_is_refused():
    path = ps.robot_path(XACRO_WRAPPER)
    for strict in (False, True):
        with pytest.raises(ps.URDFError, match="run xacro first") as info:
            ps.load_urdf(path, strict=strict)
        assert str(path) in str(info.value)
        assert "<robot" in str(info.value)


# Doubtful files the issue names (the links/joints found by an eigenvalue check outside the loader).
KNOWN = [
    ("allegro_left_hand", "inertia triangle inequality", "link_15.0"),
    ("allegro_right_hand", "inertia triangle inequality", "link_3.0"),
    ("pr2", "inertia triangle inequality", "sensor_mount_link"),
    ("romeo_small", "inertia triangle inequality", "RShoulderYawLink"),
    ("romeo_laas_small", "inertia not PSD", "body"),
    ("tiago", "inertia not PSD", "base_antenna_left_link"),
    ("romeo_laas_small", "massless subtree", "l_gripper_joint"),
    ("panda", "mimic independent", "panda_finger_joint2"),
    ("talos_full_v2", "mimic independent", "gripper_left_inner_double_joint"),
    ("alex_psyonic_hands", "mimic of a missing joint", "Left_index_q2"),
]


@pytest.mark.parametrize(("name", "category", "element"), KNOWN, ids=[f"{n}-{e}" for n, _, e in KNOWN])
def test_known_doubtful_files(name, category, element):
    _, msgs = lenient(name)
    assert any(category in categories(m) and f"name={element!r}" in m for m in msgs), msgs


def test_clean_files_stay_clean():
    """Arms without doubtful data load without any warning (the checks do not cry wolf)."""
    for name in ("ur5", "ur10", "z1", "kinova", "xarm7", "icub", "paper_2dof"):
        assert lenient(name)[1] == (), name


def test_pinocchio_notes_for_every_warned_file(capfd):
    warned = [n for n in ROBOTS if lenient(n)[1]]
    assert warned
    for name in warned:
        notes = pinocchio_notes(ps.robot_path(name))
        assert notes[0].startswith("Pinocchio loads it:"), (name, notes)
        assert all(isinstance(n, str) and "\n" not in n for n in notes)
    out, err = capfd.readouterr()
    assert out == ""
    assert err == ""
    tiago = pinocchio_notes(ps.robot_path("tiago"))
    assert any("does not check inertia validity" in n for n in tiago)
    refused = pinocchio_notes(ps.robot_path(XACRO_WRAPPER))
    assert refused[0].startswith("Pinocchio refuses it too")
