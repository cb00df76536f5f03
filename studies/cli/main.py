"""The ``twinrig`` command line.

Each command group lives in its own module with a ``register(commands, studies)`` function
that adds its sub-commands: ``commands`` are the top-level sub-parsers (``twinrig X``),
``studies`` those of ``twinrig study X``. A command's handler is stored as ``func`` in the
parser defaults and receives the parsed arguments; it returns an exit code.
"""
from __future__ import annotations

import argparse
import importlib
import os
import sys
import warnings
from pathlib import Path

# command modules, in the order their commands appear in --help
COMMAND_MODULES = (
    "studies.cli.configs",
    "studies.cli.support",
    "studies.cli.rig",
    "studies.cli.surrogates",
    "studies.cli.drivetrain",
    "studies.cli.diagnose",
    "studies.cli.uq",
    "studies.cli.multifidelity",
    "studies.cli.runup",
    "studies.cli.cage",
)


class UserError(Exception):
    """An error caused by the user's input: printed without a traceback, exit code 2."""


class DefaultsFormatter(argparse.HelpFormatter):
    """Help that names every option's default: ``(default: X)`` is added unless the help text
    already says ``default``; options without a value (flags, None) get nothing."""

    def _get_help_string(self, action):
        text, default = action.help or "", action.default
        sequence = isinstance(default, (list, tuple))
        shown = default is not None and default is not False and default is not argparse.SUPPRESS and (
            not sequence or len(default) > 0)
        if action.option_strings and shown and "default" not in text.lower() and text is not argparse.SUPPRESS:
            text += f" (default: {' '.join(map(str, default)) if sequence else default})"
        return text


class Parser(argparse.ArgumentParser):
    """The parser of ``twinrig`` and of each sub-command: help with defaults (:class:`DefaultsFormatter`)."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", DefaultsFormatter)
        super().__init__(*args, **kwargs)


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog="twinrig",
        description="Surrogate models and UQ for machine supports and drivetrains.",
    )
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")
    report = commands.add_parser("report", help="join the report.html of several runs into one index page",
                                 description="Write one HTML index page that links the report.html of each run "
                                 "folder (every study and `twinrig diagnose -o DIR` write one) with its headline "
                                 "and first figure.")
    report.add_argument("folders", nargs="+", type=Path, metavar="DIR", help="run folders holding report.json")
    report.add_argument("-o", "--output", type=Path,
                        help="index page to write (default: index.html in the folders' common parent)")
    report.set_defaults(func=_report)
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


def _report(args) -> int:
    from studies.html_report import write_index

    output = args.output
    if output is None:
        folders = [str(f.resolve()) for f in args.folders]
        common = Path(os.path.commonpath(folders))
        output = (common.parent if len(folders) == 1 else common) / "index.html"
    print(f"wrote {write_index(args.folders, output)}: {len(args.folders)} runs")
    return 0


def _missing(parser: argparse.ArgumentParser) -> int:
    parser.print_help(sys.stderr)
    return 2


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    print(f"twinrig: warning: {message}", file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    """Run one command; an error in the user's input (a bad file or path, a value out of range)
    is one line ``twinrig: error: ...`` on stderr and exit code 2, never a traceback."""
    from studies.cli.common import discard_empty, prepare_outputs

    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        return _missing(parser)
    from studies.html_report import invoked_as

    created = []
    with warnings.catch_warnings():
        warnings.showwarning = _show_warning
        try:
            created = prepare_outputs(args)  # every output path checked before the work starts
            with invoked_as(sys.argv[1:] if argv is None else argv):  # the reports' command line
                code = int(args.func(args) or 0)
        except (UserError, ValueError, OSError, MemoryError) as error:
            # ValueError covers the input checks, bad numbers (LinAlgError), CSV, JSON, codec and Arrow
            # errors; OSError missing, unreadable or unwritable paths
            discard_empty(created)
            text = str(error) or ("not enough memory for this run; ask for a smaller one"
                                  if isinstance(error, MemoryError) else type(error).__name__)
            print(f"twinrig: error: {text}", file=sys.stderr)
            return 2
        except KeyboardInterrupt:
            discard_empty(created)
            print("twinrig: interrupted", file=sys.stderr)
            return 130
    return code


if __name__ == "__main__":
    sys.exit(main())
