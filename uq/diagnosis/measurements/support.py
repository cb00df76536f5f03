"""Support measurements the diagnosis reads: identified K and C, and what every reader shares.

File format: docs/measurements.md. One row per test repeat with ``temperature_C``,
``force_N``, ``frequency_Hz``, ``stiffness_N_per_m``, ``damping_Ns_per_m``; optional ``repeat``,
``stiffness_sigma``, ``damping_sigma``; extra columns are kept and ignored (drivetrain modal
frequencies: :mod:`uq.diagnosis.measurements.modal`). Every problem is an error naming the file,
the row (the line of the file, the header being line 1) and the column; nothing is dropped
silently. The noise comes from the sigma columns, else from the repeats (pooled relative pure
error), else from a stated fallback.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from physics.numerics.checks import InputError, OutsideValidity, PathError
from physics.numerics.frames import read_csv_cells
from physics.support.model import COEFFICIENT_COLUMNS, POINT_COLUMNS

CONDITION_COLUMNS = POINT_COLUMNS  # the operating point, as the support's model names it
OUTPUT_COLUMNS = COEFFICIENT_COLUMNS
OUTPUTS = ("stiffness", "damping")  # the outputs' short names (the JSON's rmse_rel_stiffness, where's output)
REQUIRED_COLUMNS = CONDITION_COLUMNS + OUTPUT_COLUMNS
SIGMA_COLUMNS = ("stiffness_sigma", "damping_sigma")
FALLBACK_NOISE = (0.01, 0.02)  # relative one-sigma noise on K and C when neither sigmas nor repeats exist

# the largest stiffness and damping a support measurement can hold: 1e10 N/m (10 kN/um, a rigid steel
# housing) and 1e7 N s/m are 500 and 1000 times the seed rig's largest K and C; beyond is a typo or a unit
MAX_STIFFNESS, MAX_DAMPING = 1e10, 1e7
# a repeat deviating from its condition's median by more than this many robust sigmas is an outlier. The
# scale is 1.4826 MAD of the pooled non-zero relative deviations, or the spread of the condition's other
# repeats where that is larger. With Gaussian noise the largest ratio to the pooled scale over 10 000
# simulated conditions of 3, 4 or 5 repeats was 5.8, 6.7, 4.8 (rows equal to the median left out of the
# MAD: with them, 3 repeats reached 13.5); the second scale only ever lowers the ratio.
OUTLIER_SIGMAS = 10.0
MIN_RELATIVE_NOISE = 1e-9  # a pure error below this (round-off of equal repeats) counts as zero
# a given sigma below this fraction of its value (1 ppm) is no rig's noise: the residuals it scales overflow
MIN_RELATIVE_SIGMA = 1e-6
MIN_FREQUENCY_HZ = 0.1  # below, a squeeze film sees a static load: no rig identifies K and C there



class MeasurementError(InputError):
    """A measurement file or frame that cannot be used as it is."""


@dataclass(frozen=True)
class Measurements:
    """Validated measurements with a one-sigma noise per row and output.

    Attributes
    ----------
    frame : DataFrame (n rows)
        The rows as read (all columns kept).
    sigma : ndarray (n, 2)
        One-sigma noise of (K [N/m], C [N s/m]) per row.
    noise_source : str
        "sigmas" (given columns), "repeats" (pooled relative pure error) or "fallback".
    condition : ndarray (n,) int
        Index of the row's distinct condition (T, F, f) in ``conditions``.
    conditions : DataFrame (m, 3)
        The distinct conditions.
    source : str
        File name or "<DataFrame>".
    """

    frame: pd.DataFrame
    sigma: np.ndarray
    noise_source: str
    condition: np.ndarray
    conditions: pd.DataFrame
    source: str
    note: str = ""
    first_line: int = 1

    def row_name(self, i: int) -> str:
        """How messages name row i: its file line, or its position and index in a DataFrame."""
        return row_name(self.frame, i, self.first_line)

    @property
    def y(self) -> np.ndarray:
        """(n, 2) measured stiffness [N/m] and damping [N s/m]."""
        return self.frame[list(OUTPUT_COLUMNS)].to_numpy(dtype=float)

    @property
    def n(self) -> int:
        return len(self.frame)

    def pure_error_dof(self) -> int:
        """Degrees of freedom of the pure error per output (rows minus distinct conditions)."""
        return self.n - len(self.conditions)

    def to_frame(self) -> pd.DataFrame:
        out = self.frame.copy()
        out["stiffness_sigma_used"], out["damping_sigma_used"] = self.sigma[:, 0], self.sigma[:, 1]
        return out


def read_measurements(path: str | Path, outliers: str = "refuse") -> Measurements:
    """Read and validate a measurement CSV (see the module docstring).

    Raises
    ------
    MeasurementError
        Empty file, duplicated or missing column, text in a number, a non-finite value, a
        negative or zero stiffness or damping, a condition outside the model's range; the
        message names the file, the row (line) and the column.
    FileNotFoundError
    """
    frame = read_csv_frame(path, REQUIRED_COLUMNS)
    return validate_measurements(frame, source=str(path), first_line=2, outliers=outliers)


def row_name(frame: pd.DataFrame, i: int, first_line: int) -> str:
    """How messages name row i: its file line (``first_line`` > 1; blank lines counted when the frame
    was read by :func:`read_csv_frame`), or its position and index in a DataFrame."""
    if first_line == 1:
        return f"row {i} (index {frame.index[i]!r})"
    lines = frame.attrs.get("lines")
    return f"row {lines[i] if lines is not None and len(lines) == len(frame) else i + first_line}"


def read_csv_frame(path: str | Path, required) -> pd.DataFrame:
    """The cells of a CSV as strings (:func:`physics.numerics.frames.read_csv_cells`: an empty file, a
    duplicated column, a ragged row or bytes that are not UTF-8 are errors naming the file and the line)."""
    try:
        return read_csv_cells(path)
    except PathError:  # the user's path (missing, a FIFO, permission denied): kept, with its .path and OSError
        raise
    except ValueError as error:
        raise MeasurementError(str(error)) from None


def validate_measurements(frame: pd.DataFrame, source: str = "<DataFrame>", first_line: int = 1,
                          outliers: str = "refuse") -> Measurements:
    """Validate a frame of measurements (strings or numbers) and estimate the noise.

    ``first_line`` is the file line of the first row (2 for a file with a header), used in messages;
    for a DataFrame the row is its position (0-based) and index label. A repeat far off the other
    repeats of its condition (:data:`OUTLIER_SIGMAS`) is refused with ``outliers="refuse"`` and
    kept with a warning with ``"keep"``; rows repeated exactly, and repeats all equal, are warned
    about and refused.
    """
    if outliers not in ("refuse", "keep"):
        raise InputError(f"outliers = {outliers!r}: use 'refuse' or 'keep'")
    where = source

    def row(i: int) -> str:
        return row_name(frame, i, first_line)

    if isinstance(frame.columns, pd.MultiIndex):
        raise MeasurementError(f"{where}: the columns have {frame.columns.nlevels} levels (a MultiIndex); give one "
                               "level of column names (docs/measurements.md)")
    if len(frame.columns) != len(set(frame.columns)):
        dup = frame.columns[frame.columns.duplicated()][0]
        raise MeasurementError(f"{where}: header: column {dup!r} appears twice")
    missing = [c for c in REQUIRED_COLUMNS if c not in frame.columns]
    if missing:
        raise MeasurementError(
            f"{where}: missing column(s) {missing}; required {list(REQUIRED_COLUMNS)}, found {list(frame.columns)}"
        )
    if len(frame) == 0:
        raise MeasurementError(f"{where}: no data rows after the header")
    numeric = {}
    for column in REQUIRED_COLUMNS + tuple(c for c in SIGMA_COLUMNS if c in frame.columns):
        raw = frame[column]
        values = pd.to_numeric(raw, errors="coerce").to_numpy(dtype=float)
        text_bad = np.isnan(values) & ~raw.astype(str).str.strip().str.lower().isin(["nan"])
        if text_bad.any():
            i = int(np.argmax(text_bad))
            raise MeasurementError(f"{where}: {row(i)}, column {column!r}: {raw.iloc[i]!r} is not a number")
        bad = ~np.isfinite(values)
        if bad.any():
            i = int(np.argmax(bad))
            raise MeasurementError(f"{where}: {row(i)}, column {column!r}: {raw.iloc[i]!r} is not finite")
        numeric[column] = values
    limits = {
        "temperature_C": (-10.0, 150.0, "degC (the lubricant's range)"),
        "force_N": (0.0, np.inf, "N (positive)"),
        "frequency_Hz": (MIN_FREQUENCY_HZ, np.inf, f"Hz (below {MIN_FREQUENCY_HZ:g} Hz a film sees a static load)"),
        "stiffness_N_per_m": (0.0, MAX_STIFFNESS,
                              "N/m (positive: a negative or zero stiffness is not a measurement of this support; "
                              "above, a typo or a unit)"),
        "damping_Ns_per_m": (0.0, MAX_DAMPING, "N s/m (positive; above, a typo or a unit)"),
        "stiffness_sigma": (0.0, MAX_STIFFNESS, "N/m (positive)"),
        "damping_sigma": (0.0, MAX_DAMPING, "N s/m (positive)"),
    }
    for column, values in numeric.items():
        lo, hi, text = limits[column]
        low_bad = values <= lo if column != "temperature_C" else values < lo
        bad = low_bad | (values > hi)
        if bad.any():
            i = int(np.argmax(bad))
            raise MeasurementError(
                f"{where}: {row(i)}, column {column!r}: {values[i]:g} is outside the valid range "
                f"{'[' if column == 'temperature_C' else '('}{lo:g}, {hi:g}] {text}"
            )
    clean = frame.copy()
    for column, values in numeric.items():
        clean[column] = values
    conditions, condition = np.unique(clean[list(CONDITION_COLUMNS)].to_numpy(float), axis=0, return_inverse=True)
    condition = condition.ravel()
    conditions = pd.DataFrame(conditions, columns=list(CONDITION_COLUMNS))
    y = clean[list(OUTPUT_COLUMNS)].to_numpy(float)
    check_repeats(frame, clean, y, condition, source, first_line, outliers)
    if len(conditions) == 1:
        rows = f"{len(clean)} row{'s' * (len(clean) > 1)}"
        warnings.warn(f"{source}: a single condition ({rows}): the model cannot be cross-validated and a verdict "
                      "rests on one K and one C; measure at more conditions", UserWarning, stacklevel=2)
    has_sigmas = [c in clean.columns for c in SIGMA_COLUMNS]
    note = ""
    if all(has_sigmas):
        sigma, noise_source = clean[list(SIGMA_COLUMNS)].to_numpy(float), "sigmas"
        tiny = sigma < MIN_RELATIVE_SIGMA * y
        if tiny.any():
            i, k = (int(v) for v in np.argwhere(tiny)[0])
            raise MeasurementError(
                f"{where}: {row(i)}, column {SIGMA_COLUMNS[k]!r}: {sigma[i, k]:g} is below {MIN_RELATIVE_SIGMA:g} of "
                f"the measured {OUTPUT_COLUMNS[k]} ({y[i, k]:g}): no rig measures that well; give the one-sigma "
                "noise in the unit of the value (N/m, N s/m), not relative")
    elif len(conditions) < len(clean):
        sigma, noise_source = pure_error_sigma(y, condition), "repeats"
        note = "noise estimated from the repeats (pooled relative pure error)"
        zero = [OUTPUT_COLUMNS[k] for k in range(2) if np.all(sigma[:, k] <= MIN_RELATIVE_NOISE * y[:, k])]
        if zero:
            raise MeasurementError(
                f"{where}: the repeats of every condition are identical in {zero}: the noise estimated from "
                "them is zero; add the columns stiffness_sigma and damping_sigma (one-sigma noise per row)"
            )
    else:
        sigma, noise_source = y * np.array(FALLBACK_NOISE), "fallback"
        note = (f"no sigma columns and no repeats: assuming {FALLBACK_NOISE[0]:.0%} noise on stiffness and "
                f"{FALLBACK_NOISE[1]:.0%} on damping")
    return Measurements(clean, sigma, noise_source, condition, conditions, source, note, first_line)


def check_repeats(frame, clean, y, condition, source, first_line, outliers) -> None:
    """Warn about rows repeated exactly; refuse (or, with ``outliers="keep"``, warn about) a repeat
    more than :data:`OUTLIER_SIGMAS` robust sigmas off its condition's median."""
    columns = list(CONDITION_COLUMNS + OUTPUT_COLUMNS)
    dup = clean.duplicated(subset=columns).to_numpy()
    if dup.any():
        i = int(np.argmax(dup))
        warnings.warn(f"{source}: {int(dup.sum())} of {len(clean)} rows repeat an earlier row exactly (the first: "
                      f"{row_name(frame, i, first_line)}); a copy? They count as repeats and shrink the noise "
                      "estimate", UserWarning, stacklevel=3)
    m = condition.max() + 1
    counts = np.bincount(condition, minlength=m)
    several = counts[condition] >= 3
    if not several.any():
        return
    for k, column in enumerate(OUTPUT_COLUMNS):
        median = pd.Series(y[:, k]).groupby(condition).median().reindex(range(m)).to_numpy()
        rel = np.where(several, y[:, k] / median[condition] - 1.0, 0.0)
        deviations = np.abs(rel[several])
        deviations = deviations[deviations > 0]  # the median row of an odd number of repeats deviates by 0
        if deviations.size == 0:
            continue
        pooled = 1.4826 * np.median(deviations)
        # a condition whose repeats scatter more than the others (the damping at a small loss angle, where
        # the phase calibration dominates) is judged by the spread of its own other repeats
        scale = np.maximum(pooled, spread_of_the_others(rel, condition, counts, several))
        ratio = np.abs(rel) / scale
        bad = ratio > OUTLIER_SIGMAS
        if bad.any():
            i = int(np.argmax(bad))
            text = (f"{source}: {row_name(frame, i, first_line)}, column {column!r}: {y[i, k]:g} is "
                    f"{ratio[i]:.3g} robust sigmas off the median {median[condition[i]]:g} of its "
                    f"condition's repeats ({int(bad.sum())} such rows)")
            if outliers == "refuse":
                raise MeasurementError(text + "; remove or repair it, or keep it on purpose (--keep-outliers)")
            warnings.warn(text + "; kept as asked", UserWarning, stacklevel=3)


def spread_of_the_others(rel: np.ndarray, condition: np.ndarray, counts: np.ndarray, several: np.ndarray) -> np.ndarray:
    """Standard deviation of the other repeats of each row's condition (0 where fewer than 3 repeats).

    Leave-one-out sums per condition (vectorised with bincount): a gross error does not inflate the
    scale it is judged by."""
    s1 = np.bincount(condition, weights=rel, minlength=len(counts))[condition] - rel
    s2 = np.bincount(condition, weights=rel * rel, minlength=len(counts))[condition] - rel * rel
    others = counts[condition] - 1.0
    with np.errstate(invalid="ignore", divide="ignore"):
        var = (s2 - s1 * s1 / others) / (others - 1.0)
    return np.where(several, np.sqrt(np.clip(var, 0.0, None)), 0.0)


def pure_error_sigma(y: np.ndarray, condition: np.ndarray) -> np.ndarray:
    """Pooled relative pure error from repeats: sigma_ik = s_k * mean_k(condition of row i).

    y (n, 2), condition (n,) int. The relative scatter about each condition's mean is pooled
    over all conditions with (n - m) degrees of freedom.
    """
    m = condition.max() + 1
    counts = np.bincount(condition, minlength=m)
    means = np.stack([np.bincount(condition, y[:, k], minlength=m) / counts for k in range(2)], axis=1)
    rel = y / means[condition] - 1.0
    dof = len(y) - m
    s = np.sqrt(np.sum(rel**2, axis=0) / dof)
    return means[condition] * s


def check_validity(meas: Measurements, check) -> None:
    """Refuse conditions where the baseline is invalid (e.g. eccentricity ratio >= 0.95).

    ``check(temperature_C, force_N, frequency_Hz)`` raises :class:`physics.numerics.checks.OutsideValidity` on
    arrays of conditions where the model is invalid (:func:`uq.diagnosis.calibration.forward_support.check_network`,
    :func:`uq.diagnosis.calibration.forward_rig.check_rig`); any other error propagates. The message names the
    file, the first row with that condition and the model's reason.
    """
    c = meas.conditions
    try:
        check(*(c[k].to_numpy() for k in CONDITION_COLUMNS))
        return
    except OutsideValidity:
        pass
    for j in range(len(c)):  # error path only: find the first offending condition
        try:
            check(*(c[k].to_numpy()[j : j + 1] for k in CONDITION_COLUMNS))
        except OutsideValidity as error:
            i = int(np.argmax(meas.condition == j))
            values = ", ".join(f"{k}={c[k].iloc[j]:g}" for k in CONDITION_COLUMNS)
            raise MeasurementError(
                f"{meas.source}: {meas.row_name(i)}, columns {list(CONDITION_COLUMNS)}: the condition ({values}) "
                f"is outside the model's validity: {error}"
            ) from None
