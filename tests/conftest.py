"""Session fixtures shared by the test modules (robot reference values: ``robot_cases.py``)."""

from __future__ import annotations

import pytest

import phasescrew as ps


@pytest.fixture(scope="session")
def paper_1dof():
    return ps.load_robot("paper_1dof")


@pytest.fixture(scope="session")
def paper_2dof():
    return ps.load_robot("paper_2dof")
