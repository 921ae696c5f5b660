"""Reading a URDF source: a path, bytes or text, under the size cap, decoded to text.

:func:`read_source` returns the text and the file name; every failure is a
:class:`~phasescrew.errors.URDFError` (:class:`~phasescrew.errors.URDFReadError` for a
file that cannot be read, :class:`~phasescrew.errors.URDFUnsafeError` over
:data:`MAX_BYTES`, :class:`~phasescrew.errors.URDFSyntaxError` for bytes that are
not text: see :func:`decode`). A ``str`` is text already: its XML
declaration, if any, is not used (as ``ElementTree.fromstring`` does).
"""

from __future__ import annotations

import codecs
import os
import re
from pathlib import Path

from ..errors import InvalidTypeError, URDFReadError, URDFSyntaxError, URDFUnsafeError

__all__ = ["MAX_BYTES", "read_source", "decode"]

MAX_BYTES = 64 * 1024 * 1024
_ENCODING_DECL = re.compile(rb"""^\s*<\?xml[^>]*\bencoding\s*=\s*["']([A-Za-z0-9._-]+)["']""")
_ENCODING_DECL_TEXT = re.compile(_ENCODING_DECL.pattern.decode("ascii"))
#: byte-order marks (UTF-32 before UTF-16: FF FE 00 00 starts with FF FE) and the codec each selects
_BOMS = ((codecs.BOM_UTF32_LE, "utf-32"), (codecs.BOM_UTF32_BE, "utf-32"), (codecs.BOM_UTF16_LE, "utf-16"),
         (codecs.BOM_UTF16_BE, "utf-16"), (codecs.BOM_UTF8, "utf-8-sig"))
#: Python's own text codecs that are transformations, not character sets
_NOT_CHARSETS = frozenset({"idna", "punycode", "raw-unicode-escape", "unicode-escape", "undefined"})
_ASCII = bytes(range(0x20, 0x7F)) + b"\t\n\r"      # what an XML declaration is written in


def decode(data: bytes, file: str | None) -> str:
    """The text of a URDF file: UTF-8/16/32 by its byte-order mark, else the declared encoding, else UTF-8.

    Every failure is a :class:`~phasescrew.errors.URDFSyntaxError`: an encoding
    Python does not know, one that is not a character set (``rot13``,
    ``base64``, ``zlib``, ``idna``, ``unicode_escape``, ...), one that does
    not read the ASCII declaration as ASCII (UTF-16 or UTF-7 declared without
    a byte-order mark, EBCDIC), a declaration that contradicts the
    byte-order mark, and bytes that are not valid text in the encoding.
    """
    bom = next((enc for mark, enc in _BOMS if data.startswith(mark)), None)
    m = _ENCODING_DECL.match(data[:200])
    declared = m.group(1).decode("ascii") if m and bom is None else None
    encoding = bom or declared or "utf-8"
    try:
        info = codecs.lookup(encoding)
    except LookupError:
        raise URDFSyntaxError(f"unknown encoding {encoding!r} in the XML declaration", file=file, line=1) from None
    if not getattr(info, "_is_text_encoding", True) or info.name in _NOT_CHARSETS:
        raise URDFSyntaxError(f"encoding {encoding!r} in the XML declaration is not a character set", file=file, line=1)
    if declared and not _reads_ascii(info):
        raise URDFSyntaxError(f"encoding {encoding!r} in the XML declaration does not read the declaration's own "
                              "ASCII as ASCII (UTF-16/32 without a byte-order mark, UTF-7, EBCDIC?)", file=file, line=1)
    try:
        text = data.decode(encoding)
    except UnicodeDecodeError as exc:
        line = data[:exc.start].count(b"\n") + 1
        raise URDFSyntaxError(f"not valid {encoding} text (byte {exc.start})", file=file, line=line) from None
    except Exception as exc:  # noqa: BLE001 - any other failure of a codec is undecodable input
        raise URDFSyntaxError(f"cannot decode as {encoding}: {type(exc).__name__}: {exc}", file=file, line=1) from None
    inner = _ENCODING_DECL_TEXT.match(text[:200]) if bom else None
    if inner and bom and not _same_family(inner.group(1), bom):
        raise URDFSyntaxError(f"the byte-order mark says {bom.removesuffix('-sig').upper()} but the XML declaration "
                              f"says encoding={inner.group(1)!r}", file=file, line=1)
    return text


def _reads_ascii(info) -> bool:
    try:
        return info.decode(_ASCII)[0] == _ASCII.decode("ascii")
    except Exception:  # noqa: BLE001 - a codec that cannot even read ASCII
        return False


def _same_family(declared: str, bom: str) -> bool:
    try:
        return codecs.lookup(declared).name.startswith(bom.removesuffix("-sig"))
    except LookupError:
        return False


def _not_a_file(path: Path) -> str:
    """What an existing path that is not a regular file is (never opened: a FIFO would block)."""
    import stat
    try:
        mode = path.stat().st_mode
    except OSError as exc:
        return f"cannot read: {exc.strerror or exc}"
    if stat.S_ISDIR(mode):
        return "a directory, not a file"
    kind = ("a named pipe (FIFO)" if stat.S_ISFIFO(mode) else "a character device" if stat.S_ISCHR(mode)
            else "a block device" if stat.S_ISBLK(mode) else "a socket" if stat.S_ISSOCK(mode) else "not a regular file")
    return f"{kind}, not a regular file: refused unread"


def read_source(source) -> tuple[str, str | None]:
    """Return (text, file name or None).

    A ``str`` holding ``<`` or a line break is URDF text, any other ``str``
    or ``os.PathLike`` a path; ``bytes`` are the file's content.
    """
    if isinstance(source, (bytes, bytearray, memoryview)):
        data = bytes(source)
        if len(data) > MAX_BYTES:
            raise URDFUnsafeError(f"input is {len(data)} bytes, over the {MAX_BYTES}-byte cap")
        return decode(data, None), None
    if isinstance(source, str) and ("<" in source or "\n" in source or not source.strip()):
        if len(source) > MAX_BYTES:
            raise URDFUnsafeError(f"input is {len(source)} characters, over the {MAX_BYTES}-byte cap")
        return source, None
    if isinstance(source, (str, os.PathLike)):
        path = Path(source)
        try:
            is_file, exists = path.is_file(), path.exists()
            size = path.stat().st_size if is_file else 0
        except (OSError, ValueError) as exc:     # name too long, embedded NUL, ...
            raise URDFReadError(f"cannot read: {getattr(exc, 'strerror', None) or exc}", file=str(path)) from None
        if not is_file:
            raise URDFReadError(_not_a_file(path) if exists else "no such URDF file", file=str(path))
        if size > MAX_BYTES:
            raise URDFUnsafeError(f"file is {size} bytes, over the {MAX_BYTES}-byte cap", file=str(path))
        try:
            with open(path, "rb") as f:
                data = f.read(MAX_BYTES + 1)
        except OSError as exc:
            reason = getattr(exc, "strerror", None) or str(exc)
            raise URDFReadError(f"cannot read: {reason}", file=str(path)) from None
        if len(data) > MAX_BYTES:        # grew since stat
            raise URDFUnsafeError(f"file is over the {MAX_BYTES}-byte cap", file=str(path))
        return decode(data, str(path)), str(path)
    raise InvalidTypeError(f"URDF source must be a path or URDF text, not {type(source).__name__}")
