"""``phasescrew bench``'s derivative pairs: their rows, peers, growth fit and report section (no timings checked)."""

from __future__ import annotations

import pytest

from phasescrew import schemas
from phasescrew.bench import DERIVATIVES, bench_robot, growth, render_markdown


@pytest.fixture(scope="module")
def rows():
    out = []
    for robot in ("ur5", "xarm7"):
        out += bench_robot(robot, batch=8, repeat=1, threads=(1,), backends=("compiled",))
    return out


def test_every_derivative_is_paired_with_pinocchios_derivative_algorithm_per_state(rows):
    deriv = [r for r in rows if r["quantity"] in DERIVATIVES]
    assert {(r["robot"], r["quantity"], r["out_reused"]) for r in deriv} == {
        (robot, q, reused) for robot in ("ur5", "xarm7") for q in DERIVATIVES
        for reused in ((False,) if q == "gravity_torque_derivative" else (False, True))}
    for r in deriv:
        assert r["peer"] == DERIVATIVES[r["quantity"]]
        assert r["per_state_loop"]
        assert r["peer_threads"] == 1
        assert r["batch"] == 8
        assert r["ours_best_us"] > 0
        assert r["peer_best_us"] > 0
        assert r["ratio_best"] == pytest.approx(r["ours_best_us"] / r["peer_best_us"])


def test_growth_exponent_of_dtau_dq_is_fitted_against_its_target(rows):
    fit = {g["quantity"]: g for g in growth(rows)}
    g = fit["inverse_dynamics_derivatives"]
    assert g["robots"] == 2
    assert g["target"] == 2.1
    assert g["peer"] == "computeRNEADerivatives"
    assert g["ours"] is not None
    assert g["peer_exponent"] is not None


def test_bench_report_has_a_derivative_section_and_conforms_to_the_schema(rows):
    result = {"schema": schemas.BENCH, "machine": {"cpu": "x", "cores": 2, "python": "3", "numpy": "2",
                                                   "numba": "0", "pinocchio": "4"},
              "settings": {"robots": ["ur5", "xarm7"], "batch": 8, "repeat": 1, "threads": [1],
                           "backends": ["compiled"]},
              "rows": rows, "growth": growth(rows), "memory": [], "latency": None, "notes": [],
              "load_average_start": None, "load_average_end": None}
    schemas.check(result)
    md = render_markdown(result)
    section = md.split("derivatives, against Pinocchio's derivative algorithms per state")[1]
    assert "computeRNEADerivatives" in section
    assert "computeABADerivatives" in section
