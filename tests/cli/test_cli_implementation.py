"""``validate --implementation``: every way an implementation can fail is exit 2 and one line naming it.

Each case writes a small module into a fresh folder on ``sys.path``; the
expected cause is the one the module was written to have.
"""

from __future__ import annotations

import io
import itertools
import subprocess
import textwrap

import pytest

from phasescrew.cli import main

_names = itertools.count()

QUANTITY = "    def mass_matrix(self, chain, q):\n        return q\n"


def _run(*argv):
    out, err = io.StringIO(), io.StringIO()
    rc = main(list(argv), stdout=out, stderr=err)
    return rc, out.getvalue(), err.getvalue()


@pytest.fixture
def module(tmp_path, monkeypatch):
    """``module(source) -> name``: a fresh module of that source, importable by its name."""
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.chdir(tmp_path)

    def make(source: str) -> str:
        name = f"impl_case_{next(_names)}_{tmp_path.name[-12:].replace('-', '_')}"
        (tmp_path / f"{name}.py").write_text(textwrap.dedent(source))
        return name
    return make


def _fails_with_one_line(tmp_path, spec: str, *fragments: str, robots=("paper_2dof",), jobs: int = 1):
    out = tmp_path / "reports"
    rc, stdout, err = _run("validate", *robots, "--samples", "2", "--jobs", str(jobs), "--out", str(out),
                           "--implementation", spec)
    assert rc == 2, (stdout, err)
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("phasescrew: error: implementation "), err
    for fragment in fragments:
        assert fragment in lines[0], lines[0]
    assert not list(out.glob("*.json")) if out.exists() else True          # no report written


@pytest.mark.parametrize(("source", "fragments"), [
    ("raise RuntimeError('boom at import')\n", ["importing", "RuntimeError: boom at import"]),
    ("import sys\nsys.exit(3)\n", ["importing", "SystemExit: 3"]),
    ("raise SystemExit('bye')\n", ["SystemExit: bye"]),
    ("def f(:\n", ["SyntaxError"]),
    ("import no_such_dependency_xyz\n", ["ModuleNotFoundError", "no_such_dependency_xyz"]),
    ("x = 1\n", ["not an implementation"]),
    ("def __getattr__(name):\n    raise RuntimeError('lazy ' + name)\n", ["reading its functions failed", "lazy"]),
], ids=["raises", "sys-exit", "system-exit", "syntax-error", "missing-dependency", "no-functions", "getattr"])
def test_module_that_fails_or_is_no_implementation(tmp_path, module, source, fragments):
    name = module(source)
    _fails_with_one_line(tmp_path, name, f"'{name}'", *fragments)


@pytest.mark.parametrize(("cls", "fragments"), [
    ("class Impl:\n    def __init__(self, chain):\n        raise ValueError('bad robot')\n" + QUANTITY,
     ["constructing it with the chain failed", "paper_2dof", "ValueError: bad robot"]),
    ("class Impl:\n    def __init__(self, chain, extra):\n        pass\n" + QUANTITY,
     ["constructor needs arguments", "extra"]),
    ("class Impl:\n    def __init__(self, *, must):\n        pass\n" + QUANTITY, ["constructor needs arguments", "must"]),
    ("class Impl:\n    def __init__(self, chain):\n        import sys; sys.exit(4)\n" + QUANTITY, ["SystemExit: 4"]),
    ("class Impl:\n    pass\n", ["not an implementation"]),
], ids=["constructor-raises", "needs-arguments", "keyword-only", "constructor-exits", "empty"])
def test_class_that_cannot_be_constructed_or_used(tmp_path, module, cls, fragments):
    name = module(cls)
    _fails_with_one_line(tmp_path, f"{name}:Impl", f"{name}", "Impl", *fragments)


def test_instance_whose_property_raises(tmp_path, module):
    name = module("class C:\n    @property\n    def mass_matrix(self):\n        raise KeyError('gone')\nimpl = C()\n")
    _fails_with_one_line(tmp_path, f"{name}:impl", name, "reading its functions failed", "KeyError: 'gone'")


def test_prepare_that_raises(tmp_path, module):
    name = module("def prepare(chain):\n    raise OSError('no model file')\n"
                  "def mass_matrix(state, q):\n    return q\n")
    _fails_with_one_line(tmp_path, name, name, "prepare(chain) failed", "OSError: no model file")


def test_constructor_failure_in_a_worker_is_one_line_too(tmp_path, module):
    name = module("class Impl:\n    def __init__(self, chain):\n        raise ValueError('bad robot')\n" + QUANTITY)
    _fails_with_one_line(tmp_path, f"{name}:Impl", "ValueError: bad robot", robots=("paper_2dof", "paper_1dof"),
                         jobs=2)


@pytest.mark.parametrize(("spec", "fragment"), [
    ("..x", "not an absolute module name"), (".x", "not an absolute module name"),
    ("", "not an absolute module name"), (":", "not an absolute module name"),
    ("a..b", "not an absolute module name"), ("x y", "not an absolute module name"),
    ("1abc", "not an absolute module name"), ("no_such_module_qwerty", "no module named"),
    ("os:path", "not an implementation"), ("os:no_such_attribute", "has no attribute"),
    ("builtins:print", "not an implementation"),
], ids=["dotdot", "dot", "empty", "colon", "double-dot", "space", "digit", "missing", "os-path", "no-attr", "print"])
def test_bad_names(tmp_path, spec, fragment):
    _fails_with_one_line(tmp_path, spec, repr(spec), fragment)


def test_missing_nested_attribute(tmp_path, module):
    name = module("class Impl:\n" + QUANTITY)
    _fails_with_one_line(tmp_path, f"{name}:Impl.nope", "has no attribute", "Impl.nope")


def test_an_object_that_is_no_implementation_is_never_constructed(tmp_path, monkeypatch):
    """``subprocess:Popen`` has none of the functions: refused before anything could construct it."""
    def popen(*args, **kwargs):
        raise AssertionError("Popen constructed")
    monkeypatch.setattr(subprocess.Popen, "__init__", popen)
    _fails_with_one_line(tmp_path, "subprocess:Popen", "'subprocess:Popen'", "not an implementation")


def test_help_says_the_module_is_imported_and_run(capsys):
    rc, _, _ = _run("validate", "--help")              # argparse prints help to sys.stdout
    assert rc == 0
    text = " ".join(capsys.readouterr().out.split()).lower()
    assert "imports and runs the named python code" in text
    assert "only code you trust" in text
