"""The package's architecture, read from its source with ``ast`` (nothing is imported).

* **Layers.** ``decision/`` imports nothing else of the package; the core modules (world,
  beliefs, station, planning, human) import only ``decision/`` and each other; ``env/``
  nothing from ``agents/`` or the tools; ``agents/`` nothing from the tools; the tools
  (cli, experiments, figures, training, elicitation, perf, tables) may import anything
  below them, and among themselves only along :data:`TOOL_EDGES`, so that no two import
  each other (the CLI depends on training, never the reverse). ``_validation`` (the
  library's error messages) and ``files`` (safe writing) may be imported from everywhere.
* **No cycles** between the modules, lazy imports inside functions included.
* **No private reads.** No module imports another module's ``_private`` name
  (``from x import _y``) or reads a ``_private`` attribute that another module defines
  (``env._paths``). Known exceptions are listed, with why, in :data:`PRIVATE_ALLOWED`: the
  lead shrinks that list as public ways in are added; a new private read fails here.
"""

from __future__ import annotations

import ast
from collections import defaultdict
from pathlib import Path

import pytest

PACKAGE = "regret_search_env"
ROOT = Path(__file__).resolve().parents[1] / PACKAGE

#: Module prefix -> layer (the longest prefix wins).
LAYERS = {
    f"{PACKAGE}._validation": "helpers",
    f"{PACKAGE}.files": "helpers",
    f"{PACKAGE}.decision": "decision",
    f"{PACKAGE}.world": "core",
    f"{PACKAGE}.beliefs": "core",
    f"{PACKAGE}.station": "core",  # the package: api, orderings, ties, kernels
    f"{PACKAGE}.planning": "core",  # the package: api, dp, kernels, distinct, sweep
    f"{PACKAGE}.human": "core",
    f"{PACKAGE}.core": "core",
    f"{PACKAGE}.env": "env",
    f"{PACKAGE}.regret_search_v0": "env",
    f"{PACKAGE}.vector": "env",  # the batched simulator: the environment with an episode axis
    f"{PACKAGE}.policies": "data",
    f"{PACKAGE}.agents": "agents",
    f"{PACKAGE}.tables": "tables",
    f"{PACKAGE}.experiments": "experiments",
    f"{PACKAGE}.figures": "figures",
    f"{PACKAGE}.training": "training",
    f"{PACKAGE}.elicitation": "elicitation",
    f"{PACKAGE}.perf": "perf",
    f"{PACKAGE}.cli": "cli",
    PACKAGE: "root",
}
TOOLS = ("tables", "experiments", "figures", "training", "elicitation", "perf", "cli")
BELOW_TOOLS = {"helpers", "decision", "core", "env", "data", "agents"}
#: Layer -> the layers it may import (besides itself).
ALLOWED: dict[str, set[str]] = {
    "helpers": set(),
    "decision": {"helpers"},
    "core": {"helpers", "decision"},
    "env": {"helpers", "decision", "core"},
    "data": set(),
    "agents": {"helpers", "decision", "core", "env", "data"},
    # ``import regret_search_env`` loads the environment module only (kept light)
    "root": {"env"},
}
#: Which tool may import which other tool (written from what the code does).
TOOL_EDGES: dict[str, set[str]] = {
    "tables": set(),
    "figures": set(),
    "experiments": {"figures"},  # the bench draws its figures
    "training": {"experiments"},  # the seed ranges (experiments.seeds)
    "elicitation": set(),
    "perf": {"tables", "experiments"},  # perf vector plays seeds as the bench does
    "cli": {"tables", "experiments", "figures", "training", "elicitation", "perf"},
}
for _tool in TOOLS:
    ALLOWED[_tool] = BELOW_TOOLS | TOOL_EDGES[_tool] | {"root"}

#: Known private reads across modules: (module, private name) -> why it is still there.
#: Each belongs to files being reworked elsewhere; the lead replaces them with public
#: inspection methods and shrinks this list.
PRIVATE_ALLOWED: dict[tuple[str, str], str] = {}


#: Known import cycles (module -> module closing it) -> why; the lead removes them.
CYCLES_ALLOWED: dict[tuple[str, str], str] = {}


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _layer(module: str) -> str:
    best = max((p for p in LAYERS if module == p or module.startswith(p + ".")), key=len)
    return LAYERS[best]


def _parse() -> dict[str, tuple[Path, ast.Module]]:
    return {
        _module_name(path): (path, ast.parse(path.read_text(), str(path)))
        for path in sorted(ROOT.rglob("*.py"))
    }


MODULES = _parse()


def _resolve(module: str, path: Path, node: ast.ImportFrom) -> str:
    if not node.level:
        return node.module or ""
    package = module.split(".") if path.name == "__init__.py" else module.split(".")[:-1]
    base = package[: len(package) - node.level + 1]
    return ".".join(base + ([node.module] if node.module else []))


def _imports(module: str) -> list[tuple[str, str | None, int]]:
    """``(imported module, imported name or None, line)`` of every package import.

    Imports under ``if TYPE_CHECKING:`` are left out: they never run.
    """
    path, tree = MODULES[module]
    typing_only = {
        id(inner)
        for node in ast.walk(tree)
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test)
        for stmt in node.body
        for inner in ast.walk(stmt)
    }
    found = []
    for node in ast.walk(tree):
        if id(node) in typing_only:
            continue
        if isinstance(node, ast.Import):
            found += [(a.name, None, node.lineno) for a in node.names if a.name.startswith(PACKAGE)]
        elif isinstance(node, ast.ImportFrom):
            target = _resolve(module, path, node)
            if target == PACKAGE or target.startswith(PACKAGE + "."):
                found += [(target, a.name, node.lineno) for a in node.names]
    return found


def _target_module(target: str, name: str | None) -> str:
    """The module an import loads: ``from pkg import mod`` loads ``pkg.mod``."""
    if name is not None and f"{target}.{name}" in MODULES:
        return f"{target}.{name}"
    return target


def _defined_private_names(tree: ast.Module) -> set[str]:
    """``_names`` a module defines: functions, classes, assignments, ``self._x = ...``."""
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
            names.add(node.id)
        elif isinstance(node, ast.Attribute) and isinstance(node.ctx, ast.Store):
            if isinstance(node.value, ast.Name) and node.value.id in ("self", "cls"):
                names.add(node.attr)  # its own attribute, not one set on another's object
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
    return {n for n in names if n.startswith("_") and not n.startswith("__")}


DEFINED = {m: _defined_private_names(tree) for m, (_, tree) in MODULES.items()}


def _private_reads(module: str) -> list[tuple[str, int, str]]:
    """``(private name, line, how)`` this module takes from another module."""
    _, tree = MODULES[module]
    reads = []
    for target, name, line in _imports(module):
        if name and name.startswith("_") and not name.startswith("__"):
            reads.append((name, line, f"from {target} import {name}"))
        if target.rsplit(".", 1)[-1].startswith("_") and _layer(target) != "helpers":
            reads.append((target, line, f"import of the private module {target}"))
    elsewhere = set().union(*(names for m, names in DEFINED.items() if m != module))
    for node in ast.walk(tree):
        if not (isinstance(node, ast.Attribute) and node.attr.startswith("_")):
            continue
        if node.attr.startswith("__") or node.attr in DEFINED[module]:
            continue  # dunder, or this module's own private name
        if isinstance(node.value, ast.Name) and node.value.id in ("self", "cls"):
            continue
        if node.attr in elsewhere:
            reads.append((node.attr, node.lineno, f"attribute .{node.attr}"))
    return reads


def test_the_walk_sees_the_package():
    assert f"{PACKAGE}.env.regret_search" in MODULES
    assert f"{PACKAGE}.cli.main" in MODULES and f"{PACKAGE}.training.common" in MODULES
    assert f"{PACKAGE}.station.kernels" in MODULES and _layer(f"{PACKAGE}.station.ties") == "core"
    assert all(_layer(m) in ALLOWED for m in MODULES)


def test_the_private_read_detector_sees_planted_reads(monkeypatch):
    """A crafted module taking two private names of others: both are reported."""
    source = (
        "from regret_search_env.planning.kernels import _unlink\n"
        "def f(model):\n    return model._net_advantage(1, 2, 3, 4), _unlink\n"
    )
    name = f"{PACKAGE}.env.planted"
    monkeypatch.setitem(MODULES, name, (ROOT / "env" / "planted.py", ast.parse(source)))
    monkeypatch.setitem(DEFINED, name, set())
    found = {n for n, *_ in _private_reads(name)}
    assert found == {"_unlink", "_net_advantage"}


@pytest.mark.parametrize("module", sorted(MODULES))
def test_layers(module):
    layer = _layer(module)
    bad = []
    for target, name, line in _imports(module):
        other = _layer(_target_module(target, name))
        if other != layer and other not in ALLOWED[layer]:
            bad.append(f"line {line}: {layer} imports {other} ({target})")
    assert not bad, f"{module}: " + "; ".join(bad)


def test_no_import_cycles():
    graph: dict[str, set[str]] = defaultdict(set)
    for module in MODULES:
        for target, name, _ in _imports(module):
            dep = _target_module(target, name)
            while dep not in MODULES and "." in dep:
                dep = dep.rsplit(".", 1)[0]
            if dep != module and dep in MODULES:
                graph[module].add(dep)
    # an ``__init__`` re-exporting its submodules is no cycle: drop edges into a package
    # from the modules it contains
    for module in list(graph):
        graph[module] = {d for d in graph[module] if not module.startswith(d + ".")}
        graph[module] -= {d for m, d in CYCLES_ALLOWED if m == module}
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> None:
        state[node] = 1
        stack.append(node)
        for dep in sorted(graph[node]):
            if state.get(dep) == 1:
                cycle = [*stack[stack.index(dep) :], dep]
                pytest.fail("import cycle: " + " -> ".join(cycle))
            if dep not in state:
                visit(dep)
        stack.pop()
        state[node] = 2

    for module in sorted(MODULES):
        if module not in state:
            visit(module)


@pytest.mark.parametrize("module", sorted(MODULES))
def test_no_private_reads(module):
    bad = [
        f"line {line}: {how}"
        for name, line, how in _private_reads(module)
        if (module, name) not in PRIVATE_ALLOWED
    ]
    assert not bad, f"{module} reads private names of other modules: " + "; ".join(bad)


def test_allowed_private_reads_are_still_needed():
    """An exception that is not needed is removed from the list (so it cannot come back)."""
    found = {(m, name) for m in MODULES for name, *_ in _private_reads(m)}
    stale = sorted(set(PRIVATE_ALLOWED) - found)
    assert not stale, f"remove from PRIVATE_ALLOWED: {stale}"


#: Modules allowed above :data:`MAX_MODULE_LINES`, each one cohesive thing, with its name.
LONG_MODULES_ALLOWED: dict[str, str] = {
    f"{PACKAGE}.env.regret_search": (
        "the PettingZoo environment class: its Gymnasium-style description (the spaces, "
        "rewards, episode end and arguments), the API methods and the inspection methods"
    ),
}
#: The length (lines) above which a module must be split or named in the list above.
MAX_MODULE_LINES = 650


def test_modules_stay_readable_in_size():
    long = {
        m: n
        for m, (path, _) in MODULES.items()
        if (n := len(path.read_text().splitlines())) > MAX_MODULE_LINES
    }
    unnamed = sorted(set(long) - set(LONG_MODULES_ALLOWED))
    assert not unnamed, f"split these modules (or name them): {[(m, long[m]) for m in unnamed]}"
    assert set(LONG_MODULES_ALLOWED) <= set(MODULES)
