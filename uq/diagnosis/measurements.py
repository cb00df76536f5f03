"""Identified support measurements: the reader (clear errors), the noise estimate, test data.

File format: ``reference/measurements.md``. One row per test repeat with ``temperature_C``,
``force_N``, ``frequency_Hz``, ``stiffness_N_per_m``, ``damping_Ns_per_m``; optional ``repeat``,
``stiffness_sigma``, ``damping_sigma``; extra columns are kept and ignored. Every problem is
an error naming the file, the row (the line of the file, the header being line 1) and the column;
nothing is dropped silently.
"""
from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

CONDITION_COLUMNS = ("temperature_C", "force_N", "frequency_Hz")
OUTPUT_COLUMNS = ("stiffness_N_per_m", "damping_Ns_per_m")
REQUIRED_COLUMNS = CONDITION_COLUMNS + OUTPUT_COLUMNS
SIGMA_COLUMNS = ("stiffness_sigma", "damping_sigma")
FALLBACK_NOISE = (0.01, 0.02)  # relative one-sigma noise on K and C when neither sigmas nor repeats exist

# the test matrix of the hidden-effect studies (module docstring of hidden_effect_matrix)
SEED_CONDITIONS = [(T, 1200.0, 40.0) for T in (30.0, 50.0, 65.0, 80.0, 100.0)] + [
    (30.0, F, 40.0) for F in (2200.0, 3200.0)
]
SWEEP_FREQUENCIES = (20.0, 40.0, 80.0, 160.0, 320.0)
SWEEP_CONDITIONS = ((30.0, 1200.0), (30.0, 3200.0), (80.0, 1200.0), (80.0, 3200.0))


class MeasurementError(ValueError):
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
        if self.first_line == 1:
            return f"row {i} (index {self.frame.index[i]!r})"
        return f"row {i + self.first_line}"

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


def read_measurements(path: str | Path) -> Measurements:
    """Read and validate a measurement CSV (see the module docstring).

    Raises
    ------
    MeasurementError
        Empty file, duplicated or missing column, text in a number, a non-finite value, a
        negative or zero stiffness or damping, a condition outside the model's range; the
        message names the file, the row (line) and the column.
    FileNotFoundError
    """
    path = Path(path)
    text = path.read_text()
    if not text.strip():
        raise MeasurementError(f"{path}: the file is empty; expected a header with {list(REQUIRED_COLUMNS)}")
    header = next(csv.reader(io.StringIO(text)))
    seen = {}
    for position, name in enumerate(header, start=1):
        name = name.strip()
        if name in seen:
            raise MeasurementError(
                f"{path}: row 1 (header): column {name!r} appears twice (columns {seen[name]} and {position})"
            )
        seen[name] = position
    frame = pd.read_csv(io.StringIO(text), dtype=str, skipinitialspace=True, keep_default_na=False)
    frame.columns = [c.strip() for c in frame.columns]
    return validate_measurements(frame, source=str(path), first_line=2)


def validate_measurements(frame: pd.DataFrame, source: str = "<DataFrame>", first_line: int = 1) -> Measurements:
    """Validate a frame of measurements (strings or numbers) and estimate the noise.

    ``first_line`` is the file line of the first row (2 for a file with a header), used in messages;
    for a DataFrame the row is its position (0-based) and index label.
    """
    where = source

    def row_name(i: int) -> str:
        if first_line == 1:
            return f"row {i} (index {frame.index[i]!r})"
        return f"row {i + first_line}"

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
            raise MeasurementError(f"{where}: {row_name(i)}, column {column!r}: {raw.iloc[i]!r} is not a number")
        bad = ~np.isfinite(values)
        if bad.any():
            i = int(np.argmax(bad))
            raise MeasurementError(f"{where}: {row_name(i)}, column {column!r}: {raw.iloc[i]!r} is not finite")
        numeric[column] = values
    limits = {
        "temperature_C": (-10.0, 150.0, "degC (the lubricant's range)"),
        "force_N": (0.0, np.inf, "N (positive)"),
        "frequency_Hz": (0.0, np.inf, "Hz (positive)"),
        "stiffness_N_per_m": (0.0, np.inf, "N/m (positive: a negative or zero stiffness is not a measurement of this support)"),
        "damping_Ns_per_m": (0.0, np.inf, "N s/m (positive)"),
        "stiffness_sigma": (0.0, np.inf, "N/m (positive)"),
        "damping_sigma": (0.0, np.inf, "N s/m (positive)"),
    }
    for column, values in numeric.items():
        lo, hi, text = limits[column]
        low_bad = values <= lo if column != "temperature_C" else values < lo
        bad = low_bad | (values > hi)
        if bad.any():
            i = int(np.argmax(bad))
            raise MeasurementError(
                f"{where}: {row_name(i)}, column {column!r}: {values[i]:g} is outside the valid range "
                f"{'[' if column == 'temperature_C' else '('}{lo:g}, {hi:g}] {text}"
            )
    clean = frame.copy()
    for column, values in numeric.items():
        clean[column] = values
    conditions, condition = np.unique(clean[list(CONDITION_COLUMNS)].to_numpy(float), axis=0, return_inverse=True)
    condition = condition.ravel()
    conditions = pd.DataFrame(conditions, columns=list(CONDITION_COLUMNS))
    y = clean[list(OUTPUT_COLUMNS)].to_numpy(float)
    has_sigmas = [c in clean.columns for c in SIGMA_COLUMNS]
    note = ""
    if all(has_sigmas):
        sigma, noise_source = clean[list(SIGMA_COLUMNS)].to_numpy(float), "sigmas"
    elif len(conditions) < len(clean):
        sigma, noise_source = pure_error_sigma(y, condition), "repeats"
        note = "noise estimated from the repeats (pooled relative pure error)"
    else:
        sigma, noise_source = y * np.array(FALLBACK_NOISE), "fallback"
        note = (f"no sigma columns and no repeats: assuming {FALLBACK_NOISE[0]:.0%} noise on stiffness and "
                f"{FALLBACK_NOISE[1]:.0%} on damping")
    return Measurements(clean, sigma, noise_source, condition, conditions, source, note, first_line)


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


def hidden_effect_matrix() -> pd.DataFrame:
    """Conditions of the hidden-effect studies (24 distinct).

    The seed's matrix (30, 50, 65, 80, 100 degC at 1200 N, 40 Hz; 1200, 2200, 3200 N at 30 degC,
    40 Hz) plus frequency sweeps 20, 40, 80, 160, 320 Hz at 30 and 80 degC and at 1200 and 3200 N:
    the sweeps separate what grows with frequency (fluid inertia, rig mass) from what does not
    (cage stiffness), the two forces separate the bearing from the film, and the two
    temperatures the viscous from the thermal effects. Eccentricity stays below 0.8.
    """
    rows = list(SEED_CONDITIONS)
    for T, F in SWEEP_CONDITIONS:
        rows += [(T, F, f) for f in SWEEP_FREQUENCIES]
    unique = list(dict.fromkeys(rows))
    return pd.DataFrame(unique, columns=list(CONDITION_COLUMNS))


def synthetic_measurements(
    truth: np.ndarray,
    conditions: pd.DataFrame,
    repeats: int = 5,
    noise: tuple[float, float] = (0.01, 0.02),
    rng: int | np.random.Generator | None = None,
) -> pd.DataFrame:
    """Noisy repeats of true (K, C) at ``conditions``: a measurement frame.

    truth : (m, 2) true stiffness [N/m] and damping [N s/m] at the m conditions.
    noise : relative one-sigma Gaussian noise on K and C.
    """
    rng = np.random.default_rng(rng)
    truth = np.asarray(truth, dtype=float)
    idx = np.repeat(np.arange(len(conditions)), repeats)
    y = truth[idx] * (1.0 + np.array(noise) * rng.standard_normal((len(idx), 2)))
    out = conditions.iloc[idx].reset_index(drop=True).copy()
    out["repeat"] = np.tile(np.arange(1, repeats + 1), len(conditions))
    out[list(OUTPUT_COLUMNS)] = y
    return out


def check_validity(meas: Measurements, model) -> None:
    """Refuse conditions where the baseline network is invalid (e.g. eccentricity ratio >= 0.95).

    The message names the file, the first row with that condition and the model's reason.
    """
    c = meas.conditions
    try:
        model.solve(c["temperature_C"].to_numpy(), c["force_N"].to_numpy(), c["frequency_Hz"].to_numpy())
        return
    except ValueError:
        pass
    for j in range(len(c)):  # error path only: find the first offending condition
        try:
            model.solve(*(c[k].to_numpy()[j : j + 1] for k in CONDITION_COLUMNS))
        except ValueError as error:
            i = int(np.argmax(meas.condition == j))
            values = ", ".join(f"{k}={c[k].iloc[j]:g}" for k in CONDITION_COLUMNS)
            raise MeasurementError(
                f"{meas.source}: {meas.row_name(i)}, columns {list(CONDITION_COLUMNS)}: the condition ({values}) "
                f"is outside the model's validity: {error}"
            ) from None
