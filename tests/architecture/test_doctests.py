"""Doctested examples: at least MIN_MODULES modules of the packages show a running example that checks its output,
and the default test command (``python -m pytest``) runs them."""
from __future__ import annotations

import ast
import doctest
import tomllib

from tests.architecture.imports import PACKAGES, module_name, source_files
from tests.paths import REPOSITORY

MIN_MODULES = 5


def _checked_examples(path) -> int:
    """Examples of the file's docstrings that run (no ``+SKIP``) and state their output."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    nodes = [tree] + [n for n in ast.walk(tree) if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))]
    parser, count = doctest.DocTestParser(), 0
    for node in nodes:
        text = ast.get_docstring(node, clean=False)
        if text and ">>>" in text:
            count += sum(1 for e in parser.get_examples(text)
                         if e.want.strip() and not e.options.get(doctest.SKIP, False))
    return count


def test_enough_modules_hold_checked_examples():
    doctested = sorted(module_name(p) for p in source_files() if _checked_examples(p))
    assert len(doctested) >= MIN_MODULES, (f"only {len(doctested)} modules hold a doctest example with a checked "
                                           f"output (at least {MIN_MODULES}): {doctested}")


def test_the_default_run_collects_the_doctests():
    pyproject = tomllib.loads((REPOSITORY / "pyproject.toml").read_text(encoding="utf-8"))
    options = pyproject["tool"]["pytest"]["ini_options"]
    assert "--doctest-modules" in options["addopts"]
    assert set(PACKAGES) <= set(options["testpaths"])
