"""What the command groups of ``twinrig`` share: the one spelling of an output option.

Every command that writes a file or a folder takes it as ``-o/--output``. Older spellings
(``--out``) stay accepted as hidden aliases, so scripts written against them keep working.
"""
from __future__ import annotations

import argparse
from pathlib import Path
from typing import Callable


def add_output(parser: argparse.ArgumentParser, help: str, *, required: bool = True, default=None,
               type: Callable = Path, aliases: tuple[str, ...] = ()) -> None:
    """Add ``-o/--output`` (stored as ``args.output``) and the hidden old spellings ``aliases``.

    With ``required``, one of the spellings must be given; giving two is an error.
    """
    group = parser.add_mutually_exclusive_group(required=required)
    group.add_argument("-o", "--output", type=type, default=default, help=help)
    for alias in aliases:
        group.add_argument(alias, dest="output", type=type, default=default, help=argparse.SUPPRESS)


def output_parser(subparsers, name: str, help: str, output_help: str = "output folder", *,
                  required: bool = True, default=None, type: Callable = Path,
                  aliases: tuple[str, ...] = ()) -> argparse.ArgumentParser:
    """A sub-command ``name`` that writes to ``-o/--output`` (see :func:`add_output`)."""
    parser = subparsers.add_parser(name, help=help)
    add_output(parser, output_help, required=required, default=default, type=type, aliases=aliases)
    return parser
