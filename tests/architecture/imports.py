"""The project's import graph, read from the source with ``ast`` (nothing is imported)."""
from __future__ import annotations

import ast
from dataclasses import dataclass
from pathlib import Path

from tests.paths import REPOSITORY

PACKAGES = ("physics", "surrogates", "uq", "studies")


@dataclass(frozen=True)
class Import:
    importer: str  # dotted module name
    imported: str  # dotted module name (or module.attribute for "from m import name")
    names: tuple[str, ...]
    line: int


def module_name(path: Path) -> str:
    parts = path.relative_to(REPOSITORY).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def source_files() -> list[Path]:
    return sorted(p for pkg in PACKAGES for p in (REPOSITORY / pkg).rglob("*.py"))


def modules() -> dict[str, Path]:
    return {module_name(p): p for p in source_files()}


def imports_of(path: Path) -> list[Import]:
    """Every import statement of the file, at module level or inside functions."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    me = module_name(path)
    package = me if path.name == "__init__.py" else me.rpartition(".")[0]
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [Import(me, a.name, (), node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, base] if base else anchor)
            out.append(Import(me, base, tuple(a.name for a in node.names), node.lineno))
    return out


def internal_edges() -> list[tuple[str, str, int]]:
    """(importer, imported module, line) for imports of the project's own modules.

    ``from package import name`` counts as an import of ``package.name`` when that is a module.
    """
    known = modules()
    edges = []
    for name, path in known.items():
        for imp in imports_of(path):
            if imp.imported.split(".")[0] not in PACKAGES:
                continue
            targets = [f"{imp.imported}.{n}" for n in imp.names if f"{imp.imported}.{n}" in known]
            for target in targets or [imp.imported]:
                edges.append((name, target, imp.line))
    return edges
