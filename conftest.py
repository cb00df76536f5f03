"""Doctest collection of the packages (``--doctest-modules`` in pyproject's ``addopts``).

Only the modules whose docstrings hold ``>>>`` examples are collected as doctest modules: the
others are not imported for nothing (torch, Dask, scikit-fem), and the examples' count is
checked in ``tests/architecture/test_doctests.py``.
"""
from pathlib import Path

ROOT = Path(__file__).parent
PACKAGES = ("physics", "surrogates", "uq", "studies")


def pytest_ignore_collect(collection_path, config):
    """Skip a package module without examples as a doctest module."""
    path = Path(collection_path)
    if path.suffix != ".py" or not config.getoption("doctestmodules", False):
        return None
    try:
        relative = path.resolve().relative_to(ROOT)
    except ValueError:
        return None
    if relative.parts[0] not in PACKAGES:
        return None
    if ">>>" not in path.read_text(encoding="utf-8"):
        return True
    return None
