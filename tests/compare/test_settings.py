"""The settings of a run (:class:`phasescrew.compare.RunSettings`) and the entry points' one signature.

Oracles: the same run given as ``settings=RunSettings(...)`` and as keywords gives the same report, bit for bit;
each bad setting is refused at construction with a message naming it; every entry point takes
``(robot, implementation=None, *, settings=None, **keywords)``.
"""

from __future__ import annotations

import inspect

import numpy as np
import pytest

import phasescrew as ps
from phasescrew import engine
from phasescrew.compare import RunSettings, run_comparison
from phasescrew.compare.settings import run_settings
from phasescrew.conformance import run_matrix
from phasescrew.errors import InvalidInputError, InvalidTypeError
from phasescrew.testing import assert_matches_pinocchio

QUANTITIES = ("mass_matrix", "gravity_torque", "inverse_dynamics")


@pytest.mark.parametrize(("fields", "words"), [
    ({"samples": 0}, "samples must be at least 1"),
    ({"tolerance": float("nan")}, "tolerance must be a finite number >= 0"),
    ({"tolerance": -1e-9}, "tolerance must be a finite number >= 0"),
    ({"quantities": ["mass_matrix", "mass_matrx"]}, "unknown quantities \\['mass_matrx'\\]"),
    ({"derivative_samples": 0}, "derivative_samples must be at least 1"),
    ({"timeout": 5.0}, "timeout must be a positive number of seconds, with isolate=True"),
    ({"isolate": True, "timeout": -1.0}, "timeout must be a positive number"),
    ({"backend": "cuda"}, "backend must be one of 'auto', 'compiled', 'numpy'"),
    ({"armature": "some"}, "armature must be 'zero' or 'model'"),
    ({"dtype": "float16"}, "dtype must be one of"),
    ({"jobs": 0}, "jobs must be a positive integer"),
    ({"jobs": True}, "jobs must be a positive integer"),
])
def test_a_bad_setting_is_refused_at_construction_naming_it(fields, words):
    with pytest.raises(InvalidInputError, match=words):
        RunSettings(**fields)


def test_settings_are_frozen_and_checked_into_their_types():
    s = RunSettings(samples="12", tolerance=1, quantities="mass_matrix, gravity_torque", frames=["a", "b"])
    assert (s.samples, s.tolerance, s.quantities, s.frames) == (12, 1.0, ("mass_matrix", "gravity_torque"), ("a", "b"))
    with pytest.raises(AttributeError):
        s.samples = 3                       # frozen
    assert RunSettings.of(s, seed=4, timeout=None).seed == 4
    assert RunSettings.of(s, seed=4).samples == 12
    with pytest.raises(InvalidTypeError, match="unknown setting"):
        RunSettings.of(s, sample=3)


def test_keywords_go_to_the_settings_or_the_load_options_and_an_unknown_one_is_named():
    run, load = run_settings(None, None, {"samples": 7, "floating_base": True, "strict": True})
    assert run.samples == 7
    assert load.floating_base
    assert load.strict
    with pytest.raises(InvalidTypeError, match="unknown keyword argument\\(s\\) sampels"):
        run_settings(None, None, {"sampels": 7})


def test_validate_with_settings_is_validate_with_keywords_bit_for_bit(paper_2dof):
    by_keywords = ps.validate(paper_2dof, engine, samples=9, seed=3, quantities=QUANTITIES)
    by_settings = ps.validate(paper_2dof, engine, settings=RunSettings(samples=9, seed=3, quantities=QUANTITIES))
    strip = lambda d: {k: v for k, v in d.items() if k != "timings_s"}    # noqa: E731
    assert strip(by_settings.to_dict()) == strip(by_keywords.to_dict())
    for k in QUANTITIES:
        np.testing.assert_array_equal(by_settings.errors[k], by_keywords.errors[k])
    # keywords amend the settings given (the thin front)
    amended = ps.validate(paper_2dof, engine, settings=RunSettings(samples=9, seed=3), quantities=QUANTITIES)
    assert strip(amended.to_dict()) == strip(by_keywords.to_dict())


def test_the_entry_points_share_one_signature():
    for fn in (ps.validate, ps.diagnose, assert_matches_pinocchio):
        params = list(inspect.signature(fn).parameters.values())
        assert [p.name for p in params[:2]] == ["robot", "implementation"], fn
        assert params[1].default is None
        assert params[1].kind is inspect.Parameter.POSITIONAL_OR_KEYWORD
        named = {p.name: p for p in params}
        assert named["settings"].kind is inspect.Parameter.KEYWORD_ONLY
        assert named["settings"].default is None
        assert params[-1].kind is inspect.Parameter.VAR_KEYWORD, fn
    for fn in (run_comparison, run_matrix):
        named = inspect.signature(fn).parameters
        assert named["settings"].kind is inspect.Parameter.KEYWORD_ONLY


def test_run_comparison_refuses_load_options_for_a_chain_already_loaded(paper_2dof):
    with pytest.raises(InvalidInputError, match="unknown setting\\(s\\) floating_base"):
        run_comparison(paper_2dof, engine, floating_base=True)


def test_the_backend_setting_computes_phasescrews_engine_there_and_the_report_says_so(paper_2dof):
    before = engine.get_backend()
    r = ps.validate(paper_2dof, samples=5, quantities=QUANTITIES, backend="numpy")
    assert r.settings["backend"] == "numpy"
    assert {r.quantities[k].backend for k in QUANTITIES} == {"numpy"}     # each result says which engine computed
    assert r.passed
    assert engine.get_backend() == before                # restored after the run
