"""A report set is whole, whatever stops its writer: a SIGINT or SIGTERM between a rename and its bookkeeping is
held until the commit is over; a SIGKILL in the middle leaves a journal that the next writer rolls back (temporary
files and orphans removed); a foreign ``index.json`` or ``conformance.json`` never gets files removed; a
conformance run removes the previous run's peer folders it does not list."""

from __future__ import annotations

import io
import json
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import phasescrew as ps
from phasescrew import _io
from phasescrew.cli import main

SRC = str(Path(ps.__file__).resolve().parents[1])


@pytest.fixture(autouse=True)
def _numpy_backend(monkeypatch):
    monkeypatch.setenv("PHASESCREW_BACKEND", "numpy")


@pytest.fixture(scope="module")
def first_run(tmp_path_factory):
    """The reports of paper_2dof and paper_1dof, written once (each test works on a copy)."""
    out = tmp_path_factory.mktemp("first") / "r"
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("PHASESCREW_BACKEND", "numpy")
        assert _validate(out, "paper_2dof", "paper_1dof") == 0
    return out


@pytest.fixture
def reports(first_run, tmp_path):
    import shutil
    return Path(shutil.copytree(first_run, tmp_path / "r"))


def _validate(out: Path, *robots: str, samples: int = 2) -> int:
    return main(["validate", *robots, "--samples", str(samples), "--out", str(out)], stdout=io.StringIO(),
                stderr=io.StringIO())


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.is_file()}


def _one_whole_set(folder: Path, before: dict[str, bytes], new_names: set[str]) -> str:
    """"old" when the folder is exactly ``before``, "new" when it is exactly ``new_names``, none of them as
    before (the index is rewritten by every run); fails otherwise (a mixed set, an orphan, a leftover)."""
    now = _snapshot(folder)
    if now == before:
        return "old"
    assert set(now) == new_names, f"files {sorted(now)}; a whole new set is {sorted(new_names)}"
    assert all(now[k] != before.get(k) for k in now), "a file of the previous set beside the new ones"
    return "new"


@pytest.mark.parametrize("which", [1, 4, 6])
def test_a_sigint_right_after_a_rename_leaves_one_whole_set(reports, monkeypatch, which):
    """The first run wrote paper_2dof and paper_1dof; the second (paper_2dof alone, other states) gets a SIGINT
    right after its ``which``-th rename into the folder: exit 130, and the folder holds one of the two sets."""
    out = reports
    before = _snapshot(out)
    real = os.replace
    seen = []

    def replace(src, dst):
        real(src, dst)
        if Path(dst).parent == out and not Path(dst).name.startswith(".ps-"):
            seen.append(dst)
            if len(seen) == which:
                os.kill(os.getpid(), signal.SIGINT)        # the handler raises here, after the rename
    monkeypatch.setattr(os, "replace", replace)
    assert _validate(out, "paper_2dof", samples=3) == 130
    new = {f"{s}.{e}" for s in ("paper_2dof", "index") for e in ("json", "md", "html")}
    assert _one_whole_set(out, before, new) == "new"        # the signal came during the commit: it completed


KILLED = textwrap.dedent("""
    import os, signal, sys
    from pathlib import Path
    from phasescrew import _io
    out, after = Path(sys.argv[1]), int(sys.argv[2])
    real, seen = os.replace, []
    def replace(src, dst):
        real(src, dst)
        if Path(dst).parent == out and not Path(dst).name.startswith(".ps-"):
            seen.append(dst)
            if len(seen) == after:
                os.kill(os.getpid(), signal.SIGKILL)
    os.replace = replace
    _io.write_set({out / "ur5.json": "new ur5", out / "index.json": "new index"}, remove=[out / "panda.json"])
""")


@pytest.mark.parametrize("after", [1, 2])
def test_a_writer_killed_mid_commit_is_rolled_back_by_the_next_one(tmp_path, after):
    out = tmp_path / "r"
    out.mkdir()
    for name in ("ur5.json", "panda.json", "index.json"):
        (out / name).write_text(f"old {name}")
    before = _snapshot(out)
    run = subprocess.run([sys.executable, "-c", KILLED, str(out), str(after)], env={**os.environ, "PYTHONPATH": SRC},
                         capture_output=True, timeout=60)
    assert run.returncode == -signal.SIGKILL
    left = sorted(p.name for p in out.iterdir())
    assert any(n.startswith(".ps-journal-") for n in left), left
    assert any(n.endswith(".tmp") for n in left), left
    assert _snapshot(out) != before                       # a mixed set, as the kill left it
    _io.write_set({tmp_path / "elsewhere.txt": "x"})     # a writer elsewhere touches nothing here
    assert sorted(p.name for p in out.iterdir()) == left
    _io.recover(out, locked=True)
    assert _snapshot(out) == before
    assert sorted(p.name for p in out.iterdir()) == sorted(before)


def test_the_next_validate_run_repairs_what_a_killed_one_left(reports):
    out = reports
    (out / ".ps-a1b2c3d4.tmp").write_text("a temporary file of a run killed before this phasescrew")
    (out / ".ps-999999999-x.tmp").write_text("one of a process that no longer exists")
    assert _validate(out, "paper_2dof") == 0
    assert sorted(p.name for p in out.iterdir()) == sorted(f"{s}.{e}" for s in ("paper_2dof", "index")
                                                           for e in ("json", "md", "html"))


def test_a_foreign_index_json_gets_none_of_the_files_it_lists_removed(reports, tmp_path):
    out = tmp_path / "f"
    out.mkdir()
    (out / "thesis.tex").write_text("years of work")
    (out / "index.json").write_text(json.dumps({"robots": [{"files": {"json": "thesis.tex"}}]}))
    assert _validate(out, "paper_2dof") == 0
    assert (out / "thesis.tex").read_text() == "years of work"
    out = reports
    (out / "thesis.tex").write_text("years of work")
    forged = json.loads((out / "index.json").read_text())        # phasescrew's schema, a name that is no report
    forged["robots"].append({"files": {"json": "thesis.tex", "md": "thesis.md", "html": "thesis.html"}})
    (out / "index.json").write_text(json.dumps(forged))
    assert _validate(out, "paper_2dof") == 0
    assert (out / "thesis.tex").read_text() == "years of work"


def test_conformance_removes_the_previous_runs_peer_folders_it_does_not_list(tmp_path):
    out = tmp_path / "m"
    argv = ["conformance", "paper_2dof", "--peers", "phasescrew", "--samples", "2", "--no-isolate", "--out", str(out)]
    assert main(argv, stdout=io.StringIO(), stderr=io.StringIO()) == 0
    doc = json.loads((out / "conformance.json").read_text())
    doc["peers"].append({"name": "mujoco", "version": "3", "available": True, "reason": None})
    (out / "conformance.json").write_text(json.dumps(doc))        # as a run with mujoco left it
    (out / "mujoco").mkdir()
    for name in ("index.md", "reports.md", "reports.json.xz"):
        (out / "mujoco" / name).write_text("the previous run's")
    (out / "notes").mkdir()
    (out / "notes" / "index.md").write_text("not a peer of that run: kept")
    assert main(argv, stdout=io.StringIO(), stderr=io.StringIO()) == 0
    assert not (out / "mujoco").exists()
    assert (out / "notes" / "index.md").is_file()
    assert json.loads((out / "conformance.json").read_text())["peers"][0]["name"] == "phasescrew"
