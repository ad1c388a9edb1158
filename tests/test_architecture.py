"""The package's import graph has no cycle (SPEC section 6: shared types sit below the modules
that use them). Every import counts, also those inside functions and under TYPE_CHECKING: a
lazy import only hides a cycle, it does not remove it."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent / "python"
PACKAGE = "uvrp"

#: Cycles known to exist in files this test's author does not own, each as its sorted modules.
#: Empty it as they are fixed; a listed cycle that no longer exists fails the test too.
KNOWN_CYCLES: set[tuple[str, ...]] = set()


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def package_modules() -> dict[str, Path]:
    return {module_name(p): p for p in sorted((ROOT / PACKAGE).rglob("*.py"))}


def _is_module(name: str, modules: dict[str, Path]) -> bool:
    return name in modules or any((ROOT / Path(*name.split("."))).parent.glob(name.rsplit(".", 1)[-1] + ".*.so"))


def _base(module: str, is_package: bool, level: int) -> str:
    """The package a relative import of `level` dots in `module` starts from."""
    parts = module.split(".") if is_package else module.split(".")[:-1]
    return ".".join(parts[: len(parts) - (level - 1)])


def imports_of(module: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """The package's modules that `module` imports anywhere in its source."""
    found: set[str] = set()
    is_package = path.name == "__init__.py"
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = _base(module, is_package, node.level) if node.level else ""
            source = ".".join(x for x in (base, node.module or "") if x)
            for alias in node.names:
                candidate = f"{source}.{alias.name}"
                found.add(candidate if _is_module(candidate, modules) else source)
    return {name for name in found if name in modules and name != module}


def import_graph() -> dict[str, set[str]]:
    modules = package_modules()
    return {name: imports_of(name, path, modules) for name, path in modules.items()}


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """One cycle (as a path a -> ... -> a) per strongly connected component that has one."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    components: list[list[str]] = []

    def visit(v: str) -> None:  # Tarjan's algorithm; the package is small enough to recurse
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                components.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return [_cycle_through(c, graph) for c in components]


def _cycle_through(component: list[str], graph: dict[str, set[str]]) -> list[str]:
    """A shortest cycle from the component's first module back to itself (for the message)."""
    start, inside = component[0], set(component)
    paths = {start: [start]}
    frontier = [start]
    while frontier:
        nxt = []
        for v in frontier:
            for w in sorted(graph[v] & inside):
                if w == start:
                    return paths[v] + [start]
                if w not in paths:
                    paths[w] = paths[v] + [w]
                    nxt.append(w)
        frontier = nxt
    raise AssertionError(f"not a cycle: {component}")


def test_the_graph_sees_every_kind_of_import():
    graph = import_graph()
    assert "uvrp.errors" in graph["uvrp"]                 # from .errors import ... in a package
    assert "uvrp.io" in graph["uvrp.plotting._io"]       # from ..io import ... (two dots)
    assert "uvrp.tables" in graph["uvrp.plotting.pareto"]  # under TYPE_CHECKING
    assert "uvrp.sim" in graph["uvrp.experiments.sim_vs_predicted"]  # inside a function


def test_cycle_finder_names_the_cycle():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert cycles(graph) == [["a", "b", "c", "a"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_the_package_import_graph_is_acyclic():
    found = cycles(import_graph())
    unexpected = [c for c in found if tuple(sorted(set(c))) not in KNOWN_CYCLES]
    assert not unexpected, "import cycles: " + "; ".join(" -> ".join(c) for c in unexpected)
    fixed = KNOWN_CYCLES - {tuple(sorted(set(c))) for c in found}
    assert not fixed, f"these cycles are gone, remove them from KNOWN_CYCLES: {sorted(fixed)}"


@pytest.mark.parametrize("low, high", [("uvrp.tables", "uvrp.plotting"), ("uvrp.tables", "uvrp.experiments")])
def test_shared_result_types_sit_below_plotting_and_experiments(low, high):
    graph = import_graph()
    assert not any(m == high or m.startswith(high + ".") for m in graph[low])
