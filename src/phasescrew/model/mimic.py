"""The ``<mimic>`` tags of a URDF: which are ignored (with a warning) and which couple, for ``mimic=True``.

A coupled mimic joint follows its master, ``q = multiplier q_master + offset``
(URDF's defaults 1 and 0), and has no coordinate of its own; see
:mod:`phasescrew.model.record` for the coupled Chain and
:mod:`phasescrew.engine._coupling` for the dynamics.
"""

from __future__ import annotations

from ..errors import URDFStructureError, URDFUnsupportedError

__all__ = ["MIMIC_JOINT_TYPES", "check_mimics"]

#: Joint types that may mimic, or be mimicked, with ``mimic=True`` (one coordinate, ``q = multiplier q' + offset``).
MIMIC_JOINT_TYPES = ("revolute", "continuous", "prismatic")


def check_mimics(joints: dict, ctx, coupled: bool, names) -> None:
    """Check every ``<mimic>`` of ``joints`` (name -> ``URDFJoint``); warn where it is ignored.

    ``ctx`` is the parser's error/warning context (``ctx.error``,
    ``ctx.warn``), ``names`` formats a list of names for a message.

    A ``<mimic>`` naming its own joint is an error; one naming a joint that
    does not exist is ignored (a warning; an error in strict mode). A mimic
    tag on a fixed joint does nothing. Otherwise, with ``coupled=False``
    (the default, Pinocchio's), the joint stays independent, with a warning;
    with ``coupled=True`` both joints must be revolute, continuous or
    prismatic (:data:`MIMIC_JOINT_TYPES`, else :class:`URDFUnsupportedError`;
    a master that is a fixed joint leaves the mimic independent, with a
    warning), and mimics of mimics must not form a cycle (then
    :class:`URDFStructureError`); chains of mimics are composed
    (``q = a2 (a1 q0 + b1) + b2``).
    """
    for joint in joints.values():
        if joint.mimic is None:
            continue
        if joint.mimic == joint.name:
            raise ctx.error("<mimic> names the joint itself", None, "joint", joint.name, line=joint.mimic_line,
                            kind=URDFStructureError)
        if joint.mimic not in joints:
            # Lenient: the mimic is ignored anyway, so the model is not wrong (example-robot-data's
            # alex_psyonic_hands names a missing joint); strict mode makes it an error.
            ctx.warn(f"<mimic> names joint {joint.mimic!r}, which does not exist: ignored",
                     None, "joint", joint.name, line=joint.mimic_line, kind=URDFStructureError)
            continue
        if joint.type == "fixed":
            continue
        if not coupled:
            ctx.warn(f"<mimic> of {joint.mimic!r} ignored: treated as an independent joint "
                     "(as Pinocchio's loader does by default)", None, "joint", joint.name, line=joint.mimic_line)
            continue
        master = joints[joint.mimic]
        for who, j in (("a mimic joint", joint), ("a mimicked joint", master)):
            if j.type in ("planar", "floating"):
                raise ctx.error(f"<mimic> of {joint.mimic!r}: {who} must be one of {', '.join(MIMIC_JOINT_TYPES)}, "
                                f"{j.name!r} is {j.type}", None, "joint", joint.name, line=joint.mimic_line,
                                kind=URDFUnsupportedError)
        if master.type == "fixed":
            ctx.warn(f"<mimic> names the fixed joint {joint.mimic!r}, which has no coordinate: ignored "
                     "(an independent joint)", None, "joint", joint.name, line=joint.mimic_line)
            continue
        seen = [joint.name]
        at = master
        while at.mimic is not None and at.mimic in joints and at.type != "fixed" and joints[at.mimic].type != "fixed":
            if at.name in seen:
                raise ctx.error(f"the <mimic> tags of {names(seen)} form a cycle: no joint drives them", None,
                                "joint", joint.name, line=joint.mimic_line, kind=URDFStructureError)
            seen.append(at.name)
            at = joints[at.mimic]
