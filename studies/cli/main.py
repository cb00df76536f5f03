"""The ``twinrig`` command line.

Each command group lives in its own module with a ``register(commands, studies)`` function
that adds its sub-commands: ``commands`` are the top-level sub-parsers (``twinrig X``),
``studies`` those of ``twinrig study X``. A command's handler is stored as ``func`` in the
parser defaults and receives the parsed arguments; it returns an exit code.
"""
from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import shlex
import sys
import traceback
import warnings
from pathlib import Path

from physics.numerics.checks import InputError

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

# exit codes: 2 the user's input is refused (one line); 70 a bug in twinrig (traceback), EX_SOFTWARE of sysexits.h
USAGE, BUG, INTERRUPTED, BROKEN_PIPE = 2, 70, 130, 141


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
    """The parser of ``twinrig`` and of each sub-command: help with defaults (:class:`DefaultsFormatter`).

    An option is taken only as spelled in the help, never abbreviated (``--out`` is not ``--output``): a
    script's command line means the same when a later version adds an option of the same prefix."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", DefaultsFormatter)
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)


def build_parser() -> argparse.ArgumentParser:
    from studies.cli.common import declare_outputs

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
    declare_outputs(report, output="file")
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
    from physics.numerics.files import check_output
    from studies.cli.common import check_distinct
    from studies.html_report import write_index

    output = args.output
    if output is None:  # the default is known only now: checked here as every output is before the work
        folders = [str(f.resolve()) for f in args.folders]
        common = Path(os.path.commonpath(folders))
        output = (common.parent if len(folders) == 1 else common) / "index.html"
        check_distinct({"output": (output, "file")}, list(args.folders))
        check_output(output, "file", args.overwrite)
    print(f"wrote {write_index(args.folders, output)}: {len(args.folders)} runs")
    return 0


def _missing(parser: argparse.ArgumentParser) -> int:
    parser.print_help(sys.stderr)
    return 2


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    print(f"twinrig: warning: {message}", file=sys.stderr)


def _report_bug(argv: list[str] | None) -> int:
    """Print the traceback of the exception being handled and say that it is a bug to report."""
    from surrogates.provenance import code_version

    traceback.print_exc()
    try:
        version = code_version()
    except Exception:  # the bug report must not fail in turn
        version = "unknown"
    command = shlex.join(["twinrig", *map(str, sys.argv[1:] if argv is None else argv)])
    print(f"twinrig: this is a bug in twinrig, not in your input: please report it with the traceback above, "
          f"the command line ({command}) and the version ({version})", file=sys.stderr)
    return BUG


def main(argv: list[str] | None = None) -> int:
    """Run one command and return its exit code.

    An error in the user's input (a bad value, file or path: :class:`~physics.numerics.checks.InputError`,
    or a request too large for the memory) is one line ``twinrig: error: ...`` on stderr and exit code 2.
    Any other exception is a bug in twinrig: its traceback is printed, with a line asking to report it,
    and the exit code is 70."""
    from studies.cli.common import finish_outputs, prepare_outputs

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
            finish_outputs(args, finished=code == 0)
        except (InputError, MemoryError) as error:
            _clean_up(args, created)
            text = str(error) or "not enough memory for this run; ask for a smaller one"
            print(f"twinrig: error: {text}", file=sys.stderr)
            return USAGE
        except KeyboardInterrupt:
            _clean_up(args, created)
            print("twinrig: interrupted", file=sys.stderr)
            return INTERRUPTED
        except BrokenPipeError:  # the reader of the output went away (`| head`): neither a bug nor an error
            _clean_up(args, created)
            _silence_stdout()
            return BROKEN_PIPE
        except Exception:
            code = _report_bug(argv)
            _clean_up(args, created)
            return code
    return code


def _silence_stdout() -> None:
    """Point stdout at the null device, so that flushing it at exit does not fail on the closed pipe again."""
    with contextlib.suppress(OSError, ValueError):  # no file descriptor (a captured stream): nothing to flush to
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())


def _clean_up(args, created: list[Path]) -> None:
    """After a failed command: remove the empty output folders made for it, mark the others incomplete."""
    from studies.cli.common import discard_empty, finish_outputs

    discard_empty(created)
    finish_outputs(args, finished=False)


if __name__ == "__main__":
    sys.exit(main())
