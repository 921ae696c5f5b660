"""The numba internals the compiled backend relies on (each justified where it is used, in engine/compiled):
these tests fail when numba changes them, so an upgrade shows here and not as slow or stale kernels."""

from __future__ import annotations

import re
import subprocess
import sys
import textwrap
from importlib.metadata import version
from pathlib import Path

import numba
import numpy as np
import pytest

from phasescrew.engine.compiled import _runtime

ROOT = Path(__file__).resolve().parents[3]


def _ir(nrt: bool) -> str:
    @numba.njit(inline="always", _nrt=nrt)
    def first(x):
        return x[0]

    @numba.njit(_nrt=nrt)
    def total(W):
        s = 0.0
        for i in range(W.shape[0]):
            s += first(W[i:])
        return s

    total(np.ones(4))
    return "\n".join(total.inspect_llvm().values())


def test_nrt_false_is_accepted_and_removes_reference_counting():
    """``_nrt=False`` (kernels.py): without it numba increments and decrements a count per array view."""
    assert "NRT_incref" in _ir(True) or "NRT_decref" in _ir(True)
    ir = _ir(False)
    assert "NRT_incref" not in ir
    assert "NRT_decref" not in ir


def test_the_kernels_are_compiled_without_reference_counting():
    module = _runtime.kernels()
    for k in module.KERNELS:
        assert k.targetoptions.get("_nrt") is False, k.__name__


def test_cache_dir_set_for_enable_caching_puts_a_functions_cache_in_that_folder(tmp_path):
    """``_runtime._relocate``: ``numba.config.CACHE_DIR`` read when ``Dispatcher.enable_caching`` runs."""
    mod = tmp_path / "relocated_mod.py"
    mod.write_text(textwrap.dedent("""
        from numba import njit

        @njit(cache=True)
        def twice(x):
            return 2.0 * x
    """))
    code = textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {str(tmp_path)!r})
        import numba.core.config as config
        import relocated_mod
        from phasescrew.engine.compiled._runtime import _relocate
        before = config.CACHE_DIR
        _relocate([relocated_mod], {str(tmp_path / 'cache')!r})
        assert config.CACHE_DIR == before
        assert relocated_mod.twice(2.0) == 4.0
    """)
    env = {"PYTHONPATH": str(ROOT / "src"), "PATH": "/usr/bin:/bin"}
    import os
    run = subprocess.run([sys.executable, "-c", code], env={**os.environ, **env}, capture_output=True, text=True,
                         timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    files = [p.name for p in (tmp_path / "cache").rglob("*") if p.is_file()]
    assert any(re.match(r"relocated_mod\.twice-\d+\.py\d+\.nbi$", f) for f in files), files
    assert any(re.match(r"relocated_mod\.twice-\d+\.py\d+\.\d+\.nbc$", f) for f in files), files


def test_the_real_kernels_are_cached_in_phasescrews_folder():
    _runtime.kernels()
    folder = _runtime.cache_folder()
    names = {p.name for p in folder.rglob("*.nbi")}
    for k in _runtime.kernels().KERNELS:
        assert any(n.startswith(f"kernels.{k.__name__}-") for n in names), k.__name__


DEFER = r"""
import sys, numba
from phasescrew.engine.compiled._runtime import _defer_scipy_import
from numba.np import linalg
real = linalg.ensure_blas
_defer_scipy_import()
from numba.np import arraymath
print("scipy.linalg" in sys.modules, arraymath.ensure_blas is real, linalg.ensure_blas is real)
"""

PLAIN = r"""
import sys, numba
from numba.np import arraymath
print("scipy.linalg" in sys.modules)
"""


def _python(code):
    import os
    run = subprocess.run([sys.executable, "-c", code], env={**os.environ, "PYTHONPATH": str(ROOT / "src")},
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    return run.stdout.split()


def test_numba_binds_ensure_blas_into_arraymath_and_the_deferral_keeps_scipy_linalg_out():
    """``_defer_scipy_import``: numba's arraymath imports scipy.linalg through ``ensure_blas`` (else the patch can
    go), the patch keeps it out and leaves numba's own function bound in both modules."""
    pytest.importorskip("scipy")
    assert _python(PLAIN) == ["True"], "numba no longer imports scipy.linalg with arraymath: drop the deferral"
    assert _python(DEFER) == ["False", "True", "True"]


def test_the_installed_numba_is_within_the_tested_range_of_pyproject():
    text = (ROOT / "pyproject.toml").read_text()
    m = re.search(r'"numba>=([\d.]+),<([\d.]+)"', text)
    assert m, "pyproject.toml must bound numba above (the compiled backend uses numba internals)"
    low, high = (tuple(int(x) for x in s.split(".")) for s in m.groups())
    installed = tuple(int(x) for x in version("numba").split(".")[:2])
    assert low[:2] <= installed < high[:2]
