"""The harness: ``phasescrew.validate``, ``Report`` and ``assert_matches_pinocchio``.

Error measure (``phasescrew.reference.metrics``): per state, max |ours - ref| over the
largest |ref| of the quantity over all states (relative, ref = Pinocchio).
The wrong implementations below are built from the engine by a known
perturbation, so the expected verdict follows from the perturbation, not
from the code under test: a mass matrix scaled by 1 + 1e-6 is off by exactly
1e-6 relative (> 1e-9); a gravity torque with one joint's sign flipped is off
by 2 |g_j| / max|g|, of order 1.
"""

from __future__ import annotations

import json
import math
import types

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings

import phasescrew as ps
from phasescrew.report.render import write_report
from phasescrew import engine as dynamics
from phasescrew._io import jsonable
from phasescrew.reference.quantities import DERIVATIVE_NAMES
from phasescrew.compare.validate import DEFAULT_ROBOTS
from phasescrew.compare.protocol import QUANTITIES
from phasescrew.report.result import SCHEMA
from phasescrew.testing import assert_matches_pinocchio
from phasescrew.testing.strategies import chains

SAMPLES = 200
SEED = 3


@pytest.fixture(scope="module")
def ur5_report():
    return ps.validate("ur5", samples=SAMPLES, seed=SEED)


def _engine_namespace(**overrides):
    funcs = {k: getattr(dynamics, k) for k in QUANTITIES}
    funcs.update(overrides)
    return types.SimpleNamespace(**funcs)


def _wrong_mass(chain, q):
    return dynamics.mass_matrix(chain, q) * (1.0 + 1e-6)


def _wrong_gravity(chain, q):
    g = dynamics.gravity_torque(chain, q).copy()
    g[..., 1] *= -1.0          # ur5's shoulder_lift_joint carries most of the gravity torque
    return g


# --------------------------------------------------------------------------- the engine passes

def test_ur5_passes_every_quantity(ur5_report):
    r = ur5_report
    assert r.passed
    assert set(r.quantities) == set(QUANTITIES) | set(DERIVATIVE_NAMES)     # the engine provides the derivatives
    for k, e in r.quantities.items():
        assert e.status == "passed", (k, e)
        assert 0.0 <= e.median_rel_error <= e.p99_rel_error <= e.max_rel_error <= 1e-9


def test_report_schema_fields(ur5_report):
    d = ur5_report.to_dict()
    assert d["schema"] == SCHEMA
    assert {"robot", "settings", "versions", "quantities", "diagnostics", "passed"} <= set(d)
    assert set(d["robot"]) >= {"name", "source", "sha256", "dof", "joint_names"}
    assert d["robot"]["dof"] == 6
    assert len(d["robot"]["joint_names"]) == 6
    assert len(d["robot"]["sha256"]) == 64
    assert d["settings"]["samples"] == SAMPLES
    assert d["settings"]["seed"] == SEED
    assert d["settings"]["tolerance"] == 1e-9
    assert set(d["versions"]) >= {"phasescrew", "pinocchio", "numpy", "python"}
    assert "max_k |ours_s,k - ref_s,k| / D" in d["error_measure"]
    e = d["quantities"]["mass_matrix"]
    assert set(e) >= {"max_rel_error", "median_rel_error", "p99_rel_error", "passed", "worst_state"}
    w = e["worst_state"]
    for key in ("q", "v", "a", "tau", "p"):
        assert len(w[key]) == 6
    assert np.shape(w["ours"]) == np.shape(w["ref"]) == (6, 6)
    json.dumps(d, allow_nan=False)          # strict JSON


def test_worst_state_reproduces_the_error(ur5_report):
    """The worst state's inputs and values give back the reported maximum (anyone can re-check it)."""
    e = ur5_report.quantities["inverse_dynamics"]
    w = e.worst_state
    chain = ps.load_robot("ur5")
    ours = ps.inverse_dynamics(chain, w.inputs["q"], w.inputs["v"], w.inputs["a"])
    np.testing.assert_allclose(ours, w.ours, rtol=1e-13, atol=0)
    assert np.max(np.abs(w.ours - w.ref)) / e.scale == e.max_rel_error


def test_same_seed_same_robot_and_quantities(ur5_report):
    again = ps.validate("ur5", samples=SAMPLES, seed=SEED).to_dict()
    first = ur5_report.to_dict()
    assert again["robot"] == first["robot"]
    assert again["quantities"] == first["quantities"]
    other = ps.validate("ur5", samples=SAMPLES, seed=SEED + 1).to_dict()
    assert other["quantities"] != first["quantities"]


def test_robot_forms_agree(ur5_report):
    """A Chain, a name, a path and the URDF text validate the same robot."""
    chain = ps.load_robot("ur5")
    base = ur5_report.to_dict()["quantities"]
    for form in (chain, str(ps.robot_path("ur5")), chain.urdf_text):
        assert ps.validate(form, samples=SAMPLES, seed=SEED).to_dict()["quantities"] == base


# --------------------------------------------------------------------------- wrong implementations

def test_mass_matrix_off_by_1e6_fails_mass_matrix_alone():
    r = ps.validate("ur5", samples=SAMPLES, seed=SEED, implementation=_engine_namespace(mass_matrix=_wrong_mass))
    assert not r.passed
    assert r.failed == ["mass_matrix"]
    assert r.quantities["mass_matrix"].max_rel_error == pytest.approx(1e-6, rel=1e-6)
    assert all(e.status == "passed" for k, e in r.quantities.items() if k != "mass_matrix")


def test_flipped_gravity_sign_fails_gravity_alone():
    impl = types.SimpleNamespace(gravity_torque=_wrong_gravity, mass_matrix=dynamics.mass_matrix,
                                 inverse_dynamics=dynamics.inverse_dynamics, dH_dp=dynamics.dH_dp)
    r = ps.validate("ur5", samples=SAMPLES, seed=SEED, implementation=impl)
    assert r.failed == ["gravity_torque"]
    assert r.quantities["gravity_torque"].max_rel_error > 0.1
    for k in ("mass_matrix", "inverse_dynamics", "dH_dp"):
        assert r.quantities[k].status == "passed"
    for k in set(QUANTITIES) - {"gravity_torque", "mass_matrix", "inverse_dynamics", "dH_dp"}:
        e = r.quantities[k]
        assert e.status == "skipped"
        assert e.passed is None
        assert k in e.reason


def test_raising_function_is_a_failure_not_a_crash():
    def boom(chain, q):
        raise RuntimeError("not implemented for trees")

    def wrong_shape(chain, q):
        return np.zeros((q.shape[0], 3))
    impl = types.SimpleNamespace(mass_matrix=dynamics.mass_matrix, gravity_torque=boom, potential_energy=wrong_shape)
    r = ps.validate("ur5", samples=20, implementation=impl)
    assert not r.passed
    assert r.quantities["gravity_torque"].status == "error"
    assert "RuntimeError: not implemented for trees" in r.quantities["gravity_torque"].reason
    assert "shape" in r.quantities["potential_energy"].reason
    assert r.quantities["mass_matrix"].status == "passed"
    json.dumps(r.to_dict(), allow_nan=False)


def test_nan_output_fails_and_stays_json_safe():
    impl = types.SimpleNamespace(kinetic_energy=lambda c, q, v: np.full(q.shape[0], np.nan))
    r = ps.validate("paper_2dof", samples=10, implementation=impl)
    e = r.to_dict()["quantities"]["kinetic_energy"]
    assert e["status"] == "failed"
    assert e["max_rel_error"] == "inf"
    assert e["worst_state"]["ours"] == "nan"
    json.dumps(r.to_dict(), allow_nan=False)


def test_per_state_implementation():
    """``batched = False``: functions of one state are called state by state."""
    class PerState:
        batched = False

        def mass_matrix(self, chain, q):
            assert q.shape == (chain.dof,)
            return dynamics.mass_matrix(chain, q)
    r = ps.validate("paper_2dof", samples=15, implementation=PerState())
    assert r.passed
    assert r.checked == ["mass_matrix"]
    assert r.settings["implementation"].endswith("PerState")


def test_assert_matches_pinocchio_raises_with_useful_message():
    impl = _engine_namespace(mass_matrix=_wrong_mass)
    with pytest.raises(AssertionError) as info:
        assert_matches_pinocchio("ur5", impl, quantities=["mass_matrix", "gravity_torque"], samples=50)
    msg = str(info.value)
    assert "mass_matrix" in msg
    assert "1.000e-06" in msg
    assert "q=[" in msg
    assert "Pinocchio" in msg
    assert "gravity_torque" not in msg.split("\n", 1)[1]
    report = assert_matches_pinocchio("ur5", dynamics, samples=50)
    assert report.passed


def test_assert_matches_pinocchio_requested_but_missing():
    impl = types.SimpleNamespace(mass_matrix=dynamics.mass_matrix)
    with pytest.raises(AssertionError, match="gravity_torque: not checked"):
        assert_matches_pinocchio("paper_1dof", impl, quantities=["mass_matrix", "gravity_torque"], samples=5)


@settings(deadline=None, max_examples=15, suppress_health_check=[HealthCheck.too_slow])
@given(chains(max_joints=5))
def test_engine_matches_pinocchio_on_random_trees(chain):
    """Direct quantities to 1e-9; the four solving M v = p to max(1e-9, 10 cond(M) eps).

    Random trees reach cond(M) ~ 1e13 (measured over 300 draws: dH_dp error
    3e-4 at cond 1.1e13), where no implementation can do better than cond eps.
    cond(M) is measured here on Pinocchio's M, independently of the harness.
    """
    from phasescrew.compare.protocol import HAMILTONIAN
    from phasescrew.reference.metrics import draw_states
    from phasescrew.reference import PinocchioReference
    direct = [k for k in QUANTITIES if k not in HAMILTONIAN]
    assert_matches_pinocchio(chain, None, quantities=direct, tolerance=1e-9, samples=20, seed=1)
    M = PinocchioReference(chain).mass_matrix(draw_states(chain.dof, 20, 1)["q"])
    tol = max(1e-9, 10 * float(np.max(np.linalg.cond(M))) * np.finfo(float).eps)
    assert_matches_pinocchio(chain, None, quantities=HAMILTONIAN, tolerance=tol, samples=20, seed=1)


# --------------------------------------------------------------------------- diagnostics and edge cases

def test_singular_mass_matrix_skips_hamiltonian_side():
    urdf = """<robot name="massless_tip">
      <link name="base"/>
      <link name="l1"><inertial><mass value="1"/><origin xyz="0.5 0 0"/>
        <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
      <link name="l2"/>
      <joint name="j1" type="continuous"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/></joint>
      <joint name="j2" type="continuous"><parent link="l1"/><child link="l2"/><axis xyz="0 0 1"/></joint>
    </robot>"""
    with pytest.warns(ps.URDFWarning):
        r = ps.validate(urdf, samples=20)
    for k in ("dH_dp", "dH_dq", "momentum_rate", "hamiltonian"):
        assert r.quantities[k].status == "skipped"
        assert "singular" in r.quantities[k].reason
    assert r.quantities["mass_matrix"].status == "passed"
    assert r.passed
    assert any("singular" in n and "j2" in n for n in r.diagnostics["notes"])
    assert r.diagnostics["loader_warnings"]


def test_condition_number_note_and_honest_failure():
    r = ps.validate("ur5", samples=30, seed=0, tolerance=0.0)
    note = [n for n in r.diagnostics["notes"] if "condition number" in n][0]
    assert "cond(M) eps" in note
    assert "exceeds the tolerance" in note
    from phasescrew.reference.metrics import draw_states
    from phasescrew.reference import PinocchioReference
    M = PinocchioReference(ps.load_robot("ur5")).mass_matrix(draw_states(6, 30, 0)["q"])
    cond = float(np.max(np.linalg.cond(M)))
    assert r.diagnostics["max_condition_number"] == pytest.approx(cond, rel=1e-6)


def test_loader_warnings_are_reported():
    with pytest.warns(ps.URDFWarning):
        r = ps.validate("panda", samples=10)
    assert any("mimic" in w for w in r.diagnostics["loader_warnings"])
    assert any("mimic" in n for n in r.diagnostics["pinocchio_notes"])


def test_bad_inputs_raise():
    with pytest.raises(ps.URDFError, match="no such URDF file"):
        ps.validate("/no/such/robot.urdf")
    with pytest.raises(LookupError):
        ps.validate("no_such_robot_name")
    with pytest.raises(ValueError, match="none of"):
        ps.validate("ur5", implementation=object())
    with pytest.raises(ValueError, match="samples"):
        ps.validate("ur5", samples=0)
    with pytest.raises(ValueError, match="unknown quantities"):
        ps.validate("ur5", quantities=["mass"])


def test_jsonable_non_finite():
    assert jsonable([math.inf, -math.inf, math.nan, 1.5, np.float64(2.0), np.int64(3)]) == \
        ["inf", "-inf", "nan", 1.5, 2.0, 3]


def test_default_set_is_fixed_base_arms_that_load():
    import warnings
    assert {"paper_1dof", "paper_2dof", "ur5", "panda", "xarm7"} <= set(DEFAULT_ROBOTS)
    for name in DEFAULT_ROBOTS:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ps.URDFWarning)
            chain = ps.load_robot(name)
        assert 1 <= chain.dof <= 9, name
        assert not chain.singular_joints, name


# --------------------------------------------------------------------------- writers

def test_write_reports(tmp_path, ur5_report):
    paths = write_report(ur5_report, tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ur5.html", "ur5.json", "ur5.md"]
    assert json.loads(paths["json"].read_text())["quantities"] == ur5_report.to_dict()["quantities"]
    md = paths["md"].read_text()
    assert "| mass_matrix | pass |" in md
    assert "Error measure" in md
    html = paths["html"].read_text()
    assert html.count('<img alt="per-state error histograms') == 1
    assert 'src="data:image/png;base64,' in html
    assert "http://" not in html
    assert "https://" not in html


def test_writers_take_streams(ur5_report):
    import io
    from phasescrew.report import render as rp
    buf = io.StringIO()
    rp.write_json(ur5_report, buf)
    assert json.loads(buf.getvalue())["schema"] == SCHEMA
    buf = io.StringIO()
    rp.write_index_markdown([ur5_report], buf)
    assert "1 of 1 robots pass" in buf.getvalue()


def test_histogram_png_is_a_png(ur5_report):
    from phasescrew.report import render as rp
    png = rp.histogram_png(ur5_report)
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(png) > 10_000
