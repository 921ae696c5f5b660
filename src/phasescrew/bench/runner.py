"""``phasescrew bench``: the engine timed against Pinocchio side by side, growth in dof, memory, latency.

:func:`run_bench` times every pair of :mod:`.pairs` on each robot (both
backends; the compiled one at 1 thread and at every core), fits the growth
exponent ``k`` of ``t = c dof^k`` over the robots (least squares in log-log,
1 thread), measures peak memory and the compile and start-up latency in fresh
processes (:mod:`.fresh`), and writes ``bench.json`` (schema
``phasescrew.bench/2``) and ``bench.md`` atomically, as one set.
"""

from __future__ import annotations

import math
import os
import platform
import sys
from pathlib import Path

import numpy as np

from .. import engine, schemas
from .._io import report_json, write_set
from ..reference.pinocchio import pinocchio_version
from .fresh import jobs_throughput, latency, peak_memory, validate_cold
from .pairs import BATCHED, DERIVATIVES, PER_STATE, ROBOT_BATCH, bench_robot
from .report import render_markdown
from .robots import from_mjcf, mjcf_available

__all__ = ["DEFAULT_ROBOTS", "EXPONENT_TARGET", "machine_info", "growth", "run_bench"]

DEFAULT_ROBOTS = tuple(ROBOT_BATCH)
#: The growth exponents the compiled kernels aim at (linear recursions; M and C have dof^2 entries).
EXPONENT_TARGET = {"inverse_dynamics": 1.05, "gravity_torque": 1.05, "mass_matrix": 2.0, "coriolis_matrix": 2.0,
                   "inverse_dynamics_derivatives": 2.1}
NOTES = (
    "µs per state; ratio = ours / Pinocchio of the best of the alternating runs (< 1: ours faster); the machine "
    "may be shared with other work (its load average is recorded): ratios taken within one process with the two "
    "sides alternating cancel most of that, single numbers vary by up to about 30 %.",
    "Batched pairs: Pinocchio's rneaInParallel / abaInParallel with a ModelPool at the same thread count as ours. "
    "Per-state pairs: Pinocchio called once per state from a Python loop (its call overhead, about 1 µs, is on its "
    "side); crba and computeMinverse fill the upper triangle only, ours return full matrices.",
    "forward_dynamics is the articulated-body algorithm on deep trees and the RNEA bias, M and the tree's LTDL "
    "solve on shallow ones (docs/performance.md, 'Forward dynamics'); momentum_rate is paired with "
    "abaInParallel (same inputs, the same work per state) and with computeMinverse + computeCoriolisMatrix + "
    "computeGeneralizedGravity per state.",
    "Fresh outputs pay the page faults of new memory (for the 101 x 101 M of tiago_dual, about as much as the "
    "arithmetic); the 'out=' rows write into a reused array.",
    "Derivatives (inverse_dynamics_derivatives, forward_dynamics_derivatives, gravity_torque_derivative) are "
    "timed against Pinocchio's computeRNEADerivatives / computeABADerivatives / computeGeneralizedGravityDerivatives "
    "called once per state (Pinocchio's Python API has no batched derivative call); ours over at most 500 states "
    "(50 on the numpy backend: short calls are less often preempted on a loaded machine), fresh outputs and out= "
    "reused arrays.",
    "Frames and the centroidal momentum (frame_poses, frame_jacobian, frame_jacobian_dot_v, frame_acceleration, "
    "center_of_mass, com_jacobian, centroidal_momentum_matrix, centroidal_momentum, centroidal_momentum_rate, "
    "centroidal_derivatives) are timed against Pinocchio's framesForwardKinematics, computeJointJacobians + "
    "getFrameJacobian, ..., ccrba, computeCentroidalDynamicsDerivatives once per state (phasescrew.bench.frame_pairs; "
    "the deepest default frame, whose quantities ours compute from the joints that move it alone, so frame_jacobian is "
    "also timed against computeFrameJacobian, which does the same; frame_poses and frame_jacobian also into reused "
    "out= arrays), both sides "
    "over the same states (500, fewer on large robots: about 20000 joint-states per timed call).",
    "The MJCF robots (gymnasium/..., dm_control/...: the packages' files; random_mjcf/seed<k>: phasescrew's random "
    "MJCF tree) are timed against Pinocchio's model built from the chain (phasescrew.bench.robots), and left out "
    "of the growth fits.",
    "The numpy backend is one Python thread (its matrix products may use BLAS threads); the compiled backend "
    "splits the batch over Python threads running nogil kernels (PHASESCREW_NUM_THREADS).",
)


def machine_info() -> dict:
    """CPU, cores, load average, versions (Python, numpy, numba, Pinocchio), threads."""
    cpu = platform.processor() or "unknown"
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            cpu = next((line.split(":", 1)[1].strip() for line in fh if line.startswith("model name")), cpu)
    except OSError:
        pass
    try:
        import numba
        numba_version = numba.__version__
    except ImportError:
        numba_version = None
    return {"cpu": cpu, "cores": os.cpu_count(), "platform": platform.platform(), "python": sys.version.split()[0],
            "numpy": np.__version__, "numba": numba_version, "pinocchio": pinocchio_version(),
            "threads": engine.num_threads(),
            "env": {k: os.environ.get(k) for k in ("PHASESCREW_NUM_THREADS", "PHASESCREW_BACKEND",
                                                   "OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")}}


def _fit(dofs, times) -> float | None:
    pts = [(math.log(d), math.log(t)) for d, t in zip(dofs, times) if d > 0 and t > 0]
    if len({x for x, _ in pts}) < 2:
        return None
    x, y = np.array([p[0] for p in pts]), np.array([p[1] for p in pts])
    return float(np.polyfit(x, y, 1)[0])


def growth(rows) -> list[dict]:
    """Fitted exponents ``k`` in ``t ~ dof^k`` per backend, quantity and peer (1 thread, fresh outputs), over the
    example-robot-data robots (the MJCF robots of :mod:`.robots` are timed, not fitted)."""
    out = []
    keys = sorted({(r["backend"], r["quantity"], r["peer"]) for r in rows if r["threads"] == 1})
    for backend, quantity, peer in keys:
        sel = [r for r in rows if (r["backend"], r["quantity"], r["peer"]) == (backend, quantity, peer)
               and r["threads"] == 1 and not r["out_reused"] and not from_mjcf(r["robot"])]
        dofs = [r["dof"] for r in sel]
        fit = {"backend": backend, "quantity": quantity, "peer": peer, "robots": len(sel),
               "ours": _fit(dofs, [r["ours_best_us"] for r in sel]),
               "peer_exponent": _fit(dofs, [r["peer_best_us"] for r in sel]),
               "target": EXPONENT_TARGET.get(quantity)}
        if fit["ours"] is not None:
            out.append(fit)
    return out


def run_bench(robots=DEFAULT_ROBOTS, batch: int | None = None, repeat: int = 7, out_dir="reports/bench", *,
              threads=None, backends=engine.BACKENDS, memory=("xarm7", 1_000_000), with_latency: bool = True,
              cold_validate: bool = True, jobs=("xarm7", 100_000), progress=None) -> dict:
    """Run everything and write ``bench.json`` and ``bench.md`` into ``out_dir`` (one set, atomically).

    ``batch`` overrides every robot's batch (:data:`.pairs.ROBOT_BATCH`);
    ``threads`` the compiled backend's thread counts (default 1 and every core);
    ``memory`` ``(robot, batch)`` of the peak-memory runs, or ``None``; ``with_latency``: the compiles and first
    calls (:func:`.fresh.latency`); ``cold_validate``: a plain ``validate`` on an empty kernel cache
    (:func:`.fresh.validate_cold`, with ``with_latency``); ``jobs`` ``(robot, samples)`` of the
    ``validate --jobs`` runs (:func:`.fresh.jobs_throughput`), or ``None``.
    """
    say = progress or (lambda msg: None)
    cores = engine.num_threads()
    threads = tuple(threads or sorted({1, cores}))
    load_start = list(os.getloadavg()) if hasattr(os, "getloadavg") else None
    result: dict = {"schema": schemas.BENCH, "machine": machine_info(), "load_average_start": load_start,
              "settings": {"robots": list(robots), "batch": batch, "repeat": repeat, "threads": list(threads),
                           "backends": list(backends), "batched_peers": BATCHED, "per_state_peers": PER_STATE,
                           "derivative_peers": DERIVATIVES},
              "rows": [], "notes": list(NOTES)}
    for name in robots:
        if not mjcf_available(name):
            result["notes"].append(f"{name}: not timed, its package or file is not installed (the mjcf extra)")
            say(result["notes"][-1])
            continue
        result["rows"] += bench_robot(name, batch, repeat, threads=threads, backends=backends, progress=say)
    result["growth"] = growth(result["rows"]) if len({r["dof"] for r in result["rows"]}) > 1 else []
    result["memory"] = []
    if memory:
        say(f"peak memory: {memory[1]} states of {memory[0]}, fresh processes")
        result["memory"] = peak_memory(memory[0], int(memory[1]), backends)
    result["latency"] = None
    result["validate_cold"] = []
    if with_latency and "compiled" in backends:
        say("compile and start-up latency, fresh processes (the cold compiles take a while)")
        result["latency"] = latency()
        if cold_validate:
            say("a plain validate on an empty kernel cache, per backend setting, fresh processes")
            result["validate_cold"] = validate_cold()
    result["jobs"] = None
    if jobs:
        say(f"validate {jobs[0]} --samples {jobs[1]} at --jobs 1 and 2, fresh processes, in turn")
        result["jobs"] = jobs_throughput(jobs[0], int(jobs[1]))
    result["load_average_end"] = list(os.getloadavg()) if hasattr(os, "getloadavg") else None
    out = Path(out_dir)
    write_set({out / "bench.json": report_json(result), out / "bench.md": render_markdown(result)})
    return result
