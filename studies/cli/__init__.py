"""The ``twinrig`` command line: ``main`` and one module per command group."""
from studies.cli.main import main

__all__ = ["main"]
