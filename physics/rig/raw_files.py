"""Raw rig files of ``docs/measurements.md``: one CSV per test and a JSON sidecar.

CSV header ``time_s,force_x_N,force_y_N,disp_x_m,disp_y_m``; the sidecar ``<stem>.json`` holds
``temperature_C``, ``force_N``, ``frequency_Hz``, ``sample_rate_Hz``, ``mass_kg`` and optionally
``phase_lag_rad`` and ``repeat``. Reading checks every file and names the file and the column
(or key) at fault: a missing channel, a non-numeric or non-finite sample, a time column whose
spacing disagrees with ``sample_rate_Hz``, a record too short for the identification window.
Files are written atomically (:mod:`physics.numerics.files`), so an interrupted run leaves no half file.
"""
from __future__ import annotations

import io
import json
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from physics.numerics.checks import InputError, PathError
from physics.numerics.files import atomic_write
from physics.numerics.frames import read_text
from physics.rig.identification import IdentificationSettings, identify
from physics.support.model import COEFFICIENT_COLUMNS, POINT_COLUMNS

CHANNELS = ("time_s", "force_x_N", "force_y_N", "disp_x_m", "disp_y_m")
REQUIRED_KEYS = (*POINT_COLUMNS, "sample_rate_Hz", "mass_kg")
IDENTIFIED_COLUMNS = POINT_COLUMNS + COEFFICIENT_COLUMNS
# a sample further from its channel's median than this many robust spreads (1.4826 MAD) is corrupt (a line
# cut mid-number, -7.9 for -7.9e-06): a sinusoid's peak lies 1.41 spreads out, noise spikes a few
SPIKE_SPREADS = 50.0


class RawFileError(InputError):
    """A raw rig file that cannot be identified; the message names the file and the column."""


@dataclass(frozen=True)
class RawTest:
    """One test read from disk: samples (n,), channels (n, 2) and the sidecar."""

    path: Path
    time_s: np.ndarray
    force_N: np.ndarray
    disp_m: np.ndarray
    meta: dict


def write_test(directory: Path, stem: str, time_s, force_N, disp_m, meta: dict) -> Path:
    """Write ``<stem>.csv`` and ``<stem>.json`` into ``directory``; returns the CSV path."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    frame = pd.DataFrame(
        {"time_s": time_s, "force_x_N": force_N[:, 0], "force_y_N": force_N[:, 1],
         "disp_x_m": disp_m[:, 0], "disp_y_m": disp_m[:, 1]}
    )
    csv = directory / f"{stem}.csv"
    atomic_write(csv, frame.to_csv(index=False, float_format="%.10e"))
    clean = {k: (v.item() if isinstance(v, np.generic) else v) for k, v in meta.items()}
    atomic_write(directory / f"{stem}.json", json.dumps(clean, indent=2))
    return csv


def read_test(csv: Path, expected_sample_rate_Hz: float | None = None) -> RawTest:
    """Read and check one raw test (see the module docstring)."""
    csv = Path(csv)
    sidecar = csv.with_suffix(".json")
    if not sidecar.exists():
        raise RawFileError(f"{csv}: the sidecar {sidecar.name} is missing")
    try:
        meta = json.loads(read_text(sidecar, "JSON sidecar"))
    except json.JSONDecodeError as error:
        raise RawFileError(f"{sidecar}: not valid JSON ({error})") from None
    except InputError as error:
        raise RawFileError(str(error)) from error
    if not isinstance(meta, dict):
        raise RawFileError(f"{sidecar}: expected a JSON object with {list(REQUIRED_KEYS)}, got {type(meta).__name__}")
    for key in REQUIRED_KEYS:
        if key not in meta:
            raise RawFileError(f"{sidecar}: the key {key!r} is missing (required: {list(REQUIRED_KEYS)})")
    for key in (*REQUIRED_KEYS, "phase_lag_rad"):
        if key in meta:
            value = meta[key]
            if not isinstance(value, (int, float)) or isinstance(value, bool) or not np.isfinite(value):
                raise RawFileError(f"{sidecar}: {key} = {value!r} is not a finite number")
    for key in ("sample_rate_Hz", "mass_kg", "frequency_Hz", "force_N"):
        if meta[key] <= 0:
            raise RawFileError(f"{sidecar}: {key} = {meta[key]!r} must be positive")
    if abs(meta.get("phase_lag_rad", 0.0)) > np.pi:
        raise RawFileError(f"{sidecar}: phase_lag_rad = {meta['phase_lag_rad']!r} is outside the valid range "
                           "[-pi, pi] rad (a calibrated lag; degrees given as radians?)")
    if meta["frequency_Hz"] >= 0.5 * meta["sample_rate_Hz"]:
        raise RawFileError(f"{sidecar}: frequency_Hz = {meta['frequency_Hz']:g} is at or above the Nyquist frequency "
                           f"{0.5 * meta['sample_rate_Hz']:g} Hz of sample_rate_Hz = {meta['sample_rate_Hz']:g}")
    fs = float(meta["sample_rate_Hz"])
    if expected_sample_rate_Hz is not None and not np.isclose(fs, expected_sample_rate_Hz, rtol=1e-9):
        raise RawFileError(f"{sidecar}: sample_rate_Hz = {fs:g} Hz, expected {expected_sample_rate_Hz:g} Hz")
    try:
        text = read_text(csv)
        frame = pd.read_csv(io.StringIO(text), skip_blank_lines=False)  # a blank line stays a (bad) row
    except RawFileError:
        raise
    except InputError as error:
        raise RawFileError(str(error)) from error
    except (ValueError, pd.errors.ParserError, pd.errors.EmptyDataError) as error:  # pandas on the file's text
        raise RawFileError(f"{csv}: cannot read as CSV ({error})") from error
    missing = [c for c in CHANNELS if c not in frame.columns]
    if missing:
        raise RawFileError(f"{csv}: missing channel column(s) {missing}; the header must be {','.join(CHANNELS)}")
    for column in CHANNELS:
        values = pd.to_numeric(frame[column], errors="coerce").to_numpy(dtype=float)
        bad = ~np.isfinite(values)
        if bad.any():
            row = int(np.argmax(bad))
            raise RawFileError(
                f"{csv}: column {column!r} has a non-numeric or non-finite value {frame[column].iloc[row]!r} "
                f"at data row {row + 1}, line {row + 2} ({int(bad.sum())} bad values)"
            )
        frame[column] = values
        _require_signal(csv, column, values)
    t = frame["time_s"].to_numpy()
    if t.size < 2:
        raise RawFileError(f"{csv}: only {t.size} samples; too short for the identification window")
    dt = np.diff(t)
    if not np.allclose(dt, 1.0 / fs, rtol=1e-4, atol=0.0):
        implied = 1.0 / np.median(dt)
        raise RawFileError(
            f"{csv}: column 'time_s' is sampled at {implied:.6g} Hz (steps {dt.min():.6g}..{dt.max():.6g} s), "
            f"but the sidecar says sample_rate_Hz = {fs:g} Hz"
        )
    force = frame[["force_x_N", "force_y_N"]].to_numpy()
    disp = frame[["disp_x_m", "disp_y_m"]].to_numpy()
    return RawTest(path=csv, time_s=t, force_N=force, disp_m=disp, meta=meta)


def _require_signal(csv: Path, column: str, values: np.ndarray) -> None:
    """Refuse a constant (e.g. all-zero) measurement channel, and a sample far off the rest (a cut line)."""
    if column == "time_s":
        return
    median = np.median(values)
    spread = 1.4826 * np.median(np.abs(values - median))
    if np.ptp(values) == 0:
        raise RawFileError(f"{csv}: column {column!r} is constant ({values[0]:g} in all {values.size} samples): "
                           "a dead or unplugged channel; K and C cannot be identified from it")
    far = np.abs(values - median) > SPIKE_SPREADS * spread if spread > 0 else np.zeros(values.size, bool)
    if far.any():
        row = int(np.argmax(far))
        raise RawFileError(f"{csv}: column {column!r}, data row {row + 1} (line {row + 2}): {values[row]:g} lies "
                           f"{abs(values[row] - median) / spread:.3g} robust spreads off the channel's median "
                           f"{median:.3g}: a cut or corrupt line?")


def identify_directory(directory: Path, expected_sample_rate_Hz: float | None = None, discard_s: float = 0.0,
                       progress: bool = False, exclude: Path | None = None) -> pd.DataFrame:
    """Identify every ``*.csv`` test in ``directory``; one row per test (x axis, y in extra columns).

    ``exclude``: a file not to read as a test (the identified table itself, when it is written
    into the same directory).
    """
    directory = Path(directory)
    if not directory.is_dir():
        raise PathError(directory, "no such directory")
    files = sorted(directory.glob("*.csv"))  # temporary names (.NAME.tmp-PID) do not end in .csv
    if exclude is not None:
        if Path(exclude).is_file() and Path(exclude).with_suffix(".json").is_file() and not _is_identified_table(
                Path(exclude)):
            raise RawFileError(f"{exclude} is one of the raw tests in {directory} (beside its sidecar "
                               f"{Path(exclude).with_suffix('.json').name}); write the identified table elsewhere")
        files = [f for f in files if f.resolve() != Path(exclude).resolve()]
    tables = [f for f in files if _is_identified_table(f)]
    if tables:  # an earlier run's output written beside the tests: not a test, and said so
        warnings.warn(f"{directory}: skipped {', '.join(f.name for f in tables)}: identified tables (no sidecar, "
                      "K and C columns), not raw tests", stacklevel=2)
        files = [f for f in files if f not in tables]
    if not files:
        raise RawFileError(f"{directory}: no raw test files (*.csv) found")
    rows = []
    iterator = files
    if progress:
        from tqdm import tqdm

        iterator = tqdm(files, desc="identify", unit="test")
    for csv in iterator:  # one file at a time: I/O bound, each test vectorised inside
        test = read_test(csv, expected_sample_rate_Hz)
        meta = test.meta
        try:
            result = identify(test.force_N, test.disp_m, meta["sample_rate_Hz"], meta["frequency_Hz"], meta["mass_kg"],
                              meta.get("phase_lag_rad", 0.0), settings=IdentificationSettings(discard_s=discard_s))
        except InputError as error:
            raise RawFileError(f"{csv}: {error}") from error
        row = {"test": csv.stem, "temperature_C": meta["temperature_C"], "force_N": meta["force_N"],
               "frequency_Hz": meta["frequency_Hz"]}
        row.update(result.to_frame().iloc[0].to_dict())
        if "repeat" in meta:
            row["repeat"] = meta["repeat"]
        rows.append(row)
    out = pd.DataFrame(rows)
    ordered = [c for c in ("test", *IDENTIFIED_COLUMNS) if c in out.columns]
    return out[ordered + [c for c in out.columns if c not in ordered]]


def _is_identified_table(csv: Path) -> bool:
    """A CSV without a sidecar whose header names the identified stiffness: a table :func:`identify_directory` wrote."""
    if csv.with_suffix(".json").exists():
        return False
    try:
        with open(csv, encoding="utf-8-sig") as handle:
            header = handle.readline()
    except (OSError, UnicodeDecodeError):
        return False
    return "stiffness_N_per_m" in [cell.strip() for cell in header.split(",")]


def write_frame(frame: pd.DataFrame, path: Path) -> None:
    """An identified table (or any frame) as CSV, written atomically; the folder is created."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, frame.to_csv(index=False))
