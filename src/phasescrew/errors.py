"""The exception and warning hierarchy of phasescrew.

Every error carries its context (file, line, element, name) both as
attributes and in its one-line message, so that a command-line user sees
exactly what is wrong without a traceback.
"""

from __future__ import annotations

__all__ = ["PhasescrewError", "InvalidInputError", "InvalidTypeError", "URDFError", "URDFReadError", "URDFSyntaxError", "URDFUnsafeError",
           "URDFXacroError", "XacroError", "URDFStructureError", "URDFValueError", "URDFUnsupportedError", "URDFWarning",
           "MJCFError", "MJCFUnsupportedError",
           "SingularMassMatrixError", "RobotNotFoundError", "UndefinedFormError", "ImplementationError",
           "PinocchioError"]


class PhasescrewError(Exception):
    """Base class of every exception phasescrew raises on purpose."""


class InvalidInputError(PhasescrewError, ValueError):
    """A bad argument: wrong array shape, unknown quantity, non-finite gravity, samples below 1, ..."""


class InvalidTypeError(InvalidInputError, TypeError):
    """A bad argument of the wrong type (a URDF source that is neither a path nor text, ...)."""


class ImplementationError(InvalidInputError):
    """An implementation (``--implementation``, ``validate(implementation=...)``) that cannot be used:
    not importable, no such attribute, failing constructor, or none of the quantities."""


class PinocchioError(PhasescrewError):
    """Pinocchio, the reference, cannot model this robot (it refuses the URDF, or its joints differ)."""


class URDFError(PhasescrewError, ValueError):
    """A URDF that cannot become a :class:`~phasescrew.Chain`.

    Attributes ``file``, ``line``, ``element`` and ``name`` hold what is
    known of where the problem is (``None`` when unknown); ``reason`` is
    the bare description.
    """

    def __init__(self, reason: str, *, file: str | None = None, line: int | None = None,
                 element: str | None = None, name: str | None = None) -> None:
        self.reason = reason
        self.file = file
        self.line = line
        self.element = element
        self.name = name
        super().__init__(self._format())

    def _format(self) -> str:
        where = []
        if self.file:
            where.append(str(self.file) + (f":{self.line}" if self.line else ""))
        elif self.line:
            where.append(f"line {self.line}")
        if self.element:
            where.append(f"<{self.element}" + (f" name={self.name!r}" if self.name is not None else "") + ">")
        elif self.name is not None:
            where.append(repr(self.name))
        return (": ".join(where) + ": " if where else "") + self.reason


class URDFReadError(URDFError):
    """The URDF could not be read: no such file, not a file, unreadable."""


class URDFSyntaxError(URDFError):
    """Not a URDF document: empty, not well-formed XML, undecodable text, a root other than ``<robot>``."""


class URDFUnsafeError(URDFError):
    """Refused before parsing for safety: DTDs and entities, or over the size and element caps."""


class URDFXacroError(URDFError):
    """A xacro file (elements, attributes or expressions of xacro), not a URDF: run xacro first."""


class XacroError(URDFError):
    """A xacro file that xacro cannot expand: a package, an argument or an included file not found, a macro
    or expression error, or the xacro package not installed (``pip install 'phasescrew[xacro]'``)."""


class URDFStructureError(URDFError):
    """Not one kinematic tree: missing or duplicate links and joints, cycles, several roots, bad ``<mimic>``."""


class URDFValueError(URDFError):
    """A value that cannot be physics: a malformed or non-finite number, a missing attribute or element,
    negative mass, a zero axis, numbers too large; also every warning in strict mode."""


class URDFUnsupportedError(URDFError):
    """Valid URDF that phasescrew does not model (yet): a joint type it does not support."""


class MJCFError(URDFValueError):
    """An MJCF file that cannot become a :class:`~phasescrew.Chain`: what MuJoCo's compiler refuses too (a
    missing required attribute, a bad number, inertia that breaks A + B >= C, ...), or a file that is not MJCF.

    A :class:`URDFError` (with ``file``, ``line``, ``element``, ``name``), so that every caller that handles a
    robot file it cannot read handles an MJCF file too; ``line`` is the line in ``file``, which is the included
    file for an element that came from an ``<include>``.
    """


class MJCFUnsupportedError(MJCFError, URDFUnsupportedError):
    """Valid MJCF that phasescrew refuses, with the reason: what it cannot yet represent exactly (a mesh format
    it does not read, a primitive fitted to a mesh, composite and flex elements, ...)."""


class URDFWarning(UserWarning):
    """Doubtful physics in a URDF that still loads (see ``Chain.diagnostics``)."""


class SingularMassMatrixError(PhasescrewError, ValueError):
    """The mass matrix is singular, so momentum does not determine velocity.

    ``joints`` names the moving joints whose whole subtree is massless.
    """

    def __init__(self, joints: tuple[str, ...], robot: str = "") -> None:
        self.joints = tuple(joints)
        self.robot = robot
        who = f"robot {robot!r}: " if robot else ""
        super().__init__(
            f"{who}the mass matrix is singular: the subtree of joint(s) "
            f"{', '.join(self.joints)} carries no mass, so p = M(q) v does not determine v"
        )


class RobotNotFoundError(PhasescrewError, LookupError):
    """``load_robot`` was given a name it does not know (or one that is ambiguous)."""


class UndefinedFormError(PhasescrewError):
    """A printed form of the paper that cannot be evaluated on this robot (the reason is the message).

    Raised by :mod:`phasescrew.paper.literal` (as ``literal.Undefined``), for
    example for ``N_i^-1`` of the paper's singular point-mass inertias: a
    verdict (``undefined``), not a failure.
    """
