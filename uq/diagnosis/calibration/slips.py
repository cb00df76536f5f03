"""The slips engineers make with units and columns, tested as explanations of their own before any physics.

Each slip is a named *fix* of the measurement frame (divide the frequencies by 2 pi, convert degF to
degC, swap two columns, ...). A slip explains the data when, with its fix, the nominal model (every
nuisance at its prior's mean, no effect) fits within :data:`SLIP_FIT` (chi2/nu) and at least
:data:`SLIP_RATIO` times better than without it: a uniform factor or offset that a real effect cannot
mimic. Slips of a factor of about 1000 in an output are the older, ratio-based check of
:func:`uq.diagnosis.calibration.mismatch.unit_slips`.

- :func:`find`: the slip that explains valid measurements (the ladder then names no effect);
- :func:`refusal`: the slip behind measurements the reader refused (a temperature in K is no valid degC):
  raised as :class:`UnitSlipError`, naming the slip and its fix.
"""
from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pandas as pd

from physics.numerics.checks import InputError, OutsideValidity
from physics.support.network import ConvergenceError
from uq.diagnosis.calibration.mismatch import UnitSlip
from uq.diagnosis.measurements.support import MeasurementError

SLIP_FIT = 20.0  # with the fix, the nominal model fits within this chi2/nu
SLIP_RATIO = 10.0  # ... and this many times better than without it
LBF_S_PER_IN = 4.4482216152605 / 0.0254  # 1 lbf s/in = 175.1 N s/m (and 1 lbf/in = 175.1 N/m)
LBF_IN = 4.4482216152605 * 0.0254  # 1 lbf in = 0.1130 N m


class UnitSlipError(MeasurementError):
    """Measurements refused as they are, which a unit or column slip explains (the message gives the fix)."""


@dataclass(frozen=True)
class Slip:
    """A slip: the column(s) it touches, what it looks like, the fix in words and the fix on a frame."""

    column: str
    looks: str
    fix: str
    apply: Callable[[pd.DataFrame], pd.DataFrame]
    factor: float = 1.0  # the factor of the file's values over the true ones (1 for an offset, a swap)


def _scaled(column: str, by: float):
    def apply(frame):
        out = frame.copy()
        out[column] = out[column].astype(float) * by
        return out
    return apply


def _shifted(column: str, by: float, scale: float = 1.0):
    def apply(frame):
        out = frame.copy()
        out[column] = (out[column].astype(float) + by) * scale
        return out
    return apply


def _swapped(a: str, b: str):
    def apply(frame):
        out = frame.copy()
        out[a], out[b] = frame[b], frame[a]
        return out
    return apply


def _relative_sigma(pairs):
    def apply(frame):
        out = frame.copy()
        for sigma, value in pairs:
            out[sigma] = out[sigma].astype(float) * out[value].astype(float).abs()
        return out
    return apply


SUPPORT_SLIPS = (
    Slip("frequency_Hz", "the frequencies look like rad/s, not Hz", "divide frequency_Hz by 2 pi",
         _scaled("frequency_Hz", 1 / (2 * np.pi)), 2 * np.pi),
    Slip("frequency_Hz", "the frequencies look like kHz, not Hz", "multiply frequency_Hz by 1000",
         _scaled("frequency_Hz", 1000.0), 1e-3),
    Slip("temperature_C", "the temperatures look like degF, not degC", "convert: (T - 32) / 1.8",
         _shifted("temperature_C", -32.0, 1 / 1.8)),
    Slip("temperature_C", "the temperatures look like K, not degC", "subtract 273.15",
         _shifted("temperature_C", -273.15)),
    Slip("damping_Ns_per_m", "the damping looks like lbf s/in, not N s/m", "multiply damping_Ns_per_m by 175.1",
         _scaled("damping_Ns_per_m", LBF_S_PER_IN), 1 / LBF_S_PER_IN),
    Slip("stiffness_N_per_m", "the stiffness looks like lbf/in, not N/m", "multiply stiffness_N_per_m by 175.1",
         _scaled("stiffness_N_per_m", LBF_S_PER_IN), 1 / LBF_S_PER_IN),
    Slip("temperature_C, frequency_Hz", "the temperature and frequency columns look swapped",
         "swap the columns temperature_C and frequency_Hz", _swapped("temperature_C", "frequency_Hz")),
)
SUPPORT_SIGMA = (("stiffness_sigma", "stiffness_N_per_m"), ("damping_sigma", "damping_Ns_per_m"))
DRIVETRAIN_SLIPS = (
    Slip("frequency_Hz", "the frequencies look like rad/s, not Hz", "divide frequency_Hz by 2 pi",
         _scaled("frequency_Hz", 1 / (2 * np.pi)), 2 * np.pi),
    Slip("torque_Nm", "the torques look like lbf in, not N m", "multiply torque_Nm by 0.113",
         _scaled("torque_Nm", LBF_IN), 1 / LBF_IN),
)
DRIVETRAIN_SIGMA = (("frequency_sigma", "frequency_Hz"),)
# each model kind's slips and its (sigma column, output column) pairs
BY_KIND = {"support": (SUPPORT_SLIPS, SUPPORT_SIGMA), "rig": (SUPPORT_SLIPS, SUPPORT_SIGMA),
           "drivetrain": (DRIVETRAIN_SLIPS, DRIVETRAIN_SIGMA)}


def candidates(frame: pd.DataFrame, kind: str) -> tuple[Slip, ...]:
    """The slips to try on ``frame`` for a model ``kind`` ("support", "rig", "drivetrain"): the unit and column
    slips, and a sigma column given relative (only where the frame has one)."""
    slips, sigma = BY_KIND[kind]
    slips = tuple(s for s in slips if all(c in frame.columns for c in s.column.split(", ")))  # only its columns
    given = tuple(p for p in sigma if p[0] in frame.columns)
    if given:
        names = ", ".join(p[0] for p in given)
        slips += (Slip(names, f"{names} look relative (a fraction), not in the output's unit",
                       f"multiply {names} by the measured value (or give them in the output's unit)",
                       _relative_sigma(given)),)
    return slips


def nominal_chi2(frame: pd.DataFrame, target) -> float:
    """chi2/nu of the nominal model (no effect, nuisances at their priors) on ``frame``; inf where the frame is
    refused or lies outside the model's validity (the kind's own nominal fit,
    :meth:`uq.diagnosis.ladder.protocol.Diagnosable.nominal`)."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            meas = target.read(frame)
            target.check_measurements(meas)
            chi2 = float(target.case(meas).nominal().chi2_per_dof)
    except (InputError, OutsideValidity, ConvergenceError, FloatingPointError):  # refused, or no answer there
        return float("inf")
    return chi2 if np.isfinite(chi2) else float("inf")


def _score(slip: Slip, frame: pd.DataFrame, target) -> float:
    """The nominal chi2/nu with the slip's fix; inf where the fix cannot be applied (a value that is no number)."""
    try:
        fixed = slip.apply(frame)
    except (ValueError, TypeError, KeyError):
        return float("inf")
    return nominal_chi2(fixed, target)


def _record(slip: Slip, before: float, after: float) -> UnitSlip:
    was = "as given it is refused" if not np.isfinite(before) else f"instead of {before:.3g}"
    return UnitSlip(output=slip.column, ratio=slip.factor, factor=slip.factor,
                    statement=f"{slip.looks}: {slip.fix}; with that the nominal model fits with chi2/nu "
                              f"{after:.3g} ({was})", fix=slip.fix, chi2_per_dof_fixed=after)


def find(frame: pd.DataFrame, target, before: float) -> UnitSlip | None:
    """The slip whose fix makes the nominal model fit (the module's rule), the best one; None when none does.
    ``before``: the nominal chi2/nu as the data are (inf when refused)."""
    if before <= SLIP_FIT:  # the nominal model fits already: nothing to fix
        return None
    scored = [(_score(s, frame, target), s) for s in candidates(frame, target.kind)]
    scored = [(c, s) for c, s in scored if c <= SLIP_FIT and c * SLIP_RATIO <= before]
    if not scored:
        return None
    after, slip = min(scored, key=lambda cs: cs[0])
    return _record(slip, before, after)


def refusal(measurements, target, error: Exception) -> UnitSlipError | None:
    """The slip behind a refusal of ``measurements`` (a DataFrame or a CSV path), as the error to raise; None
    where no slip makes them valid and fitting."""
    try:
        frame = measurements if isinstance(measurements, pd.DataFrame) else pd.read_csv(measurements)
    except (OSError, ValueError, TypeError):
        return None
    slip = find(frame, target, float("inf"))
    if slip is None:
        return None
    return UnitSlipError(f"{error}\nThis looks like a slip, not physics: {slip.statement}. Fix it and diagnose again.")
