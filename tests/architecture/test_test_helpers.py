"""Test modules import no test module: what tests share lives in a helper module (tests/helpers.py and the
data modules beside it), so that running, moving or deleting one test file never breaks another."""
from __future__ import annotations

import ast

from tests.paths import REPOSITORY


def _is_test_module(dotted: str) -> bool:
    last = dotted.rpartition(".")[2]
    return last.startswith("test_") or last == "conftest"


def imported_test_modules(source: str, module: str) -> list[str]:
    """The test modules (``test_*``, ``conftest``) that ``source``, the module ``module``, imports from."""
    package = module.rpartition(".")[0]
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [a.name for a in node.names if _is_test_module(a.name)]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:  # relative: from the package up (level - 1) steps
                parts = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                base = ".".join([*parts, base] if base else parts)
            targets = [base] + [f"{base}.{a.name}" for a in node.names if not node.module or node.level]
            found += [t for t in targets if t.startswith("tests") and _is_test_module(t)]
    return found


def test_no_test_module_imports_another():
    bad = {}
    for path in sorted((REPOSITORY / "tests").rglob("*.py")):
        module = ".".join(path.relative_to(REPOSITORY).with_suffix("").parts)
        hits = imported_test_modules(path.read_text(encoding="utf-8"), module)
        if hits:
            bad[str(path.relative_to(REPOSITORY))] = hits
    assert not bad, f"move what these import into tests/helpers.py: {bad}"


def test_the_rule_sees_absolute_and_relative_imports():
    assert imported_test_modules("from tests.studies.cli.test_fuzz import WRITERS\n", "tests.x.test_y") == [
        "tests.studies.cli.test_fuzz"]
    assert imported_test_modules("from .test_config import MALFORMED\n", "tests.physics.support.test_z") == [
        "tests.physics.support.test_config"]
    assert imported_test_modules("from . import conftest\n", "tests.studies.cli.test_z") == [
        "tests.studies.cli.conftest"]
    assert imported_test_modules("import tests.uq.test_sobol\n", "tests.a") == ["tests.uq.test_sobol"]
    assert imported_test_modules("from tests.helpers import tree\nfrom tests.paths import REPOSITORY\n",
                                 "tests.a.test_b") == []
