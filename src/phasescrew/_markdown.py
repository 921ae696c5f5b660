"""Names and messages in Markdown (reports, ``index.md``, ``conformance.md``, the GitHub job summary) and in the
terminal's tables, shown as they are and never as markup.

A name (of a robot, a joint, a link, a quantity, a file) comes from a URDF or a command line and may hold
anything: ``<img src=x onerror=...>``, a newline followed by ``## heading`` (``&#10;`` in the XML), backticks,
pipes. A message (an implementation's exception, a loader warning, a diagnosis sentence) may quote such names.
GitHub renders Markdown with raw HTML allowed, so both are escaped:

* :func:`md_code` -- a name as an inline code span: CommonMark shows a code span's content literally (no HTML,
  no emphasis, no links); the fence is one backtick longer than any run inside, and control characters
  (newlines) are shown as their escapes (:func:`visible`), so that the span stays on its line;
* :func:`md_text` -- a message: its own code spans (text between backticks) become :func:`md_code` spans; the
  rest has its white space collapsed to single spaces, ``& < >`` as HTML entities, and what opens a
  Markdown construct backslash-escaped: ``\\ ` * ~``, ``_`` at a word's edge, the ``](`` of a link and the
  ``![`` of an image, the ``]:`` of a link definition, a list marker or a heading's ``#`` at the start (brackets alone stay: ``M[j1, j2]``);
* :func:`md_cell` -- a table cell: ``|`` as ``\\|`` (GitHub's tables split on a bare pipe, even inside a code
  span, and honour the escape there too).

The terminal table uses :func:`visible` alone: a newline in a name never splits a row.
"""

from __future__ import annotations

import re

__all__ = ["visible", "md_code", "md_text", "md_cell"]

_CONTROL = re.compile(r"[\x00-\x1f\x7f-\x9f\u2028\u2029]")
_NAMED = {"\n": "\\n", "\r": "\\r", "\t": "\\t"}
_SPAN = re.compile(r"`([^`\n]*)`")
_PUNCT = re.compile(r"([\\`*~])")
_LINK = re.compile(r"(!)\[|\](?=[(\[:])")          # an image's "![", a link's "](" or "][", a definition's "]:"
_EDGE_UNDERSCORE = re.compile(r"(?<![A-Za-z0-9])_|_(?![A-Za-z0-9])")
_LEADING = re.compile(r"^(\s*)(?:([-+#])(?=[\s\-#]|$)|(\d{1,9})([.)])(?=\s|$))")


def visible(text) -> str:
    """``text`` with every control character as its escape (``\\n``, ``\\t``, ``\\x1b``): one line, as it is."""
    return _CONTROL.sub(lambda m: _NAMED.get(m.group(), repr(m.group())[1:-1]), str(text))


def md_code(text) -> str:
    """``text`` as a Markdown inline code span that shows exactly it (control characters as escapes)."""
    t = visible(text)
    if not t:
        return '`""`'                                   # a code span cannot be empty: the empty name, quoted
    runs = [len(r) for r in re.findall(r"`+", t)]
    fence = "`" * (max(runs, default=0) + 1)
    if t.strip(" ") and (t[0] in "` " or t[-1] in "` "):
        t = f" {t} "                                    # CommonMark strips one space on each side
    return f"{fence}{t}{fence}"


def _plain(text: str) -> str:
    t = _CONTROL.sub(" ", text)
    t = t.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
    t = _PUNCT.sub(r"\\\1", t)
    t = _LINK.sub(lambda m: "!\\[" if m.group(1) else "\\]", t)
    t = _EDGE_UNDERSCORE.sub(r"\\_", t)
    return _LEADING.sub(_unlisted, t)             # a list marker or a rule at the start: text


def _unlisted(m: re.Match) -> str:
    if m.group(2):
        return f"{m.group(1)}\\{m.group(2)}"
    return f"{m.group(1)}{m.group(3)}\\{m.group(4)}"


def md_text(text) -> str:
    """A message in Markdown: its code spans kept as code (:func:`md_code`), the rest escaped; one line."""
    text = " ".join(_CONTROL.sub(" ", str(text)).split())
    out, at = [], 0
    for m in _SPAN.finditer(text):
        out.append(_plain(text[at:m.start()]))
        out.append(md_code(m.group(1)))
        at = m.end()
    out.append(_plain(text[at:]))
    return "".join(out)


def md_cell(text) -> str:
    """A table cell: Markdown text with ``|`` escaped (and on one line)."""
    return str(text).replace("\n", " ").replace("|", "\\|")
