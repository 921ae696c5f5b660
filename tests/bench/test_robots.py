"""The bench's robots: example-robot-data's by name, MJCF files of installed packages, phasescrew's random MJCF
trees; a missing package is said, by name, not guessed around."""

from __future__ import annotations

import numpy as np
import pytest

from phasescrew.bench import robots
from phasescrew.bench.pairs import ROBOT_BATCH
from phasescrew.errors import InvalidInputError
from phasescrew.model.mjcf_build import load_mjcf


def test_a_random_mjcf_robot_is_the_seeded_tree_with_ball_hinge_and_slide_joints():
    chain = robots.load_bench_robot("random_mjcf/seed1")
    assert chain.name == "random_mjcf/seed1"
    assert chain.source_format == "mjcf"
    kinds = [str(t) for t in chain.joint_types]
    assert (kinds.count("spherical"), kinds.count("revolute"), kinds.count("prismatic")) == (9, 9, 11)
    assert chain.nv == 47
    again = robots.load_bench_robot("random_mjcf/seed1")
    assert again.joint_names == chain.joint_names
    assert np.array_equal(again.frame_placements, chain.frame_placements)
    assert robots.load_bench_robot("random_mjcf/seed2").joint_names != chain.joint_names
    assert robots.from_mjcf("random_mjcf/seed1")
    assert not robots.from_mjcf("random_mjcf/seedx")


def test_every_mjcf_robot_of_the_bench_is_in_its_batch_table_and_names_its_rows():
    assert set(robots.MJCF_ROBOTS) <= set(ROBOT_BATCH)
    assert not robots.from_mjcf("ur5")
    assert robots.mjcf_available("ur5")
    name = "dm_control/model_with_ball_joints"
    if not robots.mjcf_available(name):
        pytest.skip("dm_control is not installed (the mjcf extra)")
    chain = robots.load_bench_robot(name)
    assert chain.name == name
    plain = load_mjcf(_installed_file(name))
    assert chain.joint_names == plain.joint_names
    assert chain.nv == plain.nv == 6


def _installed_file(name):
    import importlib.util
    from pathlib import Path
    package, inside = robots.MJCF_ROBOTS[name]
    spec = importlib.util.find_spec(package)
    return Path(list(spec.submodule_search_locations)[0]) / inside


def test_a_robot_whose_package_is_missing_is_unavailable_and_its_load_names_the_package(monkeypatch):
    monkeypatch.setitem(robots.MJCF_ROBOTS, "nopkg/robot", ("phasescrew_no_such_package", "robot.xml"))
    monkeypatch.setitem(robots.MJCF_ROBOTS, "ur_missing/file", ("phasescrew", "no/such/file.xml"))
    assert not robots.mjcf_available("nopkg/robot")
    assert not robots.mjcf_available("ur_missing/file")
    with pytest.raises(InvalidInputError, match="nopkg/robot.*phasescrew_no_such_package is not installed"):
        robots.load_bench_robot("nopkg/robot")
    with pytest.raises(InvalidInputError, match="ur_missing/file.*phasescrew has no file no/such/file.xml"):
        robots.load_bench_robot("ur_missing/file")
