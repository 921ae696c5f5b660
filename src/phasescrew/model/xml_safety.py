"""XML safety of the URDF parser: defused parsing, a cap on elements, xacro refused, namespaces stripped.

See :mod:`.urdf` ("Safety", "xacro"): :func:`parse_xml` forbids DTDs,
entities and external references (refused when the parser meets them),
counts elements (:data:`MAX_ELEMENTS`) and records each element's line.
"""

from __future__ import annotations

import re
from xml.etree import ElementTree as ET

from defusedxml import DefusedXmlException
from defusedxml.ElementTree import DefusedXMLParser

from ..errors import URDFSyntaxError, URDFUnsafeError, URDFXacroError
from .parse_context import ParseContext

__all__ = ["MAX_ELEMENTS", "XACRO_NS", "is_xacro_namespace", "parse_xml", "safe_line", "check_xacro_elements",
           "check_xacro_attributes", "local_name", "strip_default_namespace"]


MAX_ELEMENTS = 2_000_000


#: the namespace URIs xacro files use in the wild (any URI containing "xacro" counts)
XACRO_NS = ("http://www.ros.org/wiki/xacro", "http://ros.org/wiki/xacro", "http://wiki.ros.org/xacro")


def is_xacro_namespace(uri: str) -> bool:
    """True for a namespace URI of xacro (``http://www.ros.org/wiki/xacro`` and its variants)."""
    return "xacro" in uri.lower()


def parse_xml(text: str, file: str | None):
    """Parse with DTDs/entities forbidden; return (root, line table, namespace declarations)."""
    if not text.strip():
        raise URDFSyntaxError("empty input: no URDF to read", file=file)
    lines: dict[int, int] = {}
    keep: list = []                      # keeps the elements alive so that their id()s stay unique
    namespaces: list[tuple[str, str, int]] = []

    class Target(ET.TreeBuilder):
        def start(self, tag, attrs):  # the TreeBuilder protocol
            if len(keep) >= MAX_ELEMENTS:
                raise URDFUnsafeError(f"more than {MAX_ELEMENTS} XML elements: refused", file=file,
                                line=parser.parser.CurrentLineNumber)
            el = super().start(tag, attrs)
            lines[id(el)] = parser.parser.CurrentLineNumber
            keep.append(el)
            return el

        def start_ns(self, prefix, uri):
            namespaces.append((prefix or "", uri, parser.parser.CurrentLineNumber))

    parser = DefusedXMLParser(target=Target(), forbid_dtd=True, forbid_entities=True, forbid_external=True)
    try:
        parser.feed(text)
        root = parser.close()
    except DefusedXmlException as exc:
        line = safe_line(parser)
        raise URDFUnsafeError(f"DTDs and entities are refused (unsafe XML, not expanded): {type(exc).__name__}",
                        file=file, line=line) from None
    except ET.ParseError as exc:
        line, col = getattr(exc, "position", (None, None))
        msg = str(exc)
        if "unbound prefix" in msg and line:
            src = text.splitlines()[line - 1] if line - 1 < len(text.splitlines()) else ""
            tagm = re.match(r"</?\s*([A-Za-z_][\w.-]*):", src[col or 0:])
            if tagm and tagm.group(1).lower() == "xacro":
                raise URDFXacroError("this is a xacro file (xacro: elements), not a URDF: run xacro first",
                                file=file, line=line) from None
        if "no element found" in msg or "unclosed token" in msg:
            msg += " (is the file truncated?)"
        raise URDFSyntaxError(f"not well-formed XML: {msg}", file=file, line=line) from None
    except UnicodeError as exc:          # e.g. a lone surrogate in a str
        raise URDFSyntaxError(f"not valid Unicode text: {exc.reason}", file=file, line=safe_line(parser)) from None
    return root, lines, namespaces


def safe_line(parser) -> int | None:
    try:
        return int(parser.parser.CurrentLineNumber)
    except Exception:  # noqa: BLE001 - the expat parser may be gone
        return None


def check_xacro_elements(root, namespaces, ctx: ParseContext) -> None:
    xacro_uris = {uri for prefix, uri, _ in namespaces if prefix == "xacro" or is_xacro_namespace(uri)}
    for el in root.iter():
        tag = el.tag
        if tag.startswith("{"):
            uri, _, local = tag[1:].partition("}")
            if uri in xacro_uris or is_xacro_namespace(uri):
                raise ctx.error("a xacro element: this is a xacro file, not a URDF: run xacro first",
                                None, element=f"xacro:{local}", name=el.get("name"), line=ctx.line(el), kind=URDFXacroError)
        for key in el.attrib:
            if key.startswith("{"):
                uri, _, local = key[1:].partition("}")
                if uri in xacro_uris or is_xacro_namespace(uri):
                    raise ctx.error(f"attribute xacro:{local} is xacro: run xacro first", el,
                                    element=local_name(tag), name=el.get("name"), kind=URDFXacroError)


def check_xacro_attributes(root, ctx: ParseContext) -> None:
    for el in root.iter():
        for key, value in el.attrib.items():
            if "${" in value or "$(" in value:
                owner, owner_name = el.tag, el.get("name")
                raise ctx.error(f"{local_name(key)}={value!r} holds a xacro expression: run xacro first",
                                el, element=owner, name=owner_name, kind=URDFXacroError)


def local_name(tag: str) -> str:
    return tag.rpartition("}")[2] if tag.startswith("{") else tag


def strip_default_namespace(root, namespaces) -> None:
    """``<robot xmlns="...">``: urdfdom ignores namespaces, so the default one is dropped."""
    defaults = {uri for prefix, uri, _ in namespaces if prefix == "" and not is_xacro_namespace(uri)}
    if not defaults:
        return
    for el in root.iter():
        if el.tag.startswith("{"):
            uri, _, local = el.tag[1:].partition("}")
            if uri in defaults:
                el.tag = local
