"""What must keep holding for output: file names that stay inside --out, and sets of files written all or nothing."""

from __future__ import annotations

import errno
import os
from pathlib import Path

import pytest

from phasescrew import _io
from phasescrew.compare.validate import report_stems

HOSTILE = ["../../etc/passwd", "/abs/robot", "..", ".", ".hidden", "a\\b\\c", "nul\x00byte", "line\nbreak",
           "semi;colon", "space name", "名前/ロボット", "", "CON", "-dash", "index"]


@pytest.mark.parametrize("name", HOSTILE)
def test_file_stem_stays_a_plain_name(tmp_path, name):
    stem = _io.file_stem(name)
    assert stem
    assert not stem.startswith(".")
    assert not any(c in stem for c in "/\\\x00\n;: ")
    assert (tmp_path / f"{stem}.json").resolve().parent == tmp_path.resolve()


def test_report_stems_are_unique_and_never_the_index():
    specs = ["../x/index.urdf", "index", "robots/a.urdf", "other/a.urdf", "a", "../../a.xml"]
    stems = report_stems(specs)
    assert len(set(stems)) == len(stems)
    assert "index" not in stems
    assert all("/" not in s and not s.startswith(".") for s in stems)


def test_a_long_legal_name_is_written(tmp_path):
    """Temporary names are short: a 250-character target (5 under the usual limit of 255) is fine."""
    target = tmp_path / ("r" * 245 + ".json")
    _io.write_set({target: "{}", tmp_path / "index.md": "x"})
    assert target.read_text() == "{}"
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([target.name, "index.md"])


def test_a_set_that_fails_midway_leaves_nothing_new_and_names_the_file(tmp_path, monkeypatch):
    old = tmp_path / "robot.md"
    old.write_text("old report")
    files = {tmp_path / "robot.json": "{}", old: "new report", tmp_path / "robot.html": "<html/>"}
    real_replace = os.replace
    calls = []

    def replace(src, dst):
        calls.append(dst)
        if len(calls) == 3:                       # the disk fills up at the last rename
            raise OSError(errno.ENOSPC, "No space left on device")
        real_replace(src, dst)
    monkeypatch.setattr(os, "replace", replace)
    with pytest.raises(OSError, match="robot.html") as info:
        _io.write_set(files)
    assert info.value.errno == errno.ENOSPC
    # the new set is gone, temporaries and backups too; the previous run's robot.md is back, untouched
    assert sorted(p.name for p in tmp_path.iterdir()) == ["robot.md"]
    assert old.read_text() == "old report"


def test_a_set_that_fails_while_filling_keeps_old_files(tmp_path, monkeypatch):
    old = tmp_path / "robot.md"
    old.write_text("old report")
    real_fill = _io._fill

    def fill(tmp, data):
        if data == b"boom":
            raise OSError(errno.ENOSPC, "No space left on device")
        real_fill(tmp, data)
    monkeypatch.setattr(_io, "_fill", fill)
    with pytest.raises(OSError, match="robot.html"):
        _io.write_set({tmp_path / "robot.json": "{}", old: "new", tmp_path / "robot.html": "boom"})
    assert [p.name for p in Path(tmp_path).iterdir()] == ["robot.md"]
    assert old.read_text() == "old report"
