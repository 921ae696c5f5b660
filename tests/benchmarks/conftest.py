"""The timing suite: skipped unless ``--run-benchmarks`` or ``PHASESCREW_BENCHMARKS=1`` is given.

Run with ``python -m pytest tests/benchmarks --run-benchmarks`` (needs the
``bench`` extra, pytest-benchmark). No timing assertions: it only measures.
"""
from __future__ import annotations

import os

import pytest


def pytest_addoption(parser):
    try:
        parser.addoption("--run-benchmarks", action="store_true", default=False,
                         help="run the pytest-benchmark timing suite in tests/benchmarks")
    except ValueError:      # already added (e.g. by a root conftest)
        pass


def _enabled(config) -> bool:
    return bool(config.getoption("--run-benchmarks", default=False)) or os.environ.get("PHASESCREW_BENCHMARKS") == "1"


def pytest_collection_modifyitems(config, items):
    here = os.path.dirname(__file__)
    skip = None
    if not _enabled(config):
        skip = pytest.mark.skip(reason="timing suite: pass --run-benchmarks (or PHASESCREW_BENCHMARKS=1)")
    else:
        try:
            import pytest_benchmark  # noqa: F401
        except ImportError:
            skip = pytest.mark.skip(reason="pytest-benchmark is not installed (pip install -e '.[bench]')")
    if skip is None:
        return
    for item in items:
        if str(item.fspath).startswith(here):
            item.add_marker(skip)
