"""Session fixtures shared by the test modules (robot reference values: ``robot_cases.py``)."""

from __future__ import annotations

import json
import os

import pytest
from hypothesis import settings

import phasescrew as ps

from robot_cases import NothingToCompare, all_robot_names, load_case, mimic_robot_names

# Reproducible hypothesis runs: the draws are real (and shrink on failure) but derived from the test's
# name, so every run, in CI or here, tries the same examples. HYPOTHESIS_PROFILE=explore draws afresh.
settings.register_profile("phasescrew", derandomize=True, deadline=None, print_blob=True)
settings.register_profile("explore", deadline=None, print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "phasescrew"))


@pytest.fixture(scope="session")
def compiled_kernels():
    """Every kernel of the compiled backend compiled (or loaded from the disk cache) once per session.

    Requested by the tests that start fresh Python processes computing with the engine (the CLI folder, the
    reliability folder, the plugin's tests, through a ``conftest.py`` there; a few single tests elsewhere): those
    processes then load the kernels from the cache instead of each compiling them on a cold cache (tens of seconds,
    against their timeouts). Not autouse: a test in this process compiles only the kernels it calls (a test of the
    model alone compiles none).
    """
    from phasescrew.engine import compiled
    compiled.warm_up()


@pytest.fixture(scope="session")
def paper_1dof():
    return ps.load_robot("paper_1dof")


@pytest.fixture(scope="session")
def paper_2dof():
    return ps.load_robot("paper_2dof")


@pytest.fixture(scope="session", params=all_robot_names())
def robot_case(request):
    """Every robot of the registry with its Pinocchio values (computed once); skipped when nothing compares."""
    try:
        return load_case(request.param)
    except NothingToCompare as exc:
        pytest.skip(str(exc))


@pytest.fixture(autouse=True)
def _reports_conform_to_their_schemas(request):
    """After each test that used ``tmp_path``: every JSON report it wrote there conforms to its JSON Schema."""
    yield
    tmp = request.node.funcargs.get("tmp_path")
    if tmp is None or not tmp.exists():
        return
    from phasescrew import schemas
    for path in tmp.rglob("*.json"):
        try:
            doc = json.loads(path.read_text())
        except (ValueError, OSError):
            continue
        if isinstance(doc, dict) and doc.get("schema") in schemas.SCHEMA_FILES:
            schemas.check(doc)


@pytest.fixture(scope="session", params=all_robot_names())
def floating_case(request):
    """Every robot of the registry on a free root (``floating_base=True``) with Pinocchio's free-flyer values."""
    try:
        return load_case(request.param, floating_base=True)
    except NothingToCompare as exc:
        pytest.skip(str(exc))


@pytest.fixture(scope="session", params=mimic_robot_names())
def mimic_case(request):
    """Every robot with ``<mimic>`` tags, loaded with ``mimic=True``, and Pinocchio's coupled values."""
    try:
        return load_case(request.param, mimic=True)
    except NothingToCompare as exc:
        pytest.skip(str(exc))
