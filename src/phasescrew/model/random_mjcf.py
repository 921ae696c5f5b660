"""Random MJCF robots: the MJCF counterpart of :mod:`.random_urdf` (ball and free joints, joints composed).

:func:`random_mjcf` writes the MJCF text of a random tree of ``n_bodies`` bodies drawn from a
:class:`~.random_urdf.Draw` (:class:`~.random_urdf.NumpyDraw` or the hypothesis draws of
:mod:`phasescrew.testing.strategies`). The distributions:

* topology: body ``i`` hangs from a body drawn uniformly among the world and bodies ``1 .. i - 1``;
* frames: ``pos`` uniform in ``[-0.5, 0.5]`` m, ``euler`` uniform in ``[-180, 180]`` degrees (MuJoCo's
  default angle unit and ``xyz`` sequence);
* joints of a body, drawn among ``JOINT_SETS``: none (welded), one hinge, slide or ball, two hinges, a slide
  then a hinge, two slides and a hinge, a slide then a ball (MuJoCo allows no rotation after a ball), or,
  for a child of the world with ``free=True``, a free joint; ``pos`` uniform in ``[-0.2, 0.2]`` m, axes
  uniform in ``[-1, 1]^3`` (a draw within 0.1 of zero becomes ``0 0 1``), hinge ``ref`` uniform in
  ``[-30, 30]`` degrees, slide ``ref`` in ``[-0.2, 0.2]`` m;
* mass: an ``<inertial>`` (mass uniform in ``[0.2, 3]`` kg, ``pos`` in ``[-0.3, 0.3]`` m, ``fullinertia``
  from second moments ``a, b, c`` uniform in ``[0.01, 0.3]`` kg m^2 rotated by a drawn ``euler``, positive
  definite) or a geom (a sphere, capsule or box of sizes uniform in ``[0.03, 0.2]`` m, density 1000).
"""

from __future__ import annotations

import numpy as np

from .frames import rpy_matrix
from .random_urdf import Draw

__all__ = ["random_mjcf", "JOINT_SETS"]

#: The sets of joints a body draws from (MuJoCo's rules: no rotation after a ball; a free joint alone).
JOINT_SETS = ((), ("hinge",), ("slide",), ("ball",), ("hinge", "hinge"), ("slide", "hinge"),
              ("slide", "slide", "hinge"), ("slide", "ball"))


def _v(xs) -> str:
    return " ".join(repr(float(x)) for x in xs)


def _axis(draw: Draw) -> list[float]:
    a = [draw.uniform(-1, 1) for _ in range(3)]
    return a if sum(x * x for x in a) > 0.01 else [0.0, 0.0, 1.0]


def _mass(draw: Draw) -> str:
    if draw.boolean(0.5):
        a, b, c = (draw.uniform(0.01, 0.3) for _ in range(3))
        R = rpy_matrix([draw.uniform(-np.pi, np.pi) for _ in range(3)])
        I = R @ np.diag([b + c, a + c, a + b]) @ R.T
        full = [I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]
        pos = [draw.uniform(-0.3, 0.3) for _ in range(3)]
        return f'<inertial pos="{_v(pos)}" mass="{draw.uniform(0.2, 3.0)!r}" fullinertia="{_v(full)}"/>'
    kind = draw.choice(("sphere", "capsule", "box"))
    size = [draw.uniform(0.03, 0.2) for _ in range({"sphere": 1, "capsule": 2, "box": 3}[kind])]
    pos = [draw.uniform(-0.3, 0.3) for _ in range(3)]
    return f'<geom type="{kind}" size="{_v(size)}" pos="{_v(pos)}" euler="{_v([draw.uniform(-180, 180) for _ in range(3)])}"/>'


def random_mjcf(draw: Draw, n_bodies: int, *, free: bool = False, name: str = "random_mjcf") -> str:
    """MJCF text of a random tree of ``n_bodies`` bodies (module docstring), at least one joint."""
    parents = [0] + [draw.integer(0, i - 1) for i in range(1, n_bodies + 1)]
    children: dict[int, list[int]] = {}
    for i in range(1, n_bodies + 1):
        children.setdefault(parents[i], []).append(i)
    joints: dict[int, tuple[str, ...]] = {}
    for i in range(1, n_bodies + 1):
        options = JOINT_SETS + ((("free",),) if free and parents[i] == 0 else ())
        joints[i] = draw.choice(options)
    if not any(joints.values()):
        joints[1] = ("hinge",)
    lines = [f'<mujoco model="{name}">', "<worldbody>"]
    stack: list = [(c, 1) for c in reversed(children.get(0, []))]
    closing: list = []
    k = 0

    def body(i: int, depth: int) -> None:
        nonlocal k
        pad = "  " * depth
        pos = [draw.uniform(-0.5, 0.5) for _ in range(3)]
        euler = [draw.uniform(-180, 180) for _ in range(3)]
        lines.append(f'{pad}<body name="b{i}" pos="{_v(pos)}" euler="{_v(euler)}">')
        for t in joints[i]:
            k += 1
            if t == "free":
                lines.append(f'{pad}  <freejoint name="j{k}"/>')
                continue
            attrs = f'name="j{k}" type="{t}" pos="{_v([draw.uniform(-0.2, 0.2) for _ in range(3)])}"'
            if t in ("hinge", "slide"):
                ref = draw.uniform(-30, 30) if t == "hinge" else draw.uniform(-0.2, 0.2)
                attrs += f' axis="{_v(_axis(draw))}" ref="{ref!r}"'
            lines.append(f"{pad}  <joint {attrs}/>")
        lines.append(f"{pad}  {_mass(draw)}")
    while stack:
        item = stack.pop()
        if item == "close":
            lines.append(closing.pop())
            continue
        i, depth = item
        body(i, depth)
        closing.append("  " * depth + "</body>")
        stack.append("close")
        stack.extend((c, depth + 1) for c in reversed(children.get(i, [])))
    lines += ["</worldbody>", "</mujoco>"]
    return "\n".join(lines) + "\n"
