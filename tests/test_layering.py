"""Imports go one way: the library never imports the teaching, the simulation, the
experiments or the command line, and no module of cip_bt is part of an import circle.

Every import statement counts, also those inside functions and under TYPE_CHECKING.
The layers themselves are import-linter contracts (tests/test_import_contracts.py);
these tests read the source with ``ast``, module by module, and need no tool.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "cip_bt"
FORBIDDEN = (
    "cip_bt.study",
    "cip_bt.demo",
    "cip_bt.evaluation",
    "cip_bt.teaching",
    "cip_bt.sim",
    "cip_bt.cli",
    "cip_bt.figures",
    "cip_bt.__main__",  # python -m cip_bt: the command line
    "cip_bt.web",
    "cip_bt.conveyor",
)
"""What the library must not import."""


def _name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def imports(source: str, module: str, *, is_package: bool = False) -> set[str]:
    """The modules that ``source`` (the module ``module``) imports, wherever it does.

    ``from a import b`` counts as importing ``a.b`` when that is a module of cip_bt,
    else as importing ``a``; relative imports are resolved against ``module``.
    """
    found: set[str] = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = module.split(".")
                anchor = anchor if is_package else anchor[:-1]
                anchor = anchor[: len(anchor) - (node.level - 1)]
                base = ".".join([*anchor, base] if base else anchor)
            for alias in node.names:
                full = f"{base}.{alias.name}"
                found.add(full if full in MODULES else base)
    return found


def _imports_of(module: str) -> set[str]:
    path = MODULES[module]
    return imports(path.read_text(), module, is_package=path.name == "__init__.py")


def _within(name: str, packages: tuple[str, ...]) -> bool:
    return any(name == p or name.startswith(p + ".") for p in packages)


LIBRARY = sorted(m for m in MODULES if not _within(m, FORBIDDEN))
"""The library: every module of cip_bt but the teaching, the simulation, the experiments
and the command line."""


def test_the_parser_sees_deferred_guarded_and_relative_imports():
    source = (
        "from typing import TYPE_CHECKING\n"
        "if TYPE_CHECKING:\n    from cip_bt.sim import World\n"
        "def f():\n    import cip_bt.teaching.cip\n    from . import results\n"
        "from .config import TASKS\n"
    )
    found = imports(source, "cip_bt.study.report")
    assert {"cip_bt.sim", "cip_bt.teaching.cip", "cip_bt.study.results"} <= found
    assert "cip_bt.study.config" in found


def test_the_library_is_what_it_should_be():
    for name in ("cip_bt", "cip_bt.state", "cip_bt.graph", "cip_bt.task_tree", "cip_bt.testing"):
        assert name in LIBRARY
    assert "cip_bt.learning.monitor" in LIBRARY and "cip_bt.behaviours.track_action" in LIBRARY
    assert "cip_bt.teaching.sbp.pool" in MODULES and "cip_bt.teaching.sbp.pool" not in LIBRARY


@pytest.mark.parametrize("module", LIBRARY)
def test_the_library_imports_no_teaching_simulation_experiment_or_cli(module):
    wrong = sorted(name for name in _imports_of(module) if _within(name, FORBIDDEN))
    assert not wrong, f"{module} imports {wrong}"


def find_circle(edges: dict[str, list[str]]) -> list[str]:
    """A circle in the directed graph ``edges`` (module -> imported modules), or []."""
    done: set[str] = set()

    def visit(module: str, path: list[str]) -> list[str]:
        if module in path:
            return [*path[path.index(module) :], module]
        if module in done:
            return []
        for target in edges.get(module, []):
            circle = visit(target, [*path, module])
            if circle:
                return circle
        done.add(module)
        return []

    for module in edges:
        circle = visit(module, [])
        if circle:
            return circle
    return []


def test_the_circle_finder_finds_circles_and_only_circles():
    assert find_circle({"a": ["b"], "b": ["c"], "c": ["a"], "d": ["a"]}) == ["a", "b", "c", "a"]
    assert find_circle({"a": ["b", "c"], "b": ["c"], "c": []}) == []


def import_graph(members: list[str]) -> dict[str, list[str]]:
    """module -> the modules of ``members`` it imports (itself left out)."""
    return {m: sorted(n for n in _imports_of(m) if n in members and n != m) for m in members}


def test_no_module_of_cip_bt_is_part_of_an_import_circle():
    edges = import_graph(sorted(MODULES))
    assert "cip_bt.graph.files" in edges["cip_bt.graph.task_graph"]  # edges are seen
    assert "cip_bt.learning.thresholds" in edges["cip_bt.learning.monitor"]
    circle = find_circle(edges)
    assert not circle, " -> ".join(circle)


def test_a_deferred_or_type_only_import_back_makes_a_circle():
    source = (
        "from typing import TYPE_CHECKING\n"
        "if TYPE_CHECKING:\n    from cip_bt.graph.task_graph import G\n"
    )
    edges = import_graph(sorted(MODULES))
    found = imports(source, "cip_bt.graph.files")
    edges["cip_bt.graph.files"] = sorted({*edges["cip_bt.graph.files"], *found})
    circle = find_circle(edges)
    assert (
        set(circle) == {"cip_bt.graph.task_graph", "cip_bt.graph.files"} and circle[0] == circle[-1]
    )


@pytest.mark.parametrize("module", [m for m in LIBRARY if not _within(m, ("cip_bt.btcpp",))])
def test_the_library_needs_no_behaviortree_cpp(module):
    wrong = sorted(n for n in _imports_of(module) if _within(n, ("cip_bt.btcpp", "behaviortreepy")))
    assert not wrong, f"{module} imports {wrong}"


def test_the_top_level_names_come_from_the_library_only():
    import cip_bt

    wrong = sorted({m for m in cip_bt._EXPORTS.values() if _within(m, FORBIDDEN)})
    assert not wrong, f"cip_bt exports names of {wrong}"


@pytest.mark.parametrize("package", ["cip_bt.study", "cip_bt.demo", "cip_bt.evaluation"])
def test_the_experiments_have_no_import_circle(package):
    members = [m for m in MODULES if _within(m, (package,))]
    assert len(members) > 1
    edges = import_graph(members)
    assert edges[package]  # the package's __init__ imports its modules: edges are seen
    circle = find_circle(edges)
    assert not circle, " -> ".join(circle)


def _reach(module: str, package: str) -> set[str]:
    """The modules of ``package`` that ``module`` imports, directly or through others."""
    seen: set[str] = set()
    todo = [module]
    while todo:
        for name in _imports_of(todo.pop()):
            if _within(name, (package,)) and name not in seen:
                seen.add(name)
                todo.append(name)
    return seen


@pytest.mark.parametrize("module", ["cip_bt.study.report", "cip_bt.study.plots"])
def test_the_report_and_figures_need_the_results_never_the_runner(module):
    reached = _reach(module, "cip_bt.study")
    assert "cip_bt.study.results" in reached
    assert not reached & {"cip_bt.study", "cip_bt.study.runner", "cip_bt.study.programming"}


@pytest.mark.parametrize("module", ["cip_bt.study.jobs", "cip_bt.study.backends"])
def test_no_program_of_the_study_reads_the_papers_findings(module):
    # a job (and all it reaches) makes a program; only the report reads the paper
    reached = _reach(module, "cip_bt.study")
    assert "cip_bt.study.pressing" in reached or module.endswith("backends")
    assert not {m for m in reached if m.startswith("cip_bt.study.report")}
