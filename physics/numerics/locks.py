"""Lock files: one run at a time on one output.

A run takes ``.<name>.lock`` beside its output (created exclusively) and writes into it who holds
it: process id, host, the process's start time (from ``/proc`` where there is one) and the command
line. Another run finds it and stops with an error only if that very process still runs: same
host, the id alive, the same start time (an id reused by an unrelated process is not a holder).
A lock from another host cannot be checked and is respected; any other lock is stale and taken. A lock
this very process holds is held once (:func:`hold` inside a run that took it already).
"""
from __future__ import annotations

import json
import os
import socket
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from physics.numerics.files import OutputError


def process_start(pid: int) -> str | None:
    """The start time of process ``pid`` (clock ticks since boot, as ``/proc`` gives it), None if unknown."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return text.rsplit(")", 1)[-1].split()[19]


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (OSError, OverflowError):  # exists, another user's
        return True
    return True


def holder(pid: int) -> dict:
    """What a lock records about process ``pid``."""
    return {"pid": pid, "host": socket.gethostname(), "start": process_start(pid), "command": " ".join(sys.argv)}


def live_holder(lock: Path) -> dict | None:
    """The record of the run that holds ``lock``, or None where the lock is stale (or unreadable)."""
    try:
        text = lock.read_text()
    except (OSError, ValueError):  # unreadable, or bytes that are not text: nothing twinrig wrote
        return None
    try:
        data = json.loads(text)
    except ValueError:
        data = None
    if not isinstance(data, dict) or not isinstance(data.get("pid"), int) or isinstance(data.get("pid"), bool):
        return None  # only an id, or nothing twinrig writes: it cannot show who holds it
    if data.get("host") != socket.gethostname():
        return data  # another machine's run (a shared disk): not ours to judge
    pid = data["pid"]
    if pid <= 0 or not _alive(pid):
        return None
    if data.get("start") is not None and process_start(pid) not in (None, data["start"]):
        return None  # the id now belongs to another process
    return data


def _mine(data: dict | None) -> bool:
    """Whether a lock's record is this very process's (same host, id and start)."""
    return (data is not None and data.get("host") == socket.gethostname() and data.get("pid") == os.getpid()
            and data.get("start") == process_start(os.getpid()))


def lock_name(path: Path) -> Path:
    """The lock file of the output ``path``: ``.<name>.lock`` beside it."""
    path = Path(path)
    return path.with_name(f".{path.name}.lock")


def take(path: Path) -> bool:
    """Take the lock of ``path`` for this process (a live run's lock is an :class:`OutputError` naming its host,
    process and command). Returns False where this process already holds it (the caller must not release it)."""
    lock = lock_name(path)
    record = json.dumps(holder(os.getpid())).encode()
    for _ in range(2):
        try:
            _create(lock, record)
            return True
        except FileExistsError:
            data = live_holder(lock)
            if _mine(data):
                return False
            if data is not None:
                raise OutputError(
                    f"{path}: another twinrig run (process {data['pid']}) is writing it (on {data.get('host')}: "
                    f"{data.get('command') or 'command unknown'}; lock file {lock}); wait for it to finish or choose "
                    "another output") from None
            lock.unlink(missing_ok=True)  # a stale lock of a run that died
        except OSError as error:
            raise OutputError(f"{path}: cannot take the lock file {lock} ({error.strerror or error})") from None
    raise OutputError(f"{path}: cannot take the lock file {lock}")


def _create(lock: Path, record: bytes) -> None:
    """Create ``lock`` holding ``record``, whole or not at all (``FileExistsError`` where it exists): written
    under a private name and hard-linked into place, so that no other run ever reads a lock still empty (and
    takes it for a stale one). Where the file system has no hard links, created exclusively and then written."""
    private = lock.with_name(f"{lock.name}.{os.getpid()}")
    with open(private, "wb") as handle:
        handle.write(record)
    try:
        os.link(private, lock)
    except FileExistsError:
        raise
    except OSError:  # no hard links here (some network and FAT file systems)
        fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        try:
            os.write(fd, record)
        finally:
            os.close(fd)
    finally:
        private.unlink(missing_ok=True)


def release(path: Path) -> None:
    """Remove the lock of ``path`` if this process holds it (another's is left alone)."""
    lock = lock_name(path)
    if _mine(live_holder(lock)):
        lock.unlink(missing_ok=True)


@contextmanager
def hold(path: Path) -> Iterator[None]:
    """Hold ``.<name>.lock`` beside ``path`` for one run (see :func:`take`); a lock this process already holds
    (the command line takes one on every output for the whole run) is kept, and left to its taker to release."""
    taken = take(path)
    try:
        yield
    finally:
        if taken:
            release(path)
