"""Threads of the compiled backend: bit-identical results whatever the thread count and chunking; fork safety;
one compiled specialisation per kernel; ``PHASESCREW_NUM_THREADS``."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
import warnings

import numpy as np
import pytest

import phasescrew as ps
from phasescrew.engine.compiled import _runtime
from phasescrew.model.random_urdf import NumpyDraw, random_urdf
from phasescrew.reference.metrics import draw_states

from compiled_cases import FUNCTIONS, spec as _spec

B = 37          # not a multiple of any chunk count


@pytest.fixture(autouse=True)
def _compiled_backend():
    """These claims are the compiled backend's: under ``auto`` a small call is the numpy engine's until the
    kernels are loaded, which made the results depend on the tests run before."""
    with ps.engine.use_backend("compiled"):
        yield


@pytest.fixture(scope="module")
def robots():
    """A 101-joint tree, a free-base tree with planar and floating joints inside, coupled mimic joints."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ps.URDFWarning)
        tiago = ps.load_robot("tiago_dual")
        panda = ps.load_robot("panda", mimic=True)
    text = random_urdf(NumpyDraw(np.random.default_rng(0)), 9, serial=False, massive_root=True,
                       joint_types=("revolute", "prismatic", "continuous", "planar", "floating"))
    tree = ps.load_urdf(text, floating_base=True)
    assert {"planar", "floating"} <= set(tree.joint_types[1:])
    assert panda.has_mimic
    out = []
    for chain in (tiago, tree, panda):
        s = draw_states(chain, B, seed=3)
        s["p"] = ps.momentum(chain, s["q"], s["v"], backend="numpy")
        out.append((chain, s))
    return out


@pytest.fixture
def many_chunks(monkeypatch):
    """Threads and chunks even for small batches."""
    monkeypatch.setattr(_runtime, "MIN_JOINT_STATES_PER_THREAD", 1)
    previous = _runtime.num_threads()
    yield
    _runtime.set_num_threads(previous)


@pytest.mark.parametrize("name", FUNCTIONS)
def test_results_bitwise_identical_for_any_thread_count_chunking_and_batch_split(robots, name, many_chunks,
                                                                                monkeypatch):
    f = getattr(ps, name)
    for chain, s in robots:
        args = [s[a] for a in _spec(name)[0]]
        _runtime.set_num_threads(1)
        one = f(chain, *args)
        results = []
        for threads, chunks in ((2, 4), (3, 1), (2, 7)):
            _runtime.set_num_threads(threads)
            monkeypatch.setattr(_runtime, "CHUNKS_PER_THREAD", chunks)
            results.append(f(chain, *args))
        _runtime.set_num_threads(1)
        monkeypatch.setattr(_runtime, "MAX_JOINT_STATES_PER_CHUNK", 3 * chain.n_joints)
        results.append(f(chain, *args))                         # one thread, chunks of three states
        monkeypatch.setattr(_runtime, "MAX_JOINT_STATES_PER_CHUNK", 1 << 18)
        pieces = np.concatenate([f(chain, *(a[i:i + 5] for a in args)) for i in range(0, B, 5)])
        single = f(chain, *(a[11] for a in args))
        for r in (*results, pieces):
            assert r.tobytes() == one.tobytes(), f"{chain.name}: {name} depends on the threads or chunks"
        assert single.tobytes() == one[11].tobytes(), f"{chain.name}: {name} of one state differs from its row"


def test_each_kernel_has_one_compiled_specialisation(robots, many_chunks):
    """Inputs of any layout, broadcasting, out=, threads: every call reaches the same machine code."""
    chain, s = robots[1]
    _runtime.set_num_threads(2)
    q_f = np.asfortranarray(s["q"])
    ps.mass_matrix(chain, q_f)
    ps.inverse_dynamics(chain, s["q"][:1], s["v"], np.zeros(chain.nv))
    ps.mass_matrix(chain, s["q"], out=np.empty((B, chain.nv, chain.nv)))
    ps.gravity_torque(chain, s["q"].astype(np.float32))
    for name in FUNCTIONS:
        getattr(ps, name)(chain, *[s[a] for a in _spec(name)[0]])
    for k in _runtime.kernels().KERNELS:
        assert len(k.signatures) == 1, f"{k.__name__} compiled {len(k.signatures)} times: {k.signatures}"


def _fork_and_compute(chain, q, expected) -> int:
    """Fork; the child computes with two threads and exits 0 when it gets ``expected``; the exit status."""
    pid = os.fork()
    if pid == 0:                                  # the child: never returns into pytest
        code = 1
        try:
            code = 0 if ps.mass_matrix(chain, q).tobytes() == expected else 3
        finally:
            os._exit(code)
    deadline = time.monotonic() + 120.0
    while time.monotonic() < deadline:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            return os.waitstatus_to_exitcode(status)
        time.sleep(0.05)
    os.kill(pid, signal.SIGKILL)
    os.waitpid(pid, 0)
    pytest.fail("the forked child hung in a threaded compiled call")


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs os.fork")
def test_threaded_kernels_work_in_a_child_forked_after_the_parent_used_them(robots, many_chunks):
    chain, s = robots[0]
    _runtime.set_num_threads(2)
    expected = ps.mass_matrix(chain, s["q"]).tobytes()         # the parent's pool threads are running
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)     # fork() of a process with threads
        assert _fork_and_compute(chain, s["q"], expected) == 0
        assert _fork_and_compute(chain, s["q"], expected) == 0
    assert ps.mass_matrix(chain, s["q"]).tobytes() == expected  # and the parent's pool still works


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs os.fork")
def test_the_job_runner_children_compute_after_the_parent_did(robots, many_chunks):
    """``validate --jobs``' runner (forked children) after a threaded compiled call in the parent."""
    from phasescrew._proc.jobs import run_jobs
    _runtime.set_num_threads(2)
    chain, s = robots[1]
    expected = ps.inverse_dynamics(chain, s["q"], s["v"], s["a"])
    got = {}
    run_jobs(ps.inverse_dynamics, [(chain, s["q"], s["v"], s["a"])] * 2, lambda i, r: got.__setitem__(i, r),
             jobs=2)
    assert sorted(got) == [0, 1]
    assert all(r.tobytes() == expected.tobytes() for r in got.values())


def _threads_in_fresh_process(value):
    code = ("import phasescrew.engine as e; print(e.num_threads())")
    env = {**os.environ, "PHASESCREW_NUM_THREADS": value}
    return subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120)


def test_thread_count_comes_from_phasescrew_num_threads():
    assert _threads_in_fresh_process("3").stdout.strip() == "3"
    bad = _threads_in_fresh_process("zero")
    assert bad.returncode != 0
    assert "PHASESCREW_NUM_THREADS must be a positive integer, got 'zero'" in bad.stderr


def test_default_thread_count_is_the_cores_this_process_may_use(monkeypatch):
    monkeypatch.delenv("PHASESCREW_NUM_THREADS", raising=False)
    assert _runtime._threads_from_env() == len(os.sched_getaffinity(0))



@pytest.mark.parametrize("name", ["mass_matrix", "coriolis_matrix"])
def test_large_fresh_tree_matrices_equal_the_small_batches(robots, name):
    """Outputs of at least FRESH_ZERO_BYTES come zeroed from the allocator instead of the kernel: same bits."""
    from phasescrew.engine.compiled import api
    chain, _ = robots[0]
    s = draw_states(chain, 1 + api.FRESH_ZERO_BYTES // (8 * chain.nv ** 2), seed=4)
    args = [s[a] for a in _spec(name)[0]]
    big = getattr(ps, name)(chain, *args)
    assert big.nbytes >= api.FRESH_ZERO_BYTES
    small = np.concatenate([getattr(ps, name)(chain, *(a[i:i + 50] for a in args)) for i in range(0, len(big), 50)])
    assert big.tobytes() == small.tobytes()


def test_a_caller_that_prepares_to_fork_gives_its_workers_the_loaded_kernels(compiled_kernels):
    """With the compiled backend, ``engine.prepare_to_fork()`` before ``run_jobs`` loads numba and the kernels
    once in the parent and the forked workers inherit them; the job runner alone loads nothing (it knows nothing
    of the engine), and under "auto" and "numpy" nothing is loaded (the workers choose for themselves)."""
    code = ("import sys\n"
            "from phasescrew import engine\n"
            "from phasescrew._proc.jobs import run_jobs\n"
            "engine.set_backend(sys.argv[1])\n"
            "assert 'numba' not in sys.modules\n"
            "got = {}\n"
            "PREPARE\n"
            "run_jobs(lambda i: 'phasescrew.engine.compiled.kernels' in sys.modules, [(1,), (2,)],\n"
            "         lambda i, r: got.__setitem__(i, r), jobs=2)\n"
            "print(sorted(got.values()), len(engine.backend_info().loaded) == len(engine.compiled.KERNEL_NAMES))\n")
    yes, no = ["[True,", "True]", "True"], ["[False,", "False]", "False"]
    for backend, prepare, expected in (("compiled", "engine.prepare_to_fork()", yes), ("compiled", "pass", no),
                                       ("auto", "engine.prepare_to_fork()", no),
                                       ("numpy", "engine.prepare_to_fork()", no)):
        out = subprocess.run([sys.executable, "-c", code.replace("PREPARE", prepare), backend], capture_output=True,
                             text=True, timeout=300)
        assert out.stdout.split() == expected, (backend, prepare, out.stderr)
