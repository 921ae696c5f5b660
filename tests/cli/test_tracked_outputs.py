"""By default no command overwrites files that git tracks: in a checkout whose ``reports/conformance`` (or
``reports/paper``) is committed, ``conformance`` and ``paper`` without ``--out`` exit 2 before any work naming
the files; an explicit ``--out`` there regenerates them."""

from __future__ import annotations

import io
import shutil
import subprocess

import pytest

from phasescrew.cli import main

pytestmark = pytest.mark.skipif(shutil.which("git") is None, reason="needs git")


@pytest.fixture
def checkout(tmp_path, monkeypatch):
    for folder in ("reports/conformance", "reports/paper"):
        (tmp_path / folder).mkdir(parents=True)
    (tmp_path / "reports/conformance/conformance.md").write_text("the committed matrix")
    (tmp_path / "reports/paper/fig4.png").write_bytes(b"the committed figure")
    git = ["git", "-C", str(tmp_path), "-c", "user.email=t@example.org", "-c", "user.name=t"]
    subprocess.run([*git, "init", "-q"], check=True)
    subprocess.run([*git, "add", "reports"], check=True)
    subprocess.run([*git, "commit", "-q", "-m", "reports"], check=True)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("PHASESCREW_BACKEND", "numpy")
    return tmp_path


CONFORMANCE = ["conformance", "paper_2dof", "--peers", "phasescrew", "--samples", "2", "--no-isolate"]


@pytest.mark.parametrize(("argv", "tracked"), [(CONFORMANCE, "conformance.md"), (["paper", "--quick"], "fig4.png")])
def test_the_default_output_folder_with_tracked_files_is_refused_before_any_work(checkout, argv, tracked):
    err = io.StringIO()
    assert main(argv, stdout=io.StringIO(), stderr=err) == 2
    assert tracked in err.getvalue()
    assert "tracked by git" in err.getvalue()
    assert "--out" in err.getvalue()
    assert (checkout / "reports/paper/fig4.png").read_bytes() == b"the committed figure"
    assert (checkout / "reports/conformance/conformance.md").read_text() == "the committed matrix"


def test_an_explicit_out_regenerates_the_committed_reports(checkout):
    err = io.StringIO()
    assert main([*CONFORMANCE, "--out", "reports/conformance"], stdout=io.StringIO(), stderr=err) == 0, err.getvalue()
    assert (checkout / "reports/conformance/conformance.md").read_text().startswith("## phasescrew conformance")


def test_outside_a_checkout_the_default_is_written(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("PHASESCREW_BACKEND", "numpy")
    monkeypatch.setenv("GIT_CEILING_DIRECTORIES", str(tmp_path.parent))   # no checkout above either
    assert main(CONFORMANCE, stdout=io.StringIO(), stderr=io.StringIO()) == 0
    assert (tmp_path / "reports/conformance/conformance.json").is_file()
