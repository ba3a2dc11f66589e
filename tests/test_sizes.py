"""No module of cip_bt over MAX_MODULE_LINES lines, no function over MAX_FUNCTION_LINES.

The guideline is about 400 lines a module and 60 a function; the limits leave a margin,
so that a module near the guideline does not fail the suite for one more line, while
one that has grown past it does. A module holds one concept, and may be longer where the
concept is (py_trees' decorators.py is 922 lines): such a module goes into ALLOWED with
the concept it holds.
"""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "cip_bt"
MAX_MODULE_LINES = 450
MAX_FUNCTION_LINES = 70

ALLOWED: dict[str, str] = {
    "graph/task_graph.py": "one class: the task graph, its queries and its edits (Sect. 4.3)",
    "graph/edits.py": "the edits, Eq. 5 and the two rules that place a new action",
    "graph/invariants.py": "what a valid graph is: its fields, plain values and structure",
}
"""``"path/inside/cip_bt.py"`` or ``"path/inside/cip_bt.py:qualified.name"`` -> why."""


def oversized(source: str, where: str) -> list[str]:
    """The module (by its lines) and the functions (from ``def`` to their last line,
    methods and nested functions included) of ``source`` over the limits."""
    found = []
    lines = len(source.splitlines())
    if lines > MAX_MODULE_LINES:
        found.append(f"{where}: {lines} lines (at most {MAX_MODULE_LINES})")

    def visit(node: ast.AST, prefix: str) -> None:
        for child in ast.iter_child_nodes(node):
            name = prefix
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                name = f"{prefix}{child.name}"
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                length = child.end_lineno - child.lineno + 1
                if length > MAX_FUNCTION_LINES:
                    found.append(
                        f"{where}:{name} (line {child.lineno}): {length} lines "
                        f"(at most {MAX_FUNCTION_LINES})"
                    )
            visit(child, f"{name}." if name != prefix else prefix)

    visit(ast.parse(source), "")
    return found


def _key(offence: str) -> str:
    """``path`` or ``path:qualified.name``: how ALLOWED names an offence."""
    return offence.split(" ", 1)[0].rstrip(":")


def _offences() -> list[str]:
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        found += oversized(path.read_text(encoding="utf-8"), path.relative_to(PACKAGE).as_posix())
    return found


def test_the_measure_sees_long_modules_methods_and_nested_functions():
    body = "".join(f"    x{i} = {i}\n" for i in range(MAX_FUNCTION_LINES))
    source = (
        f"def long():\n{body}"
        f"class C:\n    def method(self):\n{body.replace('    ', '        ')}"
        "def outer():\n    def inner():\n" + body.replace("    ", "        ")
    )
    found = oversized(source, "m.py")
    expected = ["m.py:long", "m.py:C.method", "m.py:outer", "m.py:outer.inner"]
    assert [_key(f) for f in found] == expected
    fits = "def short():\n" + "".join(f"    x{i} = {i}\n" for i in range(MAX_FUNCTION_LINES - 1))
    assert oversized(fits, "m.py") == []
    assert oversized("x = 1\n" * (MAX_MODULE_LINES + 1), "m.py") == [
        f"m.py: {MAX_MODULE_LINES + 1} lines (at most {MAX_MODULE_LINES})"
    ]


def test_no_module_or_function_is_over_the_limits():
    offences = _offences()
    unexplained = [o for o in offences if _key(o) not in ALLOWED]
    assert not unexplained, "over the size limits:\n" + "\n".join(unexplained)
    stale = set(ALLOWED) - {_key(o) for o in offences}
    assert not stale, f"allowed, but within the limits now: {sorted(stale)}"
