"""Backend selection (``backend=``, set_backend, use_backend, PHASESCREW_BACKEND), lazy numba, ``out=``, the
compiled backend's input checks, and the compiled backend."""

from __future__ import annotations

import inspect
import os
import subprocess
import sys
import types
import warnings

import numpy as np
import pytest

import phasescrew as ps
from phasescrew import engine
from phasescrew.errors import InvalidInputError


def _fresh(code: str, **env) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], env={**os.environ, **env}, capture_output=True, text=True,
                          timeout=300)


def test_default_backend_is_auto_and_the_keyword_selects_either(paper_2dof):
    assert engine.get_backend() == "auto"
    assert engine.BACKENDS == ("compiled", "numpy")
    assert engine.CHOICES == ("auto", "compiled", "numpy")
    q = np.array([[0.3, -0.2], [1.0, 0.5]])
    a = ps.mass_matrix(paper_2dof, q, backend="numpy")
    b = ps.mass_matrix(paper_2dof, q, backend="compiled")
    np.testing.assert_allclose(a, b, rtol=1e-14, atol=0)
    with pytest.raises(InvalidInputError, match="backend must be one of 'auto', 'compiled', 'numpy', got 'cuda'"):
        ps.mass_matrix(paper_2dof, q, backend="cuda")


def test_set_backend_and_use_backend_switch_the_process_default_and_restore_it(paper_2dof, monkeypatch):
    calls = []

    class Spy:
        def __getattr__(self, name):
            return lambda *args, **kwargs: calls.append(name)
    monkeypatch.setattr(engine.backend, "_compiled_api", lambda: Spy())
    engine.set_backend("compiled")
    with engine.use_backend("numpy"):
        assert engine.get_backend() == "numpy"
        assert ps.mass_matrix(paper_2dof, np.zeros(2)).shape == (2, 2)
        assert calls == []
    assert engine.get_backend() == "compiled"
    ps.mass_matrix(paper_2dof, np.zeros(2))
    assert calls == ["mass_matrix"]
    previous = engine.set_backend("numpy")
    try:
        assert previous == "compiled"
        assert engine.get_backend() == "numpy"
        ps.gravity_torque(paper_2dof, np.zeros(2), backend="compiled")
        assert calls == ["mass_matrix", "gravity_torque"]
    finally:
        engine.set_backend("auto")
    with pytest.raises(InvalidInputError):
        engine.set_backend("fast")


def test_the_backend_table_names_every_compiled_kernel_and_a_missing_one_is_an_error(paper_2dof, monkeypatch):
    """The explicit table (``COMPILED_KERNELS``) is the set of dispatched functions, each has a kernel of its name in
    the compiled API, and a compiled call whose kernel is missing raises instead of answering with numpy."""
    from phasescrew.engine.compiled import api
    dispatched = {n for n in engine.__all__ if hasattr(getattr(engine, n), "numpy") and "out" in
                  inspect.signature(getattr(engine, n)).parameters}
    assert dispatched == set(engine.COMPILED_KERNELS)
    assert all(callable(getattr(api, n, None)) for n in engine.COMPILED_KERNELS)

    class Without:
        def __getattr__(self, name):
            raise AttributeError(name)
    monkeypatch.setattr(engine.backend, "_compiled_api", lambda: Without())
    with pytest.raises(RuntimeError, match="no kernel 'mass_matrix'"):
        ps.mass_matrix(paper_2dof, np.zeros(2), backend="compiled")
    assert ps.mass_matrix(paper_2dof, np.zeros(2), backend="numpy").shape == (2, 2)
    with pytest.raises(ValueError, match="not in the backend table"):
        engine.dispatching(lambda chain, q: q)


def test_public_functions_show_out_and_backend_in_their_signatures():
    for name in ("mass_matrix", "momentum_rate", "space_jacobian", "total_momentum"):
        params = inspect.signature(getattr(ps, name)).parameters
        assert list(params)[-2:] == ["out", "backend"]
        assert params["backend"].kind is inspect.Parameter.KEYWORD_ONLY
        assert "backend" in getattr(ps, name).__doc__


def test_importing_phasescrew_and_the_numpy_backend_do_not_import_numba(compiled_kernels):
    code = ("import sys, numpy as np, phasescrew as ps\n"
            "assert 'numba' not in sys.modules, 'import'\n"
            "c = ps.load_robot('paper_2dof')\n"
            "ps.mass_matrix(c, np.zeros(2), backend='numpy')\n"
            "assert 'numba' not in sys.modules, 'numpy backend'\n"
            "ps.mass_matrix(c, np.zeros(2))\n"
            "assert 'numba' not in sys.modules, 'auto on small work'\n"
            "ps.mass_matrix(c, np.zeros(2), backend='compiled')\n"
            "assert 'numba' in sys.modules, 'compiled'\n")
    proc = _fresh(code)
    assert proc.returncode == 0, proc.stderr
    cli = _fresh("import sys\nfrom phasescrew.cli import main\nmain(['--help'])\n")
    assert "usage" in cli.stdout


def test_phasescrew_backend_environment_variable(compiled_kernels):
    ok = _fresh("import sys, numpy as np, phasescrew as ps\n"
                "print(ps.engine.get_backend())\n"
                "ps.gravity_torque(ps.load_robot('paper_2dof'), np.zeros(2))\n"
                "print('numba' in sys.modules)\n", PHASESCREW_BACKEND="numpy")
    assert ok.stdout.split() == ["numpy", "False"], ok.stderr
    bad = _fresh("import numpy as np, phasescrew as ps\nps.gravity_torque(ps.load_robot('paper_2dof'), np.zeros(2))\n",
                 PHASESCREW_BACKEND="gpu")
    assert bad.returncode != 0
    assert "PHASESCREW_BACKEND must be one of 'auto', 'compiled', 'numpy', got 'gpu'" in bad.stderr


@pytest.mark.parametrize("backend", engine.BACKENDS)
def test_out_receives_the_result_on_both_backends(paper_2dof, backend):
    q = np.array([[0.3, -0.2], [1.0, 0.5], [0.0, 2.0]])
    out = np.full((3, 2, 2), np.nan)
    assert ps.mass_matrix(paper_2dof, q, out=out, backend=backend) is out
    np.testing.assert_allclose(out, ps.mass_matrix(paper_2dof, q, backend="numpy"), rtol=1e-14, atol=0)
    with pytest.raises(InvalidInputError, match=r"out must be a writeable C-contiguous float64 array of shape \(3, 2, 2\)"):
        ps.mass_matrix(paper_2dof, q, out=np.empty((3, 2)), backend=backend)


def test_out_must_not_overlap_the_inputs(paper_2dof):
    buf = np.zeros((2, 2))
    with pytest.raises(InvalidInputError, match="must not overlap"):
        ps.gravity_torque(paper_2dof, buf, out=buf)


def test_compiled_backend_raises_the_numpy_engines_input_errors():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ps.URDFWarning)
        solo = ps.load_robot("solo12", floating_base=True)
    for backend in engine.BACKENDS:
        with pytest.raises(InvalidInputError, match=r"nq = 19 configuration and nv = 18 velocity"):
            ps.inverse_dynamics(solo, np.zeros(18), np.zeros(18), np.zeros(18), backend=backend)
        with pytest.raises(InvalidInputError, match=r"quaternion q\[3:7\] of floating joint 'root_joint' is zero"):
            ps.mass_matrix(solo, np.zeros(19), backend=backend)


def test_validate_passes_on_every_backend_and_says_which_computed_each_quantity():
    for backend in engine.CHOICES:
        with engine.use_backend(backend):
            report = ps.validate("paper_2dof", samples=20)
        assert report.passed, (backend, report.settings)
        assert report.settings["backend"] == backend, (backend, report.settings)
        served = {k: r.backend for k, r in report.quantities.items() if r.status != "skipped"}
        assert set(served.values()) <= set(engine.BACKENDS), served
        assert None not in served.values(), served
        if backend != "auto":
            assert set(served.values()) == {backend}
        assert all(report.to_dict()["quantities"][k]["backend"] == b for k, b in served.items())
    other = ps.validate("paper_2dof", samples=5, implementation=types.SimpleNamespace(mass_matrix=engine.mass_matrix))
    assert "backend" not in other.settings
    assert other.quantities["mass_matrix"].backend is None


# The kernel cache (folder per source fingerprint, checksums, self-test): tests/engine/compiled/test_kernel_cache*.py.
