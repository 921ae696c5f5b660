"""xacro: a robot description written in xacro, expanded into URDF by the xacro package (PyPI ``xacro``).

:func:`expand_xacro` runs the real xacro (ROS 2's implementation, published on PyPI without ROS: the
``xacro`` extra) on a file and returns the URDF it writes, the text ``xacro FILE`` prints, with what
phasescrew needs around it:

Packages
    ``$(find pkg)`` and ``package://pkg/...`` (in an include's ``filename``) resolve to the folder of
    package ``pkg``, searched in this order: each folder of ``package_paths`` (``--package-path``), each
    folder of ``ROS_PACKAGE_PATH``, then the folders above the xacro file. A folder *is* package ``pkg`` when
    its ``package.xml`` says ``<name>pkg</name>`` or, without a ``package.xml``, when it is named ``pkg``
    (a robot-description package installed by pip has no ``package.xml``); a search folder is searched
    down to :data:`SEARCH_DEPTH` levels, not below a package. A package found nowhere is a
    :class:`~phasescrew.errors.XacroError` that lists where it was looked for.
Arguments
    ``$(arg name)`` takes the value of ``xacro_args`` (``--xacro-arg name:=value``), else the file's
    ``<xacro:arg name=... default=...>``; an argument without either is a :class:`XacroError` naming it.
Where an element came from
    Every element read from a xacro file carries its file and line through the expansion (an attribute
    added while parsing and removed before the URDF is written; xacro copies it with the element into
    each macro instantiation), so that an error in the expanded URDF names both its line in the expanded
    text and the xacro line it came from (:meth:`XacroExpansion.origin`).
Safety
    Each file is parsed with DTDs and entities forbidden (defusedxml) and under the URDF size cap. xacro
    evaluates Python expressions (``${...}``) and reads the files and environment variables its
    ``$(...)`` name: expand only xacro files you trust (``docs/untrusted-input.md``).

xacro keeps its state in module globals, so expansions hold a lock (one at a time per process); its
warnings, which it prints, are captured and kept in :attr:`XacroExpansion.diagnostics`.
"""

from __future__ import annotations

import contextlib
import io
import os
import re
import threading
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

from ..errors import URDFError, URDFReadError, URDFUnsafeError, XacroError
from ._source import MAX_BYTES
from .formats import XACRO_SUFFIXES, is_xacro_path

__all__ = ["XacroExpansion", "expand_xacro", "is_xacro_path", "find_package", "SEARCH_DEPTH", "XACRO_SUFFIXES"]

#: how many folder levels below a search folder a package is looked for
SEARCH_DEPTH = 4
_ORIGIN = "phasescrew-xacro-origin"
_LOCK = threading.Lock()
_PACKAGE_URL = re.compile(r"^package://([^/]+)/?(.*)$")
_NAME = re.compile(r"<name>\s*([^<\s]+)\s*</name>")


@dataclass(frozen=True)
class XacroExpansion:
    """The URDF that xacro wrote from :attr:`source`, and where its elements came from."""

    text: str                                   # the expanded URDF, as ``xacro FILE`` prints it
    source: str                                 # the xacro file as it was named
    files: tuple[str, ...]                      # every file xacro read: the source first, then its includes
    origins: Mapping[int, tuple[str, int]] = field(default_factory=lambda: MappingProxyType({}), repr=False)
    diagnostics: tuple[str, ...] = ()           # xacro's own warnings

    def origin(self, line: int | None) -> str | None:
        """``"leg.xacro:23"``: the xacro line of the element at ``line`` of :attr:`text` (None if unknown)."""
        if line is None or line not in self.origins:
            return None
        file, at = self.origins[line]
        top = Path(self.source).parent
        shown = Path(file).relative_to(top) if Path(file).is_relative_to(top) else Path(file)
        return f"{shown.as_posix()}:{at}"


def _package_name(folder: Path) -> str | None:
    try:
        text = (folder / "package.xml").read_text(encoding="utf-8", errors="replace")[:100_000]
    except OSError:
        return None
    m = _NAME.search(text)
    return m.group(1) if m else ""


def _is_package(folder: Path, pkg: str) -> bool:
    declared = _package_name(folder)
    return declared == pkg if declared is not None else folder.name == pkg


def _search(root: Path, pkg: str) -> Path | None:
    """Package ``pkg`` at or below ``root`` (breadth first, :data:`SEARCH_DEPTH` levels, not below a package)."""
    level = [root]
    for _ in range(SEARCH_DEPTH + 1):
        below = []
        for folder in level:
            if _is_package(folder, pkg):
                return folder
            if _package_name(folder) is not None:
                continue                        # a package: its own folders are not searched
            try:
                below += sorted(p for p in folder.iterdir() if p.is_dir() and not p.name.startswith("."))
            except OSError:
                continue
        level = below
    return None


def find_package(pkg: str, package_paths=(), near: str | os.PathLike | None = None) -> Path:
    """The folder of ROS package ``pkg`` (module doc: ``package_paths``, ``ROS_PACKAGE_PATH``, above ``near``)."""
    roots = [Path(p) for p in package_paths]
    roots += [Path(p) for p in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if p]
    for root in roots:
        found = _search(root, pkg) if root.is_dir() else None
        if found is not None:
            return found
    if near is not None:
        for folder in Path(near).resolve().parents:
            if _is_package(folder, pkg):
                return folder
    where = ", ".join(str(r) for r in roots) or "no --package-path and no ROS_PACKAGE_PATH"
    raise _PackageNotFound(pkg, where)


class _PackageNotFound(Exception):
    def __init__(self, pkg: str, where: str) -> None:
        super().__init__(f"package {pkg!r} not found (searched: {where}; and the folders above the xacro file): "
                         "give the folder that holds it with --package-path DIR (package_paths=[...])")
        self.pkg = pkg


def expand_xacro(path, *, package_paths=(), args=None) -> XacroExpansion:
    """Expand the xacro file ``path`` with xacro; raise :class:`~phasescrew.errors.XacroError` if it cannot be.

    ``package_paths`` and ``args`` (``{name: value}`` or ``(name, value)`` pairs) as in the module doc.
    A file that cannot be read is a :class:`~phasescrew.errors.URDFReadError`.
    """
    try:
        import xacro
    except ImportError:
        raise XacroError("expanding xacro needs the xacro package: pip install 'phasescrew[xacro]'",
                         file=str(path)) from None
    source = os.fspath(path)
    _check_file(source)
    mappings = dict(args.items() if isinstance(args, Mapping) else (args or ()))
    files: list[str] = []
    log = io.StringIO()
    with _LOCK, _patched(xacro, files, tuple(package_paths), source), contextlib.redirect_stderr(log), \
            contextlib.redirect_stdout(log):
        try:
            doc = xacro.process_file(source, mappings=mappings)
        except Exception as exc:  # noqa: BLE001 - xacro raises XacroException, ExpatError, NameError, ...
            raise _expansion_error(exc, xacro, source) from None
        finally:
            xacro.substitution_args_context.clear()
        origins = _take_origins(doc, files)
        text = doc.toprettyxml(indent="  ")
    return XacroExpansion(text=text, source=source, files=tuple(dict.fromkeys(files)),
                          origins=_line_origins(text, origins),
                          diagnostics=tuple(" ".join(line.split()) for line in log.getvalue().splitlines()
                                            if line.strip()))


def _check_file(path: str) -> None:
    p = Path(path)
    try:
        if not p.is_file():
            raise URDFReadError("no such xacro file" if not p.exists() else "not a regular file", file=path)
        size = p.stat().st_size
    except OSError as exc:
        raise URDFReadError(f"cannot read: {exc.strerror or exc}", file=path) from None
    if size > MAX_BYTES:
        raise URDFUnsafeError(f"file is {size} bytes, over the {MAX_BYTES}-byte cap", file=path)


@contextlib.contextmanager
def _patched(xacro, files: list[str], package_paths: tuple[str, ...], source: str) -> Iterator[None]:
    """xacro with phasescrew's package finder, ``package://`` includes and a safe, annotating parser."""
    from xacro import substitution_args as sa

    def find(pkg: str) -> str:
        return str(find_package(pkg, package_paths, near=source))

    def abs_filename_spec(spec: str) -> str:
        m = _PACKAGE_URL.match(spec)
        return str(Path(find(m.group(1))) / m.group(2)) if m else original_abs(spec)

    def parse(inp, filename=None):
        if inp is not None:
            return original_parse(inp, filename)
        name = os.path.join(xacro.root_dir, filename)
        try:
            _check_file(name)
            with open(name, "rb") as f:
                data = f.read(MAX_BYTES + 1)
        except (OSError, URDFError) as exc:
            xacro.filestack.pop()
            reason = exc.reason if isinstance(exc, URDFError) else (exc.strerror or str(exc))
            raise xacro.XacroException(f"{reason}: {filename}") from None
        files.append(filename)
        return _parse_annotated(data, len(files) - 1)

    saved = (sa._eval_find, sa._eval_dict.get("find"), xacro.abs_filename_spec, xacro.parse)
    original_abs, original_parse = xacro.abs_filename_spec, xacro.parse
    sa._eval_find, sa._eval_dict["find"], xacro.abs_filename_spec, xacro.parse = find, find, abs_filename_spec, parse
    try:
        yield
    finally:
        sa._eval_find, sa._eval_dict["find"], xacro.abs_filename_spec, xacro.parse = saved


def _parse_annotated(data: bytes, index: int):
    """A minidom document of ``data`` (DTDs and entities refused), each non-xacro element marked with
    ``index:line`` in the attribute :data:`_ORIGIN`."""
    from defusedxml.expatbuilder import DefusedExpatBuilderNS

    class Builder(DefusedExpatBuilderNS):
        def start_element_handler(self, name, attributes):
            super().start_element_handler(name, attributes)
            node = self.curNode
            uri = node.namespaceURI or ""
            if "xacro" not in uri.lower() and not node.tagName.startswith("xacro:"):
                node.setAttribute(_ORIGIN, f"{index}:{self._parser.CurrentLineNumber}")

    return Builder(forbid_dtd=True, forbid_entities=True, forbid_external=True).parseString(data)


def _take_origins(doc, files: list[str]) -> list[tuple[str, int] | None]:
    """The origin of each element of ``doc`` in document order, the marks removed."""
    out: list[tuple[str, int] | None] = []
    stack = [doc.documentElement]
    while stack:
        el = stack.pop()
        mark = el.getAttribute(_ORIGIN) if el.hasAttribute(_ORIGIN) else ""
        if mark:
            el.removeAttribute(_ORIGIN)
            index, _, line = mark.partition(":")
            out.append((files[int(index)], int(line)))
        else:
            out.append(None)
        stack.extend(reversed([c for c in el.childNodes if c.nodeType == c.ELEMENT_NODE]))
    return out


def _line_origins(text: str, origins: list[tuple[str, int] | None]) -> Mapping[int, tuple[str, int]]:
    """``{line of an element in text: its origin}`` (elements in document order, the first per line)."""
    from .xml_safety import parse_xml
    try:
        parsed = parse_xml(text, None)
    except URDFError:
        return MappingProxyType({})
    out: dict[int, tuple[str, int]] = {}
    for el, origin in zip(parsed.root.iter(), origins):
        line = parsed.lines.get(id(el))
        if origin is not None and line is not None:
            out.setdefault(line, origin)
    return MappingProxyType(out)


def _expansion_error(exc: Exception, xacro, source: str) -> XacroError:
    """One XacroError for a failed expansion: what failed, in which file (and macro) it was."""
    causes: list[BaseException] = []
    seen: BaseException | None = exc
    while seen is not None and len(causes) < 8:
        causes.append(seen)
        seen = getattr(seen, "exc", None) or seen.__cause__ or seen.__context__
    missing = next((c for c in causes if isinstance(c, _PackageNotFound)), None)
    arg = next((c for c in causes if type(c).__name__ == "ArgException"), None)
    stack = [f for f in (xacro.filestack or []) if f]
    file = stack[-1] if stack else source
    line = next((getattr(c, "lineno", None) for c in causes if getattr(c, "lineno", None)), None)
    macros = [m.body.getAttribute("name") for m in (xacro.macrostack or []) if getattr(m, "body", None)]
    where = f" (in macro {', '.join(repr(m) for m in macros)})" if macros else ""
    unsafe = next((c for c in causes if type(c).__module__.startswith("defusedxml")), None)
    if unsafe is not None:
        reason = f"DTDs and entities are refused (unsafe XML, not expanded): {type(unsafe).__name__}"
    elif missing is not None:
        reason = f"$(find {missing.pkg}): {missing}"
    elif arg is not None:
        reason = (f"$(arg {arg}): xacro argument {str(arg)!r} is not given and has no <xacro:arg default=...>: "
                  f"pass --xacro-arg {arg}:=VALUE (xacro_args={{{str(arg)!r}: ...}})")
    else:
        reason = " ".join(f"{type(exc).__name__}: {exc}".split())
        if type(exc).__name__ == "XacroException":
            reason = " ".join(str(exc).split())
    return XacroError(f"xacro cannot expand it: {reason}{where}", file=file, line=line)
