"""Modules stay small enough to read in one sitting: one concept each, split along its seams."""
from tests.architecture.imports import source_files
from tests.paths import REPOSITORY

MAX_LINES = 450  # "about 400": a module past this wants splitting along a seam


def test_no_module_over_the_limit():
    long = {str(p.relative_to(REPOSITORY)): n for p in source_files()
            if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_LINES}
    assert not long, f"modules over {MAX_LINES} lines: {long}"
