"""Names from a URDF (robot, joints, links) and an implementation's messages are text in every Markdown file a run
writes (the robot's ``.md``, ``index.md``, the ``GITHUB_STEP_SUMMARY`` file), never headings or HTML: the files are
rendered with markdown-it-py (CommonMark, raw HTML allowed as on GitHub, tables) and searched for what the names
would inject."""

from __future__ import annotations

import io

import numpy as np
import pytest

from phasescrew import engine
from phasescrew.cli import main

markdown_it = pytest.importorskip("markdown_it")

IMG = "<img src=x onerror=alert(1)>"
#: ``&#10;`` is a newline once the XML is parsed: a heading if it reached a line start.
HOSTILE = "x&#10;## INJECTED &lt;img src=x onerror=alert(1)&gt;"


def _urdf() -> str:
    inertial = ('<inertial><origin xyz="0.5 0 0"/><mass value="1"/>'
                '<inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>')
    return (f'<robot name="r{HOSTILE}"><link name="base"/>'
            f'<joint name="j1{HOSTILE}" type="revolute"><parent link="base"/><child link="l1{HOSTILE}"/>'
            f'<axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>'
            f'<link name="l1{HOSTILE}">{inertial}</link>'
            f'<joint name="j2{HOSTILE}" type="revolute"><parent link="l1{HOSTILE}"/><child link="l2"/>'
            f'<origin xyz="1 0 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>'
            f'<link name="l2">{inertial}</link></robot>')


class WrongMassMatrix:
    """Fails the mass matrix (so the worst entries, named by joints, and a diagnosis are written), and raises
    in the gravity with a message that quotes the robot's hostile name."""

    def mass_matrix(self, chain, q):
        return 1.1 * engine.mass_matrix(chain, q)

    def gravity_torque(self, chain, q):
        raise RuntimeError(f"no gravity for {chain.name}")

    def inverse_dynamics(self, chain, q, v, a):
        return engine.inverse_dynamics(chain, q, v, a)


def _injected(markdown: str) -> list[str]:
    rendered = markdown_it.MarkdownIt("commonmark").enable("table").render(markdown)
    return [what for what in ("<img", "<h2>INJECTED", "<h1>INJECTED", "<h3>INJECTED") if what in rendered]


def test_hostile_names_are_text_in_every_markdown_file(tmp_path, monkeypatch):
    path = tmp_path / "hostile.urdf"
    path.write_text(_urdf())
    broken = tmp_path / f"{IMG}.urdf"                 # a robot that does not load, named in index.md's list
    broken.write_text("<robot")
    summary = tmp_path / "summary.md"
    monkeypatch.setenv("GITHUB_STEP_SUMMARY", str(summary))
    monkeypatch.setenv("PHASESCREW_BACKEND", "numpy")
    out = tmp_path / "r"
    err = io.StringIO()
    rc = main(["validate", str(path), str(broken), "--samples", "3", "--implementation",
               f"{__name__}:WrongMassMatrix", "--out", str(out)], stdout=io.StringIO(), stderr=err)
    assert rc == 2, err.getvalue()                   # the broken robot: an input error; the other failed
    [robot_md] = [p for p in out.glob("*.md") if p.name != "index.md"]     # named by the robot's <robot name>
    report = robot_md.read_text()
    shown = markdown_it.MarkdownIt("commonmark").enable("table").render(report)
    assert "INJECTED &lt;img" in shown
    assert "M[j1x" in shown
    assert "no gravity for" in shown
    for path in (robot_md, out / "index.md"):
        assert _injected(path.read_text()) == [], path.name
    assert _injected(summary.read_text()) == []
    assert np.all([line.count("|") - line.count("\\|") == 10 for line in report.splitlines()
                   if line.startswith("| mass_matrix")])       # the table's row stays 9 cells
