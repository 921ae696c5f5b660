"""The loader: :func:`load_urdf` (a path or URDF text -> :class:`~.record.Chain`).

Parsing (:mod:`.urdf`), building (:mod:`.build`) and checking
(:mod:`.checks`) are separate modules; the record and its conventions are
in :mod:`.record`, the frame and inertia helpers in :mod:`.frames`. Each
name is imported from the module that defines it; :mod:`phasescrew.model`
re-exports the public ones.
"""

from __future__ import annotations

import dataclasses
import re
import warnings
from typing import TYPE_CHECKING

from ..errors import URDFError, URDFWarning
from .build import build_chain
from .options import LoadOptions
from .record import Chain
from .urdf import parse_urdf

if TYPE_CHECKING:
    from .xacro import XacroExpansion

__all__ = ["load_urdf", "load_xacro"]


def load_urdf(source, *, options: LoadOptions | None = None, floating_base: bool | None = None,
              mimic: bool | None = None, strict: bool | None = None, gravity=None,
              source_name: str | None = None) -> Chain:
    """Load a URDF (a path or the URDF text) as a :class:`Chain`.

    Raises :class:`~phasescrew.errors.URDFError` for a file that cannot become a
    chain; issues :class:`~phasescrew.URDFWarning` (kept in
    ``Chain.diagnostics``) for doubtful physics, errors with ``strict=True``.
    ``options`` (:class:`~phasescrew.model.options.LoadOptions`) holds the
    settings; the keywords, when given, replace its fields:
    ``floating_base=True`` puts the free joint ``root_joint`` between the
    world and the root link (Pinocchio's ``JointModelFreeFlyer`` root);
    ``mimic=True`` couples each ``<mimic>`` joint to its master as
    Pinocchio's ``mimic=True`` does (default: independent joints, with a
    warning, as Pinocchio's default). ``source_name`` names the file (or the
    text) in messages and in ``Chain.source`` instead of its path (the
    registry's portable names, e.g.
    ``example-robot-data:robots/ur_description/urdf/ur5_robot.urdf``).
    """
    opts = LoadOptions.of(options, floating_base=floating_base, mimic=mimic, strict=strict, gravity=gravity)
    model = parse_urdf(source, strict=opts.strict, source_name=source_name, mimic=opts.mimic)
    return build_chain(model, gravity=opts.gravity, strict=opts.strict, floating_base=opts.floating_base,
                       mimic=opts.mimic)


def load_xacro(path, *, options: LoadOptions | None = None, floating_base: bool | None = None,
               mimic: bool | None = None, strict: bool | None = None, gravity=None, package_paths=None,
               xacro_args=None, source_name: str | None = None) -> Chain:
    """Expand the xacro file ``path`` with xacro (:mod:`.xacro`) and load the URDF it writes as a :class:`Chain`.

    ``package_paths`` and ``xacro_args`` resolve ``$(find pkg)``/``package://`` and ``$(arg name)``; the other
    options are :func:`load_urdf`'s. ``Chain.urdf_text`` is the expanded URDF, ``Chain.xacro_files`` the
    files xacro read. An error or warning in the expanded URDF names its line there
    (``robot.urdf.xacro (expanded):57``) and the xacro line the element came from
    (``[xacro: leg.xacro:23]``); a file xacro cannot expand is a :class:`~phasescrew.errors.XacroError`.
    """
    opts = LoadOptions.of(options, floating_base=floating_base, mimic=mimic, strict=strict, gravity=gravity,
                          package_paths=package_paths, xacro_args=xacro_args)
    from .xacro import expand_xacro        # xacro's reader, imported by the first xacro file (formats.py)
    expansion = expand_xacro(path, package_paths=opts.package_paths, args=opts.xacro_mappings)
    name = str(source_name or expansion.source)
    label = f"{name} (expanded)"
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", URDFWarning)
            chain = load_urdf(expansion.text, options=opts, source_name=label)
    except URDFError as exc:
        where = expansion.origin(exc.line)
        raise type(exc)(exc.reason + (f" [xacro: {where}]" if where else ""), file=exc.file, line=exc.line,
                        element=exc.element, name=exc.name) from None
    for other in caught:                  # what is not the loader's own is passed on as it was
        if not issubclass(other.category, URDFWarning):
            warnings.warn_explicit(other.message, other.category, other.filename, other.lineno)
    located = tuple(_located(d, label, expansion) for d in chain.diagnostics)
    for message in located:
        warnings.warn(message, URDFWarning, stacklevel=2)
    return dataclasses.replace(chain, source=name, xacro_files=expansion.files,
                               diagnostics=tuple(f"{name}: xacro: {d}" for d in expansion.diagnostics) + located)


def _located(message: str, label: str, expansion: XacroExpansion) -> str:
    """A diagnostic of the expanded URDF with the xacro line its element came from appended."""
    m = re.match(re.escape(label) + r":(\d+):", message)
    where = expansion.origin(int(m.group(1))) if m else None
    return message + (f" [xacro: {where}]" if where else "")
