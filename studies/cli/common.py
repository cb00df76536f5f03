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
  twinrig output (its marker file) with ``--overwrite``; the command writes into a private sibling
  ``.NAME.tmp-PID`` (marked as being written) that is swapped in when it ends (:func:`publish`);
- ``"surrogate"``: a folder replaced whole when the work is done (:meth:`surrogates.base.Surrogate.save`);
  the same rule, checked up front, created only at the end.

Every output is locked for the whole run (``.NAME.lock`` beside it, recording host, process, start and
command: :mod:`physics.numerics.locks`), so a second run on it stops at once naming the first. The marker of
a folder records only the files the run wrote; what appears in the folder while the run writes (a user's
file, a file a user's hook writes) is kept, unrecorded, and so never deleted by a later ``--overwrite``.
Every input that names an existing path must be a regular file or a folder: a FIFO, a socket or a device
would block its reader for ever.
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
    foreign_entries,
    record,
    regular_file,
    remove_stale,
    start_folder,
    temporary_name,
    user_path,
)
from physics.numerics.locks import release, take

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
    :func:`physics.numerics.files.check_output`), take each one's lock for the whole run
    (:func:`physics.numerics.locks.take`: a second run on the same output stops here, naming the first), and
    point each ``"folder"`` output at a private sibling ``.NAME.tmp-PID`` that the command writes into, marked
    as being written; :func:`finish_outputs` swaps it in. Returns the folders created here (see
    :func:`discard_empty`); :func:`release_outputs` gives the locks back."""
    overwrite = bool(getattr(args, "overwrite", False))
    paths = output_paths(args)
    inputs = input_paths(args)
    for given in inputs:  # a FIFO, socket or device would block its reader for ever: refused before any work
        if not os.path.isdir(given):
            regular_file(given, "input file")
    check_distinct(paths, inputs)
    for path, kind in paths.values():
        check_output(path, "file" if kind == "file" else "folder", overwrite)
    created: list[Path] = []
    args.held_outputs = []
    args.staged = {}
    for dest, (path, kind) in paths.items():
        created += _make_folders(path.parent)  # missing folders above an output are made now
        if take(path):
            args.held_outputs.append(path)
        check_output(path, "file" if kind == "file" else "folder", overwrite)  # again, now that it is ours
        if kind == "folder":
            remove_stale(path)  # what runs killed before they finished left beside it, where twinrig's whole
            stage = temporary_name(path)
            if stage.exists() or stage.is_symlink():
                raise OutputError(f"{stage} is in the way (not twinrig's whole); remove it and try again")
            with user_path(stage, "cannot create the folder"):
                stage.mkdir()
            start_folder(stage, _what(args))
            args.staged[dest] = (path, stage)
            setattr(args, dest, stage)
    return created


def _what(args: argparse.Namespace) -> str:
    return f"twinrig {getattr(args, 'command', '')} {getattr(args, 'study', '') or ''}".strip() + " output"


def finish_outputs(args: argparse.Namespace, finished: bool) -> None:
    """Record each ``"folder"`` output the run wrote into its private sibling, with the hash of every file in it
    (the run's own, and only those): marked finished only when the command ended well, else incomplete; then swap
    it in at the output path (:func:`publish`). A sibling the run wrote nothing into is removed, the path left as
    it was."""
    staged = getattr(args, "staged", None) or {}
    while staged:
        dest, (path, stage) = staged.popitem()
        setattr(args, dest, path)
        if not stage.is_dir() or stage.is_symlink():
            continue
        if all(p.name == MARKER for p in stage.iterdir()):  # nothing written: no trace left
            shutil.rmtree(stage)
            continue
        try:
            record(stage, _what(args), FINISHED if finished else INCOMPLETE)
        except OSError as error:  # disk full: the sibling stays marked as being written, never finished
            if finished:
                raise PathError(path, f"cannot record the finished output ({os_problem(error)})") from error
        publish(stage, path)


def publish(stage: Path, path: Path) -> None:
    """Swap the finished folder ``stage`` in at ``path``, deleting nothing twinrig did not write.

    ``path`` was checked before the run (new, empty, or an earlier twinrig output given ``--overwrite``) and has
    been locked since; what appeared in it during the run (a user's file, a hook's) is not twinrig's: it is
    moved into the new folder under its own name, and the new marker does not record it (so a later
    ``--overwrite`` refuses to replace it). Only the earlier output's own entries, unchanged, are removed. Where
    such an entry has the name of one the run wrote, nothing is replaced and the new output is kept beside, under
    a visible name the error gives."""
    if not path.exists() and not path.is_symlink():
        stage.rename(path)
        return
    foreign = foreign_entries(path) if path.is_dir() and not path.is_symlink() else [""]
    clash = [rel for rel in foreign if not rel or os.path.lexists(stage / rel) or any(
        (stage / parent).is_file() for parent in Path(rel).parents if str(parent) != ".")]
    if clash:
        kept = path.with_name(f"{path.name}.twinrig-{os.getpid()}")
        stage.rename(kept)
        what = f"{clash[0]} appeared in it" if clash[0] else "it became a file or link"
        raise OutputError(f"{path}: {what} during the run, not written by twinrig, where the run writes; nothing there "
                          f"was replaced: the new output is in {kept}")
    old = temporary_name(path.with_name(f"{path.name}.old"))
    if old.exists() or old.is_symlink():
        raise OutputError(f"{old} is in the way (left by an interrupted run?); remove it and try again; the new "
                          f"output is in {stage}")
    path.rename(old)
    try:
        stage.rename(path)
    except BaseException:
        old.rename(path)
        raise
    moved: list[str] = []
    for rel in sorted(foreign):
        if any(rel.startswith(m + os.sep) for m in moved):
            continue
        (path / rel).parent.mkdir(parents=True, exist_ok=True)
        (old / rel).rename(path / rel)
        moved.append(rel)
    if not foreign_entries(old):  # the earlier output's own files, as it recorded them
        shutil.rmtree(old)


def release_outputs(args: argparse.Namespace) -> None:
    """Give back the output locks :func:`prepare_outputs` took."""
    for path in getattr(args, "held_outputs", None) or []:
        release(path)
    args.held_outputs = []


def shown(args: argparse.Namespace, text: str) -> str:
    """``text`` with each private sibling's name replaced by the output path it stands for (what the user gave)."""
    for path, stage in (getattr(args, "staged", None) or {}).values():
        text = text.replace(str(stage), str(path))
    return text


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
