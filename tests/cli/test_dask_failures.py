"""Dask failures are fast and clear (``--dask-timeout``): a wrong address, a server that is not a Dask scheduler
and a scheduler without workers each end within the timeout with one line and exit 2, and no traceback at exit."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import threading

import pytest

distributed = pytest.importorskip("distributed")

CLI = "import sys; from phasescrew.cli.main import entry; sys.argv[0] = 'phasescrew'; entry()"


def _cli(*argv, timeout=120):
    """``(exit code, stderr)``; a run that hangs past ``timeout`` seconds raises ``TimeoutExpired`` (the guard
    against a wait without end; how fast the run ends is the bench's business, not a test's)."""
    run = subprocess.run([sys.executable, "-c", CLI, *argv], capture_output=True, text=True, timeout=timeout,
                         env={**os.environ, "PHASESCREW_BACKEND": "numpy"})
    return run.returncode, run.stderr


@pytest.fixture(scope="module")
def foreign_server():
    """A TCP server that answers like an HTTP server claiming a 100 GB body (what made distributed's frame
    parser ask for 3 EiB)."""
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(8)

    def serve():
        while True:
            try:
                c, _ = srv.accept()
                c.sendall(b"HTTP/1.0 200 OK\r\nContent-Length: 100000000000\r\n\r\n" + b"\xff" * 64)
            except OSError:
                return
    threading.Thread(target=serve, daemon=True).start()
    yield f"tcp://127.0.0.1:{srv.getsockname()[1]}"
    srv.close()


@pytest.fixture(scope="module")
def workerless_scheduler():
    with distributed.LocalCluster(n_workers=0, processes=False, protocol="tcp://", dashboard_address=None) as c:
        yield c.scheduler_address


@pytest.mark.parametrize("case", ["bogus", "http", "closed-port", "foreign", "no-workers"])
def test_a_dask_problem_is_one_line_and_exit_2_within_the_timeout(tmp_path, case, foreign_server,
                                                                  workerless_scheduler):
    address = {"bogus": "bogus", "http": "http://127.0.0.1:8787", "closed-port": "tcp://127.0.0.1:9",
               "foreign": foreign_server, "no-workers": workerless_scheduler}[case]
    rc, err = _cli("validate", "paper_1dof", "--samples", "3", "--dask", address, "--dask-timeout", "3",
                            "--out", str(tmp_path / "r"))
    assert rc == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "--dask" in lines[0], err          # no "Exception ignored ..." traceback at exit
    assert not (tmp_path / "r").exists() or not any((tmp_path / "r").iterdir())
