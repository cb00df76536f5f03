"""Files: atomic writes (every file the project writes appears whole or not at all), the
rule for output paths (never delete or replace what twinrig did not write) and read-only
configuration read from TOML.

A writer writes to a temporary name beside the target (same folder, hence the same file
system) and renames it into place with ``os.replace``, which is atomic on POSIX and Windows.
An interrupted run leaves at most a hidden ``.NAME.tmp-PID`` file, never a half-written
``NAME``. Files get the ordinary permissions of ``open`` (the user's umask), not 0600.

>>> atomic_write("out/summary.json", json.dumps(result))  # doctest: +SKIP
>>> with atomic_path("out/figure.png") as tmp:  # doctest: +SKIP
...     fig.savefig(tmp, format="png")

What twinrig owns (the one rule, :func:`check_output`): what it recorded, with content hashes,
when it wrote it. A folder twinrig writes carries the marker :data:`MARKER`, which lists every
file in it with its SHA-256, every sub-folder, the state of the run (``running`` while it
writes, ``finished`` only when the command ended well, ``incomplete`` when it failed) and the
process. A folder is replaced or emptied only if every entry in it is one the marker records
and still has the recorded hash (no link, nothing added, nothing edited); a marker that lists
hashes that do not match, a marker without hashes, or a folder left ``running`` by a run
that was killed gives twinrig nothing. A file output that exists is replaced only with
``overwrite``; a symbolic link is never written through. JSON twinrig writes is strict (no
``NaN`` or ``Infinity`` tokens: :func:`strict_dumps`, and every ``.json`` through
:func:`atomic_write`). :func:`replace_folder`, :func:`set_aside` and :func:`discard` are the places a
folder is replaced or removed.
"""
from __future__ import annotations

import glob
import hashlib
import json
import math
import os
import shutil
import socket
import tempfile
import time
import tomllib
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from types import MappingProxyType
from typing import Any

from physics.numerics.checks import InputError, PathError, os_problem


def temporary_name(path: str | Path) -> Path:
    """A hidden temporary path beside ``path`` (same file system, so the rename is atomic)."""
    path = Path(path)
    return path.with_name(f".{path.name}.tmp-{os.getpid()}")


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path to write; on success rename it to ``path``, on error remove it.

    The writer must name the format explicitly where it is guessed from the suffix (the
    temporary name ends in ``.tmp-PID``), e.g. ``savefig(tmp, format="png")``.
    """
    path = Path(path)
    tmp = temporary_name(path)
    try:
        yield tmp
        os.replace(tmp, path)
    except OSError as error:  # disk full, file-size limit, permissions: the user's to fix; say which file
        raise PathError(path, f"cannot write it ({os_problem(error)})") from error
    finally:
        if tmp.exists():
            tmp.unlink()


def atomic_write(path: str | Path, data: bytes | str, *, encoding: str = "utf-8") -> Path:
    """Write ``data`` (bytes, or text in ``encoding``) to ``path`` atomically; return the path."""
    if isinstance(data, str) and Path(path).suffix == ".json" and ("NaN" in data or "Infinity" in data):
        data = strict_json(data)  # JSON twinrig writes is strict: no NaN or Infinity tokens, null instead
    payload = data.encode(encoding) if isinstance(data, str) else bytes(data)
    with atomic_path(path) as tmp, open(tmp, "wb") as handle:
        handle.write(payload)
        handle.flush()
        os.fsync(handle.fileno())
    return Path(path)


MARKER = ".twinrig-output.json"
FINISHED, RUNNING, INCOMPLETE = "finished", "running", "incomplete"


@contextmanager
def user_path(path: str | Path, doing: str = "cannot read it") -> Iterator[None]:
    """Turn an ``OSError`` raised inside the block (missing file, permission denied, a folder where a file
    is expected, disk full) into a :class:`~physics.numerics.checks.PathError` naming ``path``: a problem
    of the user's files, reported in one line, with the ``OSError`` chained as its cause.

    >>> try:
    ...     with user_path("no-such-file.csv"):
    ...         text = Path("no-such-file.csv").read_text()
    ... except PathError as error:
    ...     print(error, "| cause:", type(error.__cause__).__name__)
    no-such-file.csv: cannot read it (No such file or directory) | cause: FileNotFoundError
    """
    try:
        yield
    except PathError:
        raise
    except OSError as error:
        raise PathError(path, f"{doing} ({os_problem(error)})") from error


class OutputError(InputError):
    """An output path that twinrig must not (or cannot) write; the message names the path."""


def strict_json(text: str) -> str:
    """``text`` (JSON) with every ``NaN``/``Infinity`` token made ``null``: strict JSON that any reader takes."""
    try:
        value = json.loads(text, parse_constant=lambda _: None)
    except ValueError:
        return text  # not JSON at all: the writer's business
    return json.dumps(value, indent=1, allow_nan=False)


def _finite_or_none(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _finite_or_none(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite_or_none(v) for v in value]
    return value


def strict_dumps(value: Any, indent: int | None = 2, **kwargs: Any) -> str:
    """``json.dumps`` that writes strict JSON: a non-finite float becomes ``null`` (never ``NaN``/``Infinity``)."""
    text = json.dumps(value, indent=indent, **kwargs)  # default= and the like convert first
    if "NaN" not in text and "Infinity" not in text:
        return text
    return json.dumps(_finite_or_none(json.loads(text)), indent=indent, allow_nan=False)


def file_hash(path: str | Path) -> str:
    """SHA-256 of the file's bytes (hex)."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def first_existing(path: Path) -> Path:
    """The nearest ancestor of ``path`` (or ``path`` itself) that exists."""
    path = Path(os.path.abspath(path))
    while not path.exists() and path != path.parent:
        path = path.parent
    return path


def name_limit(folder: Path) -> int:
    """The longest file name (bytes) the file system of ``folder`` takes."""
    try:
        return int(os.pathconf(folder, "PC_NAME_MAX"))
    except (OSError, ValueError, AttributeError):
        return 255


def check_parent(path: str | Path) -> Path:
    """Check that the folder of ``path`` exists or can be created, that it is writable, and that the
    name (and the temporary name it is written under) fits the file system."""
    path = Path(path)
    if not str(path) or path.name in ("", ".", ".."):
        raise OutputError(f"{str(path)!r} is not a usable output name")
    parts = path.parts
    if any(part == ".." and parts[i - 1] != ".." for i, part in enumerate(parts) if i > 0):
        raise OutputError(f"{path}: give the output path without 'NAME/..' inside it (write the folder it means)")
    base = first_existing(path.parent)
    if not base.is_dir():
        raise OutputError(f"{path}: {base} is a file, not a folder, so {path.name} cannot be written under it")
    longest = max(len(os.fsencode(part)) for part in Path(os.path.abspath(path)).relative_to(base).parts)
    if longest + len(f"..old.tmp-{os.getpid()}") > name_limit(base):
        raise OutputError(f"{path}: a name of {longest} bytes is too long for this file system "
                          f"(at most {name_limit(base) - len(f'..old.tmp-{os.getpid()}')} here)")
    try:  # a real probe: permissions, read-only mounts and pseudo file systems (/sys) all show here
        fd, probe = tempfile.mkstemp(prefix=".twinrig-probe-", dir=base)
        os.close(fd)
        os.unlink(probe)
    except OSError as error:
        raise OutputError(f"{path}: cannot write in the folder {base} ({error.strerror or error})") from error
    return path


def read_marker(folder: str | Path) -> dict | None:
    """twinrig's marker in ``folder`` (None: none, or not one twinrig could have written)."""
    marker = Path(folder) / MARKER
    if marker.is_symlink():
        return None
    try:
        data = json.loads(marker.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict) or data.get("written_by") != "twinrig" or not isinstance(data.get("files"), dict):
        return None
    return data


def marked_files(folder: str | Path) -> list[str] | None:
    """The files (relative paths) twinrig's marker in ``folder`` records (None: no readable marker)."""
    data = read_marker(folder)
    return None if data is None else sorted(data["files"])


def _tree(folder: Path) -> tuple[list[Path], list[Path], list[Path]]:
    """Files, folders and symbolic links under ``folder`` (links are not followed), relative to it."""
    files, folders, links = [], [], []
    for root, dirs, names in os.walk(folder):
        for name in dirs + names:
            full = Path(root) / name
            rel = full.relative_to(folder)
            if full.is_symlink():
                links.append(rel)
            elif full.is_dir():
                folders.append(rel)
            elif rel != Path(MARKER):
                files.append(rel)
        dirs[:] = [d for d in dirs if not (Path(root) / d).is_symlink()]
    return files, folders, links


def record(folder: str | Path, what: str, state: str = FINISHED) -> Path:
    """Write twinrig's marker into ``folder``, recording every file it now holds with its content hash.

    Call it when twinrig alone has written the folder's contents: ``state`` says whether the run finished
    (:data:`FINISHED`), failed (:data:`INCOMPLETE`) or is still writing (:data:`RUNNING`, nothing recorded).
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    files, folders, _ = _tree(folder) if state != RUNNING else ([], [], [])
    body = {"written_by": "twinrig", "what": what, "state": state,
            "files": {str(f): file_hash(folder / f) for f in sorted(files)},
            "folders": sorted(str(f) for f in folders),
            "process": {"pid": os.getpid(), "host": socket.gethostname(), "started": time.time()}}
    return atomic_write(folder / MARKER, json.dumps(body, indent=1))


def mark_folder(folder: str | Path, what: str, files: list[str] | None = None) -> Path:
    """Mark ``folder`` finished: twinrig wrote everything in it (``files`` is accepted and ignored: the
    marker records what the folder holds, with hashes)."""
    return record(folder, what, FINISHED)


def start_folder(folder: str | Path, what: str) -> Path:
    """Mark ``folder`` as being written by this run (an interrupted run's folder stays marked so)."""
    return record(folder, what, RUNNING)


def rerecord(folder: str | Path, *names: str) -> None:
    """After twinrig rewrote ``names`` in its own ``folder``, record their new hashes (a folder twinrig does
    not own, or a name its marker does not record, is left as it is)."""
    data = read_marker(folder)
    if data is None or foreign_entries(Path(folder), ignore=names):
        return
    for name in names:
        if name in data["files"]:
            data["files"][name] = file_hash(Path(folder) / name)
    atomic_write(Path(folder) / MARKER, json.dumps(data, indent=1))


def foreign_entries(folder: Path, ignore: tuple[str, ...] = ()) -> list[str]:
    """What in ``folder`` twinrig cannot show it wrote: every entry without a marker; else each file the
    marker does not record or whose content changed since, each unrecorded folder, every link."""
    data = read_marker(folder)
    files, folders, links = _tree(folder)
    if data is None:
        return sorted({str(p.parts[0]) for p in files + folders + links} | ({MARKER} if (folder / MARKER).exists()
                                                                              else set()))
    recorded, known = data["files"], set(data.get("folders") or [])
    changed = [str(f) for f in files if str(f) not in ignore and (
        str(f) not in recorded or file_hash(folder / f) != recorded[str(f)])]
    unknown = [str(f) for f in folders if str(f) not in known]
    return sorted(changed + unknown + [str(link) for link in links])


def _describe_foreign(path: Path, foreign: list[str]) -> str:
    shown = ", ".join(foreign[:3]) + (", ..." if len(foreign) > 3 else "")
    data = read_marker(path)
    if data is not None and data.get("state") == RUNNING:
        run = data.get("process") or {}
        return (f"{path} was left unfinished by a twinrig run (process {run.get('pid')}) that did not end, and "
                f"twinrig cannot tell its files from others ({shown}); remove it or give another folder")
    if data is None and not (path / MARKER).exists():
        return (f"{path} exists and holds {len(foreign)} {'entry' if len(foreign) == 1 else 'entries'} twinrig did "
                f"not write ({shown}); twinrig never replaces a folder it did not create: give a new or empty folder")
    return (f"{path} holds entries twinrig did not write or that changed since ({shown}); twinrig replaces only "
            "what it wrote and still holds as it wrote it: move them out first, or give another folder")


def check_output(path: str | Path, kind: str = "file", overwrite: bool = False) -> Path:
    """Check an output path before any work: raise :class:`OutputError` naming the path if it cannot
    or must not be written.

    ``kind="file"``: the folder must be writable (or creatable); an existing file is replaced only
    with ``overwrite``; a folder or a symbolic link there is refused. ``kind="folder"``: a file or a link
    there is refused; an existing folder must be empty, or one twinrig wrote whose every entry still
    has the hash its marker recorded (then it needs ``overwrite``).
    """
    path = check_parent(path)
    if path.is_symlink():
        raise OutputError(f"{path} is a symbolic link (to {os.readlink(path)}); twinrig does not write through "
                          "links: give the real path or a new name")
    if not path.exists():
        return path
    if kind == "file":
        if path.is_dir():
            raise OutputError(f"{path} is a folder; give the name of a file to write")
        if not path.is_file():
            raise OutputError(f"{path} is not a regular file; give the name of a file to write")
        if not overwrite:
            raise OutputError(f"{path} exists; give --overwrite to replace it, or another name")
        if not os.access(path, os.W_OK):
            raise OutputError(f"{path} exists and is not writable")
        return path
    if not path.is_dir():
        raise OutputError(f"{path} is a file, not a folder; give a new folder name")
    if all(p.name == MARKER for p in path.iterdir()):  # empty, or only the marker of a run that wrote nothing
        return path
    foreign = foreign_entries(path)
    if foreign:
        raise OutputError(_describe_foreign(path, foreign))
    if not overwrite:
        raise OutputError(f"{path} holds an earlier twinrig output; give --overwrite to replace it, or another folder")
    return path


def set_aside(path: str | Path) -> Path:
    """Move the folder ``path`` of an earlier twinrig output (checked as :func:`check_output` does) aside to a
    hidden temporary name beside it, so that a new run writes into an empty ``path``; return where it went
    (:func:`discard` removes it once the new output is finished, or it is renamed back)."""
    path = Path(path)
    old = temporary_name(path.with_name(f"{path.name}.old"))
    if old.exists() or old.is_symlink():
        raise OutputError(f"{old} is in the way (left by an interrupted run?); remove it and try again")
    foreign = foreign_entries(path)
    if foreign:
        raise OutputError(_describe_foreign(path, foreign))
    path.rename(old)
    return old


def discard(folder: Path) -> None:
    """Remove ``folder`` if twinrig wrote every entry in it as its marker records (else leave it)."""
    if folder.is_dir() and not folder.is_symlink() and read_marker(folder) is not None and not foreign_entries(folder):
        shutil.rmtree(folder)


def replace_folder(new: Path, path: Path, overwrite: bool = False) -> None:
    """Rename the finished folder ``new`` to ``path``.

    A folder already at ``path`` is replaced only if :func:`check_output` allows it (``overwrite``, and
    every entry one twinrig wrote with the hash it recorded); it is moved aside first (and put back if
    the rename fails), then removed. Temporaries beside ``path`` left by runs that were killed are removed
    where they are twinrig's whole (see :func:`remove_stale`).
    """
    path = check_output(path, "folder", overwrite)
    if not path.exists():
        new.rename(path)
        remove_stale(path)
        return
    old = temporary_name(path.with_name(f"{path.name}.old"))
    if old.exists() or old.is_symlink():
        raise OutputError(f"{old} is in the way (left by an interrupted run?); remove it and try again")
    path.rename(old)
    try:
        foreign = foreign_entries(old)  # checked again now it is out of reach: nothing added meanwhile
        if foreign:
            raise OutputError(_describe_foreign(path, foreign))
        new.rename(path)
    except BaseException:
        old.rename(path)
        raise
    shutil.rmtree(old)
    remove_stale(path)


def remove_stale(path: Path) -> list[Path]:
    """Remove the temporaries beside ``path`` (``.NAME.tmp-PID``, ``.NAME.old.tmp-PID``) of processes of
    this host that no longer run, where twinrig recorded their every entry; return what went."""
    gone = []
    for prefix in (f".{path.name}.tmp-", f".{path.name}.old.tmp-"):
        for candidate in path.parent.glob(glob.escape(prefix) + "*"):
            pid = candidate.name[len(prefix):]
            if not pid.isdigit() or int(pid) == os.getpid() or _alive(int(pid)) or candidate.is_symlink():
                continue
            if candidate.is_dir() and read_marker(candidate) is not None and not foreign_entries(candidate):
                shutil.rmtree(candidate)
                gone.append(candidate)
    return gone


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # exists, another user's
        return True
    return True


def frozen(value: Any) -> Any:
    """A read-only view of parsed TOML or JSON: tables as mapping proxies, arrays as tuples."""
    if isinstance(value, dict):
        return MappingProxyType({key: frozen(item) for key, item in value.items()})
    if isinstance(value, list):
        return tuple(frozen(item) for item in value)
    return value


def thawed(value: Any) -> Any:
    """The inverse of :func:`frozen`: plain dicts and lists (for JSON, pickling, edits and merges)."""
    if isinstance(value, Mapping):
        return {key: thawed(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [thawed(item) for item in value]
    return value


def read_toml(path: str | Path) -> MappingProxyType:
    """The TOML file at ``path`` as a read-only mapping (see :func:`frozen`)."""
    try:
        with user_path(path):
            text = Path(path).read_text(encoding="utf-8")
        return frozen(tomllib.loads(text))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as error:
        raise InputError(f"{path}: not valid TOML ({error})") from error
