"""The package's import graph has no cycles, counting imports inside functions too, and the
layers import in one direction (guides: control/ sees no simulator, recorder or schema)."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "walkctl"


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def import_graph() -> dict[str, set[str]]:
    """walkctl module -> the walkctl modules it imports anywhere in its source (module level,
    functions, methods). ``from pkg import name`` counts as importing ``pkg.name`` when that is
    a module, else ``pkg``. Parent packages are not counted: Python runs them first, and a
    package's ``__init__`` that imports its own submodules is no cycle."""
    paths = {_module_name(p): p for p in PACKAGE.rglob("*.py")}
    graph: dict[str, set[str]] = {name: set() for name in paths}
    for name, path in paths.items():
        is_package = path.name == "__init__.py"
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:  # relative: from the module's package
                    base = name.split(".") if is_package else name.split(".")[:-1]
                    base = base[: len(base) - (node.level - 1)]
                    module = ".".join([*base, node.module] if node.module else base)
                else:
                    module = node.module or ""
                targets = [f"{module}.{a.name}" if f"{module}.{a.name}" in paths else module for a in node.names]
            for target in targets:
                if target in paths and target != name:
                    graph[name].add(target)
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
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
                out.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_no_import_cycles() -> None:
    assert _cycles(import_graph()) == []


def test_the_cycle_check_finds_a_cycle() -> None:
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert _cycles(graph) == [["a", "b", "c"]]


def test_nothing_imports_the_cli() -> None:
    graph = import_graph()
    assert [m for m, deps in graph.items() if "walkctl.cli" in deps and m != "walkctl.__main__"] == []


def test_control_imports_no_simulator_recorder_or_schema() -> None:
    forbidden = ("walkctl.sim", "walkctl.record", "walkctl.config", "walkctl.sweep", "walkctl.experiment")
    for module, deps in import_graph().items():
        if module.startswith("walkctl.control"):
            bad = sorted(d for d in deps if d.startswith(forbidden))
            assert bad == [], f"{module} imports {bad}"
    for path in (PACKAGE / "control").rglob("*.py"):
        text = path.read_text()
        for name in ("pybullet", "mujoco", "rerun", "pydantic"):
            assert f"import {name}" not in text, f"{path} imports {name}"
