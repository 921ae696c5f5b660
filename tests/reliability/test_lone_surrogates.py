"""Text UTF-8 cannot encode never loses a run: a lone surrogate in an implementation's message (``os.fsdecode``
of a file name that is not UTF-8) reaches every report, the JUnit XML and the job summary as its escape."""

from __future__ import annotations

import io
import json
import os
import xml.etree.ElementTree as ET

import pytest

from phasescrew import _io, engine
from phasescrew.cli import main

MESH = os.fsdecode(b"/meshes/\xff.stl")          # '/meshes/\udcff.stl'


class SurrogateInMessage:
    def gravity_torque(self, chain, q):
        return engine.gravity_torque(chain, q)

    def mass_matrix(self, chain, q):
        raise RuntimeError(f"cannot parse mesh {MESH}")


def test_write_set_writes_a_lone_surrogate_as_its_escape(tmp_path):
    _io.write_set({tmp_path / "a.md": f"mesh {MESH}"})
    assert (tmp_path / "a.md").read_bytes() == b"mesh /meshes/\\udcff.stl"


@pytest.mark.parametrize("isolate", [[], ["--isolate"]], ids=["in-process", "isolated"])
def test_a_lone_surrogate_in_an_implementations_error_reaches_every_file(tmp_path, monkeypatch, isolate):
    summary = tmp_path / "summary.md"
    monkeypatch.setenv("GITHUB_STEP_SUMMARY", str(summary))
    monkeypatch.setenv("PHASESCREW_BACKEND", "numpy")
    out, err = io.StringIO(), io.StringIO()
    rc = main(["validate", "paper_2dof", "--samples", "2", *isolate, "--implementation",
               f"{__name__}:SurrogateInMessage", "--out", str(tmp_path / "r"), "--junit-xml",
               str(tmp_path / "j.xml")], stdout=out, stderr=err)
    assert rc == 1, err.getvalue()
    report = json.loads((tmp_path / "r" / "paper_2dof.json").read_text(encoding="utf-8"))
    assert report["quantities"]["mass_matrix"]["reason"] == f"RuntimeError: cannot parse mesh {MESH}"
    for name in ("paper_2dof.md", "paper_2dof.html"):
        assert "cannot parse mesh /meshes/\\udcff.stl" in (tmp_path / "r" / name).read_text(encoding="utf-8")
    ET.parse(tmp_path / "j.xml")
    assert summary.read_text(encoding="utf-8").strip()
