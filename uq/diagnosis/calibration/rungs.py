"""A model version against the data as the error ladder reports it: :class:`Rung` and :class:`NominalFit`.

A rung is one calibrated model version (the baseline, then each set of effects the selection kept): the
relative RMS error of each output, chi2/nu, the lack-of-fit p-value and the grouped cross-validated error.
The nominal fit is the model with every nuisance at its prior's mean and no effect, reported beside the
calibrated baseline. Each record's ``to_dict()`` is its entry of the JSON contract (docs/measurements.md).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats

from uq.diagnosis.calibration.adequacy import ALPHA, Comparison
from uq.diagnosis.calibration.evidence import dof
from uq.diagnosis.calibration.fit import ModalCalibration
from uq.diagnosis.measurements.modal import ModalMeasurements
from uq.diagnosis.measurements.support import OUTPUTS


@dataclass(frozen=True, kw_only=True)
class Rung:
    """One model version against the data.

    ``rmse_rel``: output ("stiffness" and "damping", or "frequency") -> relative RMS error, in the order
    the JSON lists them (``rmse_rel_stiffness``, ...); ``cv_error``: the grouped cross-validated mean
    squared standardised error (NaN where no fold exists).
    """

    effects: tuple[str, ...]
    rmse_rel: dict[str, float]
    chi2_per_dof: float
    lack_of_fit_p: float
    cv_error: float
    plausibility: dict | None = None  # its nuisances' (uq.diagnosis.calibration.plausibility), where judged

    @property
    def consistent(self) -> bool:
        """The model agrees with the data within the noise (lack of fit not significant at ALPHA)."""
        return self.lack_of_fit_p > ALPHA

    def to_dict(self) -> dict:
        return {"effects": list(self.effects), **{f"rmse_rel_{k}": v for k, v in self.rmse_rel.items()},
                "chi2_per_dof": self.chi2_per_dof, "lack_of_fit_p": self.lack_of_fit_p, "cv_error": self.cv_error,
                **({} if self.plausibility is None else {"plausibility": self.plausibility})}


@dataclass(frozen=True, kw_only=True)
class NominalFit:
    """The nominal model (every nuisance at its prior's mean, no effect) against the data: the relative RMS
    error of each output (as :attr:`Rung.rmse_rel`) and chi2/nu; it has no lack-of-fit test of its own."""

    rmse_rel: dict[str, float]
    chi2_per_dof: float

    def to_dict(self) -> dict:
        return {"effects": [], **{f"rmse_rel_{k}": v for k, v in self.rmse_rel.items()},
                "chi2_per_dof": self.chi2_per_dof, "lack_of_fit_p": None}


def support_rung(effects, comp: Comparison, cv_error: float) -> Rung:
    """The rung of a support (or rig) model version with ``effects``, from its comparison with the data."""
    return Rung(effects=tuple(effects), rmse_rel=dict(zip(OUTPUTS, map(float, comp.rmse_rel))),
                chi2_per_dof=float(comp.chi2_per_dof), lack_of_fit_p=float(comp.lof_p), cv_error=cv_error)


def modal_rmse_rel(meas: ModalMeasurements, cal: ModalCalibration) -> float:
    """The relative RMS error of a calibrated drivetrain's frequencies."""
    return float(np.sqrt(np.mean(((meas.y - cal.prediction) / meas.y) ** 2)))


def modal_rung(meas: ModalMeasurements, cal: ModalCalibration, cv_error: float) -> Rung:
    """The rung of a drivetrain model version: relative RMS error of the frequencies, chi2/nu (the calibration's,
    as every rung and ranking says it), and the lack of fit: chi2 against chi2(nu) with nu the rows less the effect
    parameters (the nuisance scales are held by their priors)."""
    nu_lof = dof(meas.n, sum(map(bool, cal.owners)))  # the lack of fit leaves the prior-held scales out
    return Rung(effects=tuple(cal.effects), rmse_rel={"frequency": modal_rmse_rel(meas, cal)},
                chi2_per_dof=cal.chi2_per_dof, lack_of_fit_p=float(stats.chi2.sf(cal.chi2, nu_lof)),
                cv_error=cv_error)


def support_nominal(meas, pred: np.ndarray) -> NominalFit:
    """The nominal support (or rig) model's predictions ``pred`` (per condition) against the data."""
    z = (meas.y - pred[meas.condition]) / meas.sigma
    rel = np.sqrt(np.mean(((meas.y - pred[meas.condition]) / meas.y) ** 2, axis=0))
    return NominalFit(rmse_rel=dict(zip(OUTPUTS, map(float, rel))),
                      chi2_per_dof=float(np.sum(z**2) / z.size))


def modal_nominal(meas: ModalMeasurements, f: np.ndarray) -> NominalFit:
    """The nominal drivetrain's frequencies ``f`` (per row, its modes assigned) against the data."""
    z = (meas.y - f) / meas.sigma
    return NominalFit(rmse_rel={"frequency": float(np.sqrt(np.mean((z * meas.sigma / meas.y) ** 2)))},
                      chi2_per_dof=float(np.mean(z**2)))
