"""Public functions take at most ten parameters: options that belong together travel as a settings object."""
from __future__ import annotations

import ast
from pathlib import Path

from tests.architecture.imports import module_name, source_files

MAX_PARAMETERS = 10  # self and cls not counted

# Functions allowed over the limit for now, each with its reason (none today). An entry goes once its
# function is within the limit (the second test says so).
ALLOWED: dict[str, str] = {}


def _is_public(name: str) -> bool:
    return not name.startswith("_") or name == "__init__"


def _count(args: ast.arguments, *, method: bool) -> int:
    names = [a.arg for a in (*args.posonlyargs, *args.args, *args.kwonlyargs)]
    names += [a.arg for a in (args.vararg, args.kwarg) if a is not None]
    if method and names and names[0] in ("self", "cls"):
        names = names[1:]
    return len(names)


def _public_functions(path: Path):
    """Yield (qualified name, parameter count) of every public module-level function and public method."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    module = module_name(path)
    if any(part.startswith("_") and part != "__init__" for part in module.split(".")):
        return
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and _is_public(node.name):
            yield f"{module}.{node.name}", _count(node.args, method=False)
        elif isinstance(node, ast.ClassDef) and not node.name.startswith("_"):
            for item in node.body:
                if isinstance(item, (ast.FunctionDef, ast.AsyncFunctionDef)) and _is_public(item.name):
                    yield f"{module}.{node.name}.{item.name}", _count(item.args, method=True)


def _over_the_limit() -> dict[str, int]:
    return {name: n for path in source_files() for name, n in _public_functions(path) if n > MAX_PARAMETERS}


def test_no_public_function_takes_more_than_ten_parameters():
    long = {name: n for name, n in _over_the_limit().items() if name not in ALLOWED}
    assert not long, (f"public functions over {MAX_PARAMETERS} parameters (group options into a frozen, "
                      f"keyword-only settings dataclass): {long}")


def test_the_allowance_names_only_functions_still_over_the_limit():
    stale = set(ALLOWED) - set(_over_the_limit())
    assert not stale, f"allowed but no longer over the limit (remove them from ALLOWED): {sorted(stale)}"
