"""What a person reads of a diagnosis: one function (``diagnose.shown``) and every renderer through it.

The entry lists below are written here, in the form the diagnosis gives (a derivative's list opens with its
localization); the claims are about what is shown, never about how the entries were found.
"""

from __future__ import annotations

import io
import types
import warnings

import numpy as np
import pytest

import phasescrew as ps
from phasescrew import engine as E
from phasescrew.conformance import render as conformance_render
from phasescrew.report import render
from phasescrew.diagnosis import cause_label, cause_sentence
from phasescrew.report.shown import shown
from phasescrew.report.junit import validate_cases
from phasescrew.compare.values import quantity_value

LOCALIZATION = {"hypothesis": "localization", "target": ["elbow_joint"], "residual_max_rel_error": None,
                "explains": False, "evidence": "dtau_dq: the derivative along elbow_joint is off (column 2)"}
TRANSPOSED = {"hypothesis": "transposed", "target": "dtau_dq", "residual_max_rel_error": 2e-16, "explains": True,
              "evidence": "dtau_dq agrees with the transpose of Pinocchio's"}
CLOSE = {"hypothesis": "gravity", "target": None, "residual_max_rel_error": 2.5e-16, "explains": False,
         "evidence": "closest, does not explain: gravity is reversed: ...",
         "reason": "would agree with Pinocchio to 2e-16, but then potential_energy would fail (they agree as they are)"}


def test_the_first_entry_that_explains_is_shown_with_the_localization_as_context():
    s = shown([LOCALIZATION, {**CLOSE, "hypothesis": "base_linear_first"}, TRANSPOSED])
    assert s.explains
    assert s.label == "transposed [dtau_dq]"
    assert s.sentence().startswith("dtau_dq agrees with the transpose")
    assert "localization: dtau_dq: the deriv" in \
        s.sentence()
    assert cause_label([LOCALIZATION, TRANSPOSED]) == "transposed [dtau_dq]"


def test_nothing_explaining_is_unexplained_with_where_and_the_closest_entries_reasons():
    s = shown([LOCALIZATION, CLOSE])
    assert not s.explains
    assert s.label == "unexplained [elbow_joint]"
    said = s.sentence()
    assert "column 2" in said
    assert "closest, does not explain: gravity" in said
    assert "but then potential_energy would fail" in said                # the reason, not a bare residual


def test_no_diagnosis_shows_nothing():
    assert shown([]) is None
    assert cause_label(()) == "-"
    assert cause_sentence(None) == ""


@pytest.fixture(scope="module")
def transposed_report():
    """ur5 with a transposed dtau_dq and an exception in C: one validate, every renderer reads it."""
    def dtau_dq(c, q, v, a):
        return np.swapaxes(E.inverse_dynamics_derivatives(c, q, v, a)[0], -1, -2)

    def coriolis_matrix(c, q, v):
        raise ValueError("the solver failed\nline two: the joint limits")
    impl = types.SimpleNamespace(dtau_dq=dtau_dq, mass_matrix=E.mass_matrix, coriolis_matrix=coriolis_matrix)
    return ps.validate("ur5", implementation=impl, samples=4)


def test_every_renderer_shows_the_explaining_derivative_entry(transposed_report):
    r = transposed_report
    row = [x for x in render.summary_table([r])[1:]][0]
    assert "transposed [dtau_dq]" in row[-1]                                          # the CLI table
    assert "| transposed [dtau_dq] |" in render.to_markdown(r)                        # Markdown cause column
    assert "- dtau_dq: dtau_dq agrees with the transpose" in render.to_markdown(r)    # its Diagnosis section
    assert "transposed [dtau_dq]" in render.to_html(r)
    case = next(c for c in validate_cases(r) if c.name == "dtau_dq")
    assert "diagnosis: transposed [dtau_dq]: dtau_dq agrees with the transpose" in case.message       # JUnit, pytest
    assert "closest, does not explain" not in case.message


def test_assert_matches_pinocchio_says_the_shown_cause():
    impl = types.SimpleNamespace(dtau_dq=lambda c, q, v, a: np.swapaxes(
        E.inverse_dynamics_derivatives(c, q, v, a)[0], -1, -2))
    with pytest.raises(AssertionError, match=r"diagnosis: transposed \[dtau_dq\]"):
        ps.testing.assert_matches_pinocchio("ur5", impl, samples=3)


def test_the_conformance_matrix_lists_each_disagreement_with_its_shown_cause(transposed_report):
    from phasescrew.conformance.cells import rows_of
    rows = rows_of("mine", "ur5", {"report": transposed_report, "offered": ("dtau_dq", "mass_matrix",
                                                                             "coriolis_matrix"), "error": None})
    derivative = next(x for x in rows if x["quantity"] == "dtau_dq")
    assert derivative["method"] == "analytical"
    assert derivative["tolerance"] == 1e-9
    doc = {"settings": {"robots": ["ur5"], "samples": 4, "seed": 0, "tolerance": 1e-9},
           "versions": {"pinocchio": "-", "phasescrew": "-", "numpy": "-", "python": "-"}, "error_measure": "-",
           "peers": [{"name": "mine", "version": "1", "available": True, "reason": None}], "rows": rows}
    md = conformance_render.to_markdown(doc)
    assert "dID/dq 1.1e-01 (transposed [dtau_dq])" in md or "(transposed [dtau_dq])" in md
    assert "line two: the joint limits" in md                                           # the message whole


def test_an_error_row_prints_the_exceptions_last_line(transposed_report):
    assert render.error_lines(transposed_report) == ["error in coriolis_matrix: ValueError: the solver failed "
                                                     "line two: the joint limits"]


def test_a_c_level_system_error_shows_the_message_it_wraps_and_what_was_printed(capfd):
    import os

    def mass_matrix(c, q):
        os.write(1, b"calculateMassMatrix: expected 6 joint positions\n")
        try:
            raise RuntimeError("Error calculating mass matrix")
        except RuntimeError as exc:
            raise SystemError("<built-in function calculateMassMatrix> returned a result with an exception "
                              "set") from exc
    chain = ps.load_robot("ur5")
    from phasescrew.compare.protocol import bind
    states = ps.reference.draw_states(chain, 2, seed=0)
    r = quantity_value(bind(types.SimpleNamespace(mass_matrix=mass_matrix), chain), "mass_matrix", chain,
                       {**states, "p": states["v"]})
    assert r.reason.startswith("RuntimeError: Error calculating mass matrix; it printed: calculateMassMatrix: "
                               "expected 6 joint positions; reported by C code as SystemError: ")
    assert "expected 6 joint positions" in capfd.readouterr().out        # passed on, not swallowed


def test_the_x_tolerance_column_is_relative_to_the_band_used():
    class Differences:
        derivative_method, derivative_step = "finite_difference", 1e-6

        @staticmethod
        def dg_dq(c, q):
            return E.gravity_torque_derivative(c, q) * (1 + 3e-5)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = ps.validate("ur5", implementation=Differences, samples=3)
    e = r.quantities["dg_dq"]
    row = render.summary_table([r])[1]
    assert float(row[5]) == pytest.approx(e.max_rel_error / e.tolerance, rel=0.06)     # not relative to 1e-9
    assert e.tolerance > 1e-9
    out = io.StringIO()
    out.write(render.to_markdown(r))
    assert f"| {e.max_rel_error / e.tolerance:.1e} |" in out.getvalue()
