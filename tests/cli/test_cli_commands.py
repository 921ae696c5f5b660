"""``phasescrew robots``, ``phasescrew bench`` and ``python -m phasescrew`` end to end."""

from __future__ import annotations

import io
import json
import subprocess
import sys

from phasescrew.cli import main


def _run(*argv):
    out, err = io.StringIO(), io.StringIO()
    rc = main(list(argv), stdout=out, stderr=err)
    return rc, out.getvalue(), err.getvalue()


def test_robots_lists_the_paper_robots_with_their_dof():
    rc, out, err = _run("robots")
    assert rc == 0
    assert err == ""
    lines = {line.split()[0]: line.split()[1] for line in out.splitlines()}
    assert lines["paper_1dof"] == "1"
    assert lines["paper_2dof"] == "2"
    assert lines["ur5"] == "6"


def test_robots_into_a_closed_pipe_exits_0_without_traceback():
    """``phasescrew robots | head``: the reader leaves before we write; that is not an error of ours."""
    proc = subprocess.Popen([sys.executable, "-m", "phasescrew", "robots", "--names-only"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.close()                              # closed before the child writes anything
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err.decode()
    assert b"Traceback" not in err, err.decode()
    assert b"BrokenPipe" not in err, err.decode()


def test_bench_small_batch_writes_a_conforming_report(tmp_path):
    rc, out, err = _run("bench", "--robot", "xarm7", "--batch", "50", "--repeat", "1", "--threads", "1",
                        "--memory-batch", "0", "--no-latency", "--jobs-samples", "0", "--out", str(tmp_path))
    assert rc == 0, err
    report = json.loads((tmp_path / "bench.json").read_text())
    assert report["schema"] == "phasescrew.bench/2"
    rows = report["rows"]
    assert {r["robot"] for r in rows} == {"xarm7"}
    assert {r["batch"] for r in rows} == {50}
    assert {r["backend"] for r in rows} == {"compiled", "numpy"}
    pairs = {(r["quantity"], r["peer"]) for r in rows}
    assert {("inverse_dynamics", "rneaInParallel"), ("forward_dynamics", "abaInParallel"),
            ("mass_matrix", "crba"), ("coriolis_matrix", "computeCoriolisMatrix"),
            ("dH_dp", "computeMinverse")} <= pairs
    assert all(r["ours_best_us"] > 0 and r["peer_best_us"] > 0 for r in rows)
    assert (tmp_path / "bench.md").read_text().startswith("#")


def test_python_dash_m_phasescrew_help_exits_0():
    proc = subprocess.run([sys.executable, "-m", "phasescrew", "--help"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0
    assert "validate" in proc.stdout
