"""What the command groups of ``twinrig`` share: the one spelling of an output option, and the
checks on every output path, done before any work starts.

Every command that writes a file or a folder takes it as ``-o/--output`` (the one spelling).

Each command declares its output arguments (:func:`declare_outputs`, called by
:func:`add_output` and :func:`output_parser`) and gets ``--overwrite``; :func:`prepare_outputs`
(run by :func:`studies.cli.main.main` before the command) checks them with
:func:`physics.numerics.files.check_output`: twinrig never deletes or replaces a path it did
not write. The kinds of output:

- ``"file"``: an existing file is replaced only with ``--overwrite``; a folder there is refused;
- ``"folder"``: a folder the command writes files into; it must be new, empty, or an earlier
  twinrig output (its marker file) with ``--overwrite``; it is created and marked up front;
- ``"surrogate"``: a folder replaced whole when the work is done (:meth:`surrogates.base.Surrogate.save`);
  the same rule, checked up front, created only at the end.
"""
from __future__ import annotations

import argparse
import os
import shutil
from collections.abc import Callable
from pathlib import Path

from physics.numerics.checks import PathError, os_problem
from physics.numerics.files import (
    FINISHED,
    INCOMPLETE,
    MARKER,
    OutputError,
    check_output,
    discard,
    read_marker,
    record,
    remove_stale,
    set_aside,
    start_folder,
    user_path,
)

KINDS = ("file", "folder", "surrogate")


def declare_outputs(parser: argparse.ArgumentParser, **kinds: str) -> None:
    """Declare the parsed arguments (by ``dest``) that are output paths, each ``"file"``, ``"folder"``
    or ``"surrogate"``, and add ``--overwrite`` to ``parser``."""
    unknown = {dest: kind for dest, kind in kinds.items() if kind not in KINDS}
    if unknown:
        raise ValueError(f"unknown output kinds {unknown}; use one of {KINDS}")
    parser.set_defaults(output_kinds={**(parser.get_default("output_kinds") or {}), **kinds})
    if parser.get_default("overwrite") is None:
        parser.add_argument("--overwrite", action="store_true",
                            help="replace an earlier output of twinrig (never a file or folder twinrig did not write)")


def add_output(parser: argparse.ArgumentParser, help: str, *, required: bool = True, default=None,
               type: Callable = Path, kind: str = "file") -> None:
    """Add ``-o/--output`` (stored as ``args.output``, an output of ``kind``), given or not as ``required``."""
    parser.add_argument("-o", "--output", type=type, default=default, required=required, help=help)
    declare_outputs(parser, output=kind)


def output_parser(subparsers, name: str, help: str, output_help: str = "output folder", *,
                  required: bool = True, default=None, type: Callable = Path,
                  kind: str = "folder") -> argparse.ArgumentParser:
    """A sub-command ``name`` that writes to ``-o/--output`` (see :func:`add_output`)."""
    parser = subparsers.add_parser(name, help=help)
    add_output(parser, output_help, required=required, default=default, type=type, kind=kind)
    return parser


def output_paths(args: argparse.Namespace) -> dict[str, tuple[Path, str]]:
    """The declared outputs of ``args`` that were given: dest -> (path, kind)."""
    kinds = getattr(args, "output_kinds", None) or {}
    return {dest: (Path(getattr(args, dest)), kind) for dest, kind in kinds.items()
            if getattr(args, dest, None) is not None}


def input_paths(args: argparse.Namespace) -> list[Path]:
    """Every argument of ``args`` that names an existing file or folder and is not an output: a ``Path``, or
    text that reads as a path (it holds a folder separator or a suffix; a choice such as ``gp`` does not).
    The inputs a command names in ``rewritable_inputs`` (read whole before its output replaces them, such as
    ``--resume-from``) are left out."""
    outputs = set(getattr(args, "output_kinds", None) or {}) | set(getattr(args, "rewritable_inputs", ()))
    found = []
    for dest, value in vars(args).items():
        if dest in outputs or dest == "output_kinds":
            continue
        for item in value if isinstance(value, (list, tuple)) else [value]:
            looks = isinstance(item, Path) or (isinstance(item, str) and (os.sep in item or Path(item).suffix))
            if looks and str(item) and os.path.lexists(item):
                found.append(Path(item))
    return found


def _inside(inner: str, outer: str) -> bool:
    return inner != outer and inner.startswith(outer.rstrip(os.sep) + os.sep)


def check_distinct(outputs: dict[str, tuple[Path, str]], inputs: list[Path]) -> None:
    """Refuse outputs that are (after links are followed) an input, a folder holding an input, the same path as
    another output, or inside a folder another output replaces whole. A file inside an input folder is allowed
    (``identify raw -o raw/k.csv``: identify skips such tables), and replaced only with ``--overwrite``."""
    real_in = {os.path.realpath(p): p for p in inputs}
    seen: dict[str, tuple[Path, str]] = {}
    for path, kind in outputs.values():
        real = os.path.realpath(path)
        for where, given in real_in.items():
            if real == where:
                raise OutputError(f"{path} is also an input of this command ({given}); give another output name")
            if kind != "file" and _inside(where, real):
                raise OutputError(f"the output folder {path} holds the input {given}; give another output folder")
        for other, (other_path, other_kind) in seen.items():
            if real == other or (other_kind == "surrogate" and _inside(real, other)) or (
                    kind == "surrogate" and _inside(other, real)):
                raise OutputError(f"the outputs {other_path} and {path} are the same place; give each its own")
        seen[real] = (path, kind)


def prepare_outputs(args: argparse.Namespace) -> list[Path]:
    """Check every declared output of ``args`` before the work (:func:`check_distinct`, then
    :func:`physics.numerics.files.check_output`); set an earlier twinrig ``"folder"`` output aside given
    ``--overwrite`` (it is removed when the new one is finished, put back when the run fails before writing
    anything), create the new ones and mark them as being written. Returns the folders created here
    (see :func:`discard_empty`)."""
    overwrite = bool(getattr(args, "overwrite", False))
    paths = output_paths(args)
    check_distinct(paths, input_paths(args))
    for path, kind in paths.values():
        check_output(path, "file" if kind == "file" else "folder", overwrite)
    created: list[Path] = []
    for path, kind in paths.values():
        created += _make_folders(path.parent)  # missing folders above an output are made now
        if kind == "folder":
            remove_stale(path)  # what runs killed before they finished left beside it, where twinrig's whole
            if path.is_dir() and any(p.name != MARKER for p in path.iterdir()):
                aside = set_aside(path)
                args.outputs_aside = {**getattr(args, "outputs_aside", {}), str(path): aside}
                path.mkdir()
            created += _make_folders(path)
            start_folder(path, _what(args))
    return created


def _what(args: argparse.Namespace) -> str:
    return f"twinrig {getattr(args, 'command', '')} {getattr(args, 'study', '') or ''}".strip() + " output"


def finish_outputs(args: argparse.Namespace, finished: bool) -> None:
    """Record the ``"folder"`` outputs of this run with the hash of each file written: marked finished
    only when the command ended well, else marked incomplete (an interrupted run's folder says so)."""
    for path, kind in output_paths(args).values():
        data = read_marker(path) if kind == "folder" and path.is_dir() else None
        if data is not None and (data.get("process") or {}).get("pid") == os.getpid():
            wrote = any(p.name != MARKER for p in path.iterdir())
            aside = getattr(args, "outputs_aside", {}).pop(str(path), None)
            if not finished and not wrote:  # nothing written: the folder as it was before the run
                (path / MARKER).unlink(missing_ok=True)
                if aside is not None:
                    path.rmdir()
                    aside.rename(path)
                continue
            try:
                record(path, _what(args), FINISHED if finished else INCOMPLETE)
            except OSError as error:  # disk full: the folder stays marked as being written, never finished
                if finished:
                    raise PathError(path, f"cannot record the finished output ({os_problem(error)})") from error
            if aside is not None:
                discard(aside)


def _make_folders(folder: Path) -> list[Path]:
    """Create ``folder`` and its missing parents; return the folders created, outermost first."""
    missing = []
    while not folder.exists() and folder != folder.parent:
        missing.append(folder)
        folder = folder.parent
    for made in reversed(missing):
        with user_path(made, "cannot create the folder"):
            made.mkdir()
    return missing[::-1]


def discard_empty(folders: list[Path]) -> None:
    """Remove the folders :func:`prepare_outputs` created (innermost first) that still hold nothing
    but the marker, so that a failed command leaves no trace."""
    for folder in reversed(folders):
        if folder.is_dir() and all(p.name == MARKER for p in folder.iterdir()):
            shutil.rmtree(folder)
