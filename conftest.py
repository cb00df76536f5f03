"""Doctest collection of the packages (``--doctest-modules`` in pyproject's ``addopts``).

Only the modules whose docstrings hold ``>>>`` examples are collected as doctest modules: the
others are not imported for nothing (torch, Dask, scikit-fem), and the examples' count is
checked in ``tests/architecture/test_doctests.py``.
"""
from pathlib import Path

ROOT = Path(__file__).parent
PACKAGES = ("physics", "surrogates", "uq", "studies")
# Modules whose examples read the user's own files; collected again once their lines carry
# ``# doctest: +SKIP`` (uq/diagnosis/__init__.py: the from_toml, diagnose and d.verdict lines).
USER_FILE_EXAMPLES = {"uq/diagnosis/__init__.py"}


def pytest_ignore_collect(collection_path, config):
    """Skip a package module without examples (or with examples on the user's files) as a doctest module."""
    path = Path(collection_path)
    if path.suffix != ".py" or not config.getoption("doctestmodules", False):
        return None
    try:
        relative = path.resolve().relative_to(ROOT)
    except ValueError:
        return None
    if relative.parts[0] not in PACKAGES:
        return None
    if relative.as_posix() in USER_FILE_EXAMPLES or ">>>" not in path.read_text(encoding="utf-8"):
        return True
    return None
