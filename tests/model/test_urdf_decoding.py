"""Bytes to text (phasescrew.model._source) and text to numbers: every failure a URDFError.

Files are bytes: an XML declaration naming a codec that is unknown, not a
character set or not ASCII-compatible, a byte-order mark the declaration
contradicts, bytes that are not text in the encoding: each is a
URDFSyntaxError at line 1 (or the line of the bad byte) naming the file.
Inside numbers only ASCII whitespace separates: a non-ASCII space is a
URDFValueError that says which one.
"""

from __future__ import annotations

import codecs
import warnings

import pytest

import phasescrew as ps
from phasescrew.errors import URDFSyntaxError, URDFValueError

from urdf_texts import BASE, j2_sub, line_of


def declared(encoding: str) -> str:
    return f'<?xml version="1.0" encoding="{encoding}"?>\n' + BASE


def _load_file(tmp_path, data: bytes):
    path = tmp_path / "coded.urdf"
    path.write_bytes(data)
    with warnings.catch_warnings():
        warnings.simplefilter("error")             # no DeprecationWarning of a codec, no numpy warning
        return path, ps.load_urdf(path)


@pytest.mark.parametrize(('encoding', 'fragment'), [
    ("rot13", "not a character set"), ("rot_13", "not a character set"), ("base64", "not a character set"),
    ("hex", "not a character set"), ("zlib", "not a character set"), ("bz2", "not a character set"),
    ("uu", "not a character set"), ("quopri", "not a character set"), ("punycode", "not a character set"),
    ("idna", "not a character set"), ("undefined", "not a character set"),
    ("unicode_escape", "not a character set"), ("raw_unicode_escape", "not a character set"),
    ("no-such-codec", "unknown encoding"), ("mbcs", "unknown encoding"),
    ("utf-7", "ASCII as ASCII"), ("utf-16", "ASCII as ASCII"), ("utf-32-be", "ASCII as ASCII"),
    ("cp037", "ASCII as ASCII"),
])
def test_declared_codec_that_is_not_a_text_charset_is_a_syntax_error(tmp_path, encoding, fragment):
    with pytest.raises(URDFSyntaxError, match=fragment) as info:
        _load_file(tmp_path, declared(encoding).encode("ascii"))
    assert info.value.line == 1
    assert info.value.file.endswith("coded.urdf")
    assert encoding in str(info.value)
    assert "\n" not in str(info.value)
    with pytest.raises(URDFSyntaxError, match=fragment):          # the same for bytes in memory
        ps.load_urdf(declared(encoding).encode("ascii"))


@pytest.mark.parametrize("encoding", ["utf-8", "UTF8", "latin-1", "ascii", "cp1252", "koi8-r", "utf_8_sig"])
def test_declared_ascii_compatible_charsets_load(tmp_path, encoding):
    _, chain = _load_file(tmp_path, declared(encoding).encode(encoding))
    assert chain.joint_names == ("j1", "j2")


@pytest.mark.parametrize(('bom', 'body', 'decl'), [
    (codecs.BOM_UTF8, "utf-8", None), (codecs.BOM_UTF8, "utf-8", "utf-8"), (codecs.BOM_UTF8, "utf-8", "UTF8"),
    (codecs.BOM_UTF16_LE, "utf-16-le", None), (codecs.BOM_UTF16_BE, "utf-16-be", "utf-16"),
    (codecs.BOM_UTF16_LE, "utf-16-le", "UTF-16LE"), (codecs.BOM_UTF32_LE, "utf-32-le", None),
    (codecs.BOM_UTF32_BE, "utf-32-be", "utf-32"),
], ids=["u8", "u8-decl", "u8-alias", "u16le", "u16be-decl", "u16le-decl", "u32le", "u32be-decl"])
def test_byte_order_mark_that_agrees_loads(tmp_path, bom, body, decl):
    text = declared(decl) if decl else BASE
    _, chain = _load_file(tmp_path, bom + text.encode(body))
    assert chain.joint_names == ("j1", "j2")


@pytest.mark.parametrize(('bom', 'body', 'decl'), [
    (codecs.BOM_UTF8, "utf-8", "latin-1"), (codecs.BOM_UTF8, "utf-8", "utf-16"),
    (codecs.BOM_UTF16_LE, "utf-16-le", "utf-8"), (codecs.BOM_UTF16_BE, "utf-16-be", "latin-1"),
    (codecs.BOM_UTF32_LE, "utf-32-le", "utf-16"), (codecs.BOM_UTF16_LE, "utf-16-le", "no-such-codec"),
], ids=["u8-latin1", "u8-u16", "u16-u8", "u16-latin1", "u32-u16", "u16-unknown"])
def test_byte_order_mark_contradicted_by_the_declaration_is_a_syntax_error(tmp_path, bom, body, decl):
    with pytest.raises(URDFSyntaxError, match="byte-order mark says") as info:
        _load_file(tmp_path, bom + declared(decl).encode(body))
    assert info.value.line == 1
    assert decl in str(info.value)


@pytest.mark.parametrize(('data', 'fragment'), [
    (codecs.BOM_UTF16_LE + BASE.encode("utf-16-le")[:-1], "not valid utf-16"),       # odd length: truncated
    (codecs.BOM_UTF32_LE + BASE.encode("utf-32-le")[:-2], "not valid utf-32"),
    (codecs.BOM_UTF16_LE + BASE.encode("utf-8"), "not well-formed"),                  # a mark that lies
    (BASE.encode("utf-8").replace(b'name="l2"', b'name="l\xff2"'), "not valid utf-8"),
    (declared("ascii").encode("ascii").replace(b'name="l2"', b'name="l\xe92"'), "not valid ascii"),
])
def test_undecodable_bytes_are_a_syntax_error(tmp_path, data, fragment):
    with pytest.raises(URDFSyntaxError, match=fragment):
        _load_file(tmp_path, data)


def test_bad_byte_is_reported_at_its_line(tmp_path):
    data = BASE.encode("utf-8").replace(b'<link name="l2">', b'<link name="l\xc32">')
    with pytest.raises(URDFSyntaxError) as info:
        _load_file(tmp_path, data)
    assert info.value.line == line_of(BASE, '<link name="l2">')


def test_text_is_already_decoded_its_declaration_is_not_used():
    """A ``str`` holds characters, not bytes: like ElementTree.fromstring, its encoding declaration is moot."""
    assert ps.load_urdf(declared("rot13")).joint_names == ("j1", "j2")


NON_ASCII_SPACES = ["\u00a0", "\u3000", "\u2003", "\u0085", "\u2028", "\u1680", "\u202f", "\u205f"]


@pytest.mark.parametrize("space", NON_ASCII_SPACES, ids=[f"U+{ord(c):04X}" for c in NON_ASCII_SPACES])
@pytest.mark.parametrize("site", ["scalar", "vector-separator", "vector-edge"])
def test_non_ascii_space_in_a_number_is_an_error_that_names_it(space, site):
    if site == "scalar":
        text, name, marker = j2_sub('effort="1"', f'effort="{space}1"'), "j2", ('<limit lower="-1"', 2)
    elif site == "vector-separator":
        text, name, marker = j2_sub('xyz="0.2 0 0"', f'xyz="0.2{space}0 0"'), "j2", 'xyz="0.2'
    else:
        text, name, marker = j2_sub('xyz="0.2 0 0"', f'xyz="0.2 0 0{space}"'), "j2", 'xyz="0.2'
    with pytest.raises(URDFValueError) as info:
        ps.load_urdf(text)
    assert f"U+{ord(space):04X}" in str(info.value)
    assert "only ASCII spaces" in str(info.value)
    assert info.value.name == name
    assert info.value.line == line_of(text, *marker if isinstance(marker, tuple) else (marker,))


def test_ascii_whitespace_separates_numbers():
    text = j2_sub('xyz="0.2 0 0"', 'xyz=" 0.2\t0\n 0 "').replace('<mass value="1.0"/>', '<mass value=" 1.0\t"/>', 1)
    chain = ps.load_urdf(text)
    assert chain.joint_names == ("j1", "j2")
