"""The kernel cache's housekeeping: folders of other versions unused for 30 days are pruned (never the one in use,
never one another process holds, never anything that is not a kernel folder, never an exception), and a process
that never asks for a derivative does not import the derivative kernels."""

from __future__ import annotations

import fcntl
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

import phasescrew
from phasescrew.engine.compiled import _diskcache, _runtime, api
from phasescrew.engine.compiled._diskcache import LAST_USED, PRUNE_AFTER_DAYS, KernelCache, prune_unused

SRC = str(Path(phasescrew.__file__).resolve().parents[1])
DAY = 86400.0


def _name(tag: str, fingerprint: str = "0123456789abcdef") -> str:
    """A kernel folder's name as cache_folder() makes it (the tag as phasescrew's version)."""
    return f"kernels-{tag}-py3.11-numba0.60.0-llvmlite0.43.0-{fingerprint}"


def _age(path: Path, age_days: float) -> None:
    then = time.time() - age_days * DAY
    for p in [*path.rglob("*"), path]:
        os.utime(p, (then, then), follow_symlinks=False)


def _folder(root: Path, name: str, age_days: float | None, *, stamp: bool = True) -> Path:
    """A fake kernel folder (with phasescrew's manifest) whose last use, the newest time of anything inside it,
    was ``age_days`` ago (``last-used`` among the rest)."""
    folder = root / name
    (folder / "compiled_abc").mkdir(parents=True)
    (folder / "compiled_abc" / "kernels.gravity_kernel-56.py311.nbi").write_bytes(b"index")
    (folder / "manifest.json").write_text('{"format": 1, "files": {}}')
    (folder / ".lock").write_bytes(b"")
    if stamp:
        (folder / LAST_USED).write_bytes(b"")
    if age_days is not None:
        _age(folder, age_days)
    return folder


@pytest.fixture
def root(tmp_path, monkeypatch):
    monkeypatch.setenv("PHASESCREW_CACHE_DIR", str(tmp_path))
    return tmp_path


def test_a_folder_unused_for_more_than_the_prune_age_is_removed_and_recent_ones_stay(root):
    old = _folder(root, _name("0.0.9", "aaaaaaaaaaaaaaaa"), PRUNE_AFTER_DAYS + 1)
    recent = _folder(root, _name("0.0.9", "bbbbbbbbbbbbbbbb"), PRUNE_AFTER_DAYS - 1)
    current = _folder(root, _name("current"), PRUNE_AFTER_DAYS + 5)       # the one in use: kept however old
    other = root / "notes-kernels-old"                                    # not a kernel folder: never touched
    other.mkdir()
    os.utime(other, (0, 0))
    assert prune_unused(root, current) == [old]
    assert not old.exists()
    assert recent.is_dir()
    assert current.is_dir()
    assert other.is_dir()
    assert sorted(p.name for p in root.iterdir()) == sorted([recent.name, current.name, other.name])


def test_a_folder_of_an_earlier_phasescrew_without_a_stamp_counts_from_the_newest_time_inside(root):
    stale = _folder(root, _name("0.0.1"), PRUNE_AFTER_DAYS + 2, stamp=False)
    fresh = _folder(root, _name("0.0.2"), None, stamp=False)              # just written
    assert prune_unused(root, root / _name("current")) == [stale]
    assert fresh.is_dir()


def test_a_folder_changed_inside_today_is_kept_whatever_its_own_time(root):
    """Judged by the newest modification time inside: a file written today keeps an old-looking folder."""
    folder = _folder(root, _name("0.0.3"), PRUNE_AFTER_DAYS + 9)
    (folder / "compiled_abc" / "kernels.new.nbi").write_bytes(b"today")
    os.utime(folder, (0, 0))
    assert prune_unused(root, root / _name("current")) == []
    assert folder.is_dir()


@pytest.mark.parametrize(("name", "manifest"), [
    ("kernels-experiments", True),                       # the prefix alone: a user's folder
    (_name("0.0.4") + ".deleting-1", False),             # a renamed-looking folder without phasescrew's manifest
    ("kernels-experiments.deleting-1", True),            # the suffix on a name that is not phasescrew's
    (_name("0.0.5"), False),                             # phasescrew's name, no manifest: not known to be ours
])
def test_only_folders_with_phasescrews_name_and_manifest_are_ever_removed(root, name, manifest):
    folder = root / name
    (folder / "results").mkdir(parents=True)
    (folder / "results" / "run.csv").write_text("a user's data")
    if manifest:
        (folder / "manifest.json").write_text('{"format": 1, "files": {}}')
    _age(folder, PRUNE_AFTER_DAYS + 100)
    assert prune_unused(root, root / _name("current")) == []
    assert (folder / "results" / "run.csv").read_text() == "a user's data"


def test_a_folder_whose_lock_another_process_holds_is_kept(root):
    held = _folder(root, _name("held"), PRUNE_AFTER_DAYS + 3)
    fd = os.open(held / ".lock", os.O_RDWR)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)                  # a compile in that folder, as KernelCache.locked does
        assert prune_unused(root, root / _name("current")) == []
        assert held.is_dir()
    finally:
        os.close(fd)
    _age(held, PRUNE_AFTER_DAYS + 3)
    assert prune_unused(root, root / _name("current")) == [held]


def test_a_folder_a_running_process_uses_is_kept_however_long_it_has_run(root):
    """A process holds a shared lock on its folder's .in-use for its whole life (KernelCache.hold_in_use): a
    process of another version that prunes after 30 days leaves its folder alone."""
    folder = _folder(root, _name("running"), None)
    fd = KernelCache(folder).hold_in_use()
    try:
        _age(folder, PRUNE_AFTER_DAYS + 40)              # started 70 days ago, never touched since
        assert prune_unused(root, root / _name("current")) == []
        assert folder.is_dir()
    finally:
        os.close(fd)
    assert prune_unused(root, root / _name("current")) == [folder]


def test_a_half_removed_folder_of_a_pruner_that_died_is_finished_and_no_renamed_folder_is_left(root):
    leftover = _folder(root, _name("x") + ".deleting-999999999", None)     # its pruner's pid: no such process
    old = _folder(root, _name("y"), PRUNE_AFTER_DAYS + 1)
    prune_unused(root, root / _name("current"))
    assert not leftover.exists()
    assert not old.exists()
    assert list(root.iterdir()) == []


def test_pruning_a_missing_or_unreadable_root_returns_nothing_and_raises_nothing(tmp_path):
    assert prune_unused(tmp_path / "absent", tmp_path / "absent" / _name("current")) == []
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert prune_unused(blocker, blocker / _name("current")) == []


def test_touch_marks_a_folder_in_use_and_the_stamp_is_not_a_cache_file(root):
    cache = KernelCache(root / _name("a"))
    cache.touch()
    then = time.time() - 40 * DAY
    os.utime(cache.folder / LAST_USED, (then, then))
    cache.touch()
    assert time.time() - (cache.folder / LAST_USED).stat().st_mtime < DAY
    assert cache.files() == []
    with cache.locked():
        assert cache.verify() == []                     # the stamp is neither recorded nor discarded
    assert (cache.folder / LAST_USED).exists()


def test_loading_the_kernels_stamps_this_process_folder_as_used():
    """The process's own folder (the suite's cache) carries the stamp once the kernels are loaded."""
    _runtime.kernels()
    stamp = _runtime.cache_folder() / LAST_USED
    assert stamp.exists()
    assert _runtime.cache_folder().name.startswith("kernels-")
    assert _diskcache.cache_folder() == _runtime.cache_folder()


LAZY = r"""
import sys
import numpy as np
import phasescrew as ps
chain = ps.load_robot("ur5")
q = np.zeros((2, chain.nq))
ps.inverse_dynamics(chain, q, q, q, backend="compiled")
print(sorted(m for m in sys.modules if "derivative_kernels" in m or "_derivative_passes" in m))
ps.engine.gravity_torque_derivative(chain, q, backend="compiled")
print(sorted(m for m in sys.modules if "derivative_kernels" in m or "_derivative_passes" in m))
"""


def test_a_process_that_asks_for_no_derivative_does_not_import_the_derivative_kernels():
    for name in ("rnea_kernel", "gravity_derivative_kernel"):   # the suite's cache holds both (loaded here once)
        _runtime.kernel(name, api.self_test if name == "rnea_kernel" else _derivative_self_test())
    run = subprocess.run([sys.executable, "-c", LAZY], capture_output=True, text=True, timeout=600,
                         env={**os.environ, "PYTHONPATH": SRC})
    assert run.returncode == 0, run.stderr[-3000:]
    before, after = run.stdout.strip().splitlines()
    assert before == "[]"
    assert "phasescrew.engine.compiled.derivative_kernels" in after
    assert "phasescrew.engine.compiled._derivative_passes" in after


def _derivative_self_test():
    from phasescrew.engine.compiled import derivative_api
    return derivative_api.self_test
