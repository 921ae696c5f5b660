"""Every PHASESCREW_* environment variable is checked when the CLI starts: exit 2 and one line naming it."""

from __future__ import annotations

import io

import pytest

from phasescrew.cli.main import main


@pytest.mark.parametrize(("name", "value", "allowed"), [
    ("PHASESCREW_NUM_THREADS", "0", "positive integer"),
    ("PHASESCREW_NUM_THREADS", "-1", "positive integer"),
    ("PHASESCREW_NUM_THREADS", "abc", "positive integer"),
    ("PHASESCREW_BACKEND", "bogus", "'auto', 'compiled' or 'numpy'"),
    ("PHASESCREW_ROBOTS", "/nonexistent/robots", "existing folder"),
    ("PHASESCREW_CACHE_DIR", "/etc/hostname", "folder"),
    ("PHASESCREW_NUMTHREADS", "2", "PHASESCREW_NUM_THREADS"),          # a typo of a name
])
@pytest.mark.parametrize("command", [["robots"], ["validate", "paper_1dof", "--samples", "2"]])
def test_a_bad_environment_variable_is_exit_2_with_one_line_naming_it(monkeypatch, tmp_path, name, value, allowed,
                                                                     command):
    monkeypatch.setenv(name, value)
    out, err = io.StringIO(), io.StringIO()
    code = main([*command, *(["--out", str(tmp_path / "r")] if command[0] == "validate" else [])],
                stdout=out, stderr=err)
    assert code == 2
    lines = err.getvalue().splitlines()
    assert len(lines) == 1, lines
    assert name in lines[0], lines
    assert allowed in lines[0], lines
    assert not (tmp_path / "r").exists()                     # no work done


def test_valid_and_empty_variables_pass(monkeypatch, tmp_path):
    monkeypatch.setenv("PHASESCREW_NUM_THREADS", "2")
    monkeypatch.setenv("PHASESCREW_BACKEND", "")
    out, err = io.StringIO(), io.StringIO()
    assert main(["robots"], stdout=out, stderr=err) == 0, err.getvalue()
