"""Provenance helpers shared by datasets and saved surrogates: code and library versions,
content hashes of tables and JSON-safe conversion (file writes: :mod:`physics.numerics.files`)."""
from __future__ import annotations

import hashlib
import json
import subprocess
from importlib import metadata
from pathlib import Path

import numpy as np
import pandas as pd

LIBRARIES = ("numpy", "scipy", "pandas", "scikit-learn", "torch", "pyarrow", "dask", "distributed")


def code_version() -> str:
    """twinrig's version, with the git commit when the code runs from a checkout."""
    try:
        version = metadata.version("twinrig")
    except metadata.PackageNotFoundError:
        version = "unknown"
    root = Path(__file__).resolve().parent.parent
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], cwd=root, capture_output=True, text=True, timeout=5
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        commit = ""
    return f"{version}+g{commit}" if commit else version


def library_versions() -> dict[str, str]:
    """Installed versions of the numerical libraries (None where one is absent)."""
    out = {}
    for name in LIBRARIES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def frame_hash(*frames: pd.DataFrame) -> str:
    """SHA-256 of the column names and values of the frames (row order matters, index does not)."""
    digest = hashlib.sha256()
    for frame in frames:
        digest.update(json.dumps(list(map(str, frame.columns))).encode())
        digest.update(pd.util.hash_pandas_object(frame, index=False).to_numpy().tobytes())
    return digest.hexdigest()


def jsonable(obj):
    """A copy of ``obj`` made of JSON types (numpy scalars and arrays converted, others as str)."""

    def default(value):
        if isinstance(value, np.generic):
            return value.item()
        if isinstance(value, np.ndarray):
            return value.tolist()
        if isinstance(value, Path):
            return str(value)
        return repr(value)

    return json.loads(json.dumps(obj, default=default))
