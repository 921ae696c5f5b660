"""The layering of the package: who may import whom, no import cycle, modules small enough to read.

The import graph is read from the source (every ``import`` statement,
function-level ones included; imports under ``if TYPE_CHECKING:`` are not
edges). Layers, bottom to top, each importing only the ones below it:

    base (errors, _io, _version, _text, _markdown, schemas) < _proc < algebra < model < contract < engine < reference
    < report, paper (never each other; paper never imports diagnosis, compare or harness either) < diagnosis
    < compare < harness (re-exports only) < peers, bench, testing, corpus < conformance, reduce (never each
    other) < cli < the package itself

The table is printed by ``test_the_docs_layer_table_is_the_one_this_test_enforces``; docs/architecture.md
shows the same.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "phasescrew"

#: Layer of each top-level module or subpackage of phasescrew.
LAYER = {
    "errors": 0, "_io": 0, "_version": 0, "schemas": 0, "_text": 0, "_markdown": 0,
    "_proc": 0.5,                       # base, above errors (its exceptions are PhasescrewErrors)
    "algebra": 1, "model": 2, "contract": 2.5, "engine": 3, "reference": 4,
    "report": 5, "diagnosis": 5.2, "compare": 5.4, "paper": 5,
    "harness": 5.6,                     # the previous home of compare/report/diagnosis: re-exports, imported by none
    "peers": 6, "bench": 6, "testing": 6, "corpus": 6,
    "conformance": 7, "reduce": 7,
    "cli": 8, "__main__": 9, "__init__": 9,
}
#: Pairs of the same layer that must not import each other.
SEPARATE = {frozenset((room, "paper")) for room in ("report", "diagnosis", "compare", "harness")}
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


#: The longest function (or method) outside the fused numba kernels, in lines from ``def`` to its last line.
MAX_FUNCTION_LINES = 80
#: The fused numba kernels allowed longer: one forward and one backward pass over the joints per state, a loop
#: that splitting would turn into calls inside the compiled kernel (module.function). Each must still be an
#: ``@njit`` function over the limit: one that shrinks leaves this list.
FUSED_KERNELS = {
    "phasescrew.engine.compiled.frame_kernels.centroidal_derivative_state",
    "phasescrew.engine.compiled._passes.coriolis_state",
    "phasescrew.engine.compiled._passes.aba_pass",
}


def _long_functions(name: str, path: Path, limit: int = MAX_FUNCTION_LINES) -> dict[str, tuple[int, bool]]:
    """``module.function`` -> ``(lines, numba-compiled)`` of each function of ``name`` longer than ``limit``."""
    out = {}
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            size = node.end_lineno - node.lineno + 1
            if size > limit:
                jit = any(_decorator_name(d) in ("njit", "jit") for d in node.decorator_list)
                out[f"{name}.{node.name}"] = (size, jit)
    return out


def _decorator_name(node: ast.expr) -> str:
    """``njit`` of ``@njit``, ``@njit(...)``, ``@numba.njit(...)``."""
    f = node.func if isinstance(node, ast.Call) else node
    return f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else ""


@pytest.mark.parametrize("name", sorted(MODULES))
def test_no_function_is_longer_than_eighty_lines_outside_the_fused_kernels(name):
    long = _long_functions(name, MODULES[name])
    bad = {f: n for f, (n, _) in long.items() if f not in FUSED_KERNELS}
    assert not bad, f"functions over {MAX_FUNCTION_LINES} lines (split them into named steps): {bad}"


def test_the_fused_kernels_allowed_longer_are_long_numba_kernels():
    found: dict[str, tuple[int, bool]] = {}
    for kernel in FUSED_KERNELS:
        module = kernel.rpartition(".")[0]
        found.update(_long_functions(module, MODULES[module]))
    missing = sorted(k for k in FUSED_KERNELS if k not in found)
    assert not missing, f"no longer over {MAX_FUNCTION_LINES} lines (take them off FUSED_KERNELS): {missing}"
    not_jit = sorted(k for k in FUSED_KERNELS if not found[k][1])
    assert not not_jit, f"not numba kernels: {not_jit}"


def test_the_function_size_check_sees_a_long_function(tmp_path):
    probe = _probe(tmp_path, "def short():\n    return 1\n\n\ndef long():\n" + "    x = 1\n" * 81 +
                   "\n\n@njit(cache=True)\ndef kernel():\n" + "    y = 2\n" * 90)
    assert _long_functions("phasescrew.probe", probe) == {"phasescrew.probe.long": (82, False),
                                                          "phasescrew.probe.kernel": (91, True)}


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


# --------------------------------------------------------------------------- private names, layer-climbing imports

#: Base-layer modules named with an underscore for historical reasons: the package's documented internal API
#: (atomic writes, the version, worker processes), meant to be imported from everywhere.
BASE_INTERNALS = {"phasescrew._io", "phasescrew._version", "phasescrew._text", "phasescrew._markdown", "phasescrew._proc",
                  "phasescrew._proc.signals", "phasescrew._proc.child", "phasescrew._proc.jobs"}
#: The compiled backend shares the numpy engine's per-chain model, batching and input rules through public names
#: of the engine's underscore modules (``engine._model.model_of``, ``engine._inputs.check_out``, ...): the
#: engine's documented internal API. There the rule is on the names alone: no ``_name`` is imported.
NAMES_ONLY = {"phasescrew.engine.compiled", "phasescrew.engine.numpy"}
#: Single imports still waiting for a public name in the package that owns them (module -> imported module).
PENDING: set = set()


def _package_of(name: str, path: Path) -> str:
    return name if path.name == "__init__.py" else name.rpartition(".")[0]


def _holder(target: str) -> str:
    """The package that holds module or package ``target``."""
    path = MODULES.get(target)
    return target if path is not None and path.name == "__init__.py" else target.rpartition(".")[0]


def _private_imports(name: str, path: Path, names_only: bool = False) -> list[str]:
    """``from X import _y`` (or of a name in a private module ``X._m``, unless ``names_only``) where X lies
    outside ``name``'s package."""
    package = _package_of(name, path)
    bad = []
    for node in ast.walk(ast.parse(path.read_text())):
        if not isinstance(node, ast.ImportFrom):
            continue
        if node.level:
            base = package.split(".")
            mod = ".".join(base[: len(base) - (node.level - 1)] + ([node.module] if node.module else []))
        else:
            mod = node.module or ""
        if not mod.startswith("phasescrew"):
            continue
        for alias in node.names:
            target = f"{mod}.{alias.name}" if f"{mod}.{alias.name}" in MODULES else mod
            if target in BASE_INTERNALS or (name, target) in PENDING:
                continue
            parts = [alias.name] if names_only else target.split(".") + [alias.name]
            private = [p for p in parts if p.startswith("_") and not p.startswith("__")]
            if private and _holder(target) != package:
                bad.append(f"line {node.lineno}: from {mod} import {alias.name}")
    return bad


@pytest.mark.parametrize("name", sorted(MODULES))
def test_no_private_name_imported_from_outside_the_own_subpackage(name):
    names_only = any(name == e or name.startswith(e + ".") for e in NAMES_ONLY)
    bad = _private_imports(name, MODULES[name], names_only)
    assert not bad, (f"{name} imports private names of another package (share a named, documented API "
                     f"instead): {bad}")


def _probe(tmp_path: Path, text: str) -> Path:
    """A module file written for a test of the checks themselves."""
    path = tmp_path / "probe.py"
    path.write_text(text)
    return path


def test_the_private_name_check_sees_a_private_import(tmp_path):
    """The check above on a module written for it: it must flag ``from ..reference._capture import ...``."""
    probe = _probe(tmp_path, "from ..reference._capture import captured_output\nfrom .protocol import _private\n"
                             "from .._io import jsonable\n")
    bad = _private_imports("phasescrew.compare.probe", probe)
    assert bad == ["line 1: from phasescrew.reference._capture import captured_output"]
    # ... and a private name of the module's own package is its own business (line 2), as is the base layer (3).


def test_the_climbing_check_sees_a_call_back_up_into_the_parent_package(tmp_path):
    """The check below on a module written for it: ``engine.compiled.x`` importing ``..backend`` in a function."""
    probe = _probe(tmp_path, "from ..numpy._ops import solve_states\n\ndef f():\n    from ..backend import get_backend\n"
                             "    from ...cli import main\n    from .api import warm_up\n")
    found = _function_level_imports("phasescrew.engine.compiled.probe", probe)
    assert found == [(4, "phasescrew.engine.backend"), (5, "phasescrew.cli.main"),
                     (6, "phasescrew.engine.compiled.api")]
    assert _climbing("phasescrew.engine.compiled.probe", found, "phasescrew.engine.compiled") == [
        "line 4: phasescrew.engine.backend (the parent package, from inside a function)",
        "line 5: phasescrew.cli.main (layer 8 above 3)"]


def _function_level_imports(name: str, path: Path) -> list[tuple[int, str]]:
    """``(line, module)`` of the phasescrew imports inside a function body of module ``name``."""
    package = _package_of(name, path)
    found = []

    def visit(node, inside: bool):
        if isinstance(node, ast.If) and _is_type_checking(node):
            return
        if inside and isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                mod = ".".join(base[: len(base) - (node.level - 1)] + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if mod.startswith("phasescrew"):
                for alias in node.names:
                    sub = f"{mod}.{alias.name}"
                    found.append((node.lineno, sub if sub in MODULES else mod))
        elif inside and isinstance(node, ast.Import):
            found.extend((node.lineno, a.name) for a in node.names if a.name.startswith("phasescrew"))
        for child in ast.iter_child_nodes(node):
            visit(child, inside or isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)))

    visit(ast.parse(path.read_text()), False)
    return found


def _depth(name: str) -> tuple[float, int]:
    """Where a module sits: its top layer, then how deep in the package (a sub-package's modules sit higher)."""
    return LAYER[_top(name)], len(name.split("."))


@pytest.mark.parametrize("name", sorted(MODULES))
def test_no_function_level_import_climbs_a_layer(name):
    """An import inside a function (to dodge a cycle) must not reach a layer above, nor back up to the module
    that called down into this one: within one top-level subpackage, a sub-package never imports its parent
    package's modules from inside a function (``engine.compiled.api`` calling back up into ``engine.backend``)."""
    bad = _climbing(name, _function_level_imports(name, MODULES[name]), _package_of(name, MODULES[name]))
    assert not bad, f"{name} imports from inside a function, climbing: {bad}"


def _climbing(name: str, imports, package: str) -> list[str]:
    bad = []
    for line, dep in imports:
        dep = dep if dep in MODULES else dep.rpartition(".")[0]
        if dep not in MODULES or dep == name:
            continue
        here, there = _top(name), _top(dep)
        if LAYER[there] > LAYER[here] or (here != there and LAYER[there] == LAYER[here]):
            bad.append(f"line {line}: {dep} (layer {LAYER[there]} above {LAYER[here]})")
        elif here == there and package.startswith(_package_of(dep, MODULES[dep]) + "."):
            bad.append(f"line {line}: {dep} (the parent package, from inside a function)")
    return bad


def test_results_are_data_that_the_renderers_take():
    """No result renders itself: the result module imports no renderer, and a result has no ``render``/``write``
    and is read by attribute only (``to_dict()`` for serialisation), never as ``result["status"]``."""
    from phasescrew.report.result import QuantityResult, Report, Status
    assert not GRAPH["phasescrew.report.result"] & {"phasescrew.report.render", "phasescrew.report.plots"}
    assert not hasattr(Report, "render")
    assert not hasattr(Report, "write")
    r = QuantityResult(Status.SKIPPED, reason="not requested")
    with pytest.raises(TypeError):
        r["status"]
    assert r.status is Status.SKIPPED
    assert r.to_dict()["status"] == "skipped"


def _hypothesis_ids() -> set[str]:
    """The catalogue's ids, read from the source: the first argument of each ``Hypothesis(...)`` in the catalogue."""
    tree = ast.parse((SRC / "diagnosis" / "catalogue.py").read_text())
    return {node.args[0].value for node in ast.walk(tree)
            if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "Hypothesis"
            and node.args and isinstance(node.args[0], ast.Constant)}


def test_the_diagnosis_catalogue_holds_one_registry():
    """Every hypothesis is one ``Hypothesis(id, ...)`` record in one table; no module of the diagnosis keeps a
    table of its own keyed by the ids (a dict literal with two or more of them as keys, a second record of an id)."""
    ids = _hypothesis_ids()
    assert len(ids) >= 10
    from phasescrew.diagnosis import HYPOTHESES, REGISTRY
    assert set(REGISTRY) == ids == set(HYPOTHESES)
    records = 0
    for path in sorted((SRC / "diagnosis").glob("*.py")):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Dict):
                keyed = [k.value for k in node.keys if isinstance(k, ast.Constant) and k.value in ids]
                assert len(keyed) < 2, f"{path.name}:{node.lineno}: a second table keyed by hypothesis ids {keyed}"
            if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "Hypothesis":
                assert path.name == "catalogue.py", f"{path.name}:{node.lineno}: a Hypothesis record outside the catalogue"
                records += 1
    assert records == len(ids), "an id recorded twice"


# --------------------------------------------------------------------------- type-only cycles, private attributes, peers, the docs

def _imports_all(name: str, path: Path) -> set[str]:
    """Every phasescrew module ``name`` imports, those under ``if TYPE_CHECKING:`` included."""
    tree = ast.parse(path.read_text(), filename=str(path))
    package = _package_of(name, path)
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.startswith("phasescrew")}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                mod = ".".join(base[: len(base) - (node.level - 1)] + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if mod.startswith("phasescrew"):
                for alias in node.names:
                    sub = f"{mod}.{alias.name}"
                    found.add(sub if sub in MODULES else mod)
    return {m for m in found if m in MODULES and m != name}


GRAPH_ALL = {name: _imports_all(name, path) for name, path in MODULES.items()}

#: Type-only circles waiting for the module that breaks them (each pair: the two modules). The test below fails
#: when one of them is no longer a circle, so that it leaves this list.
PENDING_TYPE_CYCLES: set = set()


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_no_import_cycle_type_only_imports_included():
    """No circle of imports even counting those under ``if TYPE_CHECKING:`` (a circle a type checker follows is
    still a circle of the design; the way out is a module below both)."""
    found = {frozenset(c) for c in _cycles(GRAPH_ALL)}
    assert found - PENDING_TYPE_CYCLES == set(), f"import cycles (type-only imports included): {found - PENDING_TYPE_CYCLES}"
    assert PENDING_TYPE_CYCLES <= found, f"no longer a cycle, take it off PENDING_TYPE_CYCLES: {PENDING_TYPE_CYCLES - found}"


def test_the_cycle_check_sees_a_type_only_circle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def _imported_names(name: str, path: Path) -> dict[str, str]:
    """Local name -> the phasescrew module it comes from (a module imported as a name, or a name from a module)."""
    package = _package_of(name, path)
    out = {}
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("phasescrew"):
                    out[a.asname or a.name.split(".")[0]] = a.name if a.asname else "phasescrew"
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                mod = ".".join(base[: len(base) - (node.level - 1)] + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if mod.startswith("phasescrew"):
                for a in node.names:
                    sub = f"{mod}.{a.name}"
                    out[a.asname or a.name] = sub if sub in MODULES else mod
    return out


def _private_attributes(name: str, path: Path) -> list[str]:
    """``x._y`` where ``x`` is a module or an object imported from another package of phasescrew (the base
    layer's internal modules aside): a private attribute read across modules."""
    package = _package_of(name, path)
    names = _imported_names(name, path)
    bad = []
    for node in ast.walk(ast.parse(path.read_text())):
        if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in names
                and node.attr.startswith("_") and not node.attr.startswith("__")):
            source = names[node.value.id]
            holder = _holder(source)
            if source in BASE_INTERNALS or holder == package or holder.startswith(package + "."):
                continue
            bad.append((node.lineno, f"line {node.lineno}: {node.value.id}.{node.attr} ({source})"))
    return [text for _, text in sorted(bad)]


@pytest.mark.parametrize("name", sorted(MODULES))
def test_no_private_attribute_of_another_package_is_read(name):
    bad = _private_attributes(name, MODULES[name])
    assert not bad, f"{name} reads private attributes of another package (share a public name instead): {bad}"


def test_the_private_attribute_check_sees_one(tmp_path):
    probe = _probe(tmp_path, "from ..model import urdf as u\nfrom .protocol import bind\nimport phasescrew\n"
                             "u._parse(1)\nbind._cache\nphasescrew._LAZY\nu.parse_urdf\n")
    assert _private_attributes("phasescrew.compare.probe", probe) == [
        "line 4: u._parse (phasescrew.model.urdf)", "line 6: phasescrew._LAZY (phasescrew)"]


#: What the peers' adapters may import: the base layer, the model and the contract (a peer is measured as its users
#: get it, from the URDF and the chain; never through the engine, the reference or the rooms that measure it).
PEER_IMPORTS = {"errors", "_io", "_version", "_text", "algebra", "model", "contract", "peers"}
#: Who imports the peers by module: the conformance matrix, the reduction (its reproduce.py is written in each
#: peer's own API, from what the adapter knows: the joint order, urdf2casadi's root-to-tip chain) and the command
#: line. The comparison reaches an adapter by name at run time only (``compare.protocol.load_implementation``,
#: the user's choice).
PEER_IMPORTERS = {"peers", "conformance", "reduce", "cli"}


def test_the_peers_sit_beside_the_harness_and_are_imported_by_the_matrix_alone():
    bad = [f"{m} imports {d}" for m in GRAPH_ALL if _top(m) == "peers" for d in GRAPH_ALL[m]
           if _top(d) not in PEER_IMPORTS]
    bad += [f"{m} imports {d}" for m in GRAPH_ALL for d in GRAPH_ALL[m] if _top(d) == "peers" and _top(m) not in PEER_IMPORTERS]
    assert not bad, bad


def test_nothing_inside_the_package_imports_the_harness():
    """``phasescrew.harness`` is the previous home of the comparison, the reports and the diagnosis, kept for user
    code: it re-exports, and no module of phasescrew imports it."""
    users = sorted(m for m in GRAPH_ALL if _top(m) != "harness" and any(_top(d) == "harness" for d in GRAPH_ALL[m]))
    assert users == [], users
    import phasescrew.harness as h
    for name in h.__all__:
        assert getattr(h, name) is not None, name


def layer_table() -> str:
    """The layers this file enforces, bottom to top: one row per layer, its rooms (top-level modules and
    subpackages) in name order."""
    rows: dict[float, list[str]] = {}
    for room, layer in LAYER.items():
        rows.setdefault(layer, []).append(room)
    return "\n".join(f"{layer:<5g}{', '.join(sorted(rooms))}" for layer, rooms in sorted(rows.items()))


def _docs_table() -> str:
    text = (SRC.parents[1] / "docs" / "architecture.md").read_text()
    start = text.index("<!-- layer table: tests/test_architecture.py -->")
    block = text[start:].split("```text\n", 1)[1].split("```", 1)[0]
    return block.rstrip("\n")


def test_the_docs_layer_table_is_the_one_this_test_enforces():
    """``docs/architecture.md`` shows the table below (printed; ``pytest -s`` shows it) verbatim."""
    table = layer_table()
    print(table)
    assert _docs_table() == table, f"docs/architecture.md's layer table differs from the enforced one:\n{table}"


TESTS = Path(__file__).resolve().parent


def test_test_modules_import_no_other_test_module():
    """A test module imports helpers (``robot_cases``, a folder's ``*_cases``/``urdf_texts``, ``phasescrew.testing``)
    and fixtures (``conftest.py``), never another ``test_*`` module."""
    bad = []
    for path in sorted(TESTS.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            mods = ([a.name for a in node.names] if isinstance(node, ast.Import)
                    else [node.module or ""] if isinstance(node, ast.ImportFrom) and not node.level else [])
            bad += [f"{path.relative_to(TESTS)}:{node.lineno}: {m}" for m in mods if m.split(".")[-1].startswith("test_")]
    assert not bad, bad
