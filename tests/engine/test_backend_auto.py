"""``backend="auto"``: the rule that chooses an engine per call, what ``backend_info()`` reports, the compile line,
and compiles in worker processes and in the background.

Oracles: the rule of :mod:`phasescrew.engine._auto` on stand-ins for the kernel cache (which kernels are loaded,
cached, compiling); fresh processes on an empty kernel cache (numba not imported while the numpy engine serves,
the first line of stderr, the cache's own record of what was compiled); the numpy engine's values.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

import phasescrew as ps
from phasescrew import engine
from phasescrew.engine import _auto
from phasescrew.engine import compiled
from phasescrew.engine.compiled import _catalog


class _Cache:
    """Stand-ins for the kernel cache: loaded and cached kernels, and the calls the rule makes."""

    def __init__(self, monkeypatch, loaded=(), cached=()):
        self.loaded, self.cached = set(loaded), set(cached)
        self.loads, self.background = [], []
        monkeypatch.setattr(compiled, "loaded", lambda k: k in self.loaded)
        monkeypatch.setattr(compiled, "missing", lambda names: [k for k in names if k not in self.cached])
        monkeypatch.setattr(compiled, "background_compiling", lambda: ())
        monkeypatch.setattr(compiled, "compile_in_background", lambda names: self.background.append(list(names)))
        monkeypatch.setattr(compiled, "load_kernels", lambda names, jobs=None: self.loads.append(list(names)) or [])
        _auto.reset()


@pytest.fixture
def ur5():
    return ps.load_robot("ur5")


def test_auto_serves_numpy_until_the_numpy_work_reaches_the_threshold_then_loads_the_cached_kernels(monkeypatch, ur5):
    cache = _Cache(monkeypatch, cached=_catalog.ALL_KERNELS)
    per_call = _auto.numpy_seconds("mass_matrix", ur5, 1000)
    calls = int(_auto.THRESHOLD_SECONDS // per_call)
    assert per_call == 1000 * 6 * _auto.NUMPY_SECONDS_PER_JOINT_STATE["values"]
    assert calls >= 2
    assert [_auto.choose("mass_matrix", ur5, 1000) for _ in range(calls)] == ["numpy"] * calls
    assert cache.loads == []
    assert not engine.backend_info().engaged
    assert _auto.choose("mass_matrix", ur5, 1000) == "compiled"         # this call's work reaches the threshold
    assert cache.loads == [["mass_kernel"]]
    assert engine.backend_info().engaged
    assert _auto.choose("gravity_torque", ur5, 1) == "compiled"         # engaged: small calls too
    assert cache.loads == [["mass_kernel"], ["gravity_kernel"]]


def test_loaded_kernels_serve_every_call_and_functions_without_kernels_are_numpy(monkeypatch, ur5):
    cache = _Cache(monkeypatch, loaded={"rnea_kernel"})
    assert _auto.choose("inverse_dynamics", ur5, 1) == "compiled"
    assert cache.loads == []
    assert _auto.choose("link_poses", ur5, 10 ** 9) == "numpy"


def test_a_large_call_whose_kernels_are_not_cached_starts_a_background_compile_and_is_served_by_numpy(monkeypatch,
                                                                                                  ur5):
    cache = _Cache(monkeypatch, cached=())
    assert _auto.choose("inverse_dynamics_derivatives", ur5, 10 ** 5) == "numpy"
    assert cache.background == [["rnea_derivatives_kernel"]]
    assert cache.loads == []
    chain = ps.load_robot("paper_2dof")
    assert _auto.choose("forward_dynamics_derivatives", chain, 1) == "numpy"      # engaged, still not cached
    assert cache.background[-1] == ["aba_derivatives_kernel"]


def test_resolve_weighs_the_whole_run_and_never_compiles(monkeypatch, ur5):
    cache = _Cache(monkeypatch, cached={"mass_kernel"})
    assert engine.backend.resolve("mass_matrix", ur5, 10, work_seconds=0.1) == "numpy"
    assert engine.backend.resolve("mass_matrix", ur5, 10, work_seconds=5.0) == "compiled"
    assert engine.backend.resolve("coriolis_matrix", ur5, 10, work_seconds=5.0) == "numpy"   # not cached
    assert cache.background == []
    assert cache.loads == [["mass_kernel"]]
    assert engine.backend_info().numpy_seconds == 0.0
    assert not engine.backend_info().engaged
    assert engine.backend.resolve("coriolis_matrix", ur5, 10, backend="compiled") == "compiled"


def test_backend_info_counts_what_served_each_function(paper_2dof):
    _auto.reset()
    ps.mass_matrix(paper_2dof, np.zeros(2), backend="numpy")
    ps.mass_matrix(paper_2dof, np.zeros(2), backend="compiled")
    ps.gravity_torque(paper_2dof, np.zeros(2), backend="numpy")
    info = engine.backend_info()
    assert info.served["mass_matrix"] == {"numpy": 1, "compiled": 1}
    assert info.last["gravity_torque"] == "numpy"
    assert "mass_kernel" in info.loaded
    assert info.setting == "auto"
    assert json.loads(json.dumps(info.to_dict()))["served"]["gravity_torque"] == {"numpy": 1}


def test_states_of_a_call_is_the_broadcast_batch():
    assert _auto.states_of([np.zeros((4, 1, 6)), np.zeros((3, 6))]) == 12
    assert _auto.states_of([np.zeros(6)]) == 1


def test_compile_groups_balance_the_measured_compile_times():
    groups = _catalog.balanced(list(_catalog.ALL_KERNELS), 2)
    loads = [sum(_catalog.COMPILE_SECONDS[k] for k in g) for g in groups]
    assert sorted(k for g in groups for k in g) == sorted(_catalog.ALL_KERNELS)
    assert len(groups) == 2
    assert max(loads) - min(loads) <= max(_catalog.COMPILE_SECONDS.values())
    assert _catalog.compile_estimate(_catalog.ALL_KERNELS, 2) < _catalog.compile_estimate(_catalog.ALL_KERNELS, 1)
    assert set(_catalog.KERNELS_OF) == {k for k in ps.engine.__all__ if _catalog.kernels_of(k)}


_COLD = r"""
import json, sys, time
import numpy as np
import phasescrew as ps
from phasescrew import engine
from phasescrew.engine.compiled import _compile
chain = ps.load_robot("ur5")
q = np.random.default_rng(1).uniform(-1, 1, (300000, 6))      # about 0.5 s of numpy work: past the threshold
v = q * 0.5
tau = ps.inverse_dynamics(chain, q, v, v)                          # auto: past the threshold, rnea_kernel not cached
during = {"last": engine.backend_info().last["inverse_dynamics"], "compiling": list(_compile.background_compiling()),
          "numba": "numba" in sys.modules}
for _ in range(3000):
    if not _compile.background_compiling():
        break
    time.sleep(0.1)
tau2 = ps.inverse_dynamics(chain, q, v, v)
after = engine.backend_info().last["inverse_dynamics"]
ref = ps.inverse_dynamics(chain, q, v, v, backend="numpy")
print(json.dumps({"during": during, "after": after, "err": float(np.max(np.abs(tau2 - ref)) / np.max(np.abs(ref)))}))
"""


def test_on_an_empty_cache_auto_compiles_in_worker_processes_in_the_background_and_serves_numpy_meanwhile(tmp_path):
    env = {**os.environ, "PHASESCREW_CACHE_DIR": str(tmp_path / "cache")}
    env.pop("PHASESCREW_BACKEND", None)
    run = subprocess.run([sys.executable, "-c", _COLD], env=env, capture_output=True, text=True, timeout=1800)
    assert run.returncode == 0, run.stderr[-3000:]
    first = run.stderr.splitlines()[0]
    assert first.startswith("compiling phasescrew's kernels (first run after install, about ")
    assert "rnea_kernel" in first
    assert first.endswith("in the background: the numpy backend serves until they are ready"), first
    out = json.loads(run.stdout)
    # served by numpy while it compiled, numba never imported here for it (the workers compile)
    assert out["during"] == {"last": "numpy", "compiling": ["rnea_kernel"], "numba": False}
    assert out["after"] == "compiled"
    assert out["err"] < 1e-13
    again = subprocess.run([sys.executable, "-c", "import numpy as np, phasescrew as ps\n"
                            "c = ps.load_robot('ur5')\nq = np.zeros((2, 6))\n"
                            "ps.inverse_dynamics(c, q, q, q, backend='compiled')\n"],
                           env=env, capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stderr
    assert "compiling" not in again.stderr, again.stderr    # adopted into the cache: loaded, not compiled


def test_a_compile_in_this_process_is_announced_on_stderr_before_numba_is_imported(monkeypatch):
    """The line (with its estimate and the kernels) comes before the kernels module (numba) is asked for."""
    import io

    from phasescrew.engine.compiled import _announce, _runtime
    events, stream = [], io.StringIO()
    real = _announce.Compiling

    class Recorded(real):
        def __init__(self, names, *args, **kwargs):
            super().__init__(names, *args, stream=stream, **kwargs)

        def __enter__(self):
            out = super().__enter__()
            events.append(("line", stream.getvalue()))
            return out
    monkeypatch.setattr(_announce, "Compiling", Recorded)
    monkeypatch.setattr(_announce, "missing", lambda names: list(names))
    monkeypatch.setattr(_runtime, "_checked", {})
    real_kernels = _runtime.kernels
    monkeypatch.setattr(_runtime, "kernels", lambda: events.append(("kernels", None)) or real_kernels())
    _runtime.kernel("gravity_kernel", api_self_test())
    assert [e[0] for e in events][:2] == ["line", "kernels"]
    line = events[0][1]
    assert line.startswith("compiling phasescrew's kernels (first run after install, about "), line
    assert line.rstrip().endswith("s): gravity_kernel"), line


def api_self_test():
    from phasescrew.engine.compiled import api
    return api.self_test


def test_a_plain_validate_under_auto_imports_no_numba():
    code = ("import sys, tempfile\nfrom phasescrew.cli import main\n"
            "rc = main(['validate', 'paper_2dof', 'ur5', '--samples', '50', '--out', tempfile.mkdtemp()])\n"
            "print(rc, 'numba' in sys.modules)\n")
    env = {k: v for k, v in os.environ.items() if k != "PHASESCREW_BACKEND"}
    run = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=600)
    assert run.stdout.split()[-2:] == ["0", "False"], run.stdout + run.stderr[-2000:]


def test_on_a_terminal_the_compile_line_is_followed_by_progress_and_what_it_took():
    import io
    import re
    import time

    from phasescrew.engine.compiled import _announce

    class Terminal(io.StringIO):
        def isatty(self):
            return True
    tty, pipe = Terminal(), io.StringIO()
    with _announce.Compiling(["gravity_kernel", "rnea_kernel"], stream=tty) as shown:
        for _ in range(200):                              # until the progress line has ticked once
            if "\r" in tty.getvalue():
                break
            time.sleep(0.05)
        shown.done("gravity_kernel")
        shown.done("rnea_kernel")
    with _announce.Compiling(["gravity_kernel"], stream=pipe):
        pass
    text = tty.getvalue()
    assert text.splitlines()[0].startswith("compiling phasescrew's kernels (first run after install, about ")
    assert "\r  0 of 2 kernels compiled, " in text
    assert re.search(r"\r  compiled 2 of 2 kernels in \d+ s\n$", text), text
    assert pipe.getvalue().count("\n") == 1                # not a terminal: the one line only
