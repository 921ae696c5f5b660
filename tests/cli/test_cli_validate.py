"""``phasescrew validate`` through ``main(argv, stdout=, stderr=)``: reports, summary and exit codes."""

from __future__ import annotations

import io
import json

import pytest

from phasescrew import engine as dynamics
from phasescrew.cli import main


def _run(*argv):
    out, err = io.StringIO(), io.StringIO()
    rc = main(list(argv), stdout=out, stderr=err)
    return rc, out.getvalue(), err.getvalue()


class WrongGravity:
    """For ``--implementation test_cli_validate:WrongGravity``: the engine with joint 0's gravity sign flipped."""

    def mass_matrix(self, chain, q):
        return dynamics.mass_matrix(chain, q)

    def gravity_torque(self, chain, q):
        g = dynamics.gravity_torque(chain, q).copy()
        g[..., 0] *= -1.0
        return g


def _no_temp_files(path):
    return not [p for p in path.rglob("*") if p.name.endswith(".tmp")]


def test_ur5_passes_and_writes_reports(tmp_path):
    rc, out, err = _run("validate", "ur5", "--samples", "200", "--seed", "3", "--out", str(tmp_path))
    assert rc == 0, err
    assert err == ""                       # no progress bar when stderr is not a terminal
    assert "ur5" in out
    assert "pass" in out
    assert "1 of 1 robots pass" in out
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == ["index.html", "index.json", "index.md", "ur5.html", "ur5.json", "ur5.md"]
    rep = json.loads((tmp_path / "ur5.json").read_text())
    assert rep["passed"]
    assert all(e["passed"] for e in rep["quantities"].values())
    html = (tmp_path / "ur5.html").read_text()
    assert "<img" in html
    assert 'src="data:image/png;base64,' in html
    index_html = (tmp_path / "index.html").read_text()
    assert "<img" in index_html
    assert 'href="ur5.html"' in index_html
    index = json.loads((tmp_path / "index.json").read_text())
    assert index["passed"]
    assert index["robots"][0]["files"]["html"] == "ur5.html"
    assert _no_temp_files(tmp_path)


def test_same_seed_identical_quantities(tmp_path):
    for d in ("a", "b"):
        assert _run("validate", "paper_2dof", "--samples", "50", "--seed", "7", "--out", str(tmp_path / d))[0] == 0
    a = json.loads((tmp_path / "a" / "paper_2dof.json").read_text())
    b = json.loads((tmp_path / "b" / "paper_2dof.json").read_text())
    assert a["robot"] == b["robot"]
    assert a["quantities"] == b["quantities"]


def test_tiny_tolerance_exits_1(tmp_path):
    rc, out, err = _run("validate", "ur5", "--samples", "20", "--tolerance", "1e-300", "--out", str(tmp_path))
    assert rc == 1
    assert "FAIL" in out
    assert not json.loads((tmp_path / "ur5.json").read_text())["passed"]


@pytest.mark.parametrize(("argv", "needle"), [
    (["validate", "/no/such/file.urdf"], "no such URDF file"),
    (["validate", "no_such_robot"], "unknown robot"),
    (["validate", "ur5", "--samples", "0"], "--samples"),
    (["validate", "ur5", "--tolerance", "nan"], "--tolerance"),
    (["validate", "ur5", "--jobs", "x"], "--jobs"),
    (["validate", "ur5", "--implementation", "no_such_module_xyz"], "no_such_module_xyz"),
])
def test_bad_input_exits_2_without_traceback(tmp_path, argv, needle):
    rc, out, err = _run(*argv, "--out", str(tmp_path / "r"))
    assert rc == 2
    assert "Traceback" not in err
    assert needle in err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "r").exists()


def test_unloadable_urdf_exits_2(tmp_path):
    bad = tmp_path / "broken.urdf"
    bad.write_text("<robot name='x'><link name='a'>")
    rc, _, err = _run("validate", str(bad), "--out", str(tmp_path / "r"))
    assert rc == 2
    assert "broken.urdf" in err
    assert "Traceback" not in err


def test_rejected_file_says_what_pinocchio_does_with_it(tmp_path):
    """A negative mass, which urdfdom loads as written: we reject it and say what Pinocchio does, on one line."""
    bad = tmp_path / "negative.urdf"
    bad.write_text("""<robot name="c"><link name="base"/>
      <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
        <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
      <link name="l1"><inertial><mass value="-1.5"/>
        <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link></robot>""")
    rc, _, err = _run("validate", str(bad), "--out", str(tmp_path / "r"))
    assert rc == 2
    assert "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
    assert "negative mass -1.5" in err
    assert "l1" in err
    assert "[what Pinocchio does: Pinocchio loads it" in err
    assert not (tmp_path / "r").exists()


def test_strict_turns_loader_warnings_into_bad_input(tmp_path):
    rc, _, err = _run("validate", "panda", "--samples", "5", "--strict", "--out", str(tmp_path))
    assert rc == 2
    assert "mimic" in err


def test_implementation_option_fails_gravity_alone(tmp_path):
    rc, out, _ = _run("validate", "paper_2dof", "--samples", "30", "--out", str(tmp_path),
                      "--implementation", "test_cli_validate:WrongGravity")
    assert rc == 1
    rep = json.loads((tmp_path / "paper_2dof.json").read_text())
    status = {k: e["status"] for k, e in rep["quantities"].items()}
    assert status.pop("gravity_torque") == "failed"
    assert status.pop("mass_matrix") == "passed"
    assert set(status.values()) == {"skipped"}
    assert rep["settings"]["implementation"] == "test_cli_validate.WrongGravity"


def test_path_robot_and_file_safe_names(tmp_path):
    from phasescrew import robot_path
    rc, out, err = _run("validate", "paper_1dof", str(robot_path("paper_1dof")), "--samples", "10",
                        "--out", str(tmp_path))
    assert rc == 0, err
    names = {p.name for p in tmp_path.iterdir()}
    # two robots with the same name: the one given by its path is named by its folder too
    assert {"paper_1dof.json", "paper_1dof-robots.json"} <= names, names
    assert "paper_1dof (robots) " in out
    rc, _, err = _run("validate", "anymal_b_simple_description/anymal", "--samples", "5", "--out", str(tmp_path))
    assert rc == 0, err
    assert (tmp_path / "anymal_b_simple_description__anymal.html").is_file()


def test_jobs_gives_identical_results(tmp_path):
    robots = ["paper_1dof", "paper_2dof", "double_pendulum"]
    for jobs in ("1", "2"):
        rc, out, err = _run("validate", *robots, "--samples", "40", "--jobs", jobs, "--out", str(tmp_path / jobs))
        assert rc == 0, err
    for name in robots + ["index"]:
        a = json.loads((tmp_path / "1" / f"{name}.json").read_text())
        b = json.loads((tmp_path / "2" / f"{name}.json").read_text())
        a.pop("timings_s", None), b.pop("timings_s", None)
        if name == "index":
            assert a == b
        else:
            assert a["robot"] == b["robot"]
            assert a["quantities"] == b["quantities"]


def test_jobs_split_one_robots_states_and_give_identical_reports(tmp_path, monkeypatch):
    from phasescrew.compare import comparison
    monkeypatch.setattr(comparison, "chunk_states", lambda chain, names, frames=0: 9)     # 40 states: 5 chunks
    for jobs in ("1", "2"):
        rc, out, err = _run("validate", "paper_2dof", "--samples", "40", "--jobs", jobs, "--out", str(tmp_path / jobs))
        assert rc == 0, err
    a, b = (json.loads((tmp_path / j / "paper_2dof.json").read_text()) for j in ("1", "2"))
    a.pop("timings_s"), b.pop("timings_s")
    assert a == b
    assert a["quantities"]["mass_matrix"]["backend"] in ("compiled", "numpy")


def test_ctrl_c_exits_130_without_partial_files(tmp_path, monkeypatch):
    from phasescrew.report import render as report

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt
    monkeypatch.setattr(report, "histogram_png", interrupted)
    rc, _, err = _run("validate", "paper_1dof", "--samples", "5", "--out", str(tmp_path))
    assert rc == 130
    assert "interrupted" in err
    assert list(tmp_path.iterdir()) == []     # nothing of the interrupted robot, no index


def test_atomic_write_interrupted_leaves_nothing(tmp_path, monkeypatch):
    import os
    from phasescrew import _io
    target = tmp_path / "r.json"
    target.write_text("old")

    def interrupted(fd):
        raise KeyboardInterrupt
    monkeypatch.setattr(os, "fsync", interrupted)
    with pytest.raises(KeyboardInterrupt):
        _io.atomic_write_text(target, "new" * 1000)
    assert [p.name for p in tmp_path.iterdir()] == ["r.json"]
    assert target.read_text() == "old"


def test_progress_bar_only_on_a_terminal(tmp_path):
    class TTY(io.StringIO):
        def isatty(self):
            return True
    err = TTY()
    rc = main(["validate", "paper_1dof", "paper_2dof", "--samples", "5", "--out", str(tmp_path)],
              stdout=io.StringIO(), stderr=err)
    assert rc == 0
    assert "2/2" in err.getvalue()


def test_markdown_report_names_failing_worst_state(tmp_path):
    rc, _, _ = _run("validate", "paper_2dof", "--samples", "10", "--out", str(tmp_path),
                    "--implementation", "test_cli_validate:WrongGravity")
    md = (tmp_path / "paper_2dof.md").read_text()
    assert "| gravity_torque | FAIL |" in md
    assert "gravity_torque(q) at state" in md
    index_md = (tmp_path / "index.md").read_text()
    assert "0 of 1 robots pass" in index_md


def test_derivative_samples_sets_the_states_the_derivatives_are_compared_on(tmp_path):
    rc, _, err = _run("validate", "ur5", "--samples", "20", "--derivative-samples", "3", "--out", str(tmp_path))
    assert rc == 0, err
    report = json.loads((tmp_path / "ur5.json").read_text())
    assert report["settings"]["derivative_samples"] == 3
    assert report["quantities"]["dtau_dq"]["states"] == 3
    assert report["quantities"]["dtau_dq"]["status"] == "passed"
    rc, _, err = _run("validate", "ur5", "--derivative-samples", "0", "--out", str(tmp_path))
    assert rc == 2
    assert "derivative-samples" in err
