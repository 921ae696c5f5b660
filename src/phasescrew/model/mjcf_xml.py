"""The MJCF document: the XML read safely, ``<include>`` expanded, ``<default>`` classes, attribute values.

The first step of the MJCF reader (:mod:`.mjcf`). It follows MuJoCo's XML reader
(``src/xml/xml_native_reader.cc``, ``xml_util.cc`` and the XML reference, ``doc/XMLreference.rst``):

``<include file="...">``
    Replaced by the children of the included file's top-level element, at its place; the file is relative
    to the directory of the main file (MuJoCo's rule for nested includes too); a file included twice, an
    include that inserts nothing, and an include in MJCF given as text (no directory to resolve it in) are
    errors. Every element remembers its file and line, so errors in included files name them.

``<default>`` classes
    A tree of classes under ``main`` (every top-level section adds to it). Each class holds, per element tag
    (``joint``, ``geom``, ``mesh``, ...), the attributes it sets, inherited from its parent class and
    overridden by its own. An element takes the class it names (``class``), else the ``childclass`` of the
    nearest enclosing ``<body>`` or ``<frame>``, else the top-level class; its own attributes override the
    class's. A vector attribute given with fewer numbers than its size (``size``, ``damping``,
    ``stiffness``: MuJoCo reads them with ``exact=false``) overwrites only its first entries, the rest keep
    the class's (or MuJoCo's internal default). ``<freejoint>`` takes no class.

Numbers
    Decimal numbers separated by ASCII whitespace (MuJoCo's ``istream >>`` grammar for the models in the
    wild: ``1``, ``-2.5e-3``, ``.5``); ``nan`` and ``inf`` (which MuJoCo accepts with a warning) are
    refused here, as are too many numbers, and too few where MuJoCo reads exactly.

Safety is the URDF reader's (:mod:`.xml_safety`: defused XML, the element cap; :mod:`._source`: the
size cap, decoding).
"""

from __future__ import annotations

import hashlib
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import MJCFError, URDFError
from ._source import read_source as _read_source
from .xml_safety import parse_xml

__all__ = ["Document", "Defaults", "read_document", "numbers", "ORIENTATION_ATTRIBUTES", "ALTERNATIVES"]

#: The orientation attributes of an element with a frame (MuJoCo's ``COrientation``).
ORIENTATION_ATTRIBUTES = ("quat", "axisangle", "xyaxes", "zaxis", "euler")
#: The alternatives to ``quat``, with their sizes.
ALTERNATIVES = {"axisangle": 4, "xyaxes": 6, "zaxis": 3, "euler": 3}

_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?\Z")


@dataclass
class Document:
    """One MJCF document with its includes expanded.

    ``root`` is the ``<mujoco>`` element; :meth:`where` gives each element's ``(file, line)``; ``file`` and
    ``directory`` are the main file's (``None`` for MJCF text); ``text`` the main file's text and ``files`` every
    file read (the main one first), with their SHA-256 in ``sha256`` (of the concatenated texts).
    """

    root: Any
    file: str | None
    directory: Path | None
    text: str
    files: list[str] = field(default_factory=list)
    sha256: str = ""
    _where: dict[int, tuple[str | None, int | None]] = field(default_factory=dict, repr=False)
    _keep: list = field(default_factory=list, repr=False)

    def where(self, el) -> tuple[str | None, int | None]:
        """``(file, line)`` of an element (``(main file, None)`` when unknown)."""
        return self._where.get(id(el), (self.file, None)) if el is not None else (self.file, None)

    def error(self, reason: str, el=None, *, element: str | None = None, name: str | None = None,
              kind: type[URDFError] = MJCFError) -> URDFError:
        """An error naming the file and line of ``el``, the MJCF element (``el``'s tag unless given) and its name."""
        file, line = self.where(el)
        if el is not None and element is None:
            element = el.tag
        if el is not None and name is None:
            name = el.get("name")
        return kind(reason, file=file, line=line, element=element, name=name)


def _parse(text: str, file: str | None, doc: Document):
    parsed = parse_xml(text, file)
    root, lines = parsed.root, parsed.lines
    for el in root.iter():
        doc._where[id(el)] = (file, lines.get(id(el)))
        doc._keep.append(el)
    return root


def read_document(source, *, source_name: str | None = None) -> Document:
    """Read an MJCF file (a path) or MJCF text: the ``<mujoco>`` root with every ``<include>`` expanded.

    Raises :class:`~phasescrew.errors.MJCFError` for a document that is not MJCF (another root element) or an
    include that cannot be resolved, and the URDF reader's errors for unreadable, unsafe or malformed XML.
    """
    text, path = _read_source(source)
    file = source_name or path
    doc = Document(root=None, file=file, directory=Path(path).resolve().parent if path else None, text=text)
    doc.root = _parse(text, file, doc)
    doc.files.append(file or "<string>")
    if doc.root.tag != "mujoco":
        raise doc.error(f"not an MJCF file: the root element is <{doc.root.tag}>, not <mujoco>", doc.root)
    texts = [text]
    _expand_includes(doc, texts, {str(Path(path).resolve())} if path else set())
    doc.sha256 = hashlib.sha256("\0".join(texts).encode("utf-8")).hexdigest()
    return doc


def _expand_includes(doc: Document, texts: list[str], seen: set[str]) -> None:
    """Replace every ``<include>`` by its file's top-level children (iteratively, nested includes too)."""
    while True:
        found = [(parent, child) for parent in doc.root.iter() for child in list(parent) if child.tag == "include"]
        if not found:
            return
        for parent, inc in found:
            name = inc.get("file")
            if not name:
                raise doc.error("missing attribute 'file'", inc)
            if doc.directory is None:
                raise doc.error(f"cannot include {name!r}: MJCF given as text has no directory to find it in "
                                "(load the file by its path)", inc)
            path = (doc.directory / name).resolve()
            if str(path) in seen:
                raise doc.error(f"{name!r} is included twice (MuJoCo includes a file at most once)", inc)
            seen.add(str(path))
            try:
                text, _ = _read_source(path)
            except URDFError as exc:
                raise doc.error(f"cannot include {name!r}: {exc.reason}", inc) from None
            sub = _parse(text, str(path), doc)
            doc.files.append(str(path))
            texts.append(text)
            children = list(sub)
            if not children:
                raise doc.error(f"the included file {name!r} inserts no element", inc)
            at = list(parent).index(inc)
            parent.remove(inc)
            for k, child in enumerate(children):
                parent.insert(at + k, child)


def numbers(doc: Document, el, attr: str, text: str | None = None, *, count: int | None = None,
            at_most: int | None = None) -> np.ndarray:
    """The numbers of ``el``'s attribute ``attr`` (or of ``text``, a default class's value of it).

    ``count``: exactly that many; ``at_most``: between one and that many. Anything but finite decimal
    numbers is an :class:`~phasescrew.errors.MJCFError` naming the element and the attribute.
    """
    raw = el.get(attr) if text is None else text
    tokens = (raw or "").split()
    values = []
    for tok in tokens:
        if not _NUMBER.match(tok):
            raise doc.error(f"attribute {attr!r}: {tok!r} is not a finite decimal number", el)
        values.append(float(tok))
    out = np.array(values, dtype=float)
    if not np.all(np.isfinite(out)):
        raise doc.error(f"attribute {attr!r}: numbers too large (not finite)", el)
    if count is not None and out.size != count:
        raise doc.error(f"attribute {attr!r} must hold {count} numbers, got {out.size}", el)
    if at_most is not None and not 1 <= out.size <= at_most:
        raise doc.error(f"attribute {attr!r} must hold 1 to {at_most} numbers, got {out.size}", el)
    return out


@dataclass
class Defaults:
    """The ``<default>`` classes: per class, per element tag, ``{attribute: (value, defining element)}``."""

    classes: dict[str, dict[str, dict[str, tuple[str, object]]]]
    top: str

    def of(self, cls: str, tag: str) -> dict[str, tuple[str, object]]:
        """The attributes class ``cls`` sets on elements ``<tag>`` (inherited ones included)."""
        return self.classes[cls].get(tag, {})


def read_defaults(doc: Document) -> Defaults:
    """The classes of the top-level ``<default>`` sections, as MuJoCo's reader builds them: every top-level
    section adds to the class ``main`` (it cannot be renamed), a nested class copies its parent's attributes
    when it is created (after the parent's own elements, before later sections change the parent), and class
    names are unique."""
    classes: dict[str, dict[str, dict[str, tuple[str, Any]]]] = {"main": {}}
    stack: list[tuple[Any, str | None]] = [(el, None) for el in reversed(doc.root.findall("default"))]
    while stack:
        el, parent = stack.pop()
        name = el.get("class")
        if parent is None:
            if name not in (None, "", "main"):
                raise doc.error("top-level default class 'main' cannot be renamed", el)
            name = "main"
            own = classes["main"]
        else:
            if not name:
                raise doc.error("a nested <default> needs a 'class' attribute", el)
            if name in classes:
                raise doc.error(f"repeated default class name {name!r}", el)
            own = {tag: dict(attrs) for tag, attrs in classes[parent].items()}
            classes[name] = own
        for child in el:
            if child.tag == "default":
                continue
            merged = own.setdefault(child.tag, {})
            for key, value in child.attrib.items():
                merged[key] = (value, child)
        stack.extend((sub, name) for sub in reversed(el.findall("default")))
    return Defaults(classes, "main")
