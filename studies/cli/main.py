"""The ``twinrig`` command line.

Each command group lives in its own module with a ``register(commands, studies)`` function
that adds its sub-commands: ``commands`` are the top-level sub-parsers (``twinrig X``),
``studies`` those of ``twinrig study X``. A command's handler is stored as ``func`` in the
parser defaults and receives the parsed arguments; it returns an exit code.
"""
from __future__ import annotations

import argparse
import importlib
import sys

# command modules, in the order their commands appear in --help
COMMAND_MODULES = (
    "studies.cli.support",
    "studies.cli.rig",
    "studies.cli.surrogates",
    "studies.cli.drivetrain",
    "studies.cli.diagnose",
    "studies.cli.uq",
    "studies.cli.runup",
    "studies.cli.cage",
)


class UserError(Exception):
    """An error caused by the user's input: printed without a traceback, exit code 2."""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="twinrig",
        description="Surrogate models and UQ for machine supports and drivetrains.",
    )
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")
    study = commands.add_parser("study", help="run a study (figures and tables in an output folder)")
    studies = study.add_subparsers(dest="study", metavar="STUDY")
    study.set_defaults(func=lambda args: _missing(study))
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as error:
            if error.name == name:  # that command group is not part of this build
                continue
            raise
        module.register(commands, studies)
    return parser


def _missing(parser: argparse.ArgumentParser) -> int:
    parser.print_help(sys.stderr)
    return 2


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        return _missing(parser)
    try:
        return int(args.func(args) or 0)
    except (UserError, ValueError, FileNotFoundError) as error:
        print(f"twinrig: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("twinrig: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
