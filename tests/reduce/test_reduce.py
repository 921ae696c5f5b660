"""``phasescrew reduce`` on a planted bug: a small file that keeps the same diagnosis, a reproducer that shows it,
the same result for the same seed, and nothing to reduce for a correct implementation."""

from __future__ import annotations

import io
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import phasescrew as ps
from phasescrew.cli.main import main
from phasescrew.errors import URDFWarning
from phasescrew.model.random_urdf import NumpyDraw, random_urdf
from phasescrew.reduce import NothingToReduce, reduce_robot
from phasescrew.reduce.document import Document
from phasescrew.reference import PinocchioReference

import planted

HERE = Path(__file__).resolve().parent


def _robot(n_joints: int, seed: int) -> str:
    """A random serial arm of ``n_joints`` moving joints with a massless tool frame fixed to its last link."""
    text = random_urdf(NumpyDraw(np.random.default_rng(seed)), n_joints, serial=True,
                       joint_types=("revolute", "continuous"))
    last = f"link{n_joints}"
    tool = (f'<joint name="tool_joint" type="fixed"><parent link="{last}"/><child link="tool"/>'
            '<origin xyz="0.1 0.02 0.3" rpy="0.4 0 0"/></joint><link name="tool"/>'
            '<material name="grey"><color rgba="0.5 0.5 0.5 1"/></material></robot>')
    return text.replace("</robot>", tool)


@pytest.fixture(scope="module")
def planted_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("reduce")
    urdf = folder / "arm.urdf"
    urdf.write_text(_robot(5, 4))
    out, err = io.StringIO(), io.StringIO()
    code = main(["reduce", str(urdf), "--implementation", "planted:OneKilogram", "--out", str(folder / "set"),
                 "--max-seconds", "200"], stdout=out, stderr=err)
    return code, folder / "set", out.getvalue(), urdf


def test_reduce_writes_a_reproducer_set_and_exits_1(planted_run):
    code, out, printed, _ = planted_run
    assert code == 1, printed
    assert sorted(p.name for p in out.iterdir()) == ["REPORT.md", "reduced.urdf", "reproduce.py"]
    assert "missing_inertial [tool]" in printed


def test_the_reduced_file_is_small_and_keeps_the_link_the_diagnosis_names(planted_run):
    _, out, _, urdf = planted_run
    doc = Document((out / "reduced.urdf").read_text())
    links, joints, moving = doc.counts()
    assert moving <= 2
    assert "tool" in doc.links()
    assert doc.links()["tool"].find("inertial") is None
    assert links < Document(urdf.read_text()).counts()[0]
    assert "<material" not in (out / "reduced.urdf").read_text()


def test_the_planted_bug_persists_on_the_reduced_file(planted_run):
    _, out, _, _ = planted_run
    text = (out / "reduced.urdf").read_text()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", URDFWarning)
        chain = ps.load_urdf(text)
        as_read = PinocchioReference(ps.load_urdf(planted.one_kilogram(text)))
    q = np.random.default_rng(2).uniform(-np.pi, np.pi, (3, chain.dof))
    M = planted.OneKilogram(chain).mass_matrix(chain, q)
    assert np.max(np.abs(M - as_read.mass_matrix(q))) <= 1e-12 * np.max(np.abs(M))
    assert np.max(np.abs(M - PinocchioReference(chain).mass_matrix(q))) >= 0.1


def test_reproduce_py_shows_the_disagreement_and_exits_1(planted_run):
    _, out, _, _ = planted_run
    done = subprocess.run([sys.executable, str(out / "reproduce.py")], capture_output=True, text=True, timeout=300,
                          env={"PYTHONPATH": f"{HERE}:{Path(ps.__file__).parents[1]}", "PATH": "/usr/bin:/bin"})
    assert done.returncode == 1, done.stdout + done.stderr
    assert "expected:" in done.stdout
    assert "the bug is there" in done.stdout


def test_report_md_names_the_diagnosis_the_state_and_every_step(planted_run):
    _, out, _, _ = planted_run
    report = (out / "REPORT.md").read_text()
    for words in ("**What differs.**", "**Diagnosis**", "missing_inertial", "**The smallest state.**",
                  "| step | pass | what |", "```xml", "```python", "It prints:"):
        assert words in report
    steps = [line for line in report.splitlines() if line.startswith("| ") and line[2].isdigit()]
    assert len(steps) >= 3
    assert steps[0].startswith("| 0 |")


def test_the_same_seed_gives_the_same_reduction():
    text = _robot(3, 9)
    first = reduce_robot(text, planted.OneKilogram, quantity="mass_matrix", samples=8)
    second = reduce_robot(text, planted.OneKilogram, quantity="mass_matrix", samples=8)
    assert first.text == second.text
    assert first.stopped is None
    assert [s.edits for s in first.steps] == [s.edits for s in second.steps]
    assert first.after.signature.hypothesis == "missing_inertial"


def test_a_correct_implementation_gives_nothing_to_reduce(tmp_path):
    text = _robot(3, 9)
    with pytest.raises(NothingToReduce, match="nothing to reduce"):
        reduce_robot(text, ps.engine, samples=8)
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(text)
    out = io.StringIO()
    code = main(["reduce", str(urdf), "--implementation", "phasescrew.engine", "--out", str(tmp_path / "set")],
                stdout=out, stderr=io.StringIO())
    assert code == 0
    assert "nothing to reduce" in out.getvalue()
    assert not (tmp_path / "set").exists()


@pytest.mark.parametrize(("argv", "words"), [
    (["reduce", "ur5"], "one of the arguments --peer --implementation is required"),
    (["reduce", "ur5", "--peer", "mujoco"], "use --implementation mujoco"),
    (["reduce", "ur5", "--peer", "pybullet", "--quantity", "kinetic_energy"], "reproduce.py for pybullet computes"),
    (["reduce", "ur5", "--implementation", "phasescrew.engine", "--max-seconds", "0"], "--max-seconds"),
])
def test_bad_arguments_are_one_line_errors_with_exit_2(argv, words):
    err = io.StringIO()
    assert main(argv, stdout=io.StringIO(), stderr=err) == 2
    assert words in err.getvalue()
    assert "Traceback" not in err.getvalue()
