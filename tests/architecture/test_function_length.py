"""Functions stay short enough to read whole: one task each, split along its seams (setup, loop, record)."""
from __future__ import annotations

import ast

from tests.architecture.imports import module_name, source_files

MAX_LINES = 120
"""Two screens of 60 lines, docstring included: a reader holds the whole function in view. A function past it
has seams (setting up, looping, recording) that want names of their own; the longest in the packages run to
about 115 lines (uq.adaptive.adaptive_design, physics.rig.identification.identify)."""

# Functions allowed over the limit, each with its reason (none). An entry goes once its function is within the
# limit (the second test says so).
ALLOWED: dict[str, str] = {}


def _lengths() -> dict[str, int]:
    """Lines of every function and method of the packages, nested ones included, by qualified name."""
    out = {}
    for path in source_files():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        module = module_name(path)

        def visit(node: ast.AST, prefix: str) -> None:
            for child in ast.iter_child_nodes(node):
                if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                    name = f"{prefix}.{child.name}"
                    if not isinstance(child, ast.ClassDef):
                        out[name] = child.end_lineno - child.lineno + 1
                    visit(child, name)

        visit(tree, module)
    return out


def test_no_function_over_the_limit():
    long = {name: n for name, n in _lengths().items() if n > MAX_LINES and name not in ALLOWED}
    assert not long, f"functions over {MAX_LINES} lines (split them along their seams): {long}"


def test_the_rule_sees_the_functions_and_the_allowance_is_current():
    lengths = _lengths()
    assert lengths["physics.rig.simulation.simulate"] < MAX_LINES  # the rule reads real functions
    assert lengths["physics.rig.simulation._Run.integrate"] > 10  # methods too
    stale = {name for name in ALLOWED if lengths.get(name, 0) <= MAX_LINES}
    assert not stale, f"allowed but within the limit (remove them from ALLOWED): {sorted(stale)}"
