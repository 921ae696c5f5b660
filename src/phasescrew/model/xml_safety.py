"""XML safety of the URDF parser: defused parsing, a cap on elements, xacro refused, namespaces as urdfdom reads them.

See :mod:`.urdf` ("Safety", "xacro"): :func:`parse_xml` forbids DTDs,
entities and external references (refused when the parser meets them),
counts elements (:data:`MAX_ELEMENTS`) and records each element's line.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from xml.etree import ElementTree as ET

from defusedxml import DefusedXmlException
from defusedxml.ElementTree import DefusedXMLParser

from ..errors import URDFError, URDFSyntaxError, URDFUnsafeError, URDFXacroError
from .parse_context import ParseContext

__all__ = ["MAX_ELEMENTS", "XACRO_NS", "UNDECLARED_NS", "ParsedXML", "is_xacro_namespace", "parse_xml", "safe_line", "check_xacro_elements",
           "check_xacro_attributes", "local_name", "strip_default_namespace"]


MAX_ELEMENTS = 2_000_000


#: the namespace URIs xacro files use in the wild (any URI containing "xacro" counts)
XACRO_NS = ("http://www.ros.org/wiki/xacro", "http://ros.org/wiki/xacro", "http://wiki.ros.org/xacro")


def is_xacro_namespace(uri: str) -> bool:
    """True for a namespace URI of xacro (``http://www.ros.org/wiki/xacro`` and its variants)."""
    return "xacro" in uri.lower()


#: the namespace URI an undeclared prefix ``p`` is bound to while parsing (the names are then plain ``p:local``)
UNDECLARED_NS = "urn:phasescrew:undeclared-prefix:"
_MARKUP_NOISE = re.compile(r"<!--.*?-->|<!\[CDATA\[.*?\]\]>|<\?.*?\?>", re.S)
_QNAME_TAG = re.compile(r"</?([A-Za-z_][\w.-]*):[A-Za-z_]")
_START_TAG = re.compile(r"<[A-Za-z_][^<>]*>")
_QNAME_ATTR = re.compile(r"\s([A-Za-z_][\w.-]*):[A-Za-z_][\w.-]*\s*=")
_ROOT_TAG = re.compile(r"\A\ufeff?(?:\s+|<\?.*?\?>|<!--.*?-->)*<([^\s/>]+)", re.S)
_DECLARED = re.compile(r"\bxmlns:([\w.-]+)\s*=")


@dataclass(frozen=True)
class ParsedXML:
    """What :func:`parse_xml` read: the root element, each element's line, the namespace declarations
    ``(prefix, uri, line)`` and the undeclared prefixes ``(prefix, first line)`` read as plain names."""

    root: ET.Element
    lines: dict[int, int]
    namespaces: list[tuple[str, str, int]]
    undeclared: list[tuple[str, int | None]] = field(default_factory=list)


def parse_xml(text: str, file: str | None) -> ParsedXML:
    """Parse with DTDs/entities forbidden; undeclared namespace prefixes read as plain names (urdfdom's tinyxml2
    knows no namespaces: ``<limit drake:acceleration="2">`` is a ``<limit>`` with an attribute named
    ``drake:acceleration``).

    A document whose parse fails on an unbound prefix is parsed once more with each prefix its markup uses
    (and its root element does not declare) declared on the root element as ``urn:phasescrew:undeclared-prefix:P``,
    on the root's own line (the line numbers stay those of the file); the names in those namespaces are then
    renamed back to ``P:local``. An undeclared ``xacro:`` prefix is a xacro file (:class:`URDFXacroError`).
    """
    if not text.strip():
        raise URDFSyntaxError("empty input: no URDF to read", file=file)
    text = _declaration_after_space(text)
    try:
        return _parse(text, file)
    except _UnboundPrefix as unbound:
        prefixes = _used_prefixes(text)
        root_tag = _ROOT_TAG.match(text)
        if not prefixes or root_tag is None:
            raise unbound.error from None
        declared = set(_DECLARED.findall(text[root_tag.end():text.find(">", root_tag.end()) + 1]))
        inject = sorted(prefixes - declared - {"xml", "xmlns"})
        decls = "".join(f' xmlns:{p}="{UNDECLARED_NS}{p}"' for p in inject)
        try:
            parsed = _parse(text[:root_tag.end()] + decls + text[root_tag.end():], file)
        except _UnboundPrefix:
            raise unbound.error from None
    parsed = _plain_names(parsed)
    xacro = [(prefix, line) for prefix, line in parsed.undeclared if prefix.lower() == "xacro"]
    if xacro:
        raise URDFXacroError("this is a xacro file (an undeclared xacro: prefix), not a URDF: run xacro first",
                             file=file, line=xacro[0][1])
    return parsed


_LATE_DECLARATION = re.compile(r"\A(\s+)(<\?xml\s[^>]*\?>)")


def _declaration_after_space(text: str) -> str:
    """An XML declaration after leading whitespace (which expat refuses, tinyxml2 reads) blanked out, its line
    breaks kept: the lines stay the file's."""
    m = _LATE_DECLARATION.match(text)
    if m is None:
        return text
    blank = "".join(c if c == "\n" else " " for c in m.group(2))
    return text[:m.start(2)] + blank + text[m.end(2):]


class _UnboundPrefix(Exception):
    def __init__(self, error: URDFError) -> None:
        super().__init__(str(error))
        self.error = error


def _used_prefixes(text: str) -> set[str]:
    """The prefixes of the qualified element and attribute names in the markup (comments, CDATA, PIs aside)."""
    markup = _MARKUP_NOISE.sub(" ", text)
    out = set(_QNAME_TAG.findall(markup))
    for tag in _START_TAG.findall(markup):
        out.update(_QNAME_ATTR.findall(tag))
    return out


def _plain_names(parsed: ParsedXML) -> ParsedXML:
    """Elements and attributes in an :data:`UNDECLARED_NS` namespace renamed ``prefix:local`` (urdfdom's names)."""
    first: dict[str, int | None] = {}

    def plain(name: str, line: int | None) -> str:
        if not name.startswith("{" + UNDECLARED_NS):
            return name
        prefix, _, local = name[len(UNDECLARED_NS) + 1:].partition("}")
        first.setdefault(prefix, line)
        return f"{prefix}:{local}"

    for el in parsed.root.iter():
        line = parsed.lines.get(id(el))
        el.tag = plain(el.tag, line)
        if any(key.startswith("{" + UNDECLARED_NS) for key in el.attrib):
            el.attrib = {plain(key, line): value for key, value in el.attrib.items()}
    kept = [ns for ns in parsed.namespaces if not ns[1].startswith(UNDECLARED_NS)]
    undeclared = sorted(first.items(), key=lambda item: (item[1] or 0, item[0]))
    return ParsedXML(parsed.root, parsed.lines, kept, undeclared)


def _parse(text: str, file: str | None) -> ParsedXML:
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
            raise _UnboundPrefix(URDFSyntaxError(f"not well-formed XML: {msg}", file=file, line=line)) from None
        if "no element found" in msg or "unclosed token" in msg:
            msg += " (is the file truncated?)"
        raise URDFSyntaxError(f"not well-formed XML: {msg}", file=file, line=line) from None
    except UnicodeError as exc:          # e.g. a lone surrogate in a str
        reason = exc.reason if isinstance(exc, (UnicodeDecodeError, UnicodeEncodeError, UnicodeTranslateError)) \
            else str(exc)
        raise URDFSyntaxError(f"not valid Unicode text: {reason}", file=file, line=safe_line(parser)) from None
    return ParsedXML(root, lines, namespaces)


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
