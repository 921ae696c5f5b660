"""The loader: :func:`load_urdf` (a path or URDF text -> :class:`~.record.Chain`), and the model's public names.

Parsing (:mod:`.urdf`), building (:mod:`.build`) and checking
(:mod:`.checks`) are separate modules; the record and its conventions are
in :mod:`.record`, the frame and inertia helpers in :mod:`.frames`. This
module keeps the names every layer imports (``from ..model.chain import
Chain, load_urdf``).
"""

from __future__ import annotations

from .build import build_chain
from .frames import plane_frame, rpy_matrix, spatial_inertia
from .record import ARMATURE_SETTINGS, DEFAULT_GRAVITY, JOINT_NQ_NV, MAX_JOINTS, MULTI_DOF_JOINT_TYPES, QUATERNION_OFFSET, ROOT_JOINT, Chain, with_armature
from .urdf import parse_urdf

__all__ = ["Chain", "with_armature", "ARMATURE_SETTINGS", "build_chain", "load_urdf", "rpy_matrix", "spatial_inertia", "DEFAULT_GRAVITY", "MAX_JOINTS",
           "ROOT_JOINT", "JOINT_NQ_NV", "MULTI_DOF_JOINT_TYPES", "QUATERNION_OFFSET", "plane_frame"]


def load_urdf(source, *, floating_base: bool = False, mimic: bool = False, strict: bool = False,
              gravity=DEFAULT_GRAVITY, source_name: str | None = None) -> Chain:
    """Load a URDF (a path or the URDF text) as a :class:`Chain`.

    Raises :class:`~phasescrew.errors.URDFError` for a file that cannot become a
    chain; issues :class:`~phasescrew.URDFWarning` (kept in
    ``Chain.diagnostics``) for doubtful physics, errors with ``strict=True``.
    ``floating_base=True`` puts the free joint ``root_joint`` between the
    world and the root link (Pinocchio's ``JointModelFreeFlyer`` root);
    ``mimic=True`` couples each ``<mimic>`` joint to its master as
    Pinocchio's ``mimic=True`` does (default: independent joints, with a
    warning, as Pinocchio's default). ``source_name`` names a file in
    messages and in ``Chain.source`` instead of its path (the registry's
    portable names, e.g.
    ``example-robot-data:robots/ur_description/urdf/ur5_robot.urdf``).
    """
    model = parse_urdf(source, strict=strict, source_name=source_name, mimic=mimic)
    return build_chain(model, gravity=gravity, strict=strict, floating_base=floating_base, mimic=mimic)
