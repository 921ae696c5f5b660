"""Hypothesis strategies for phasescrew's tests and other projects' (keyword-only options, real draws that shrink):

* :func:`urdf_trees` -- URDF text of random kinematic trees with revolute,
  continuous, prismatic and fixed joints (and, when asked for, planar and
  floating joints inside the tree and ``<mimic>`` tags), random axes, origins
  and rpy, random inertial frames and massless intermediate links;
* :func:`chains` -- the same, loaded as :class:`~phasescrew.Chain`, optionally
  on a free root (``floating_base``) and with coupled mimic joints (``mimic``);
* :func:`mjcf_chains` -- chains read from random MJCF (:mod:`phasescrew.model.random_mjcf`): ball and free
  joints, several joints composed in one body, joint ``ref``;
* :func:`states` -- states ``q, v, a, tau`` for a chain (unit quaternions on floating and spherical joints);

Requires ``hypothesis`` (the ``test`` extra); :mod:`phasescrew.testing` (the assertions) does not.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
from hypothesis import strategies as st

from ..model.record import QUATERNION_OFFSET, Chain
from ..model.load import load_urdf
from ..model.mjcf_build import load_mjcf
from ..model.random_mjcf import random_mjcf
from ..model.random_urdf import JOINT_TYPES, MULTI_DOF_TYPES, random_urdf

__all__ = ["urdf_trees", "chains", "mjcf_chains", "states", "ALL_JOINT_TYPES"]

#: Every URDF joint type the generator draws, planar and floating included.
ALL_JOINT_TYPES = JOINT_TYPES + MULTI_DOF_TYPES


class _HypothesisDraw:
    """The generator's :class:`~phasescrew.model.random_urdf.Draw` from a hypothesis ``draw`` (shrinkable)."""

    def __init__(self, draw) -> None:
        self._draw = draw

    def uniform(self, lo: float, hi: float) -> float:
        return self._draw(st.floats(lo, hi, allow_nan=False, allow_infinity=False))

    def integer(self, lo: int, hi: int) -> int:
        return self._draw(st.integers(lo, hi))

    def choice(self, options):
        return self._draw(st.sampled_from(tuple(options)))

    def boolean(self, p: float) -> bool:
        return p >= 1.0 or (p > 0.0 and self._draw(st.booleans()))


@st.composite
def urdf_trees(draw, *, min_joints: int = 1, max_joints: int = 6, joint_types=JOINT_TYPES,
               serial: bool | None = None, allow_massless: bool = True, mimic: bool = False,
               massive_root: bool = False, name: str = "random_tree") -> str:
    """URDF text of a random tree of ``min_joints..max_joints`` joints (at least one moving).

    The robots of :func:`phasescrew.model.random_urdf.random_urdf` (one
    generator for the whole project) with hypothesis draws: ``serial=True``
    draws chains only, ``False`` trees only, ``None`` either; ``joint_types``
    are drawn uniformly. Leaf links always carry mass and a positive-definite
    inertia, so the mass matrix is regular; with ``allow_massless``
    intermediate links may be massless (half of them, in distribution), which
    exercises fixed-joint merging and singular link inertias. ``joint_types``
    may include ``"planar"`` (normal along z, Pinocchio's plane) and
    ``"floating"`` (:data:`ALL_JOINT_TYPES`); ``mimic=True`` adds ``<mimic>``
    tags (each 1-DoF joint but the first may mimic an earlier one);
    ``massive_root`` gives the root link mass (for a free root).
    """
    n = draw(st.integers(min_joints, max_joints))
    return random_urdf(_HypothesisDraw(draw), n, serial=serial, joint_types=tuple(joint_types),
                       massless=0.5 if allow_massless else 0.0, mimic=0.5 if mimic else 0.0,
                       massive_root=massive_root, name=name)


@st.composite
def chains(draw, *, floating_base: bool | None = False, **kwargs) -> Chain:
    """A :class:`~phasescrew.Chain` loaded from :func:`urdf_trees` (same keyword options).

    ``floating_base``: load on a free root ``root_joint`` (``True``), fixed
    (``False``, the default) or drawn (``None``); a free root's root link
    carries mass. ``mimic=True`` also loads the mimic joints coupled.
    """
    free = draw(st.booleans()) if floating_base is None else bool(floating_base)
    text = draw(urdf_trees(massive_root=free or kwargs.pop("massive_root", False), **kwargs))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return load_urdf(text, floating_base=free, mimic=bool(kwargs.get("mimic", False)))


@st.composite
def mjcf_chains(draw, *, min_bodies: int = 1, max_bodies: int = 4, free: bool = True) -> Chain:
    """A :class:`~phasescrew.Chain` read from random MJCF (:func:`phasescrew.model.random_mjcf.random_mjcf`:
    hinge, slide, ball and free joints, several joints in one body, joint ``ref``, inertials and geoms)."""
    n = draw(st.integers(min_bodies, max_bodies))
    return load_mjcf(random_mjcf(_HypothesisDraw(draw), n, free=free))


_state_float = st.floats(-3.0, 3.0, allow_nan=False, allow_infinity=False)


@st.composite
def states(draw, chain: Chain, *, batch: int | None = None, max_rate: float = 3.0) -> dict[str, np.ndarray]:
    """``{"q", "v", "a", "tau"}`` arrays of shape ``(nq,)``/``(nv,)`` (or ``(batch, nq)``/``(batch, nv)``).

    Angles (and positions, in metres) uniform over ``[-pi, pi]``, rates and
    torques in ``[-max_rate, max_rate]``; each floating or spherical joint's quaternion is
    four draws in ``[-1, 1]`` normalised (``(0, 0, 0, 1)`` when their norm is
    below 0.1, never a retry loop).
    """
    lead = () if batch is None else (batch,)
    rate = st.floats(-max_rate, max_rate, allow_nan=False, allow_infinity=False)
    angle = st.floats(-math.pi, math.pi, allow_nan=False, allow_infinity=False)

    def arr(elem, n):
        shape = lead + (n,)
        return np.array(draw(st.lists(elem, min_size=int(np.prod(shape)), max_size=int(np.prod(shape)))),
                        dtype=float).reshape(shape)
    q = arr(angle, chain.nq)
    for j, t in enumerate(chain.joint_types):
        if t in QUATERNION_OFFSET and chain.joint_nq[j]:
            qi = chain.q_index[j] + QUATERNION_OFFSET[t]
            quat = arr(st.floats(-1.0, 1.0, allow_nan=False, allow_infinity=False), 4).reshape(lead + (4,))
            norm = np.linalg.norm(quat, axis=-1, keepdims=True)
            q[..., qi:qi + 4] = np.where(norm < 0.1, np.array([0.0, 0.0, 0.0, 1.0]), quat / np.maximum(norm, 0.1))
    return {"q": q, "v": arr(rate, chain.nv), "a": arr(rate, chain.nv), "tau": arr(rate, chain.nv)}
