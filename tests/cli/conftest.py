"""Fixtures of this folder: its tests start processes that compute with the engine (see ``compiled_kernels``)."""

import pytest


@pytest.fixture(autouse=True)
def _kernels_in_the_cache(compiled_kernels):
    """The compiled kernels are in the disk cache before a test here starts a process that loads them."""
