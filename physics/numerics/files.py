"""Files: atomic writes (every file the project writes appears whole or not at all) and
read-only configuration read from TOML.

A writer writes to a temporary name beside the target (same folder, hence the same file
system) and renames it into place with ``os.replace``, which is atomic on POSIX and Windows.
An interrupted run leaves at most a hidden ``.NAME.tmp-PID`` file, never a half-written
``NAME``. Files get the ordinary permissions of ``open`` (the user's umask), not 0600.

>>> atomic_write("out/summary.json", json.dumps(result))
>>> with atomic_path("out/figure.png") as tmp:
...     fig.savefig(tmp, format="png")
"""
from __future__ import annotations

import os
import tomllib
from contextlib import contextmanager
from pathlib import Path
from types import MappingProxyType
from typing import Any, Iterator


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
    finally:
        if tmp.exists():
            tmp.unlink()


def atomic_write(path: str | Path, data: bytes | str, *, encoding: str = "utf-8") -> Path:
    """Write ``data`` (bytes, or text in ``encoding``) to ``path`` atomically; return the path."""
    payload = data.encode(encoding) if isinstance(data, str) else bytes(data)
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as handle:
            handle.write(payload)
            handle.flush()
            os.fsync(handle.fileno())
    return Path(path)


def frozen(value: Any) -> Any:
    """A read-only view of parsed TOML or JSON: tables as mapping proxies, arrays as tuples."""
    if isinstance(value, dict):
        return MappingProxyType({key: frozen(item) for key, item in value.items()})
    if isinstance(value, list):
        return tuple(frozen(item) for item in value)
    return value


def read_toml(path: str | Path) -> MappingProxyType:
    """The TOML file at ``path`` as a read-only mapping (see :func:`frozen`)."""
    return frozen(tomllib.loads(Path(path).read_text(encoding="utf-8")))
