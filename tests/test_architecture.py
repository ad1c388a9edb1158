"""The package's import graph has no cycle (SPEC section 6: shared types sit below the modules
that use them). Every import counts, also those inside functions and under TYPE_CHECKING: a
lazy import only hides a cycle, it does not remove it."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent / "python"
PACKAGE = "uvrp"

#: Cycles tolerated while they are being removed, each as its sorted modules (none today). A
#: listed cycle that no longer exists fails the test, so the list cannot go stale.
KNOWN_CYCLES: set[tuple[str, ...]] = set()


def module_name(path: Path, root: Path = ROOT) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def package_modules(root: Path = ROOT, package: str = PACKAGE) -> dict[str, Path]:
    return {module_name(p, root): p for p in sorted((root / package).rglob("*.py"))}


def _is_module(name: str, modules: dict[str, Path], root: Path) -> bool:
    """A module of the package: a Python file, or a compiled extension such as uvrp._engine."""
    *package, last = name.split(".")
    return name in modules or any(root.joinpath(*package).glob(f"{last}.*.so"))


def _base(module: str, is_package: bool, level: int) -> str:
    """The package a relative import of `level` dots in `module` starts from."""
    parts = module.split(".") if is_package else module.split(".")[:-1]
    return ".".join(parts[: len(parts) - (level - 1)])


def imports_of(module: str, path: Path, modules: dict[str, Path], root: Path = ROOT) -> set[str]:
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
                found.add(candidate if _is_module(candidate, modules, root) else source)
    return {name for name in found if name in modules and name != module}


def import_graph(root: Path = ROOT, package: str = PACKAGE) -> dict[str, set[str]]:
    modules = package_modules(root, package)
    return {name: imports_of(name, path, modules, root) for name, path in modules.items()}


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


def test_the_graph_sees_every_kind_of_import(tmp_path):
    files = {
        "pkg/__init__.py": "from .a import x\n",
        "pkg/a.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from .sub.c import C\n",
        "pkg/b.py": "def f():\n    from . import a\n    import pkg.sub\n",
        "pkg/sub/__init__.py": "from .. import b\nfrom ..a import x\n",
        "pkg/sub/c.py": "from . import d\nfrom pkg import VERSION\nimport os\n",
        "pkg/sub/d.py": "",
    }
    for name, text in files.items():
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text(text)
    assert import_graph(tmp_path, "pkg") == {
        "pkg": {"pkg.a"},                          # from .a import ... in a package
        "pkg.a": {"pkg.sub.c"},                    # under TYPE_CHECKING
        "pkg.b": {"pkg.a", "pkg.sub"},             # inside a function; from . import module
        "pkg.sub": {"pkg.b", "pkg.a"},             # two dots
        "pkg.sub.c": {"pkg.sub.d", "pkg"},         # a name that is not a module: the package
        "pkg.sub.d": set(),
    }
    assert sorted(cycles(import_graph(tmp_path, "pkg"))) == [["pkg", "pkg.a", "pkg.sub.c", "pkg"],
                                                           ["pkg.b", "pkg.sub", "pkg.b"]]


def test_the_real_graph_is_read():
    graph = import_graph()
    assert "uvrp.errors" in graph["uvrp"] and "uvrp.io" in graph["uvrp.plotting._io"]
    assert "uvrp._engine" not in graph  # the compiled engine has no Python imports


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
