"""``phasescrew diagnose`` and the terminal summary of ``phasescrew validate`` through ``main(argv, ...)``."""

from __future__ import annotations

import io
import json

import numpy as np

import phasescrew as ps
from phasescrew import engine
from phasescrew.cli import main


def _run(*argv):
    out, err = io.StringIO(), io.StringIO()
    rc = main(list(argv), stdout=out, stderr=err)
    return rc, out.getvalue(), err.getvalue()


class ReversedGravity:
    """For ``--implementation test_cli_diagnose:ReversedGravity``: the engine with gravity pointing up."""

    def __init__(self, chain):
        self.up = ps.load_urdf(chain.urdf_text, gravity=(0.0, 0.0, 9.81), floating_base=chain.floating_base)

    def mass_matrix(self, chain, q):
        return engine.mass_matrix(self.up, q)

    def gravity_torque(self, chain, q):
        return engine.gravity_torque(self.up, q)

    def potential_energy(self, chain, q):
        return engine.potential_energy(self.up, q)


class HeavierMass:
    """The engine's mass matrix 1.5 times too large on its first row and column (no hypothesis fits)."""

    def mass_matrix(self, chain, q):
        M = engine.mass_matrix(chain, q).copy()
        M[..., 0, :] *= 1.5
        M[..., 1:, 0] *= 1.5
        return M

    def gravity_torque(self, chain, q):
        return engine.gravity_torque(chain, q)


def test_diagnose_prints_the_ranked_causes():
    rc, out, err = _run("diagnose", "ur5", "--implementation", "test_cli_diagnose:ReversedGravity")
    assert rc == 0, err
    assert "gravity_torque:" in out
    assert "potential_energy:" in out
    assert "1. gravity: residual" in out
    assert "explains" in out
    assert "gravity is reversed" in out
    assert "search:" in out


def test_diagnose_on_a_free_base():
    rc, out, err = _run("diagnose", "solo12", "--floating-base", "--implementation",
                        "test_cli_diagnose:ReversedGravity", "--samples", "8")
    assert rc == 0, err
    assert "1. gravity: residual" in out
    assert "gravity is reversed" in out
    assert "`root_joint`" in out           # the free joint localized as one joint


def test_diagnose_one_quantity_and_json():
    rc, out, _ = _run("diagnose", "ur5", "--implementation", "test_cli_diagnose:ReversedGravity", "--quantity",
                      "potential_energy")
    assert rc == 0
    assert "potential_energy:" in out
    assert "gravity_torque:" not in out
    rc, out, _ = _run("diagnose", "ur5", "--implementation", "test_cli_diagnose:ReversedGravity", "--json")
    d = json.loads(out)
    assert rc == 0
    assert d["findings"]["gravity_torque"][0]["hypothesis"] == "gravity"


def test_diagnose_says_unexplained_and_exits_1():
    rc, out, _ = _run("diagnose", "ur5", "--implementation", "test_cli_diagnose:HeavierMass", "--samples", "8")
    assert rc == 1
    assert "1. unexplained" in out
    assert "mass_matrix:" in out


def test_diagnose_of_a_correct_implementation_and_bad_input():
    rc, out, _ = _run("diagnose", "paper_2dof", "--samples", "8")
    assert rc == 0
    assert "nothing to diagnose" in out
    rc, _, err = _run("diagnose", "ur5", "--implementation", "no_such_module_xyz")
    assert rc == 2
    assert "no_such_module_xyz" in err


def test_validate_terminal_names_files_and_says_loader_warnings(tmp_path):
    text = ps.robot_path("paper_2dof").read_text().replace(     # an inertia no rigid body has: a loader warning
        '<inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>',
        '<inertia ixx="1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>', 1).replace(
        '<robot name="paper_2dof"', '<robot name="my_arm"', 1)          # a row is named by its <robot name>
    path = tmp_path / "arm.urdf"
    path.write_text(text)
    rc, out, err = _run("validate", str(path), "--samples", "10", "--out", str(tmp_path / "r"))
    assert rc == 0, err
    table = out.splitlines()
    assert table[1].startswith("my_arm ")                      # named as its robot and its files: my_arm.json, .md, .html
    assert (tmp_path / "r" / "my_arm.json").is_file()
    assert any(line.startswith("my_arm: loader warning:") and "triangle inequality" in line for line in table)
    assert "validated: fixed base" in out
    assert np.isfinite(json.loads((tmp_path / "r" / "index.json").read_text())["robots"][0]["worst_rel_error"])
