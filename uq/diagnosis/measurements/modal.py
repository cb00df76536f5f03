"""Drivetrain modal frequencies as the diagnosis reads them (docs/measurements.md): one row per (torque,
mode, repeat) with ``torque_Nm``, ``mode`` (integer >= 0) and ``frequency_Hz``; optional ``repeat`` and
``frequency_sigma`` [Hz]. Errors name the file, the row and the column."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from physics.drivetrain.model import DrivetrainModel
from uq.diagnosis.measurements.support import MeasurementError, read_csv_frame, row_name

TORQUE_COLUMN = "torque_Nm"  # the drivetrain's one operating-point column
MODAL_COLUMNS = (TORQUE_COLUMN, "mode", "frequency_Hz")
MODAL_FALLBACK_NOISE = 0.002  # relative one-sigma noise on frequencies without sigmas or repeats


@dataclass(frozen=True)
class ModalMeasurements:
    """Validated modal frequencies: frame (n rows), sigma (n,) [Hz], torques (m,) distinct sorted,
    condition (n,) index into torques, mode (n,) int, noise_source, source."""

    frame: pd.DataFrame
    sigma: np.ndarray
    torques: np.ndarray
    condition: np.ndarray
    mode: np.ndarray
    noise_source: str
    source: str

    @property
    def y(self) -> np.ndarray:
        return self.frame["frequency_Hz"].to_numpy(float)

    @property
    def n(self) -> int:
        return len(self.frame)


def _refuse_duplicate_keys(frame: pd.DataFrame, source: str, first_line: int) -> None:
    """With a ``repeat`` column, each (torque, mode, repeat) is one measurement: two rows of one key are refused."""
    if "repeat" not in frame.columns:
        return
    keys = frame[["torque_Nm", "mode", "repeat"]].astype(str)
    twice = keys.duplicated(keep=False).to_numpy()
    if twice.any():
        rows = np.flatnonzero(twice)
        first = keys.iloc[rows[0]]
        raise MeasurementError(f"{source}: {row_name(frame, int(rows[0]), first_line)} and "
                               f"{row_name(frame, int(rows[1]), first_line)} have the same (torque_Nm, mode, repeat) = "
                               f"({first['torque_Nm']}, {first['mode']}, {first['repeat']}); give each measurement "
                               "its own repeat number")


def read_modal_measurements(path, model: DrivetrainModel | None = None) -> ModalMeasurements:
    """Read and validate a modal CSV; errors name the file, the line and the column (``model``: whose torque
    range the torques must lie in, default the reference)."""
    return validate_modal(read_csv_frame(path, MODAL_COLUMNS), str(path), first_line=2, model=model)


def validate_modal(frame: pd.DataFrame, source: str = "<DataFrame>", first_line: int = 1,
                   model: DrivetrainModel | None = None) -> ModalMeasurements:
    """Validate a frame (strings or numbers); ``first_line`` is the file line of the first row."""
    missing = [c for c in MODAL_COLUMNS if c not in frame.columns]
    if missing:
        raise MeasurementError(f"{source}: missing column(s) {missing}; required {list(MODAL_COLUMNS)}, "
                               f"found {list(frame.columns)}")
    if len(frame) == 0:
        raise MeasurementError(f"{source}: no data rows after the header")
    lo_T, hi_T = (model or DrivetrainModel.reference()).valid_torque_range
    limits = {"torque_Nm": (lo_T, hi_T, "N m (the drivetrain's curves)"), "mode": (0, 200, "(an integer >= 0)"),
              "frequency_Hz": (0.0, np.inf, "Hz (positive)"), "frequency_sigma": (0.0, np.inf, "Hz (positive)")}
    values = {}
    for column in [c for c in limits if c in frame.columns]:
        raw = frame[column]
        v = pd.to_numeric(raw, errors="coerce").to_numpy(float)
        bad = ~np.isfinite(v)
        if bad.any():
            i = int(np.argmax(bad))
            raise MeasurementError(f"{source}: {row_name(frame, i, first_line)}, column {column!r}: "
                                   f"{raw.iloc[i]!r} is not a finite number")
        lo, hi, unit = limits[column]
        bad = (v < lo) | (v > hi) | ((v <= 0) if column in ("frequency_Hz", "frequency_sigma") else False)
        if column == "mode":
            bad |= v != np.round(v)
        if bad.any():
            i = int(np.argmax(bad))
            raise MeasurementError(f"{source}: {row_name(frame, i, first_line)}, column {column!r}: {v[i]:g} is "
                                   f"outside the valid range [{lo:g}, {hi:g}] {unit}")
        values[column] = v
    clean = frame.copy()
    for column, v in values.items():
        clean[column] = v
    clean["mode"] = clean["mode"].astype(int)
    _refuse_duplicate_keys(clean, source, first_line)
    torques, condition = np.unique(values["torque_Nm"], return_inverse=True)
    if len(torques) < 2:
        raise MeasurementError(f"{source}: all {len(clean)} rows are at one torque ({torques[0]:g} N m); the "
                               "drivetrain's diagnosis compares frequencies against torque: measure at two or more")
    y, mode = values["frequency_Hz"], clean["mode"].to_numpy()
    group = condition * 1000 + mode
    if "frequency_sigma" in values:
        sigma, noise = values["frequency_sigma"], "sigmas"
    elif len(np.unique(group)) < len(y):
        _, g = np.unique(group, return_inverse=True)
        mean = np.bincount(g, y) / np.bincount(g)
        rel = (y - mean[g]) / mean[g]
        s = np.sqrt(np.sum(rel**2) / (len(y) - g.max() - 1))
        sigma, noise = s * mean[g], "repeats"
    else:
        sigma, noise = MODAL_FALLBACK_NOISE * y, "fallback"
    return ModalMeasurements(clean, sigma, torques, condition, mode, noise, source)
