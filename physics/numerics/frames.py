"""Checks on DataFrames of points: exactly the expected columns, finite values.

Shared by the parameter spaces (:meth:`physics.numerics.space.ParameterSpace.check`) and the
surrogates (the columns they were trained on). Each raises ``ValueError`` naming the columns
or the first bad cell, so the user can find it.
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd


def require_columns(name: str, frame, columns: Sequence[str], owner: str) -> pd.DataFrame:
    """``frame[columns]``, after checking that ``frame`` is a DataFrame with exactly ``columns``.

    ``name`` is what the caller calls the frame (``"points"``, ``"X"``), ``owner`` whose
    columns they must be (``"the space"``); the order of the columns does not matter.
    """
    columns = list(columns)
    if not isinstance(frame, pd.DataFrame):
        raise ValueError(f"{name} must be a DataFrame with columns {columns}, got {type(frame).__name__}")
    missing = [n for n in columns if n not in frame.columns]
    unknown = [c for c in frame.columns if c not in columns]
    if missing or unknown:
        raise ValueError(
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
        raise ValueError(
            f"{label}column {frame.columns[col]!r} is {values[row, col]} at row {frame.index[row]!r} "
            f"({int(bad.sum())} non-finite values); {advice}"
        )
    return values
