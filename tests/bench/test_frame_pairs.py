"""The bench's frame and centroidal pairs: the frame they time, and their rows on an MJCF robot (Pinocchio's
side is its model of the chain), each quantity against the Pinocchio calls of the module's table (no timings
checked)."""

from __future__ import annotations

import pytest

from phasescrew.bench import bench_robot, robots
from phasescrew.bench.frame_pairs import EXTRA_PAIRS, FRAME_PAIRS, bench_frame


def test_the_timed_frame_is_a_deepest_default_frame():
    chain = robots.load_bench_robot("ur5")
    assert bench_frame(chain) == "tool0"                  # six joints above it, as above ee_link; the later one
    tree = robots.load_bench_robot("random_mjcf/seed1")
    depth = {}
    for f in tree.default_frames:
        j, d = tree.frame_bodies[tree.frame_index(f)], 0
        while j >= 0:
            d, j = d + 1, tree.parents[j]
        depth[f] = d
    assert depth[bench_frame(tree)] == max(depth.values()) > 1


def test_an_mjcf_robot_is_benched_with_every_frame_pair_and_the_second_jacobian_pair():
    name = "dm_control/model_with_ball_joints"
    if not robots.mjcf_available(name):
        pytest.skip("dm_control is not installed (the mjcf extra)")
    rows = [r for r in bench_robot(name, batch=6, repeat=1, threads=(1,), backends=("compiled",))
            if r["quantity"] in FRAME_PAIRS]
    got = [(r["quantity"], r["peer"], r["out_reused"]) for r in rows]
    assert got == ([(k, p, False) for k, p in FRAME_PAIRS.items()] + [(k, p, False) for k, p in EXTRA_PAIRS.items()]
                   + [("frame_poses", FRAME_PAIRS["frame_poses"], True)]
                   + [("frame_jacobian", p, True) for p in (FRAME_PAIRS["frame_jacobian"], EXTRA_PAIRS["frame_jacobian"])])
    for r in rows:
        assert r["robot"] == name
        assert r["batch"] == 6
        assert r["per_state_loop"]
        assert r["ours_best_us"] > 0
        assert r["peer_best_us"] > 0
