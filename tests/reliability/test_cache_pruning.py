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


def _folder(root: Path, name: str, age_days: float | None, *, stamp: bool = True) -> Path:
    """A fake kernel folder whose last use was ``age_days`` ago (by ``last-used``, or by its own times)."""
    folder = root / name
    (folder / "compiled_abc").mkdir(parents=True)
    (folder / "compiled_abc" / "kernels.gravity_kernel-56.py311.nbi").write_bytes(b"index")
    (folder / "manifest.json").write_text('{"format": 1, "files": {}}')
    (folder / ".lock").write_bytes(b"")
    if age_days is not None:
        then = time.time() - age_days * DAY
        if stamp:
            (folder / LAST_USED).write_bytes(b"")
            os.utime(folder / LAST_USED, (then, then))
        for path in (folder / "manifest.json", folder):
            os.utime(path, (then, then))
    return folder


@pytest.fixture
def root(tmp_path, monkeypatch):
    monkeypatch.setenv("PHASESCREW_CACHE_DIR", str(tmp_path))
    return tmp_path


def test_a_folder_unused_for_more_than_the_prune_age_is_removed_and_recent_ones_stay(root):
    old = _folder(root, "kernels-0.0.9-py3.11-numba0.60.0-llvmlite0.43.0-aaaa", PRUNE_AFTER_DAYS + 1)
    recent = _folder(root, "kernels-0.0.9-py3.11-numba0.61.0-llvmlite0.44.0-bbbb", PRUNE_AFTER_DAYS - 1)
    current = _folder(root, "kernels-current", PRUNE_AFTER_DAYS + 5)     # the one in use: kept however old
    other = root / "notes-kernels-old"                                    # not a kernel folder: never touched
    other.mkdir()
    os.utime(other, (0, 0))
    assert prune_unused(root, current) == [old]
    assert not old.exists()
    assert recent.is_dir()
    assert current.is_dir()
    assert other.is_dir()
    assert sorted(p.name for p in root.iterdir()) == sorted([recent.name, current.name, other.name])


def test_a_folder_of_an_earlier_phasescrew_without_a_stamp_counts_from_its_last_change(root):
    stale = _folder(root, "kernels-0.0.1-old", PRUNE_AFTER_DAYS + 2, stamp=False)
    fresh = _folder(root, "kernels-0.0.2-new", None, stamp=False)          # just written
    assert prune_unused(root, root / "kernels-current") == [stale]
    assert fresh.is_dir()


def test_a_folder_whose_lock_another_process_holds_is_kept(root):
    held = _folder(root, "kernels-held", PRUNE_AFTER_DAYS + 3)
    fd = os.open(held / ".lock", os.O_RDWR)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)                  # a compile in that folder, as KernelCache.locked does
        assert prune_unused(root, root / "kernels-current") == []
        assert held.is_dir()
    finally:
        os.close(fd)
    assert prune_unused(root, root / "kernels-current") == [held]


def test_a_half_removed_folder_of_a_pruner_that_died_is_finished_and_no_renamed_folder_is_left(root):
    leftover = _folder(root, "kernels-x.deleting-12345", None)
    old = _folder(root, "kernels-y", PRUNE_AFTER_DAYS + 1)
    prune_unused(root, root / "kernels-current")
    assert not leftover.exists()
    assert not old.exists()
    assert list(root.iterdir()) == []


def test_pruning_a_missing_or_unreadable_root_returns_nothing_and_raises_nothing(tmp_path):
    assert prune_unused(tmp_path / "absent", tmp_path / "absent" / "kernels-current") == []
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert prune_unused(blocker, blocker / "kernels-current") == []


def test_touch_marks_a_folder_in_use_and_the_stamp_is_not_a_cache_file(root):
    cache = KernelCache(root / "kernels-a")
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
