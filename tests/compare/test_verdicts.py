"""Precision-aware verdicts of the solve quantities, the arbiter, vacuous passes and the floating-base hint.

The robot: ur5 with its three wrist links made 1e-4 kg with 1e-10 kg m^2 inertias (cond(M) 1e10 fixed, 2e11 free).
A correct engine differs from Pinocchio there by up to ~3e-7 on dFD_dq (beyond the flat 1e-9), within the first-order
bound of each state's solve; a planted error of 1e-6 of the scale on forward_dynamics is beyond its bound (~1e-8).
"""

from __future__ import annotations

import re

import numpy as np
import pytest

import phasescrew as ps
from phasescrew import engine, schemas
from phasescrew.report import render as rp
from phasescrew.compare.verdicts import floating_base_hint

SAMPLES = 12


def _light_wrist_ur5() -> str:
    text = ps.load_robot("ur5").urdf_text
    for link in ("wrist_1_link", "wrist_2_link", "wrist_3_link"):
        block = re.search(rf'<link name="{link}".*?</link>', text, re.S).group(0)
        light = re.sub(r'<mass value="[^"]*"', '<mass value="0.0001"', block)
        light = re.sub(r'(i(?:xx|yy|zz))="[^"]*"', r'\1="1e-10"', light)
        text = text.replace(block, light)
    return text


@pytest.fixture(scope="module", params=[False, True], ids=["fixed", "free"])
def light(request):
    return ps.load_urdf(_light_wrist_ur5(), floating_base=request.param)


def _schema_check(report):
    jsonschema = pytest.importorskip("jsonschema")
    jsonschema.Draft202012Validator(schemas.schema(schemas.VALIDATE)).validate(report.to_dict())


def test_a_light_wristed_ur5_passes_at_precision_derivatives_included(light):
    r = ps.validate(light, samples=SAMPLES, diagnose=False)
    assert r.passed, str(r)
    d = r.quantities["dFD_dq"]
    assert d.max_rel_error > 1e-9
    assert d.agrees_at_precision
    assert d.status.value == "passed"
    assert d.solve_bound.states_over_tolerance > 0
    assert d.solve_bound.beyond_bound == 0
    assert d.solve_bound.condition_number > 1e9
    cond = r.diagnostics["conditioning"]
    assert set(cond["smallest_eigenvector_joints"]) <= {"wrist_1_joint", "wrist_2_joint", "wrist_3_joint"}
    assert {b["link"] for b in cond["lightest_bodies"]} == {"wrist_1_link", "wrist_2_link", "wrist_3_link"}
    assert rp.robot_verdict(r) == "pass at precision"
    assert "pass at precision" in rp.report_texts(r)["md"]
    _schema_check(r)


class _Planted:
    """phasescrew's engine with a seeded error of 1e-6 of the largest value added to forward_dynamics."""

    mass_matrix = staticmethod(engine.mass_matrix)

    @staticmethod
    def forward_dynamics(chain, q, v, tau):
        fd = engine.forward_dynamics(chain, q, v, tau)
        return fd + 1e-6 * np.max(np.abs(fd)) * np.random.default_rng(3).uniform(0.5, 1.0, fd.shape)


def test_a_planted_1e6_forward_dynamics_error_fails_beyond_its_bound_and_the_arbiter_sides_with_pinocchio(light):
    r = ps.validate(light, implementation=_Planted, samples=SAMPLES, diagnose=False,
                    quantities=("mass_matrix", "forward_dynamics"))
    fd = r.quantities["forward_dynamics"]
    assert not r.passed
    assert fd.status.value == "failed"
    assert not fd.agrees_at_precision
    assert fd.solve_bound.beyond_bound == SAMPLES
    assert fd.solve_bound.bound < 1e-7
    assert fd.arbiter["closer"] == "pinocchio"
    assert fd.arbiter["implementation_error"] > 1e-7
    assert fd.arbiter["pinocchio_error"] < 1e-11
    _schema_check(r)


def test_a_robot_without_mass_passes_vacuously():
    urdf = ('<robot name="ghost"><link name="a"/><link name="b"/><joint name="j" type="revolute">'
            '<parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" '
            'velocity="1"/></joint></robot>')
    r = ps.validate(ps.load_urdf(urdf), samples=4, diagnose=False)
    assert r.passed
    assert "no mass" in r.diagnostics["vacuous"]
    assert rp.summary_table([r])[1][2] == "pass (vacuous)"
    assert any(e.vacuous for e in r.quantities.values())
    _schema_check(r)


def _legged(root: str) -> str:
    inertial = '<inertial><mass value="2"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>'
    return (f'<robot name="hopper">{root}<link name="body">{inertial}</link><link name="leg">{inertial}</link>'
            '<joint name="hip" type="revolute"><parent link="body"/><child link="leg"/><origin xyz="0 0 -0.3"/>'
            '<axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>')


def test_a_fixed_base_urdf_whose_root_link_has_mass_gets_the_floating_base_hint():
    assert "--floating-base" in floating_base_hint(ps.load_urdf(_legged("")))
    assert floating_base_hint(ps.load_urdf(_legged(""), floating_base=True)) is None
    world = '<link name="world"/><joint name="fix" type="fixed"><parent link="world"/><child link="body"/></joint>'
    assert floating_base_hint(ps.load_urdf(_legged(world))) is None
    r = ps.validate(ps.load_urdf(_legged("")), samples=2, diagnose=False)
    assert "--floating-base" in r.diagnostics["floating_base_hint"]
    assert any("--floating-base" in n for n in r.diagnostics["notes"])
