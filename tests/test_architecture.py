"""The layering of the package: who may import whom, no import cycle, modules small enough to read.

The import graph is read from the source (every ``import`` statement,
function-level ones included; imports under ``if TYPE_CHECKING:`` are not
edges). Layers, bottom to top, each importing only the ones below it:

    base (errors, _io, _version, _workers, schemas) < algebra < model < engine < reference
    < harness, paper (never each other) < peers, bench, testing < conformance < cli < the package itself
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "phasescrew"

#: Layer of each top-level module or subpackage of phasescrew.
LAYER = {
    "errors": 0, "_io": 0, "_version": 0, "schemas": 0,
    "_workers": 0.5,                    # base, above errors (its exceptions are PhasescrewErrors)
    "algebra": 1, "model": 2, "engine": 3, "reference": 4,
    "harness": 5, "paper": 5,
    "peers": 6, "bench": 6, "testing": 6, "corpus": 6,
    "conformance": 7,
    "cli": 8, "__main__": 9, "__init__": 9,
}
#: Pairs of the same layer that must not import each other.
SEPARATE = {frozenset(("harness", "paper"))}
MAX_LINES = 650


def _modules() -> dict[str, Path]:
    out = {}
    for path in SRC.rglob("*.py"):
        rel = path.relative_to(SRC).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(["phasescrew", *parts])] = path
    return out


MODULES = _modules()


def _is_type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _imports(name: str, path: Path) -> set[str]:
    """Every phasescrew module ``name`` imports (resolved to modules that exist)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()

    def visit(node):
        if isinstance(node, ast.If) and _is_type_checking(node):
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("phasescrew"):
                    found.add(alias.name)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if mod.startswith("phasescrew"):
                for alias in node.names:
                    sub = f"{mod}.{alias.name}"
                    found.add(sub if sub in MODULES else mod)
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(tree)
    return {m for m in found if m in MODULES and m != name}


GRAPH = {name: _imports(name, path) for name, path in MODULES.items()}


def _top(name: str) -> str:
    parts = name.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def test_every_module_has_a_layer():
    unknown = sorted({_top(m) for m in MODULES} - set(LAYER))
    assert not unknown, f"modules without a layer in this test: {unknown}"


def test_at_least_four_subpackages():
    subpackages = {p.parent.name for p in SRC.glob("*/__init__.py")}
    assert len(subpackages) >= 4, subpackages


@pytest.mark.parametrize("name", sorted(MODULES))
def test_imports_only_layers_below(name):
    here = _top(name)
    bad = []
    for dep in GRAPH[name]:
        there = _top(dep)
        if there == here:
            continue
        if LAYER[there] > LAYER[here] or (LAYER[there] == LAYER[here] and here != there):
            bad.append(dep)
        if frozenset((here, there)) in SEPARATE:
            bad.append(dep)
    assert not bad, f"{name} ({here}, layer {LAYER[here]}) imports {sorted(set(bad))} from a layer not below it"


def test_no_import_cycle():
    state: dict[str, int] = {}
    stack: list[str] = []

    def dfs(node):
        state[node] = 1
        stack.append(node)
        for dep in sorted(GRAPH[node]):
            if state.get(dep) == 1:
                cycle = stack[stack.index(dep):] + [dep]
                raise AssertionError("import cycle: " + " -> ".join(cycle))
            if dep not in state:
                dfs(dep)
        stack.pop()
        state[node] = 2

    for name in sorted(GRAPH):
        if name not in state:
            dfs(name)


@pytest.mark.parametrize("name", sorted(MODULES))
def test_module_is_small_enough_to_read(name):
    lines = len(MODULES[name].read_text().splitlines())
    assert lines <= MAX_LINES, f"{name}: {lines} lines (at most {MAX_LINES})"


def _external(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
            names.add(node.module.split(".")[0])
    return names


def test_the_engine_never_imports_pinocchio():
    for name, path in MODULES.items():
        if _top(name) in ("engine", "model", "algebra", "errors", "_io"):
            assert "pinocchio" not in _external(path), f"{name} imports pinocchio"
