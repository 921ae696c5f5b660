"""Every path a run will write (``--out``, ``--junit-xml``, ``GITHUB_STEP_SUMMARY``) is checked before any work:
a folder where a file is wanted, a symbolic link that leads nowhere or a path below a file is exit 2 in one line
naming it, and nothing is computed or written."""

from __future__ import annotations

import io
import os

import pytest

from phasescrew.cli import main


def _run(*argv):
    out, err = io.StringIO(), io.StringIO()
    rc = main(list(argv), stdout=out, stderr=err)
    return rc, out.getvalue(), err.getvalue()


@pytest.fixture
def places(tmp_path):
    (tmp_path / "a-folder").mkdir()
    (tmp_path / "a-file").write_text("x")
    os.symlink(tmp_path / "loop-b", tmp_path / "loop-a")
    os.symlink(tmp_path / "loop-a", tmp_path / "loop-b")
    return tmp_path


@pytest.mark.parametrize("command", [["validate", "paper_2dof"], ["conformance", "paper_2dof", "--peers", "phasescrew"]])
@pytest.mark.parametrize(("where", "path", "said"), [
    ("junit", "a-folder", "--junit-xml '{p}' is a folder: it must name a file"),
    ("junit", "a-file/below.xml", "--junit-xml '{p}' cannot be made: '{t}/a-file' is not a folder"),
    ("junit", "loop-a", "--junit-xml '{p}' is a symbolic link that leads nowhere (a loop of symbolic links)"),
    ("summary", "a-folder", "environment variable GITHUB_STEP_SUMMARY '{p}' is a folder: it must name a file"),
    ("summary", "loop-a", "environment variable GITHUB_STEP_SUMMARY '{p}' is a symbolic link that leads nowhere "
                          "(a loop of symbolic links)"),
    ("out", "loop-a", "--out '{p}' is a symbolic link that leads nowhere (a loop of symbolic links)"),
])
def test_a_bad_output_path_is_exit_2_in_one_line_before_any_work(places, monkeypatch, command, where, path, said):
    full = str(places / path)
    out = places / "reports"
    argv = [*command, "--samples", "2", "--out", full if where == "out" else str(out)]
    if where == "junit":
        argv += ["--junit-xml", full]
    if where == "summary":
        monkeypatch.setenv("GITHUB_STEP_SUMMARY", full)
    rc, stdout, err = _run(*argv)
    assert rc == 2, (stdout, err)
    assert err.strip() == "phasescrew: error: " + said.format(p=full, t=places)
    assert not out.exists()
    assert stdout == ""
