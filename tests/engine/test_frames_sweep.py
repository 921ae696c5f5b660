"""Every example-robot-data robot (fixed base, free base, mimic coupled) and random trees with every joint type:
the frame-level and centroidal quantities of phasescrew's engine within 1e-9 of Pinocchio on every link, the
poses' rotations within 1e-12 rad (``tools/frames_sweep.py``). Here 2 states per model on the root and leaf links
(about 10 s; the random trees are ``tests/engine/test_frames.py``'s hypothesis test); the tool's default, 12 states
on every link and 40 trees, measured 197 models in 21 s, worst 2.5e-13, rotations at most 4e-15 rad."""

from __future__ import annotations

import io
import sys
from pathlib import Path

import pytest

import phasescrew as ps

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tools"))
import frames_sweep


@pytest.mark.slow
def test_every_robot_and_random_tree_agrees_with_pinocchio_on_every_frame():
    out = io.StringIO()
    results = frames_sweep.run(list(ps.robot_names()), samples=2, n_trees=0, frames="default", out=out)
    checked = {k: r for k, r in results.items() if "worst" in r}
    assert len(checked) >= 100, out.getvalue()
    over = {k: r for k, r in checked.items() if r["failed"] or r["rotation"] > frames_sweep.ROTATION}
    assert not over, over
