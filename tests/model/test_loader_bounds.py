"""Bounds and messages of the loader found by an outside campaign: ``<mimic>`` numbers with ``mimic=True``,
paths that are not regular files, and Pinocchio running out of memory."""

from __future__ import annotations

import os
import warnings

import numpy as np
import pytest

import phasescrew as ps
from phasescrew.errors import PinocchioError, URDFError, URDFReadError, URDFWarning

ROBOT = ('<robot name="g">\n  <link name="base"/>\n'
         + "".join(f'  <link name="l{i}"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" '
                   f'iyz="0" izz="0.01"/></inertial></link>\n'
                   f'  <joint name="j{i}" type="revolute"><parent link="{"base" if i == 1 else f"l{i - 1}"}"/>'
                   f'<child link="l{i}"/><origin xyz="0.1 0 0"/><axis xyz="0 0 1"/>'
                   f'<limit lower="-1" upper="1" effort="1" velocity="1"/>{{mimic{i}}}</joint>\n' for i in (1, 2, 3))
         + "</robot>\n")


def robot(mimic2: str = "", mimic3: str = "") -> str:
    return ROBOT.replace("{mimic1}", "").replace("{mimic2}", mimic2).replace("{mimic3}", mimic3)


def test_a_huge_mimic_multiplier_is_refused_when_it_couples():
    text = robot('<mimic joint="j1" multiplier="1e160"/>')
    with pytest.raises(URDFError, match="multiplier='1e160'.*over 1e\\+50"):
        ps.load_urdf(text, mimic=True)
    with warnings.catch_warnings(record=True) as caught:           # independent joints: the tag is not used
        warnings.simplefilter("always")
        chain = ps.load_urdf(text)
    assert chain.dof == 3
    assert not any("1e160" in str(w.message) for w in caught)


def test_a_doubtful_mimic_multiplier_warns_and_m_stays_finite():
    with pytest.warns(URDFWarning, match="multiplier='1e7'.*doubtful"):
        chain = ps.load_urdf(robot('<mimic joint="j1" multiplier="1e7"/>'), mimic=True)
    with warnings.catch_warnings():
        warnings.simplefilter("error")                            # no numpy overflow warning either
        M = ps.mass_matrix(chain, np.array([0.3, -0.2]))
    assert np.all(np.isfinite(M))


def test_a_huge_mimic_offset_is_refused_and_a_composed_multiplier_too():
    with pytest.raises(URDFError, match="offset='1e60'"):
        ps.load_urdf(robot('<mimic joint="j1" offset="1e60"/>'), mimic=True)
    text = robot('<mimic joint="j1" multiplier="1e40"/>', '<mimic joint="j2" multiplier="1e40"/>')
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", URDFWarning)
        with pytest.raises(URDFError, match="composed along the mimic chain.*1e\\+80") as info:
            ps.load_urdf(text, mimic=True)
    assert info.value.name == "j3"


def test_paths_that_are_not_regular_files_say_what_they_are(tmp_path):
    fifo = tmp_path / "pipe.urdf"
    os.mkfifo(fifo)
    with pytest.raises(URDFReadError, match="named pipe \\(FIFO\\), not a regular file"):
        ps.load_urdf(fifo)
    with pytest.raises(URDFReadError, match="character device, not a regular file"):
        ps.load_urdf("/dev/zero")
    with pytest.raises(URDFReadError, match="a directory, not a file"):
        ps.load_urdf(tmp_path)


def test_pinocchio_out_of_memory_is_said_so(monkeypatch):
    pin = pytest.importorskip("pinocchio")
    from phasescrew.reference import pinocchio_model

    def no_memory(*args, **kwargs):
        raise MemoryError()

    monkeypatch.setattr(pin, "buildModelFromXML", no_memory)
    with pytest.raises(PinocchioError) as info:
        pinocchio_model.build_model(pin, ps.load_robot("paper_2dof"))
    assert "ran out of memory" in str(info.value)
    assert not str(info.value).rstrip().endswith(":")
