"""The file-format sniffers (:mod:`phasescrew.model.formats`) and what a URDF-only process imports.

A process that reads URDF files only never imports the MJCF reader, xacro's reader or ``importlib.metadata``
(their import is about a fifth of ``import phasescrew``'s); an MJCF file or ``phasescrew.load_mjcf`` imports
the MJCF reader on first use. Each claim runs in a fresh interpreter, where ``sys.modules`` starts empty.
"""

from __future__ import annotations

import subprocess
import sys

import pytest

import phasescrew
from phasescrew.model import formats, mjcf_build, xacro

_HEAVY = ("phasescrew.model.mjcf_build", "phasescrew.model.mjcf", "phasescrew.model.xacro", "importlib.metadata")


def _fresh(code: str) -> list[str]:
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout.split()


@pytest.mark.parametrize("text, want", [
    ("<mujoco model='a'/>", True),
    ("\ufeff<?xml version='1.0'?>\n<!-- a comment -->\n<mujoco>", True),
    ("<robot name='mujoco'/>", False),
    ("<mujocoX/>", False),
    ("no element at all", False),
    ("<?xml version='1.0'", False),
])
def test_is_mjcf_reads_the_root_element_past_declarations_and_comments(text, want):
    assert formats.is_mjcf(text) is want


def test_the_readers_modules_name_the_same_sniffers():
    assert mjcf_build.is_mjcf is formats.is_mjcf
    assert xacro.is_xacro_path is formats.is_xacro_path and xacro.XACRO_SUFFIXES == formats.XACRO_SUFFIXES
    assert formats.is_xacro_path("robot.URDF.XACRO") and not formats.is_xacro_path("robot.urdf")


def test_a_urdf_load_and_call_imports_neither_the_mjcf_nor_the_xacro_reader():
    code = ("import sys, numpy as np, phasescrew as ps\n"
            "c = ps.load_robot('paper_2dof')\n"
            "ps.inverse_dynamics(c, np.zeros(2), np.zeros(2), np.zeros(2))\n"
            f"print(*[m in sys.modules for m in {_HEAVY!r}])\n")
    assert _fresh(code) == ["False"] * len(_HEAVY)


def test_load_mjcf_is_the_mjcf_readers_function_imported_on_first_use():
    code = ("import sys, phasescrew as ps\n"
            "print('phasescrew.model.mjcf_build' in sys.modules)\n"
            "f = ps.load_mjcf\n"
            "print('phasescrew.model.mjcf_build' in sys.modules, f.__module__)\n"
            "c = ps.model.load_file(\"<mujoco><worldbody><body><joint/><geom size='.1'/></body></worldbody></mujoco>\")\n"
            "print(c.nv)\n")
    assert _fresh(code) == ["False", "True", "phasescrew.model.mjcf_build", "1"]
    assert phasescrew.load_mjcf is mjcf_build.load_mjcf and "load_mjcf" in dir(phasescrew.model)
