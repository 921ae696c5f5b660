"""What is measured in fresh processes: peak memory, compiles, first calls, and ``validate --jobs``.

Each measurement runs ``python -c`` (or ``python -m phasescrew``) with this phasescrew first on the path
(the one imported here, so a checkout measures itself).

* **Peak memory**: the process's peak resident size (``VmHWM``) for one call
  on ``batch`` states, after a call on two states has loaded the kernel; the
  inputs and the output are part of it (they are reported too).
* **Cold compile** (:func:`latency`): every kernel compiled into an empty kernel cache
  (``PHASESCREW_CACHE_DIR``) by :func:`phasescrew.engine.compiled.warm_up`, in one process and in ``jobs``
  worker processes side by side; and the seconds from starting a process whose first call compiles to the
  line on its stderr that announces it.
* **First calls**: with that cache, a fresh process imports phasescrew, loads
  a robot that the warm-up did not use and makes its first call, once with the compiled backend forced (its
  kernel loads from the cache) and once under the default ``backend="auto"`` (the numpy engine serves it;
  whether numba was imported is recorded); against a fresh process that imports numpy and pinocchio (the
  median of ``trials`` each, all taken in turn with ``import numba`` and ``import numpy, phasescrew`` alone,
  so that a change of the machine's load falls on all of them; the median and the range of the trials' own
  ratios are reported too), after one untimed round has byte-compiled every module they import (an installed
  package's are byte-compiled by pip; the children write and read ``__pycache__`` even where the bench's own
  environment sets ``PYTHONDONTWRITEBYTECODE``). Also reported: whether scipy is installed (numba imports ``scipy.linalg`` on its
  first dispatch when it is, unless :mod:`phasescrew.engine.compiled._runtime` defers it) and, if it is, the
  compiled first call with scipy hidden from that process (equal when the deferral works).
* **A plain validate on an empty cache** (:func:`validate_cold`): ``phasescrew validate`` (the default
  robots) per backend setting: its seconds, the kernels it compiled, when it said so.
* **validate --jobs** (:func:`jobs_throughput`): one robot's states per second at each job count, the counts
  taken in turn, three rounds (the median of each count's three runs: single runs on the shared 2-core
  machine vary by a fifth and more).
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

__all__ = ["peak_memory", "latency", "validate_cold", "jobs_throughput", "MEMORY_QUANTITIES"]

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
import sys, time
t0 = time.perf_counter()
from phasescrew.engine import compiled
compiled.warm_up(int(sys.argv[1]))
print(time.perf_counter() - t0)
"""

# The first call in a fresh process: backend "auto" (small work: the numpy engine, numba not imported) or forced.
_WARM = r"""
import sys, time
{block}
t0 = time.perf_counter()
import numpy as np
import phasescrew as ps
chain = ps.load_robot("{robot}")
q = np.zeros(chain.nq)
ps.inverse_dynamics(chain, q, q, q{backend})
print(time.perf_counter() - t0, "numba" in sys.modules)
"""

# The time from a process's start to the line announcing a compile (a cold cache, a forced compiled call).
_ANNOUNCED = r"""
import numpy as np
import phasescrew as ps
chain = ps.load_robot("paper_2dof")
ps.mass_matrix(chain, np.zeros(2), backend="compiled")
"""

_BASELINE = "import time\nt0 = time.perf_counter()\nimport numpy, pinocchio\nprint(time.perf_counter() - t0)"
_NUMBA = "import time\nt0 = time.perf_counter()\nimport numba\nprint(time.perf_counter() - t0)"
_IMPORT = "import time\nt0 = time.perf_counter()\nimport numpy\nimport phasescrew\nprint(time.perf_counter() - t0)"


def _env(**extra) -> dict:
    """The children's environment: this phasescrew first on the path, and bytecode written and read as a plain
    ``python`` does (``PYTHONDONTWRITEBYTECODE`` dropped): an installed package's modules are byte-compiled at
    installation, and a fresh process that compiled every module from source would time the compiler."""
    here = str(Path(__file__).resolve().parents[2])          # the folder holding this phasescrew package
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env.update(extra)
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


def _cores() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def _announced(env) -> float:
    """Seconds from starting a process to the first line of its stderr, which must announce the compile."""
    t0 = time.monotonic()
    proc = subprocess.Popen([sys.executable, "-c", _ANNOUNCED], env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    assert proc.stderr is not None
    first = proc.stderr.readline()
    seconds = time.monotonic() - t0
    proc.stderr.read()
    proc.wait(timeout=1800)
    if "compiling phasescrew's kernels" not in first:
        raise RuntimeError(f"the first line on stderr did not announce the compile: {first.strip()!r}")
    return seconds


def _timed_first_call(robot: str, env, backend: str = "", block: str = "") -> tuple[float, bool]:
    out = _run(_WARM.format(robot=robot, block=block, backend=f", backend={backend!r}" if backend else ""),
               env=env).split()
    return float(out[0]), out[1] == "True"


def latency(trials: int = 5, robot: str = "solo12", jobs: int | None = None) -> dict:
    """Cold compiles (one process, ``jobs`` processes), the compile line's delay, and first calls in fresh processes.

    ``warm_import_and_first_call_s``: the first call with the compiled backend forced and its kernel in the cache;
    ``auto_import_and_first_call_s``: the same first call under ``backend="auto"`` (the default: the numpy engine,
    numba not imported, ``auto_imported_numba`` says so); each against ``import numpy, pinocchio``, taken in turn.
    """
    import importlib.util
    jobs = int(jobs or _cores())
    res: dict = {"warm_robot": robot, "trials": trials, "compile_jobs": jobs,
                 "scipy_installed": importlib.util.find_spec("scipy") is not None}
    with tempfile.TemporaryDirectory(prefix="phasescrew-kernel-cache-") as root:
        caches = [Path(root) / name for name in ("one", "parallel", "announce")]
        envs = [_env(NUMBA_CACHE_DIR=str(c), PHASESCREW_CACHE_DIR=str(c)) for c in caches]
        res["compile_message_s"] = _announced(envs[2])
        res["cold_compile_all_kernels_s"] = float(_run(_COLD, 1, env=envs[0]))
        res["cold_compile_all_kernels_parallel_s"] = float(_run(_COLD, jobs, env=envs[1]))
        env = envs[0]
        res["warm_load_all_kernels_s"] = float(_run(_COLD, 1, env=env))
        runs: dict = {"warm": [], "auto": [], "base": [], "numba": [], "import": []}
        _timed_first_call(robot, env)                  # untimed: every module the trials import byte-compiled
        _run(_BASELINE)
        _run(_NUMBA)
        res["bytecode_cached"] = True
        numba_in_auto = []
        for _ in range(trials):          # in turn: a change of the machine's load falls on every column
            runs["warm"].append(_timed_first_call(robot, env, "compiled")[0])
            seconds, imported = _timed_first_call(robot, env)
            runs["auto"].append(seconds)
            numba_in_auto.append(imported)
            runs["base"].append(float(_run(_BASELINE)))
            runs["numba"].append(float(_run(_NUMBA)))
            runs["import"].append(float(_run(_IMPORT, env=env)))
        res["warm_import_and_first_call_s"] = statistics.median(runs["warm"])
        res["auto_import_and_first_call_s"] = statistics.median(runs["auto"])
        res["auto_imported_numba"] = any(numba_in_auto)
        if res["scipy_installed"]:        # what numba's own import of scipy.linalg costs of that
            res["warm_without_scipy_s"] = statistics.median(
                _timed_first_call(robot, env, "compiled", 'sys.modules["scipy"] = None')[0] for _ in range(trials))
    res["import_numpy_pinocchio_s"] = statistics.median(runs["base"])
    res["import_numba_s"] = statistics.median(runs["numba"])
    res["import_numpy_phasescrew_s"] = statistics.median(runs["import"])
    for key, name in (("warm", "ratio_warm_to_numpy_pinocchio"), ("auto", "ratio_auto_to_numpy_pinocchio")):
        res[name] = statistics.median(runs[key]) / res["import_numpy_pinocchio_s"]
        res[name + "_per_trial"] = statistics.median(w / b for w, b in zip(runs[key], runs["base"]))
        res[name + "_range"] = [min(w / b for w, b in zip(runs[key], runs["base"])),
                                max(w / b for w, b in zip(runs[key], runs["base"]))]
    return res


def validate_cold(backends=("auto", "compiled"), samples: int | None = None) -> list[dict]:
    """A plain ``phasescrew validate`` (the default robots) in a fresh process on an empty kernel cache, per
    backend setting: its seconds, the kernels it compiled, and how long its stderr took to say so."""
    rows = []
    for backend in backends:
        with tempfile.TemporaryDirectory(prefix="phasescrew-validate-cold-") as root:
            cache, out = Path(root) / "cache", Path(root) / "reports"
            env = _env(PHASESCREW_CACHE_DIR=str(cache), PHASESCREW_BACKEND=backend)
            argv = [sys.executable, "-m", "phasescrew", "validate", "--out", str(out)]
            if samples:
                argv += ["--samples", str(samples)]
            t0 = time.monotonic()
            proc = subprocess.Popen(argv, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
            assert proc.stderr is not None
            first_line_s = None
            lines = []
            for line in proc.stderr:
                if first_line_s is None and "compiling phasescrew's kernels" in line:
                    first_line_s = time.monotonic() - t0
                lines.append(line)
            code = proc.wait()
            seconds = time.monotonic() - t0
            compiled = sorted({p.name.split(".")[1].rsplit("-", 1)[0] for p in cache.rglob("*.nbi")
                               if p.name.startswith(("kernels.", "derivative_kernels."))})
            rows.append({"backend": backend, "samples": samples or 1000, "exit_code": code, "seconds": seconds,
                         "kernels_compiled": compiled, "compile_line_s": first_line_s})
    return rows


_COMPARISON = r"""
import sys, time
import phasescrew as ps
from phasescrew import engine
from phasescrew.compare.comparison import run_comparison
chain = ps.load_robot(sys.argv[1])
t0 = time.perf_counter()
run_comparison(chain, engine, samples=int(sys.argv[2]), jobs=int(sys.argv[3]))
print(time.perf_counter() - t0)
"""


def jobs_throughput(robot: str = "xarm7", samples: int = 100_000, jobs=(1, 2), trials: int = 3) -> dict:
    """``phasescrew validate ROBOT --samples N --jobs J`` in fresh processes (warm kernel cache), and the same
    comparison alone (``run_comparison(..., jobs=J)`` timed inside a fresh process: no imports, no reports),
    the job counts taken in turn: seconds and states per second of each, and the speed-up over the first."""
    runs: dict = {j: [] for j in jobs}
    alone: dict = {j: [] for j in jobs}
    load = [list(os.getloadavg()) if hasattr(os, "getloadavg") else None]
    with tempfile.TemporaryDirectory(prefix="phasescrew-jobs-") as root:
        for _ in range(trials):
            for j in jobs:
                argv = [sys.executable, "-m", "phasescrew", "validate", robot, "--samples", str(samples),
                        "--jobs", str(j), "--out", str(Path(root) / str(j))]
                t0 = time.monotonic()
                proc = subprocess.run(argv, env=_env(), capture_output=True, text=True, timeout=3600)
                runs[j].append(time.monotonic() - t0)
                if proc.returncode != 0:
                    raise RuntimeError(f"validate --jobs {j} exited {proc.returncode}: {proc.stderr[-500:]}")
                alone[j].append(float(_run(_COMPARISON, robot, samples, j, timeout=3600)))
    load.append(list(os.getloadavg()) if hasattr(os, "getloadavg") else None)
    out: dict = {"robot": robot, "samples": samples, "trials": trials, "load_average": load, "runs": []}
    base, base_alone = statistics.median(runs[jobs[0]]), statistics.median(alone[jobs[0]])
    for j in jobs:
        med, med_alone = statistics.median(runs[j]), statistics.median(alone[j])
        out["runs"].append({"jobs": j, "seconds": runs[j], "median_s": med, "states_per_s": samples / med,
                            "speedup": base / med, "comparison_seconds": alone[j],
                            "comparison_states_per_s": samples / med_alone, "comparison_speedup": base_alone / med_alone})
    return out
