"""docs/architecture.md's module tree names every module of the packages.

Run it alone with ``python -m pytest -m docs_tree``. A module counts as named when its file name
(without ``.py``) appears as a word in the tree's entry of its folder (``  support/  lubricant,
sfd, ...``); a small sub-package may instead be named as ``name/`` inside its parent's entry
(``cage/ (the squirrel cage: ...)``), which then covers its modules.
"""
from __future__ import annotations

import re
from pathlib import Path

import pytest

from tests.architecture.imports import PACKAGES
from tests.paths import REPOSITORY

DOC = REPOSITORY / "docs" / "architecture.md"
FOLDER_LINE = re.compile(r"^(?P<indent> *)(?P<folder>[\w.]+/)(?:\s{2,}(?P<text>.*))?$")


def tree_entries(text: str) -> dict[str, str]:
    """The module tree's entries: folder path (``physics/support``) -> its text (continuation lines joined)."""
    block = next(b for b in re.findall(r"```\n(.*?)```", text, flags=re.S) if b.startswith("physics/"))
    entries: dict[str, str] = {}
    parents: list[str] = []
    current = None
    for line in block.splitlines():
        match = FOLDER_LINE.match(line)
        if match:
            depth = len(match["indent"]) // 2
            parents = parents[:depth] + [match["folder"].rstrip("/")]
            current = "/".join(parents)
            entries[current] = match["text"] or ""
        elif current is not None:
            entries[current] += " " + line.strip()
    return entries


def named(module: Path, entries: dict[str, str]) -> bool:
    folder = module.parent.relative_to(REPOSITORY)
    text = entries.get(folder.as_posix(), "")
    if re.search(rf"(?<![\w.]){re.escape(module.stem)}\b", text):
        return True
    parent = entries.get(folder.parent.as_posix(), "")  # a sub-package named inline in its parent's entry
    return re.search(rf"(?<![\w.]){re.escape(folder.name)}/", parent) is not None


@pytest.mark.docs_tree
def test_the_module_tree_names_every_module():
    entries = tree_entries(DOC.read_text(encoding="utf-8"))
    modules = sorted(p for pkg in PACKAGES for p in (REPOSITORY / pkg).rglob("*.py") if p.name != "__init__.py")
    missing = [p.relative_to(REPOSITORY).as_posix() for p in modules if not named(p, entries)]
    assert not missing, f"docs/architecture.md's module tree does not name {len(missing)} modules: {missing}"
