"""What is measured in fresh processes: peak memory of large batches, compile and start-up latency.

Each measurement runs ``python -c`` with this phasescrew first on the path
(the one imported here, so a checkout measures itself).

* **Peak memory**: the process's peak resident size (``VmHWM``) for one call
  on ``batch`` states, after a call on two states has loaded the kernel; the
  inputs and the output are part of it (they are reported too).
* **Cold compile**: every kernel compiled into an empty numba cache folder
  (``NUMBA_CACHE_DIR``), in one process (:func:`phasescrew.engine.compiled.warm_up`).
* **Warm start**: with that cache, a fresh process imports phasescrew, loads
  a robot that the warm-up did not use and makes its first compiled call;
  against a fresh process that imports numpy and pinocchio (the median of
  ``trials`` each, the two taken in turn with ``import numba`` and ``import
  numpy, phasescrew`` alone, so that a change of the machine's load falls on
  all of them; the median of the trials' own ratios is reported too). Also
  reported: ``import numba`` alone, ``import numpy, phasescrew`` alone (with
  it, what the first call itself costs), whether scipy is
  installed (numba imports ``scipy.linalg`` on its first dispatch when it is,
  unless :mod:`phasescrew.engine.compiled._runtime` defers it) and, if it is,
  the same warm start with scipy hidden from that process (equal to the warm
  start when the deferral works).
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

__all__ = ["peak_memory", "latency", "MEMORY_QUANTITIES"]

#: The quantities of the peak-memory runs and their arguments.
MEMORY_QUANTITIES = {"mass_matrix": "q", "coriolis_matrix": "qv", "inverse_dynamics": "qva",
                     "forward_dynamics": "qvt", "momentum_rate": "qpt"}

_MEMORY = r"""
import json, sys, warnings
warnings.simplefilter("ignore")
import numpy as np
from phasescrew import engine, load_robot
def hwm():
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
name, batch, fn, keys, backend = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4], sys.argv[5]
chain = load_robot(name)
f = getattr(engine, fn)
small = {"q": np.zeros((2, chain.nq))}
small.update({k: np.ones((2, chain.nv)) for k in "vapt"})
f(chain, *[small[k] for k in keys], backend=backend)
before = hwm()
rng = np.random.default_rng(0)
args = [rng.uniform(-1.0, 1.0, (batch, chain.nq if k == "q" else chain.nv)) for k in keys]
out = f(chain, *args, backend=backend)
print(json.dumps({"rss_before_MiB": before, "peak_rss_MiB": hwm(), "output_MiB": out.nbytes / 2**20,
                  "inputs_MiB": sum(a.nbytes for a in args) / 2**20}))
"""

_COLD = r"""
import time
t0 = time.perf_counter()
from phasescrew.engine import compiled
compiled.warm_up()
print(time.perf_counter() - t0)
"""

_WARM = r"""
import sys, time
{block}
t0 = time.perf_counter()
import numpy as np
import phasescrew as ps
chain = ps.load_robot("{robot}")
q = np.zeros(chain.nq)
ps.inverse_dynamics(chain, q, q, q)
print(time.perf_counter() - t0)
"""

_BASELINE = "import time\nt0 = time.perf_counter()\nimport numpy, pinocchio\nprint(time.perf_counter() - t0)"
_NUMBA = "import time\nt0 = time.perf_counter()\nimport numba\nprint(time.perf_counter() - t0)"
_IMPORT = "import time\nt0 = time.perf_counter()\nimport numpy\nimport phasescrew\nprint(time.perf_counter() - t0)"


def _env(**extra) -> dict:
    here = str(Path(__file__).resolve().parents[2])          # the folder holding this phasescrew package
    env = {**os.environ, **extra}
    env["PYTHONPATH"] = os.pathsep.join([here] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
    return env


def _run(code: str, *args, env=None, timeout: float = 1800.0) -> str:
    proc = subprocess.run([sys.executable, "-c", code, *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, env=env or _env())
    if proc.returncode != 0:
        lines = proc.stderr.strip().splitlines()
        raise RuntimeError(lines[-1] if lines else f"exit {proc.returncode}")
    return proc.stdout.strip().splitlines()[-1]


def peak_memory(name: str, batch: int, backends=("compiled",), quantities=MEMORY_QUANTITIES) -> list[dict]:
    """Peak resident memory of one call per quantity and backend, each in a fresh process."""
    rows = []
    for backend in backends:
        for fn, keys in quantities.items():
            row = {"robot": name, "batch": batch, "backend": backend, "quantity": fn}
            try:
                row.update(json.loads(_run(_MEMORY, name, batch, fn, keys, backend)))
                row["within_1GiB"] = row["peak_rss_MiB"] <= 1024.0
            except (RuntimeError, subprocess.TimeoutExpired) as exc:
                row["error"] = str(exc)
            rows.append(row)
    return rows


def latency(trials: int = 5, robot: str = "solo12") -> dict:
    """Cold compile of every kernel, and the warm start of a fresh process against ``import numpy, pinocchio``."""
    import importlib.util
    res: dict = {"warm_robot": robot, "trials": trials,
                 "scipy_installed": importlib.util.find_spec("scipy") is not None}
    with tempfile.TemporaryDirectory(prefix="phasescrew-numba-cache-") as cache:
        env = _env(NUMBA_CACHE_DIR=cache, PHASESCREW_CACHE_DIR=cache)   # phasescrew owns its kernel cache
        res["cold_compile_all_kernels_s"] = float(_run(_COLD, env=env))
        res["warm_load_all_kernels_s"] = float(_run(_COLD, env=env))
        runs: dict = {"warm": [], "base": [], "numba": [], "import": []}
        for _ in range(trials):          # in turn: a change of the machine's load falls on every column
            runs["warm"].append(float(_run(_WARM.format(robot=robot, block=""), env=env)))
            runs["base"].append(float(_run(_BASELINE)))
            runs["numba"].append(float(_run(_NUMBA)))
            runs["import"].append(float(_run(_IMPORT, env=env)))
        res["warm_import_and_first_call_s"] = statistics.median(runs["warm"])
        if res["scipy_installed"]:        # what numba's own import of scipy.linalg costs of that
            res["warm_without_scipy_s"] = statistics.median(
                float(_run(_WARM.format(robot=robot, block='sys.modules["scipy"] = None'), env=env))
                for _ in range(trials))
    res["import_numpy_pinocchio_s"] = statistics.median(runs["base"])
    res["import_numba_s"] = statistics.median(runs["numba"])
    res["import_numpy_phasescrew_s"] = statistics.median(runs["import"])
    res["ratio_warm_to_numpy_pinocchio"] = res["warm_import_and_first_call_s"] / res["import_numpy_pinocchio_s"]
    res["ratio_warm_to_numpy_pinocchio_per_trial"] = statistics.median(
        w / b for w, b in zip(runs["warm"], runs["base"]))
    return res
