"""Every ```python block of README.md and docs/*.md runs as written (a snippet runner).

The blocks of one page run in order in one namespace, in a fresh temporary folder that is also on
``sys.path``. A block whose first line is ``# file: NAME.py`` is also written to that file (later blocks, and
the page's console examples, import it). After each block, the ``test_*`` functions it defined are called, so
a page's pytest example is run too. Blocks not meant to run are fenced ```text or ```console. Pages are found
by globbing, so a page added to docs/ is checked without touching this file.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md"] + sorted((ROOT / "docs").glob("*.md"))
FENCE = re.compile(r"^(?P<fence>`{3,}|~{3,})(?P<info>[^\n`]*)$")
FILE = re.compile(r"^# file: (?P<name>[\w.]+\.py)\s*$")


def code_blocks(text: str) -> list[tuple[str, int, str]]:
    """``(language, first line number, code)`` of every fenced block of a Markdown text (CommonMark fences)."""
    blocks, lines, i = [], text.splitlines(), 0
    while i < len(lines):
        m = FENCE.match(lines[i].strip()) if not lines[i].startswith("    ") else None
        if not m:
            i += 1
            continue
        fence, info = m.group("fence"), m.group("info").strip()
        body, j = [], i + 1
        while j < len(lines) and not (lines[j].strip().startswith(fence[0] * len(fence))
                                      and lines[j].strip().strip(fence[0]) == ""):
            body.append(lines[j])
            j += 1
        blocks.append((info.split()[0] if info else "", i + 1, "\n".join(body) + "\n"))
        i = j + 1
    return blocks


def test_the_block_parser_finds_languages_and_bodies():
    text = "intro\n```python\nx = 1\n```\n\n````text\n```python\nnot a block\n```\n````\n```\nbare\n```\n"
    assert code_blocks(text) == [("python", 2, "x = 1\n"), ("text", 6, "```python\nnot a block\n```\n"),
                                 ("", 11, "bare\n")]


def test_the_pages_exist_and_hold_python_examples():
    assert (ROOT / "README.md").is_file()
    assert len(PAGES) > 10
    assert sum(lang == "python" for page in PAGES for lang, _, _ in code_blocks(page.read_text("utf-8"))) >= 5


@pytest.mark.parametrize("page", PAGES, ids=[str(p.relative_to(ROOT)) for p in PAGES])
def test_every_python_block_runs(page, tmp_path, monkeypatch):
    blocks = [(line, code) for lang, line, code in code_blocks(page.read_text(encoding="utf-8")) if lang == "python"]
    if not blocks:
        pytest.skip(f"{page.name}: no python block")
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    before = set(sys.modules)
    namespace: dict = {"__name__": f"snippets_of_{page.stem.replace('-', '_')}"}
    try:
        for line, code in blocks:
            first = code.splitlines()[0] if code.strip() else ""
            m = FILE.match(first)
            if m:
                (tmp_path / m.group("name")).write_text(code, encoding="utf-8")
            known = set(namespace)
            try:
                exec(compile(code, f"{page.relative_to(ROOT)}:{line}", "exec"), namespace)
                for name in [n for n in namespace if n not in known and n.startswith("test_")]:
                    if callable(namespace[name]):
                        namespace[name]()
            except Exception as exc:
                raise AssertionError(f"{page.relative_to(ROOT)}, the python block at line {line} failed: "
                                     f"{type(exc).__name__}: {exc}") from exc
    finally:
        for name in set(sys.modules) - before:        # the page's own modules (my_dynamics, ...) go with it
            module = sys.modules.get(name)
            if module is not None and str(getattr(module, "__file__", "") or "").startswith(str(tmp_path)):
                del sys.modules[name]


# --------------------------------------------------------------------------- the landing page's facts

README = ROOT / "README.md"
LINK = re.compile(r"\[([^\]]*)\]\([^)]*\)")


def _between(text: str, tag: str) -> str:
    m = re.search(rf"<!-- {tag}:[^\n]*-->\n(?P<body>.*?)<!-- /{tag} -->", text, re.S)
    assert m, f"README.md has no <!-- {tag}: ... --> section"
    return m.group("body")


def test_readme_is_a_landing_page_under_15_kB():
    assert len(README.read_bytes()) < 15_000


def test_readme_quick_start_holds_exactly_the_two_commands():
    text = README.read_text(encoding="utf-8")
    section = text.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    (lang, _, code), *_ = code_blocks(section)
    assert lang == "bash"
    assert code.splitlines() == ['python -m pip install -e . && phasescrew validate',
                                 'python -m pip install -e ".[test,peers,dask]" && python -m pytest -q']


def test_readme_conformance_rows_are_the_committed_matrix():
    committed = (ROOT / "reports" / "conformance" / "conformance.md").read_text(encoding="utf-8")
    rows = {LINK.sub(r"\1", line) for line in committed.splitlines() if line.startswith("|")}
    quoted = [line for line in _between(README.read_text(encoding="utf-8"), "tour-table").splitlines() if line]
    assert len(quoted) == 5
    assert [line for line in quoted if line not in rows] == []


def test_readme_diagnosis_sentence_is_the_committed_one():
    import json
    doc = json.loads((ROOT / "reports" / "conformance" / "conformance.json").read_text(encoding="utf-8"))
    row = next(r for r in doc["rows"] if (r["peer"], r["robot"], r["quantity"]) == ("pybullet", "xarm7", "mass_matrix"))
    quoted = _between(README.read_text(encoding="utf-8"), "tour-diagnosis").strip().removeprefix("> ")
    assert quoted == row["diagnosis"][0]["evidence"]


def test_readme_picture_and_links_exist():
    text = README.read_text(encoding="utf-8")
    targets = re.findall(r"\]\(([^)#]+)\)", text)
    local = [t for t in targets if "://" not in t]
    assert any(t.endswith(".png") for t in local)
    assert [t for t in local if not (ROOT / t).exists()] == []


def test_the_docs_matrix_generated_from_the_json_is_the_committed_markdown_matrix():
    sys.path.insert(0, str(ROOT / "docs" / "_ext"))
    try:
        import phasescrew_reports
    finally:
        sys.path.remove(str(ROOT / "docs" / "_ext"))
    generated = phasescrew_reports.fragments(ROOT)["conformance_matrix.md"]
    committed = (ROOT / "reports" / "conformance" / "conformance.md").read_text(encoding="utf-8")
    rows = [LINK.sub(r"\1", line) for line in committed.splitlines() if line.startswith("| `")]
    assert [line for line in generated.splitlines() if line.startswith("| `")] == rows


class _Ref(dict):
    """A stand-in for Sphinx's pending_xref node: its attributes and its ``source``."""

    source = "src/phasescrew/harness/validate.py:docstring of phasescrew.compare.validate.validate"


def _refs_extension():
    sys.path.insert(0, str(ROOT / "docs" / "_ext"))
    try:
        import phasescrew_refs
    finally:
        sys.path.remove(str(ROOT / "docs" / "_ext"))
    return phasescrew_refs


@pytest.mark.parametrize(("target", "exists"), [
    ("phasescrew.compare.isolate", True),                  # a module the API pages do not document
    ("isolate", True),                                     # relative to the docstring's own package
    ("phasescrew.model.record.Chain.home_screws", True),     # a dataclass field
    ("phasescrew.harness.comparison", False),              # a module that was renamed away
    ("phasescrew.engine.no_such_function", False),
])
def test_a_reference_to_an_existing_object_renders_and_a_dead_one_stays_a_warning(target, exists):
    contnode = object()
    node = _Ref(refdomain="py", reftarget=target, **{"py:module": "phasescrew"})
    got = _refs_extension()._missing_reference(None, None, node, contnode)
    assert (got is contnode) == exists
