"""Precision-aware verdicts of the solve quantities, the arbiter, vacuous passes and the floating-base hint.

The verdict, the diagnosis's ``precision`` hypothesis and the conformance matrix's mark read one per-state bound:
checked on the twin-axes arm of ``tests/precision_cases.py`` (cond(M) ~ 1e9), where Pinocchio's own solve of
``dH_dp`` is off by ~2e-8 and an implementation more accurate than it passes at precision.

The robot: ur5 with its three wrist links made 1e-4 kg with 1e-10 kg m^2 inertias (cond(M) 1e10 fixed, 2e11 free).
A correct engine differs from Pinocchio there by up to ~3e-7 on dFD_dq (beyond the flat 1e-9), within the first-order
bound of each state's solve; a planted error of 1e-6 of the scale on forward_dynamics is beyond its bound (~1e-8).
"""

from __future__ import annotations

import re

import numpy as np
import pytest
from precision_cases import STATES, ClosedForm, twin_axes

import phasescrew as ps
from phasescrew import engine, schemas
from phasescrew.compare.comparison import run_comparison
from phasescrew.compare.verdicts import floating_base_hint
from phasescrew.conformance.cells import rows_of
from phasescrew.conformance.render import cell_summary
from phasescrew.diagnosis.api import precision_bands
from phasescrew.reference.precision import solve_factor
from phasescrew.report import render as rp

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


class _Declared(ClosedForm):
    """The twin-axes arm's closed form (more accurate than Pinocchio), declared float64: the verdict and the
    diagnosis then judge it at the same precision."""

    DTYPE = "float64"


class _Off(_Declared):
    """The same with a seeded error of 1e-4 of the scale on dH_dp, far beyond its bound (about 1e-6)."""

    def dH_dp(self, chain, q, p):
        x = super().dH_dp(chain, q, p)
        return x + 1e-4 * np.max(np.abs(x)) * np.random.default_rng(11).uniform(0.5, 1.0, x.shape)


def test_the_verdict_the_diagnosis_and_the_conformance_mark_read_one_per_state_bound():
    chain, quantities = twin_axes(), ("mass_matrix", "dH_dp")
    run = run_comparison(chain, _Declared, quantities=quantities, samples=STATES)
    r = ps.validate(chain, implementation=_Declared, quantities=quantities, samples=STATES)
    e = r.quantities["dH_dp"]
    assert e.max_rel_error > 1e-9                 # Pinocchio's own solve is off by ~2e-8 here
    assert e.passed
    assert e.agrees_at_precision
    # the diagnosis's per-state limits are the verdict's, state by state (float64 both)
    over = np.flatnonzero(run.solve_bounds["dH_dp"] > 0)
    assert over.size == e.solve_bound.states_over_tolerance
    scale = {"dH_dp": float(run.results["dH_dp"].scale)}
    _, limits = precision_bands(chain, run.reference, run.inputs, scale, "float64", run.tolerance)
    k = solve_factor(chain, "float64")
    np.testing.assert_allclose(limits["dH_dp"][over], run.tolerance + k * run.solve_bounds["dH_dp"][over] / scale["dH_dp"],
                               rtol=1e-12)
    assert e.solve_bound.bound == pytest.approx(k * run.solve_bounds["dH_dp"][e.solve_bound.state] / scale["dH_dp"])
    assert run.solve_amplification["dH_dp"] == pytest.approx(np.max(run.solve_bounds["dH_dp"]) / scale["dH_dp"])
    # a pass at precision: nothing for the diagnosis, the mark ≈ in the matrix
    assert ps.diagnose(chain, _Declared, quantities=quantities, samples=STATES, time_budget=10).top("dH_dp") is None
    outcome = {"report": r, "offered": set(quantities), "error": None}
    assert cell_summary(rows_of("closed_form", "twin_axes", outcome))["kind"] == "precision"
    # beyond the bound: it fails, the diagnosis does not put it down to float64 rounding, the matrix says ✗
    bad = ps.validate(chain, implementation=_Off, quantities=quantities, samples=STATES)
    assert bad.quantities["dH_dp"].status.value == "failed"
    assert bad.quantities["dH_dp"].solve_bound.beyond_bound == STATES
    found = bad.quantities["dH_dp"].diagnosis
    assert found
    assert not any(x["hypothesis"] == "precision" and x["explains"] for x in found)
    outcome = {"report": bad, "offered": set(quantities), "error": None}
    assert cell_summary(rows_of("closed_form", "twin_axes", outcome))["kind"] == "disagrees"
