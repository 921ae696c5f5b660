"""``validate`` and ``phasescrew validate`` on a free base and with coupled mimic joints."""

from __future__ import annotations

import io
import json

import pytest

import phasescrew as ps
from phasescrew.cli import main
from phasescrew.report import render
from phasescrew.testing import assert_matches_pinocchio


def test_validate_on_a_free_base_checks_against_the_free_flyer_and_says_so():
    report = ps.validate("solo12", floating_base=True, samples=20, seed=1, tolerance=1e-10)
    assert report.passed, report.failed
    assert report.robot["base"] == "floating"
    assert report.robot["nq"] == 19
    assert report.robot["dof"] == 18
    assert report.robot["joint_names"][0] == "root_joint"
    assert "total_momentum" in report.quantities
    assert report.quantities["total_momentum"].passed
    assert "floating base" in render.to_markdown(report)
    assert ps.validate("solo12", samples=4).robot["base"] == "fixed"


def test_validate_with_mimic_couples_the_fingers_and_names_them():
    report = ps.validate("panda", mimic=True, samples=20, seed=1, tolerance=1e-10)
    assert report.passed, report.failed
    assert report.robot["mimic"] == ["panda_finger_joint2"]
    assert report.robot["dof"] == 8


def test_assert_matches_pinocchio_takes_the_base_and_mimic_options():
    assert_matches_pinocchio("baxter", mimic=True, floating_base=True, samples=8, tolerance=1e-10)


def test_a_chain_loaded_fixed_cannot_be_validated_as_floating():
    with pytest.raises(ps.PhasescrewError, match="fixed base"):
        ps.validate(ps.load_robot("solo12"), floating_base=True, samples=2)


def test_cli_floating_base_and_mimic_flags(tmp_path):
    out, err = io.StringIO(), io.StringIO()
    rc = main(["validate", "panda", "--floating-base", "--mimic", "--samples", "16", "--out", str(tmp_path)],
              stdout=out, stderr=err)
    assert rc == 0, err.getvalue()
    text = out.getvalue()
    assert "(floating base, 1 mimic joint(s) coupled)" in text
    assert "floating base, mimic joints coupled" in text.splitlines()[-1]
    rep = json.loads((tmp_path / "panda.json").read_text())
    assert rep["robot"]["base"] == "floating"
    assert rep["robot"]["mimic"] == ["panda_finger_joint2"]
    assert rep["passed"]
