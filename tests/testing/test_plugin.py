"""The pytest plugin, run by pytester in a project of its own: a faulty implementation fails with the diagnosis
in the output, a correct one passes; the fixtures give chains and states; and phasescrew.testing needs no
hypothesis."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from importlib import metadata

import pinocchio  # noqa: F401 - imported here, before pytester's in-process runs: they restore sys.modules after
import pytest     # each run, and Pinocchio's extension module cannot be imported a second time in one process

import phasescrew.compare  # noqa: F401 - the same for the validation path (it imports the reference)

pytest_plugins = ["pytester"]

# Installed with its entry point, pytest loads the plugin by itself; a checkout not reinstalled since the
# entry point was declared needs it named (naming it twice is an error).
_INSTALLED = any(ep.name == "phasescrew" for ep in metadata.entry_points(group="pytest11"))
PLUGIN = [] if _INSTALLED else ["-p", "phasescrew.testing.plugin"]

IMPLEMENTATIONS = textwrap.dedent('''
    import numpy as np
    import phasescrew as ps


    class Good:
        """Mass matrix and gravity from phasescrew's engine (agrees with Pinocchio)."""

        def __init__(self, chain):
            self.chain = chain

        def mass_matrix(self, chain, q):
            return ps.mass_matrix(chain, q)

        def gravity_torque(self, chain, q):
            return ps.gravity_torque(chain, q)


    class Faulty(Good):
        """The same with the gravity torque of the second joint negated."""

        def gravity_torque(self, chain, q):
            g = ps.gravity_torque(chain, q).copy()
            g[..., 1] *= -1.0
            return g
''')


@pytest.fixture
def project(pytester):
    pytester.makepyfile(plugin_impls=IMPLEMENTATIONS)
    pytester.syspathinsert()
    return pytester


def test_a_faulty_implementation_fails_with_the_diagnosis_in_the_output(project):
    result = project.runpytest(*PLUGIN, "--phasescrew-implementation", "plugin_impls:Faulty",
                               "--phasescrew-robots", "ur5", "--phasescrew-samples", "8", "-rf")
    result.assert_outcomes(passed=1, failed=1)
    result.stdout.fnmatch_lines([
        "ur5: gravity_torque: max relative error 2 > tolerance 1e-09; state *: "
        "g[[]shoulder_lift_joint[]] = * vs *; diagnosis: *shoulder_lift_joint*",
        "FAILED phasescrew[[]ur5[]]::gravity_torque - ur5: gravity_torque*",
    ])
    assert result.ret == pytest.ExitCode.TESTS_FAILED


def test_a_correct_implementation_passes_one_item_per_robot_and_quantity(project):
    result = project.runpytest(*PLUGIN, "--phasescrew-implementation", "plugin_impls:Good",
                               "--phasescrew-robots", "ur5,paper_2dof", "--phasescrew-samples", "8", "-v")
    result.assert_outcomes(passed=4)
    result.stdout.fnmatch_lines(["phasescrew[[]paper_2dof[]]::mass_matrix PASSED*"])


def test_an_unimportable_implementation_is_a_usage_error(project):
    result = project.runpytest(*PLUGIN, "--phasescrew-implementation", "no_such_module_anywhere")
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    result.stderr.fnmatch_lines(["*no_such_module_anywhere*"])


def test_without_the_option_the_plugin_adds_nothing(project):
    project.makepyfile(test_plain="def test_one():\n    assert True\n")
    result = project.runpytest(*PLUGIN)
    result.assert_outcomes(passed=1)


def test_the_fixtures_give_a_chain_per_robot_and_its_states(project):
    project.makepyfile(test_fixtures='''
        def test_states(phasescrew_chain, phasescrew_states):
            assert phasescrew_states["q"].shape == (5, phasescrew_chain.nq)
            assert phasescrew_states["tau"].shape == (5, phasescrew_chain.nv)

        def test_implementation(phasescrew_implementation):
            assert phasescrew_implementation is not None
    ''')
    result = project.runpytest(*PLUGIN, "--phasescrew-robots", "ur5,paper_1dof", "--phasescrew-samples", "5", "-v")
    result.assert_outcomes(passed=2, skipped=1)
    result.stdout.fnmatch_lines(["*test_states?ur5? PASSED*", "*test_states?paper_1dof? PASSED*"])


def test_the_entry_point_is_declared():
    import tomllib
    from pathlib import Path
    pyproject = tomllib.loads((Path(__file__).resolve().parents[2] / "pyproject.toml").read_text(encoding="utf-8"))
    assert pyproject["project"]["entry-points"]["pytest11"] == {"phasescrew": "phasescrew.testing.plugin"}


def test_phasescrew_testing_imports_without_hypothesis():
    code = ("import sys; sys.modules['hypothesis'] = None; import phasescrew.testing as t; "
            "assert callable(t.assert_matches_pinocchio); assert 'hypothesis' not in [m for m in sys.modules "
            "if sys.modules[m] is not None and m.startswith('hypothesis')]")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_the_strategies_are_still_importable_from_phasescrew_testing():
    from phasescrew.testing import chains, urdf_trees
    from phasescrew.testing import strategies
    assert chains is strategies.chains
    assert urdf_trees is strategies.urdf_trees
