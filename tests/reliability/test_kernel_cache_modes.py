"""The kernel cache when its folder cannot be used as it is: a path below a file or a loop of links is a setup error
(exit 2, one line naming it, never a quantity's error); a read-only warm cache is read (no lock, nothing written,
nowhere else either); a full disk runs the kernels uncached with one warning and the right numbers."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import phasescrew as ps
from phasescrew.engine import compiled

SRC = str(Path(ps.__file__).resolve().parents[1])
ROOT = os.geteuid() == 0 if hasattr(os, "geteuid") else False

GRAVITY = r"""
import json, warnings
import numpy as np
import phasescrew as ps
chain = ps.load_robot("ur5")
q = np.random.default_rng(0).uniform(-3, 3, (5, chain.nq))
with warnings.catch_warnings(record=True) as seen:
    warnings.simplefilter("always")
    g = ps.gravity_torque(chain, q, backend="compiled")
off = float(np.max(np.abs(g - ps.gravity_torque(chain, q, backend="numpy"))))
print(json.dumps({"off": off, "warnings": [str(w.message) for w in seen if w.category is RuntimeWarning]}))
"""


def _python(code: str, env: dict, *, wrap: list[str] | None = None, timeout: float = 600, **kw):
    argv = [sys.executable, "-c", code]
    if wrap:                                          # a shell that sets up a mount namespace first
        argv = [*wrap, " ".join(f"'{a}'" for a in argv)]
    return subprocess.run(argv, capture_output=True, text=True, timeout=timeout,
                          env={**os.environ, "PYTHONPATH": SRC, **env}, **kw)


@pytest.mark.parametrize("how", ["below a file", "a loop"])
def test_an_unusable_cache_path_is_a_setup_error_naming_it_not_a_failing_engine(tmp_path, how):
    (tmp_path / "file").write_text("")
    if how == "below a file":
        root = tmp_path / "file" / "cache"
    else:
        os.symlink(tmp_path / "b", tmp_path / "a")
        os.symlink(tmp_path / "a", tmp_path / "b")
        root = tmp_path / "a"
    run = subprocess.run([sys.executable, "-m", "phasescrew", "validate", "paper_2dof", "--samples", "2", "--out",
                          str(tmp_path / "r")], capture_output=True, text=True, timeout=300,
                         env={**os.environ, "PYTHONPATH": SRC, "PHASESCREW_CACHE_DIR": str(root)})
    assert run.returncode == 2, (run.stdout, run.stderr)
    assert str(root) in run.stderr
    assert "PHASESCREW_CACHE_DIR" in run.stderr
    assert len(run.stderr.strip().splitlines()) == 1
    assert "robots pass" not in run.stdout


def test_an_unusable_default_cache_path_is_a_setup_error_of_the_library_too(tmp_path):
    """XDG_CACHE_HOME below a file: validate on the compiled backend raises KernelCacheError (not a quantity's
    error). Under ``auto`` a run this small is served by the numpy engine and never opens the cache."""
    (tmp_path / "file").write_text("")
    code = ("import phasescrew as ps\n"
            "try:\n    ps.validate('paper_2dof', samples=2, quantities=['gravity_torque'])\n"
            "except ps.errors.KernelCacheError as exc:\n    print('setup error:', exc)\n")
    env = {"XDG_CACHE_HOME": str(tmp_path / "file" / "below"), "PHASESCREW_CACHE_DIR": "",
           "PHASESCREW_BACKEND": "compiled"}
    run = _python(code, env, timeout=300)
    assert run.stdout.startswith("setup error:"), run.stderr[-2000:]
    assert str(tmp_path / "file") in run.stdout


def _warm_copy(tmp_path: Path) -> Path:
    """A copy of this process's warm cache folder (the gravity kernels loaded first) under a new root."""
    chain = ps.load_robot("ur5")
    ps.gravity_torque(chain, [[0.0] * chain.nq], backend="compiled")
    folder = compiled.cache_folder()
    copy = tmp_path / "ro-root" / folder.name
    shutil.copytree(folder, copy, ignore=shutil.ignore_patterns(".lock", ".in-use"))
    return copy


def _state(root: Path) -> dict:
    return {str(p.relative_to(root)): (p.stat().st_mtime_ns, p.stat().st_size) for p in root.rglob("*")}


def test_a_read_only_warm_cache_is_read_without_a_lock_and_nothing_is_written(tmp_path):
    copy = _warm_copy(tmp_path)
    root = copy.parent
    before = _state(root)
    pycache = Path(compiled.__file__).parent / "__pycache__"
    nbi_before = sorted(pycache.glob("*.nbi")) if pycache.is_dir() else []
    env = {"PHASESCREW_CACHE_DIR": str(root)}
    if ROOT:                                          # root writes anywhere: a read-only mount, in its own namespace
        if shutil.which("unshare") is None:
            pytest.skip("running as root without unshare: no way to make a folder read-only")
        wrap = ["unshare", "--mount", "sh", "-c", f"mount --bind -o ro '{root}' '{root}' && exec \"$@\"", "sh"]
        run = subprocess.run([*wrap, sys.executable, "-c", GRAVITY], capture_output=True, text=True, timeout=300,
                             env={**os.environ, "PYTHONPATH": SRC, **env})
        if run.returncode != 0 and "mount" in run.stderr:
            pytest.skip(f"no read-only mount here: {run.stderr.strip()[:200]}")
    else:
        for p in [*root.rglob("*"), root]:
            p.chmod(p.stat().st_mode & 0o555)
        try:
            run = _python(GRAVITY, env, timeout=300)
        finally:
            for p in [root, *root.rglob("*")]:
                p.chmod(p.stat().st_mode | 0o200)
    assert run.returncode == 0, run.stderr[-3000:]
    out = json.loads(run.stdout)
    assert out["off"] < 1e-12
    assert out["warnings"] == []                          # complete: a setting, not a problem (said in the log)
    assert _state(root) == before                         # nothing written, the lock file included
    assert (sorted(pycache.glob("*.nbi")) if pycache.is_dir() else []) == nbi_before   # nor beside the sources


FULL = r"""
import os, resource, signal
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)       # a write past the limit fails with EFBIG, as on a full disk
resource.setrlimit(resource.RLIMIT_FSIZE, (4096, 4096))
""" + GRAVITY.replace("gravity_torque", "potential_energy")   # the kernel that compiles fastest (half gravity's)


@pytest.mark.slow
def test_a_full_disk_runs_the_kernels_uncached_with_one_warning(tmp_path):
    """A fresh cache where no file of more than 4 kB can be written (RLIMIT_FSIZE: every object file fails as
    on a full disk): the potential energy compiles in memory, one warning, the numpy engine's numbers."""
    run = _python(FULL, {"PHASESCREW_CACHE_DIR": str(tmp_path / "cache")}, timeout=900)
    assert run.returncode == 0, run.stderr[-3000:]
    out = json.loads(run.stdout)
    assert out["off"] < 1e-12
    assert len(out["warnings"]) == 1, out["warnings"]
    assert "uncached" in out["warnings"][0]
