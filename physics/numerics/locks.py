"""Lock files: one run at a time on one output.

A run takes ``.<name>.lock`` beside its output (created exclusively) and writes into it who holds
it: process id, host, the process's start time (from ``/proc`` where there is one) and the command
line. Another run finds it and stops with an error only if that very process still runs: same
host, the id alive, the same start time (an id reused by an unrelated process is not a holder).
A lock from another host cannot be checked and is respected; any other lock is stale and taken.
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


@contextmanager
def hold(path: Path) -> Iterator[None]:
    """Hold ``.<name>.lock`` beside ``path`` for one run; a live run's lock is an :class:`OutputError`."""
    lock = path.with_name(f".{path.name}.lock")
    for _ in range(2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            break
        except FileExistsError:
            data = live_holder(lock)
            if data is not None:
                raise OutputError(
                    f"{path}: another twinrig run (process {data['pid']}) is writing it (on {data.get('host')}: "
                    f"{data.get('command') or 'command unknown'}; lock file {lock}); wait for it to finish or choose "
                    "another output") from None
            lock.unlink(missing_ok=True)  # a stale lock of a run that died
    else:
        raise OutputError(f"{path}: cannot take the lock file {lock}")
    try:
        os.write(fd, json.dumps(holder(os.getpid())).encode())
        os.close(fd)
        yield
    finally:
        lock.unlink(missing_ok=True)
