"""Robot descriptions as a user names them: folders of URDF and xacro files, and the names of their robots.

:func:`description_files` turns a folder into the robot files inside it; :func:`robot_labels` names each
loaded robot by its ``<robot name>``, with its folder where two robots of one run share a name
(``iCub (iCubGenova03)``); :func:`label_stem` is the file-safe stem of a label.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from .._io import file_stem
from .record import Chain
from .formats import is_xacro_path

__all__ = ["description_files", "is_robot_xacro", "robot_labels", "label_stem", "DESCRIPTION_SUFFIXES"]

#: the file names a folder argument picks: URDF and xacro
DESCRIPTION_SUFFIXES = (".urdf", ".xacro")
#: the xacro elements that define rather than instantiate (a file holding only these is a macro file)
_DEFINING = frozenset({"macro", "property", "include", "arg"})


def is_robot_xacro(path) -> bool:
    """True when the xacro file ``path`` describes a robot of its own, False for a file of macros.

    A file of macros (``utils/inertials.xacro``, ``materials.xacro``) has, directly under its root, only
    ``xacro:macro``, ``xacro:property``, ``xacro:include`` and ``xacro:arg`` elements (and ``<material>``
    definitions, which describe no body); a robot's file instantiates something there: a ``<link>``, a
    ``<joint>`` or a macro call. A file that does not parse counts as a robot (its error is then reported).
    """
    from defusedxml.ElementTree import parse
    try:
        root = parse(os.fspath(path), forbid_dtd=True, forbid_entities=True, forbid_external=True).getroot()
    except Exception:  # noqa: BLE001 - any unreadable file is reported by the load that follows
        return True
    for child in root:
        tag = child.tag if isinstance(child.tag, str) else ""
        uri, _, local = tag[1:].partition("}") if tag.startswith("{") else ("", "", tag)
        xacro_element = "xacro" in uri.lower() or tag.startswith("xacro:")
        if xacro_element and local.rpartition(":")[2] in _DEFINING:
            continue
        if not xacro_element and local == "material":
            continue
        return True
    return False


def description_files(folder) -> tuple[list[Path], list[tuple[Path, str]]]:
    """``(robot files, skipped)`` below ``folder``: every ``*.urdf`` and every robot ``*.xacro``, sorted.

    ``skipped`` lists the xacro files of macros (:func:`is_robot_xacro`), each with the reason; hidden
    folders (``.git``) are not searched.
    """
    found, skipped = [], []
    for dirpath, dirnames, filenames in os.walk(folder):
        dirnames[:] = sorted(d for d in dirnames if not d.startswith("."))
        for name in sorted(filenames):
            path = Path(dirpath) / name
            if not name.lower().endswith(DESCRIPTION_SUFFIXES):
                continue
            if is_xacro_path(path) and not is_robot_xacro(path):
                skipped.append((path, "a xacro file of macros (no robot of its own)"))
                continue
            found.append(path)
    return sorted(found), skipped


def robot_labels(specs: Sequence[str], chains: Sequence[Chain], registry: Sequence[str] = ()) -> list[str]:
    """The name of each robot of a run: a registry name as given, else the file's ``<robot name>``.

    Where two robots of the run share a name, each one given by a path gets its folder in parentheses,
    with as many parent folders as it takes to tell them apart (``iCub (iCubGenova03)``,
    ``arm (left/urdf)``); a name a registry robot of the run also has gets its folder too.
    """
    known = set(registry)
    base = [str(spec) if str(spec) in known else chain.name for spec, chain in zip(specs, chains)]
    out = list(base)
    for name in set(base):
        group = [i for i, b in enumerate(base) if b == name]
        paths = [i for i in group if str(specs[i]) not in known and not str(specs[i]).lstrip().startswith("<")]
        if len(group) < 2 or not paths:
            continue
        parents = {i: Path(os.path.abspath(specs[i])).parent.parts[::-1] for i in paths}
        depth = 1
        while depth < max(len(p) for p in parents.values()) and \
                len({parents[i][:depth] for i in paths}) < len(paths):
            depth += 1
        for i in paths:
            folder = "/".join(reversed(parents[i][:depth]))
            out[i] = f"{name} ({folder})" if folder else name
    return out


def label_stem(label: str) -> str:
    """The file-safe stem of a label: ``iCub (iCubGenova03)`` -> ``iCub-iCubGenova03``."""
    return file_stem(label.replace(" (", "-").replace(")", "").replace(" ", "_"))
