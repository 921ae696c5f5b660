"""Acceptance on robot descriptions nobody here wrote: every URDF that Pinocchio loads with a moving joint,
among those the installed PyPI packages ship (the ``descriptions`` extra, pybullet_data, Drake's share folder,
example-robot-data), loads in phasescrew. The sweep is ``tools/sweep_descriptions.py``'s; packages that are
not installed are skipped, and at least one must be.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

pytest.importorskip("pinocchio")
TOOL = Path(__file__).resolve().parents[2] / "tools" / "sweep_descriptions.py"


def _tool():
    spec = importlib.util.spec_from_file_location("sweep_descriptions", TOOL)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module            # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def test_every_file_pinocchio_loads_with_a_moving_joint_loads_in_phasescrew():
    sweep = _tool()
    folders = {k: v for k, v in sweep.package_folders().items() if v is not None}
    assert folders, "no package of robot descriptions installed"
    rows = [sweep.sweep_file(package, path, validate=False, samples=0)
            for package, folder in folders.items() for path in sorted(folder.rglob("*.urdf"))]
    moving = [r for r in rows if r.pinocchio == "moving"]
    misses = [(r.package, str(r.path), r.ours) for r in moving if r.ours != "loads"]
    assert len(moving) >= 50 or set(folders) <= {"example-robot-data", "drake", "pybullet (pybullet_data)"}
    assert misses == []
