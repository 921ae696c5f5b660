"""The parsed URDF as plain data: :class:`URDFLink`, :class:`URDFJoint`, :class:`URDFModel` (no physics yet).

Kept apart from the parser (:mod:`.urdf`) so that the modules the parser uses (:mod:`.tree`) can name these
types without importing the parser: no import cycle, type-only included.
"""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["URDFLink", "URDFJoint", "URDFModel"]


@dataclass(frozen=True)
class URDFLink:
    """A ``<link>``: mass, centre of mass and inertia as written (link frame)."""

    name: str
    mass: float = 0.0
    com_xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    com_rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    #: rotational inertia about the centre of mass, in the ``<inertial><origin>`` frame
    inertia: tuple[tuple[float, ...], ...] = ((0.0,) * 3,) * 3
    has_inertial: bool = False
    line: int | None = None


@dataclass(frozen=True)
class URDFJoint:
    """A ``<joint>`` as written."""

    name: str
    type: str
    parent: str
    child: str
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    axis: tuple[float, float, float] = (1.0, 0.0, 0.0)
    has_limit: bool = False
    lower: float | None = None
    upper: float | None = None
    mimic: str | None = None
    line: int | None = None
    mimic_line: int | None = None
    mimic_multiplier: float = 1.0          # URDF's defaults: q = 1 q_master + 0
    mimic_offset: float = 0.0
    #: The origin's rotation matrix when a reader has it exactly (the MJCF reader's quaternions); ``rpy`` is then
    #: not read. URDF files always give ``rpy`` (None here).
    rotation: tuple[tuple[float, ...], ...] | None = None


@dataclass(frozen=True)
class URDFModel:
    """A validated URDF tree: ``root`` link, links and joints by name."""

    name: str
    links: dict[str, URDFLink]
    joints: dict[str, URDFJoint]
    root: str
    source: str                    # the path, or "<string>"
    text: str = field(repr=False)
    sha256: str = ""
    diagnostics: tuple[str, ...] = ()

    @property
    def file(self) -> str | None:
        """The path, or ``None`` for URDF text."""
        return None if self.source == "<string>" else self.source

    def children(self) -> dict[str, list[URDFJoint]]:
        """Joints below each link, in document order."""
        out: dict[str, list[URDFJoint]] = {name: [] for name in self.links}
        for j in self.joints.values():
            out[j.parent].append(j)
        return out
