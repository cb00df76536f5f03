"""Checks on DataFrames of points: exactly the expected columns, finite values.

Shared by the parameter spaces (:meth:`physics.numerics.space.ParameterSpace.check`) and the
surrogates (the columns they were trained on). Each raises ``ValueError`` naming the columns
or the first bad cell, so the user can find it. The CSV readers of the command line read
through :func:`read_csv_cells`, whose errors name the file, the line and the column.
"""
from __future__ import annotations

import csv
import hashlib
import io
import os
import re
from collections.abc import Iterator, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from physics.numerics.checks import InputError, PathError
from physics.numerics.files import regular_file, user_path


def require_columns(name: str, frame: object, columns: Sequence[str], owner: str) -> pd.DataFrame:
    """``frame[columns]``, after checking that ``frame`` is a DataFrame with exactly ``columns``.

    ``name`` is what the caller calls the frame (``"points"``, ``"X"``), ``owner`` whose
    columns they must be (``"the space"``); the order of the columns does not matter.
    """
    columns = list(columns)
    if not isinstance(frame, pd.DataFrame):
        raise InputError(f"{name} must be a DataFrame with columns {columns}, got {type(frame).__name__}")
    twice = sorted({str(c) for c in frame.columns[frame.columns.duplicated()]})
    if twice:
        raise InputError(f"{name} has the column(s) {twice} more than once; give each column once")
    missing = [n for n in columns if n not in frame.columns]
    unknown = [c for c in frame.columns if c not in columns]
    if missing or unknown:
        raise InputError(
            f"{name} columns do not match {owner}: missing {missing}, unknown {unknown}; expected {columns}"
        )
    return frame[columns]


def finite_values(frame: pd.DataFrame, label: str, advice: str) -> np.ndarray:
    """The values of a numeric ``frame`` as floats (n, k), refusing NaN and infinities.

    The message names the column and the row label of the first bad value and the count:
    ``"{label}column 'x' is nan at row 3 (2 non-finite values); {advice}"``.
    """
    values = frame.to_numpy(dtype=float)
    bad = ~np.isfinite(values)
    if bad.any():
        row, col = np.argwhere(bad)[0]
        raise InputError(
            f"{label}column {frame.columns[col]!r} is {values[row, col]} at row {frame.index[row]!r} "
            f"({int(bad.sum())} non-finite values); {advice}"
        )
    return values


# -- CSV files: every error names the file, the line (blank lines counted) and the column ----------------
def read_bytes(path: str | os.PathLike[str], what: str = "CSV file") -> bytes:
    """The bytes of ``path``, read once; a missing or unreadable path, a folder, a FIFO or a device raise
    :class:`~physics.numerics.checks.InputError` naming the path (a :class:`PathError` with the ``OSError``
    chained where the system refused)."""
    path = Path(path)
    if not os.path.lexists(path):
        raise PathError(path, "no such file")
    if path.is_dir():
        raise InputError(f"{path} is a folder; give a {what}")
    regular_file(path, what)  # a FIFO or a device would block the read for ever
    with user_path(path):
        return path.read_bytes()


def decode(path: str | os.PathLike[str], data: bytes, what: str = "CSV file") -> str:
    """``data`` read from ``path`` as UTF-8 text (a byte-order mark dropped); else an error naming the line."""
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as error:
        line = data[: error.start].count(b"\n") + 1
        raise InputError(f"{path}: line {line}: not UTF-8 text (byte {error.object[error.start]:#04x}); "
                         f"save the {what} as UTF-8") from None


def read_text(path: str | os.PathLike[str], what: str = "CSV file") -> str:
    """The text of ``path`` (UTF-8, a BOM allowed; :func:`read_bytes`, :func:`decode`)."""
    return decode(path, read_bytes(path, what), what)


def read_csv_cells(path: str | os.PathLike[str], required: Sequence[str] = ()) -> pd.DataFrame:
    """The cells of a CSV file as stripped strings, one column per header name.

    Blank lines are skipped but counted: ``frame.attrs["lines"]`` holds each row's line in the
    file (the header being line 1 when it is the first line), ``frame.attrs["source"]`` the path and
    ``frame.attrs["sha256"]`` the hash of the bytes read (what was read, when it was read). An empty
    file, a duplicated or empty header name, a row with more or fewer cells than the header, or a
    missing ``required`` column raise :class:`~physics.numerics.checks.InputError` naming the file and the line.
    A file separated by semicolons (a spreadsheet's CSV in locales that write a decimal comma) is read
    so, its decimal commas as points.
    """
    data = read_bytes(path)
    text = decode(path, data)
    delimiter = _delimiter(path, text)
    records = [(reader_line, [cell.strip() for cell in cells]) for reader_line, cells in _records(path, text,
                                                                                                     delimiter)]
    records = [(line, cells) for line, cells in records if any(cells)]
    if not records:
        raise InputError(f"{path}: the file is empty; expected a header with {list(required) or 'column names'}")
    if delimiter == ";":
        records = [records[0]] + [(line, [DECIMAL_COMMA.sub(r"\1.\2", c) for c in cells])
                                  for line, cells in records[1:]]
    header_line, header = records[0]
    seen: dict[str, int] = {}
    for position, name in enumerate(header, start=1):
        if not name:
            raise InputError(f"{path}: line {header_line} (header): column {position} has no name")
        if name in seen:
            raise InputError(f"{path}: line {header_line} (header): column {name!r} appears twice "
                             f"(columns {seen[name]} and {position})")
        seen[name] = position
    missing = [c for c in required if c not in seen]
    if missing:
        raise InputError(f"{path}: missing column(s) {missing}; required {list(required)}, found {header}")
    for line, cells in records[1:]:
        if len(cells) != len(header):
            raise InputError(f"{path}: line {line}: {len(cells)} cells, but the header has {len(header)} "
                             "(a cut or a joined line?)")
    frame = pd.DataFrame([cells for _, cells in records[1:]], columns=header, dtype=str)
    frame.attrs["lines"] = [line for line, _ in records[1:]]
    frame.attrs["source"] = str(path)
    frame.attrs["sha256"] = hashlib.sha256(data).hexdigest()
    return frame


DECIMAL_COMMA = re.compile(r"^([+-]?\d*),(\d+(?:[eE][+-]?\d+)?)$")


def _delimiter(path: str | os.PathLike[str], text: str) -> str:
    """``,``; or ``;`` for a file whose header is separated by semicolons and holds no comma."""
    header = next((line for line in text.splitlines() if line.strip()), "")
    if ";" not in header:
        return ","
    if "," in header:
        raise InputError(f"{path}: the header holds both semicolons and commas ({header.strip()[:80]!r}); separate "
                         "the columns by commas (a decimal point in numbers), or by semicolons alone")
    return ";"


def _records(path: str | os.PathLike[str], text: str, delimiter: str = ",") -> Iterator[tuple[int, list[str]]]:
    reader = csv.reader(io.StringIO(text), delimiter=delimiter)
    try:
        start = 1
        for cells in reader:
            yield start, cells
            start = reader.line_num + 1
    except csv.Error as error:
        raise InputError(f"{path}: line {reader.line_num}: {error}") from None


def line_of(frame: pd.DataFrame, i: int) -> str:
    """How a message names row ``i`` of a frame read by :func:`read_csv_cells` (its file line), or
    of any other frame (its position and index label)."""
    lines = frame.attrs.get("lines")
    if lines is not None and len(lines) == len(frame):
        return f"line {lines[i]}"
    return f"row {i} (index {frame.index[i]!r})"


def numeric_cells(frame: pd.DataFrame, columns: Sequence[str] | None = None) -> pd.DataFrame:
    """``frame`` with ``columns`` (default all) as floats; a cell that is not a finite number, or
    a boolean, raises ``ValueError`` naming the source, the line and the column."""
    source = frame.attrs.get("source", "<DataFrame>")
    out = frame.copy()
    for column in frame.columns if columns is None else columns:
        raw = frame[column]
        if pd.api.types.is_bool_dtype(raw):
            raise InputError(f"{source}: column {column!r} holds booleans, not numbers")
        text = raw.astype(str).str.strip()
        values = pd.to_numeric(text, errors="coerce").to_numpy(dtype=float)
        boolean = text.str.lower().isin(["true", "false"]).to_numpy()
        bad = boolean | ~np.isfinite(values)
        if bad.any():
            i = int(np.argmax(bad))
            why = "a boolean, not a number" if boolean[i] else (
                "not finite" if text.iloc[i].lower().lstrip("+-") in ("nan", "inf", "infinity") else "not a number")
            raise InputError(f"{source}: {line_of(frame, i)}, column {column!r}: {raw.iloc[i]!r} is {why}")
        out[column] = values
    return out
