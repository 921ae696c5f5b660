"""Names and messages in Markdown render as text, never as markup: checked by rendering with markdown-it-py (the
CommonMark parser Sphinx's MyST uses; raw HTML allowed, as GitHub renders it, plus tables)."""

from __future__ import annotations

import html
import re
from html.parser import HTMLParser

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from phasescrew._markdown import md_cell, md_code, md_text, visible

markdown_it = pytest.importorskip("markdown_it")
RENDER = markdown_it.MarkdownIt("commonmark").enable("table")

HOSTILE = ["<img src=x onerror=alert(1)>", "a\n## INJECTED", "`tick`", "``", "a|b", "[x](javascript:1)",
           "![i](http://e/p.png)", "*em* _u_ ~~s~~", "\\", "&lt;", "<!-- c -->", "line\r\nbreak\tx\x1b[31m", " ",
           "", "joint_1_a", "#", "> quote", "- item", "1. one"]
TEXT = st.text(st.characters(codec="utf-8"), max_size=40) | st.sampled_from(HOSTILE)


class _Tags(HTMLParser):
    def __init__(self):
        super().__init__()
        self.tags, self.code, self.text = [], [], []
        self._in_code = 0

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        self._in_code += tag == "code"
        if tag == "code":
            self.code.append("")

    def handle_endtag(self, tag):
        self._in_code -= tag == "code"

    def handle_data(self, data):
        self.text.append(data)
        if self._in_code:
            self.code[-1] += data


def _parse(markdown: str) -> _Tags:
    p = _Tags()
    p.feed(RENDER.render(markdown))
    p.close()
    return p


@settings(max_examples=300)
@given(TEXT)
def test_a_name_as_a_code_span_renders_as_exactly_that_name_on_one_line(name):
    p = _parse(f"joint {md_code(name)} here")
    assert p.tags == ["p", "code"]
    assert p.code == [visible(name) or '""']                  # the empty name, quoted: no code span is empty
    assert "\n" not in md_code(name)


@settings(max_examples=300)
@given(st.lists(TEXT, max_size=4))
def test_a_message_renders_as_text_and_code_spans_only(words):
    message = " ".join(words)
    p = _parse(f"- {md_text(message)}")
    assert set(p.tags) <= {"ul", "li", "code"}
    assert "\n" not in md_text(message)


@settings(max_examples=200)
@given(TEXT, TEXT)
def test_a_table_cell_stays_one_cell(a, b):
    table = "| a | b |\n|---|---|\n" + f"| {md_cell(md_code(a))} | {md_cell(md_text(b))} |\n"
    rendered = RENDER.render(table)
    assert rendered.count("<td>") == 2, rendered
    p = _parse(table)
    assert p.code[0] == (visible(a) or '""')
    assert set(p.tags) <= {"table", "thead", "tbody", "tr", "th", "td", "code"}


def test_plain_text_reads_the_same_once_rendered():
    message = "link <img src=x> of joint_1 [j2] & #3 has no `<inertial>`; 5 * 2"
    p = _parse(md_text(message))
    assert html.unescape("".join(p.text)).strip() == message.replace("`", "")     # the code span's text, as code
    assert re.search(r"dM_dq", md_text("dM_dq and gravity_torque"))
    assert "\\_" not in md_text("dM_dq")
