"""The robots of the paper's verdict: the paper's two arms, five arms of example-robot-data, random trees."""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np

from ..model.record import Chain
from ..model.load import load_urdf
from ..model.random_urdf import NumpyDraw, random_urdf
from ..model.registry import load_robot

__all__ = ["PAPER_ROBOTS", "ARMS", "RANDOM_TREES", "FLOATING_ROBOTS", "RANDOM_FREE_TREES", "random_tree_urdf",
           "random_free_tree_urdf", "load_paper_robot", "robot_list"]

PAPER_ROBOTS = ("paper_1dof", "paper_2dof")
ARMS = ("ur5", "xarm7", "panda", "kinova", "z1")
RANDOM_TREES = 3
#: Robots on a free base (``floating_base=True``), named ``<robot>+floating_base`` in the verdict: a quadruped,
#: an arm floating in space, and ``random_free_tree_0`` (a random tree on a free root with a planar and a
#: floating joint inside). Only the checks registered with ``floating=True`` apply to them.
FLOATING_ROBOTS = ("solo12", "ur5")
FLOATING_SUFFIX = "+floating_base"
RANDOM_FREE_TREES = 1


def random_tree_urdf(index: int, seed: int = 0) -> str:
    """URDF text of the verdict's random tree ``index``: :func:`~phasescrew.model.random_urdf.random_urdf`.

    ``3 + 2 index`` moving joints (revolute twice as likely as continuous or
    prismatic) and one fixed joint, drawn from
    ``numpy.random.default_rng([seed, 7919, index])``, a tree (never a chain);
    every link carries mass and a positive-definite inertia (so every ``N_i``
    is invertible).
    """
    draw = NumpyDraw(np.random.default_rng([seed, 7919, index]))
    return random_urdf(draw, 4 + 2 * index, serial=False, name=f"random_tree_{index}",
                       joint_types=("revolute", "revolute", "continuous", "prismatic"), fixed_joints=1)


def random_free_tree_urdf(index: int, seed: int = 0) -> str:
    """URDF text of the verdict's random free tree ``index``, loaded on a free root.

    ``5 + index`` joints drawn from ``default_rng([seed, 7927, index])``
    (revolute, prismatic, planar, floating; at least one planar and one
    floating joint, redrawn with the next seed until both appear), a tree,
    every link massive (the root link too: it is the free joint's body).
    """
    for attempt in range(100):
        draw = NumpyDraw(np.random.default_rng([seed, 7927, index, attempt]))
        text = random_urdf(draw, 5 + index, serial=False, name=f"random_free_tree_{index}", massive_root=True,
                           joint_types=("revolute", "prismatic", "planar", "floating"))
        if 'type="planar"' in text and 'type="floating"' in text:
            return text
    raise RuntimeError("no random free tree with both a planar and a floating joint in 100 draws")


def load_paper_robot(name: str, seed: int = 0) -> Chain:
    """A robot of the verdict by name: ``random_tree_<k>`` is :func:`random_tree_urdf` (k, seed),
    ``random_free_tree_<k>`` :func:`random_free_tree_urdf` on a free root, ``<robot>+floating_base`` the
    robot on a free root (:data:`FLOATING_ROBOTS`)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if name.startswith("random_tree_"):
            return load_urdf(random_tree_urdf(int(name.rsplit("_", 1)[1]), seed))
        if name.startswith("random_free_tree_"):
            return load_urdf(random_free_tree_urdf(int(name.rsplit("_", 1)[1]), seed), floating_base=True)
        if name.endswith(FLOATING_SUFFIX):
            base = name[:-len(FLOATING_SUFFIX)]
            return dataclasses.replace(load_robot(base, floating_base=True), name=name)
        return load_robot(name)


def robot_list() -> list[str]:
    """The verdict's robots: the fixed-base ones first (their rows come first), then the free-base ones."""
    return (list(PAPER_ROBOTS) + list(ARMS) + [f"random_tree_{k}" for k in range(RANDOM_TREES)]
            + [f"{r}{FLOATING_SUFFIX}" for r in FLOATING_ROBOTS] + [f"random_free_tree_{k}" for k in range(RANDOM_FREE_TREES)])
