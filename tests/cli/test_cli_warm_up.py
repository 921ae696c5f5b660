"""``phasescrew warm-up``: every kernel ready in the cache, said on one line (the folder's kernels compiled by the
session fixture: this run loads and self-tests them)."""

from __future__ import annotations

import io

from phasescrew.cli import main
from phasescrew.engine import compiled


def test_warm_up_loads_every_kernel_and_says_where_the_cache_is():
    out, err = io.StringIO(), io.StringIO()
    assert main(["warm-up", "--jobs", "1"], stdout=out, stderr=err) == 0, err.getvalue()
    line = out.getvalue().strip()
    assert line.startswith(f"all {len(compiled.KERNEL_NAMES)} kernels were in the cache"), line
    assert str(compiled.cache_folder()) in line
    assert set(compiled.loaded_kernels()) == set(compiled.KERNEL_NAMES)
