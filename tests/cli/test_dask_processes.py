"""Dask on real worker processes (a process-based LocalCluster, daemonic workers under nannies): isolation works
there and gives the reports of ``--jobs 1``; a worker killed mid-run is a clear result, not a hang."""

from __future__ import annotations

import io
import json
import os
import signal

import pytest

from phasescrew import engine  # the implementation's module on the workers
from phasescrew.cli import main

distributed = pytest.importorskip("distributed")


def _run(*argv):
    out, err = io.StringIO(), io.StringIO()
    rc = main(list(argv), stdout=out, stderr=err)
    return rc, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def process_cluster():
    here = os.path.dirname(os.path.abspath(__file__))      # the workers import this module's implementation
    saved = os.environ.get("PYTHONPATH")
    os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (here, saved) if p)
    try:
        with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                      protocol="tcp://") as cluster:
            yield cluster
    finally:
        if saved is None:
            os.environ.pop("PYTHONPATH", None)
        else:
            os.environ["PYTHONPATH"] = saved


@pytest.mark.slow
def test_isolated_validate_on_worker_processes_gives_the_quantities_of_one_job(tmp_path, process_cluster):
    robots = ["paper_2dof", "double_pendulum"]
    # The numpy engine here, as on the workers (fresh processes, no kernel loaded: "auto" gives numpy on 20
    # states); this process has loaded kernels, with which "auto" would pick the compiled engine.
    with engine.use_backend("numpy"):
        for d, extra in (("local", ["--jobs", "1"]), ("dask", ["--dask", process_cluster.scheduler_address])):
            rc, _, err = _run("validate", *robots, "--samples", "20", "--isolate", "--out", str(tmp_path / d),
                              *extra)
            assert rc == 0, err
    for name in robots:
        a = json.loads((tmp_path / "local" / f"{name}.json").read_text())
        b = json.loads((tmp_path / "dask" / f"{name}.json").read_text())
        assert a["quantities"] == b["quantities"]
        assert a["robot"] == b["robot"]


class KillsItsWorker:
    """Kills the Dask worker process it runs in (not isolated: the worker itself dies)."""

    def gravity_torque(self, chain, q):
        os.kill(os.getpid(), signal.SIGKILL)
        return engine.gravity_torque(chain, q)


@pytest.mark.slow
def test_a_worker_killed_mid_run_is_a_clear_error_not_a_hang(tmp_path, process_cluster):
    rc, _, err = _run("validate", "paper_2dof", "--samples", "4", "--dask", process_cluster.scheduler_address,
                      "--dask-timeout", "20", "--implementation", "test_dask_processes:KillsItsWorker",
                      "--out", str(tmp_path))
    assert rc == 2, err
    line = err.strip().splitlines()[-1]
    assert "worker process died" in line
    assert "--dask" in line
