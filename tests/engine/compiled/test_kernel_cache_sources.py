"""Every source a cached kernel inlines is in the cache's key: an edit of a helper in ``_state.py`` (inlined into
``_passes.py``'s passes, which numba keys on ``_passes.py`` alone) takes effect with the old cache present."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import phasescrew

PACKAGE = Path(phasescrew.__file__).resolve().parent

GRAVITY = r"""
import json
import numpy as np
from phasescrew.engine.compiled import _runtime, _selftest, api
_selftest.mismatches = lambda name, engine: []       # this test is about the cache's key; the edit changes the numbers
chain = _selftest.selftest_chain()
g = api.gravity_torque(chain, _selftest.selftest_state(chain)["q"])
print(json.dumps({"g": g.ravel().tolist(), "folder": str(_runtime.cache_folder())}))
"""


def _gravity(copy_root: Path, cache_root: Path) -> dict:
    env = {**os.environ, "PYTHONPATH": str(copy_root), "PHASESCREW_CACHE_DIR": str(cache_root)}
    run = subprocess.run([sys.executable, "-c", GRAVITY], env=env, capture_output=True, text=True, timeout=900,
                         cwd=str(copy_root))
    assert run.returncode == 0, run.stderr[-3000:]
    return json.loads(run.stdout)


@pytest.mark.slow
def test_an_edited_inlined_helper_takes_effect_with_the_old_cache(tmp_path):
    copy_root = tmp_path / "src"
    shutil.copytree(PACKAGE, copy_root / "phasescrew", ignore=shutil.ignore_patterns("__pycache__"))
    cache_root = tmp_path / "cache"
    before = _gravity(copy_root, cache_root)
    assert Path(before["folder"]).is_dir()
    state = copy_root / "phasescrew" / "engine" / "compiled" / "_state.py"
    text = state.read_text()
    old = '    """``h_j = m p + R h_l`` into ``bi[j, 0:3]``; returns ``R h_l`` (the first moment about ``p``)."""\n' \
          '    m = jflt[j, MASS]\n'
    assert old in text
    state.write_text(text.replace(old, old.replace("m = jflt[j, MASS]", "m = 2.0 * jflt[j, MASS]")))
    after = _gravity(copy_root, cache_root)
    assert after["folder"] != before["folder"]                 # a new key, the old cache left alone
    assert Path(before["folder"]).is_dir()
    assert after["g"] != before["g"]                           # the edit is what runs
