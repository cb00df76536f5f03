"""No module reads another module's private names: ``from m import _x`` or ``obj._x`` where
``obj`` is not ``self`` / ``cls`` (the object's own class may read its own privates)."""
import ast

from tests.architecture.imports import imports_of, source_files
from tests.paths import REPOSITORY

OWN = {"self", "cls"}


def private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def test_no_private_import_across_modules():
    found = [f"{path.relative_to(REPOSITORY)}:{imp.line} imports {imp.imported}.{n}"
             for path in source_files() for imp in imports_of(path) for n in imp.names if private(n)]
    assert not found, "\n".join(found)


def test_no_private_attribute_of_another_object():
    found = []
    for path in source_files():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Attribute) and private(node.attr):
                owner = node.value
                if not (isinstance(owner, ast.Name) and owner.id in OWN):
                    found.append(f"{path.relative_to(REPOSITORY)}:{node.lineno} reads .{node.attr}")
    assert not found, "\n".join(found)
