"""The import graph of the project's packages: no loops, and the env never imports the agents.

Every ``import`` and ``from ... import`` of every module of ``crane_env/`` and ``agents/`` counts, at the
top of a module and inside functions alike (an import inside a function still runs, only later), with
relative imports resolved and ``from package import name`` pointing at the submodule when ``name`` is
one, else at the package's ``__init__``. Read with ``ast``: nothing of the project is imported here.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("crane_env", "agents")


def module_name(path: Path) -> str:
    """``agents/learning/residual.py`` -> ``agents.learning.residual``; a package's ``__init__.py`` is
    the package itself."""
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def project_modules() -> dict[str, Path]:
    """Every module of :data:`PACKAGES` by its dotted name."""
    return {module_name(p): p for pkg in PACKAGES for p in sorted((ROOT / pkg).rglob("*.py"))}


def _resolve(target: str, modules: dict[str, Path]) -> str | None:
    """The project module ``target`` names, or its longest prefix that is one (``a.b.name`` where
    ``name`` is a function of ``a.b``); None outside the project."""
    parts = target.split(".")
    while parts:
        name = ".".join(parts)
        if name in modules:
            return name
        parts.pop()
    return None


def _targets(node: ast.Import | ast.ImportFrom, package: str, modules: dict[str, Path]) -> set[str]:
    """The project modules one import statement names, relative imports resolved from ``package``."""
    if isinstance(node, ast.Import):
        targets = [alias.name for alias in node.names]
    else:
        if node.level:
            base_parts = package.split(".")
            base_parts = base_parts[: len(base_parts) - (node.level - 1)]
            base = ".".join(base_parts + ([node.module] if node.module else []))
        else:
            base = node.module or ""
        # `from pkg import sub` imports the submodule pkg.sub; `from mod import f` imports mod
        targets = [f"{base}.{alias.name}" for alias in node.names]
    return {r for r in (_resolve(t, modules) for t in targets) if r is not None}


def _package(name: str, path: Path) -> str:
    """The package a module's relative imports start from (a package's ``__init__``: itself)."""
    return name if path.name == "__init__.py" else name.rpartition(".")[0]


def imports_of(name: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """The project modules that module ``name`` (file ``path``) imports, anywhere in its body."""
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            found |= _targets(node, _package(name, path), modules)
    found.discard(name)
    return found


def in_function_imports(name: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """The project modules that module ``name`` (file ``path``) imports inside a function body."""
    found: set[str] = set()
    for function in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(function, (ast.FunctionDef, ast.AsyncFunctionDef)):
            for node in ast.walk(function):
                if isinstance(node, (ast.Import, ast.ImportFrom)):
                    found |= _targets(node, _package(name, path), modules)
    found.discard(name)
    return found


def import_graph() -> dict[str, set[str]]:
    modules = project_modules()
    return {name: imports_of(name, path, modules) for name, path in modules.items()}


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` as ``[a, b, ..., a]``, or None if it is acyclic (depth-first search)."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return [*path[path.index(nxt) :], nxt]
            if nxt not in state:
                cycle = visit(nxt)
                if cycle:
                    return cycle
        path.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state:
            cycle = visit(node)
            if cycle:
                return cycle
    return None


def test_the_reader_resolves_relative_imports_and_submodules(tmp_path: Path) -> None:
    """The graph's reader on known lines: a relative submodule, a name of a package, a parent's
    module, an absolute one, inside a function too, and a third-party import left out."""
    modules = {
        "agents": ROOT / "agents/__init__.py",
        "agents.base": ROOT / "agents/base.py",
        "agents.benchmark": ROOT / "agents/benchmark/__init__.py",
        "agents.benchmark.runner": ROOT / "agents/benchmark/runner.py",
        "crane_env.metrics": ROOT / "crane_env/metrics.py",
    }
    source = tmp_path / "runner.py"
    source.write_text(
        "import numpy as np\n"
        "from crane_env.metrics import episode_metrics\n"
        "from ..base import Agent\n"
        "def f():\n"
        "    from .. import load_agent\n"
        "    from . import runner\n"
    )
    assert imports_of("agents.benchmark.cli", source, modules) == {
        "crane_env.metrics",
        "agents.base",
        "agents",
        "agents.benchmark.runner",
    }
    init = tmp_path / "__init__.py"
    init.write_text("from .runner import run\nfrom . import base\n")  # in a package: `.` is the package
    assert imports_of("agents.benchmark", init, modules) == {"agents.benchmark.runner"}
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": set()}) is None


def test_no_module_imports_a_module_that_imports_it_back() -> None:
    graph = import_graph()
    assert len(graph) > 40 and graph["agents.benchmark.runner"]  # the packages were read
    cycle = find_cycle(graph)
    assert cycle is None, "import loop: " + " -> ".join(cycle or [])


def test_crane_env_never_imports_agents() -> None:
    graph = import_graph()
    offending = {
        (name, target)
        for name, targets in graph.items()
        if name.split(".")[0] == "crane_env"
        for target in targets
        if target.split(".")[0] == "agents"
    }
    assert not offending, sorted(offending)


def _reach(graph: dict[str, set[str]], start: str) -> set[str]:
    """Every module ``start`` imports, directly or through others."""
    seen: set[str] = set()
    todo = [start]
    while todo:
        for nxt in graph.get(todo.pop(), ()):
            if nxt not in seen:
                seen.add(nxt)
                todo.append(nxt)
    return seen


def test_no_subpackage_init_imports_its_way_back_into_the_subpackage() -> None:
    """Importing any module of a subpackage runs its ``__init__`` first: what that ``__init__`` imports
    must not come back into the subpackage from outside it (e.g. ``agents.learning`` importing the
    benchmark, which imports the registry, which imports ``agents.learning.sb3_agent``)."""
    graph = import_graph()
    packages = [n for n, p in project_modules().items() if p.name == "__init__.py" and "." in n]
    assert "agents.learning" in packages and "agents.classical" in packages
    for package in packages:
        inside = package + "."
        for module in _reach(graph, package):
            if module.startswith(inside):
                continue
            back = sorted(t for t in graph[module] if t.startswith(inside))
            assert not back, f"{package}/__init__.py reaches {module}, which imports {back}"


#: The folders whose modules import the project's own modules at the top of the module only.
TOP_IMPORT_FOLDERS = ("crane_env", "agents")

#: The in-function imports of project modules those folders keep, as (module, imported module) with
#: the reason. An entry is added only with a reason a reader can check.
IN_FUNCTION_ALLOWED: dict[tuple[str, str], str] = {
    ("agents.registry", "agents.learning.residual"): (
        "the residual's training wrapper imports stable-baselines3 (the train extra), which `import "
        "agents` must not need: only loading a residual model does"
    ),
}


def test_the_in_function_import_reader_finds_imports_inside_functions_only(tmp_path: Path) -> None:
    modules = {
        "agents.base": ROOT / "agents/base.py",
        "agents.registry": ROOT / "agents/registry.py",
        "crane_env.metrics": ROOT / "crane_env/metrics.py",
    }
    source = tmp_path / "runner.py"
    source.write_text(
        "from ..base import Agent\n"
        "import numpy as np\n"
        "def f():\n"
        "    import json\n"
        "    from ..registry import load_agent\n"
        "class C:\n"
        "    def g(self):\n"
        "        from crane_env.metrics import aggregate\n"
    )
    assert in_function_imports("agents.benchmark.runner", source, modules) == {
        "agents.registry",
        "crane_env.metrics",
    }


def test_the_project_modules_are_imported_at_the_top_of_the_module() -> None:
    """In ``crane_env/`` and ``agents/`` an import of a project module sits at the top of the module (one direction, visible to the import graph), unless it is in the
    explicit :data:`IN_FUNCTION_ALLOWED`."""
    modules = project_modules()
    found = set()
    for name, path in modules.items():
        folder = path.relative_to(ROOT).as_posix()
        if folder.startswith(tuple(f + "/" for f in TOP_IMPORT_FOLDERS)):
            found |= {(name, target) for target in in_function_imports(name, path, modules)}
    assert len(modules) > 40  # the packages were read
    assert not found - set(IN_FUNCTION_ALLOWED), sorted(found - set(IN_FUNCTION_ALLOWED))
    assert not set(IN_FUNCTION_ALLOWED) - found, "stale entries: " + repr(
        sorted(set(IN_FUNCTION_ALLOWED) - found)
    )
