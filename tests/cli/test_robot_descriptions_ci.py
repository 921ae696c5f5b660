"""Where robot descriptions live: the pre-commit hook and the documented GitHub Actions job, run as they run.

pre-commit calls a hook's ``entry`` with the files a commit changes appended (those its ``files`` pattern
matches); the job's ``run:`` step is a command line. Both are run here, in process, on a repository of URDF
and xacro files, without network.
"""

from __future__ import annotations

import io
import re
import shlex
from pathlib import Path

import pytest

from phasescrew.cli import main

yaml = pytest.importorskip("yaml")
ROOT = Path(__file__).resolve().parents[2]
ARM = ('<robot name="arm">\n  <link name="base"/>\n'
       '  <link name="l1"><inertial><mass value="1"/>'
       '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>\n'
       '  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>'
       '<origin xyz="0 0 0.1"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>\n'
       '</robot>\n')
MACRO = ('<robot xmlns:xacro="http://www.ros.org/wiki/xacro">\n'
         '  <xacro:macro name="nothing"/>\n</robot>\n')


def _run(argv, cwd, monkeypatch):
    monkeypatch.chdir(cwd)
    out, err = io.StringIO(), io.StringIO()
    rc = main(argv, stdout=out, stderr=err)
    return rc, out.getvalue(), err.getvalue()


@pytest.fixture
def repo(tmp_path):
    (tmp_path / "urdf").mkdir()
    (tmp_path / "urdf" / "arm.urdf").write_text(ARM)
    (tmp_path / "urdf" / "macros.xacro").write_text(MACRO)
    (tmp_path / "README.md").write_text("# arm\n")
    return tmp_path


def _hook():
    hooks = yaml.safe_load((ROOT / ".pre-commit-hooks.yaml").read_text())
    return next(h for h in hooks if h["id"] == "phasescrew-validate")


def test_the_hook_is_declared_for_urdf_and_xacro_files():
    hook = _hook()
    assert hook["language"] == "python"
    assert hook["pass_filenames"] is True
    assert shlex.split(hook["entry"])[:3] == ["phasescrew", "validate", "--hook"]
    pattern = re.compile(hook["files"])
    assert all(pattern.search(f) for f in ("urdf/arm.urdf", "a/b/robot.urdf.xacro", "m.xacro"))
    assert not any(pattern.search(f) for f in ("README.md", "arm.urdf.bak", "meshes/arm.stl"))


def _changed(repo: Path, names):
    """The file arguments pre-commit passes: the changed files its ``files`` pattern matches, as written."""
    pattern = re.compile(_hook()["files"])
    return [n for n in names if pattern.search(n)]


def test_the_hook_entry_on_a_commit_with_pre_commits_calling_convention(repo, monkeypatch):
    argv = shlex.split(_hook()["entry"])[1:] + _changed(repo, ["README.md", "urdf/arm.urdf", "urdf/macros.xacro"])
    rc, out, err = _run(argv, repo, monkeypatch)
    assert rc == 0, out + err
    assert "urdf/macros.xacro: skipped: a xacro file of macros" in out
    assert "1 of 1 robots pass" in out
    assert sorted(p.name for p in repo.iterdir()) == ["README.md", "urdf"]      # nothing written in the repo


def test_the_hook_stops_a_commit_of_a_broken_file_and_passes_one_of_macros_only(repo, monkeypatch):
    (repo / "urdf" / "arm.urdf").write_text(ARM.replace('<child link="l1"/>', '<child link="l2"/>'))
    argv = shlex.split(_hook()["entry"])[1:] + ["urdf/arm.urdf"]
    rc, _, err = _run(argv, repo, monkeypatch)
    assert rc == 2
    assert "'l2' does not exist" in err
    rc, out, _ = _run(shlex.split(_hook()["entry"])[1:] + ["urdf/macros.xacro"], repo, monkeypatch)
    assert rc == 0
    assert "nothing to validate" in out


def _documented_job():
    text = (ROOT / "docs" / "robot-descriptions.md").read_text()
    blocks = re.findall(r"```yaml\n(.*?)```", text, re.S)
    return next(yaml.safe_load(b) for b in blocks if "jobs" in b)


def test_the_documented_github_actions_job_runs(repo, monkeypatch):
    steps = _documented_job()["jobs"]["phasescrew"]["steps"]
    commands = [s["run"] for s in steps if "run" in s and s["run"].startswith("phasescrew ")]
    assert len(commands) == 1
    assert any("pip install" in s.get("run", "") for s in steps)
    rc, out, err = _run(shlex.split(commands[0])[1:], repo, monkeypatch)
    assert rc == 0, out + err
    junit = (repo / "reports" / "phasescrew.xml").read_text()
    assert 'classname="arm"' in junit
    assert 'failures="0"' in junit
    assert (repo / "reports" / "index.json").is_file()
    uploaded = next(s for s in steps if s.get("uses", "").startswith("actions/upload-artifact"))
    assert uploaded["with"]["path"].rstrip("/") == "reports"
