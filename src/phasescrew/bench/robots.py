"""The robots of the benchmark: example-robot-data's by name, and MJCF models with free and ball joints.

A name of :data:`MJCF_ROBOTS` is an MJCF file that an installed package ships (gymnasium, dm_control: the
``mjcf`` extra), read by :func:`phasescrew.load_mjcf`; its Pinocchio side is the model Pinocchio builds
from the chain (:func:`phasescrew.reference.from_chain.model_from_chain`, as ``validate`` compares an MJCF
robot). ``random_mjcf/seed<k>`` is phasescrew's own random MJCF tree (:mod:`phasescrew.model.random_mjcf`,
:data:`RANDOM_BODIES` bodies drawn with that seed): the packages' models have few ball joints (two, in
dm_control's test model), the random trees have a dozen among hinges and slides. Any other name goes to
:func:`phasescrew.load_robot`.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import warnings
from pathlib import Path

import numpy as np

from ..errors import InvalidInputError
from ..model.mjcf_build import load_mjcf
from ..model.random_mjcf import random_mjcf
from ..model.random_urdf import NumpyDraw
from ..model.record import Chain
from ..model.registry import load_robot

__all__ = ["MJCF_ROBOTS", "RANDOM_BODIES", "load_bench_robot", "mjcf_available", "from_mjcf"]

#: Bench name -> (package, file inside it): free bases of 23 and 62 velocities, and two ball joints.
MJCF_ROBOTS = {
    "gymnasium/humanoid": ("gymnasium", "envs/mujoco/assets/humanoid.xml"),
    "dm_control/humanoid_CMU": ("dm_control", "suite/humanoid_CMU.xml"),
    "dm_control/model_with_ball_joints": ("dm_control", "mujoco/testing/assets/model_with_ball_joints.xml"),
}
#: Bodies of a ``random_mjcf/seed<k>`` tree (seed 1: 9 ball, 9 hinge and 11 slide joints, nv = 47).
RANDOM_BODIES = 24
_RANDOM = "random_mjcf/seed"


def _mjcf_path(name: str) -> Path | None:
    """The installed file of a :data:`MJCF_ROBOTS` name (``None``: its package or file is missing), found without
    importing the package (its import runs its code: gymnasium's registers its environments)."""
    package, inside = MJCF_ROBOTS[name]
    try:
        spec = importlib.util.find_spec(package)
    except (ImportError, ValueError):
        return None
    for root in (spec.submodule_search_locations or ()) if spec is not None else ():
        path = Path(root) / inside
        if path.is_file():
            return path
    return None


def mjcf_available(name: str) -> bool:
    """Whether a :data:`MJCF_ROBOTS` name's package (and file) is installed here (other names: ``True``)."""
    return name not in MJCF_ROBOTS or _mjcf_path(name) is not None


def from_mjcf(name: str) -> bool:
    """Whether a bench robot's name is one of the MJCF robots (a package's file or a random tree)."""
    return name in MJCF_ROBOTS or _random_seed(name) is not None


def _random_seed(name: str) -> int | None:
    tail = name[len(_RANDOM):] if name.startswith(_RANDOM) else ""
    return int(tail) if tail.isdigit() else None


def load_bench_robot(name: str) -> Chain:
    """The chain of a bench robot (module docstring), named ``name`` in the bench's rows."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if name in MJCF_ROBOTS:
            path = _mjcf_path(name)
            if path is None:
                package, inside = MJCF_ROBOTS[name]
                missing = (f"{package} has no file {inside}" if importlib.util.find_spec(package) is not None
                           else f"{package} is not installed (pip install -e '.[mjcf]')")
                raise InvalidInputError(f"bench robot {name!r}: {missing}")
            return dataclasses.replace(load_mjcf(path), name=name)
        seed = _random_seed(name)
        if seed is not None:
            text = random_mjcf(NumpyDraw(np.random.default_rng(seed)), RANDOM_BODIES, free=True, name=name)
            return load_mjcf(text)
        return load_robot(name)
