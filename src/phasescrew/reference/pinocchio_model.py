"""Pinocchio itself: importing it, its version, and its model of a chain's URDF.

Kept apart from :mod:`.pinocchio` (the evaluation) and :mod:`.conventions` (the joint map) because it is
about Pinocchio as a dependency, not about dynamics: it is the one place that imports the package (lazily,
so that ``import phasescrew`` does not pay for it), turns urdfdom's refusal of a URDF (printed on the C
streams) into one :class:`~phasescrew.errors.PinocchioError` line, and prepares the model the way every
reference value needs it (the chain's armature, zero by default; the chain's gravity). The reports' version fields read
:func:`pinocchio_version` without building anything.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import InvalidInputError, PinocchioError
from ..model.record import Chain
from ._capture import captured_output, log_lines
from .from_chain import model_from_chain

__all__ = ["pinocchio_version", "import_pinocchio", "build_model", "reference_model"]


def pinocchio_version() -> str:
    """Pinocchio's ``__version__``, or ``"unavailable"`` when it cannot be imported (never an error)."""
    try:
        import pinocchio
        return pinocchio.__version__
    except Exception:  # noqa: BLE001 - a version string, never an error
        return "unavailable"


def import_pinocchio() -> Any:
    """The ``pinocchio`` module (imported on first use)."""
    import pinocchio
    return pinocchio


def build_model(pin: Any, chain: Chain) -> Any:
    """Pinocchio's model of the chain's URDF text, or of the chain's data when it was read from another format.

    Parameters
    ----------
    pin : object
        The ``pinocchio`` module.
    chain : Chain
        The chain; its ``urdf_text`` is parsed (with a free-flyer root for ``floating_base``, mimic joints
        uncoupled: Pinocchio's own coupled models cannot run ``aba`` or the energies). A chain of another
        ``source_format`` (MJCF) gets :func:`.from_chain.model_from_chain`, Pinocchio's model assembled from the
        chain's own data.

    Returns
    -------
    object
        Pinocchio's ``pinocchio.Model`` as built, armature and gravity untouched (see :func:`reference_model`).

    Raises
    ------
    InvalidInputError
        A URDF chain carries no URDF text.
    PinocchioError
        Pinocchio (urdfdom) refuses the URDF: one line with what it printed, or its exception's text.
    """
    if not chain.urdf_text:
        if chain.source_format == "urdf":
            raise InvalidInputError(f"chain {chain.name!r} carries no URDF text for Pinocchio")
        return model_from_chain(pin, chain)
    with captured_output() as log:
        try:
            if chain.floating_base:
                model = pin.buildModelFromXML(chain.urdf_text, pin.JointModelFreeFlyer())
            else:
                model = pin.buildModelFromXML(chain.urdf_text)
        except Exception as exc:  # noqa: BLE001 - Pinocchio raises several kinds
            error: Exception | None = exc
        else:
            error = None
    if isinstance(error, MemoryError):
        raise PinocchioError(f"{chain.source}: Pinocchio ran out of memory building its model of this URDF "
                             f"(MemoryError{': ' + str(error) if str(error) else ''})") from None
    if error is not None:
        said = [line for line in log_lines(log[0]) if line]
        reason = ("; ".join(dict.fromkeys(said)) or " ".join(str(error).split())
                  or f"{type(error).__name__} without a message")
        raise PinocchioError(f"{chain.source}: Pinocchio (urdfdom) refuses this URDF: {reason}") from None
    return model


def reference_model(pin: Any, chain: Chain, model: Any = None) -> Any:
    """The model the reference values are computed on: ``model`` (built by :func:`build_model` if ``None``)
    with ``model.armature`` the chain's (``Chain.armature``: zero unless the ``--armature model`` setting gave
    the chain its model's; URDF carries none, but SRDF-aware loaders add it) and the chain's gravity.

    Parameters
    ----------
    pin : object
        The ``pinocchio`` module.
    chain : Chain
        The chain.
    model : object, optional
        A model of the chain's URDF to use instead of building one (changed in place).

    Returns
    -------
    object
        The ``pinocchio.Model``, prepared.
    """
    if model is None:
        model = build_model(pin, chain)
    armature = np.zeros(model.nv)
    if chain.has_armature:                      # the --armature model setting: each joint's on its coordinates
        for j, name in enumerate(chain.joint_names):
            if model.existJointName(name):
                jid = model.getJointId(name)
                armature[model.idx_vs[jid]:model.idx_vs[jid] + model.nvs[jid]] = chain.armature[j]
    model.armature[:] = armature
    model.gravity.linear = np.asarray(chain.gravity, dtype=float)
    return model
