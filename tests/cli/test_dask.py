"""``--dask ADDRESS``: robot jobs on an existing Dask scheduler give exactly the reports of one local job."""

from __future__ import annotations

import io
import json

import pytest

from phasescrew.cli import main
from phasescrew.reference.quantities import DERIVATIVE_NAMES, NAMES

distributed = pytest.importorskip("distributed")


def _run(*argv):
    out, err = io.StringIO(), io.StringIO()
    rc = main(list(argv), stdout=out, stderr=err)
    return rc, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def scheduler():
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as c:
        yield c.scheduler_address


def test_validate_on_dask_gives_the_quantities_of_one_job(tmp_path, scheduler):
    robots = ["paper_2dof", "double_pendulum"]
    for d, extra in (("local", ["--jobs", "1"]), ("dask", ["--dask", scheduler])):
        rc, _, err = _run("validate", *robots, "--samples", "30", "--out", str(tmp_path / d), *extra)
        assert rc == 0, err
    for name in robots:
        a = json.loads((tmp_path / "local" / f"{name}.json").read_text())
        b = json.loads((tmp_path / "dask" / f"{name}.json").read_text())
        assert a["quantities"] == b["quantities"]
        assert a["robot"] == b["robot"]


def test_conformance_on_dask_gives_the_rows_of_one_job(tmp_path, scheduler):
    argv = ["conformance", "paper_2dof", "paper_1dof", "--peers", "phasescrew", "--samples", "5", "--no-isolate"]
    for d, extra in (("local", []), ("dask", ["--dask", scheduler])):
        rc, _, err = _run(*argv, "--out", str(tmp_path / d), *extra)
        assert rc == 0, err
    a = json.loads((tmp_path / "local" / "conformance.json").read_text())
    b = json.loads((tmp_path / "dask" / "conformance.json").read_text())
    assert a["rows"] == b["rows"]
    assert len(a["rows"]) == 2 * (len(NAMES) + len(DERIVATIVE_NAMES))


def test_unreachable_scheduler_is_bad_input(tmp_path):
    rc, _, err = _run("validate", "paper_1dof", "--samples", "3", "--dask", "tcp://127.0.0.1:9", "--dask-timeout",
                      "1", "--out", str(tmp_path))
    assert rc == 2
    assert "--dask" in err
    assert len(err.strip().splitlines()) == 1
