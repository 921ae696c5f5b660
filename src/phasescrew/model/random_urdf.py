"""The one generator of random robots: URDF text of random serial chains and trees.

:func:`random_urdf` writes a robot of ``n_joints`` joints drawn from a
:class:`Draw` -- :class:`NumpyDraw` (a seeded ``numpy.random.Generator``, for
the paper's verdict and the bound) or the hypothesis strategies of
:mod:`phasescrew.testing.strategies` (real draws that shrink). One set of distributions
serves every caller:

* topology: joint ``i`` (1-based) hangs from link ``i - 1`` (serial) or from a
  link drawn uniformly among ``0 .. i - 1`` (tree);
* joint types drawn uniformly from ``joint_types`` (at least one moving joint:
  if none was drawn, one joint becomes the first moving type; ``planar`` and
  ``floating`` are drawn only when listed); origins
  ``xyz`` uniform in ``[-0.6, 0.6]`` m, ``rpy`` uniform in ``[-pi, pi]``;
  axes a uniform draw in the cube ``[-1, 1]^3``, normalised (a draw within
  0.1 of zero becomes a cardinal axis); revolute and prismatic joints get limits ``[-3.2, 3.2]``;
  planar joints get the axis ``0 0 1`` (Pinocchio's plane, no draw), floating joints no axis;
* mimic joints (``mimic > 0``, after the other draws): each revolute,
  continuous or prismatic joint but the first such joint mimics, with
  probability ``mimic``, one drawn among the earlier ones, multiplier uniform in
  ``[-1.5, 1.5]`` and offset uniform in ``[-0.5, 0.5]``;
* links: mass uniform in ``[0.2, 3]`` kg, centre of mass uniform in
  ``[-0.5, 0.5]`` m, inertial ``rpy`` uniform in ``[-pi, pi]``, principal
  moments ``(b + c, a + c, a + b)`` from second moments ``a, b, c`` uniform in
  ``[0.01, 0.5]`` kg m^2 (positive definite and physically realisable); with
  probability ``massless`` an intermediate link (not a leaf, not the root)
  has no ``<inertial>``, so every leaf carries mass and the mass matrix stays
  regular; the root link ``link0`` is massless (it is fixed to the
  world) unless ``massive_root``; the links on both sides of a planar or
  floating joint always carry mass (a massless link between two joints would
  make one redundant with the other, and M singular).
"""

from __future__ import annotations

import math
from typing import Protocol
from collections.abc import Sequence

import numpy as np

__all__ = ["Draw", "NumpyDraw", "random_urdf", "MOVING_TYPES", "JOINT_TYPES", "MULTI_DOF_TYPES"]

MOVING_TYPES = ("revolute", "continuous", "prismatic")
JOINT_TYPES = MOVING_TYPES + ("fixed",)
#: The joint types with several coordinates, drawn only when a caller lists them.
MULTI_DOF_TYPES = ("planar", "floating")


class Draw(Protocol):
    """A source of random numbers for :func:`random_urdf`."""

    def uniform(self, lo: float, hi: float) -> float: ...

    def integer(self, lo: int, hi: int) -> int: ...     # inclusive bounds

    def choice(self, options: Sequence): ...

    def boolean(self, p: float) -> bool: ...


class NumpyDraw:
    """:class:`Draw` from a ``numpy.random.Generator`` (seed it for reproducible robots)."""

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng

    def uniform(self, lo: float, hi: float) -> float:
        return float(self.rng.uniform(lo, hi))

    def integer(self, lo: int, hi: int) -> int:
        return int(self.rng.integers(lo, hi + 1))

    def choice(self, options: Sequence):
        return options[int(self.rng.integers(0, len(options)))]

    def boolean(self, p: float) -> bool:
        return bool(self.rng.random() < p)


def _f(x: float) -> str:
    return repr(float(x))


def _v(xs) -> str:
    return " ".join(_f(x) for x in xs)


def _unit_vector(draw: Draw) -> tuple[float, float, float]:
    x = [draw.uniform(-1.0, 1.0) for _ in range(3)]
    n = math.sqrt(sum(c * c for c in x))
    if n < 0.1:                  # near zero (hypothesis shrinks towards it): a cardinal axis, never a retry loop
        return draw.choice(((0.0, 0.0, 1.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)))
    return (x[0] / n, x[1] / n, x[2] / n)


def random_urdf(draw: Draw, n_joints: int, *, serial: bool | None = None, joint_types: Sequence[str] = JOINT_TYPES,
                fixed_joints: int | None = None, massless: float = 0.0, mimic: float = 0.0,
                massive_root: bool = False, name: str = "random_robot") -> str:
    """URDF text of a random robot of ``n_joints`` joints (links ``link0 .. link<n>``, joints ``joint1 ..``).

    ``serial``: a chain (``True``), a tree (``False``) or drawn (``None``).
    ``joint_types``: the types drawn from (include ``"fixed"`` for fixed
    joints); ``fixed_joints``: instead, exactly this many fixed joints at
    drawn places, the others drawn from the moving types. ``massless``: the probability that an intermediate link has no
    inertial. ``mimic``: the probability that a 1-DoF joint mimics an earlier
    one. ``massive_root``: ``link0`` carries mass too (for a robot loaded with
    ``floating_base=True``, whose root body it is). See the module docstring
    for every distribution.
    """
    n = int(n_joints)
    types = tuple(joint_types)
    moving = [t for t in types if t != "fixed"] or ["revolute"]
    is_serial = draw.boolean(0.5) if serial is None else bool(serial)
    parents = [i - 1 if is_serial else draw.integer(0, i - 1) for i in range(1, n + 1)]
    if fixed_joints is None:
        jtypes = [draw.choice(types) for _ in range(n)]
    else:
        jtypes = [draw.choice(moving) for _ in range(n)]
        for _ in range(min(int(fixed_joints), n - 1)):
            jtypes[draw.choice([i for i, t in enumerate(jtypes) if t != "fixed"])] = "fixed"
    if not any(t != "fixed" for t in jtypes):
        jtypes[draw.integer(0, n - 1)] = moving[0]
    has_children = set(parents)
    # Links next to a planar or floating joint carry mass (else a massless link between two joints makes
    # one redundant with the other: M singular); so does link0 for a robot loaded with a free root.
    massive = {k for i, jt in enumerate(jtypes, start=1) if jt in MULTI_DOF_TYPES for k in (parents[i - 1], i)}
    if massive_root:
        massive.add(0)
    lines = [f'<robot name="{name}">']
    for i in range(0 if 0 in massive else 1, n + 1):
        if i not in massive and massless > 0.0 and i in has_children and draw.boolean(massless):
            lines.append(f'  <link name="link{i}"/>')
            continue
        mass = draw.uniform(0.2, 3.0)
        a, b, c = (draw.uniform(0.01, 0.5) for _ in range(3))
        com = [draw.uniform(-0.5, 0.5) for _ in range(3)]
        rpy = [draw.uniform(-math.pi, math.pi) for _ in range(3)]
        lines += [
            f'  <link name="link{i}">',
            "    <inertial>",
            f'      <origin xyz="{_v(com)}" rpy="{_v(rpy)}"/>',
            f'      <mass value="{_f(mass)}"/>',
            f'      <inertia ixx="{_f(b + c)}" ixy="0" ixz="0" iyy="{_f(a + c)}" iyz="0" izz="{_f(a + b)}"/>',
            "    </inertial>",
            "  </link>",
        ]
    if 0 not in massive:
        lines.insert(1, '  <link name="link0"/>')
    for i, (par, jt) in enumerate(zip(parents, jtypes), start=1):
        xyz = [draw.uniform(-0.6, 0.6) for _ in range(3)]
        rpy = [draw.uniform(-math.pi, math.pi) for _ in range(3)]
        body = [f'  <joint name="joint{i}" type="{jt}">',
                f'    <parent link="link{par}"/>', f'    <child link="link{i}"/>',
                f'    <origin xyz="{_v(xyz)}" rpy="{_v(rpy)}"/>']
        if jt == "planar":
            body.append('    <axis xyz="0 0 1"/>')
        elif jt not in ("fixed", "floating"):
            body.append(f'    <axis xyz="{_v(_unit_vector(draw))}"/>')
        if jt in ("revolute", "prismatic"):
            body.append('    <limit lower="-3.2" upper="3.2" effort="100" velocity="10"/>')
        body.append("  </joint>")
        lines += body
    if mimic > 0.0:
        one_dof = [i for i, jt in enumerate(jtypes, start=1) if jt in MOVING_TYPES]
        for k, i in enumerate(one_dof[1:], start=1):
            if draw.boolean(mimic):
                master = draw.choice(one_dof[:k])
                a, b = draw.uniform(-1.5, 1.5), draw.uniform(-0.5, 0.5)
                at = lines.index(f'  <joint name="joint{i}" type="{jtypes[i - 1]}">')
                end = lines.index("  </joint>", at)
                lines.insert(end, f'    <mimic joint="joint{master}" multiplier="{_f(a)}" offset="{_f(b)}"/>')
    lines.append("</robot>")
    return "\n".join(lines) + "\n"
