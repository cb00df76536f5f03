"""Step 0 of the diagnosis: is the calibrated model adequate, and where does its residual fail?

The comparison of a calibrated model with the data (residuals, relative RMSE, chi2/nu, lack
of fit against the pure error of the repeats), the ``where`` tests (which output depends on
which input) and the verdict rules (the rungs of the error ladder:
:mod:`uq.diagnosis.calibration.rungs`), for the support (and rig)
and for the drivetrain's modal frequencies.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats

from uq.diagnosis.calibration.evidence import dof
from uq.diagnosis.calibration.fit import Calibration
from uq.diagnosis.measurements.modal import ModalMeasurements
from uq.diagnosis.measurements.support import CONDITION_COLUMNS, OUTPUTS, Measurements

ALPHA = 0.01  # significance of the adequacy and where tests
OFFSET = "none (offset)"  # the input of a misfit that trends with none


@dataclass(frozen=True, kw_only=True)
class WhereEntry:
    """Where a residual fails, for every model alike: the output ("stiffness", "damping" or "frequency:mode1"),
    the input it depends on ("temperature_C", ..., "torque_Nm", or "none (offset)" for a mode misfit by a
    constant), the strength (R^2 of the trend, or the mode's Spearman rho or mean residual), the p-value and,
    where a regression found it, its slope."""

    output: str
    input: str
    strength: float
    p_value: float
    slope: float | None = None

    @property
    def offset(self) -> bool:
        """A constant misfit that trends with no input."""
        return self.input == OFFSET

    def to_dict(self) -> dict:
        """The JSON's entry: output, input, strength, p_value."""
        return {"output": self.output, "input": self.input, "strength": self.strength, "p_value": self.p_value}


@dataclass(frozen=True)
class Comparison:
    """Model against data. residual, standardized: (n, 2); rmse_rel: (2,) for (K, C)."""

    residual: np.ndarray
    standardized: np.ndarray
    rmse_rel: np.ndarray
    chi2: float
    dof: int
    lof_p: float

    @property
    def chi2_per_dof(self) -> float:
        """chi2/nu (:func:`uq.diagnosis.calibration.evidence.chi2_per_dof`; ``dof`` is its nu)."""
        return self.chi2 / self.dof

    @property
    def consistent(self) -> bool:
        return self.lof_p > ALPHA

    def to_frame(self) -> pd.DataFrame:
        return pd.DataFrame({"residual_stiffness": self.residual[:, 0], "residual_damping": self.residual[:, 1],
                             "z_stiffness": self.standardized[:, 0], "z_damping": self.standardized[:, 1]})


def compare(meas: Measurements, cal: Calibration) -> Comparison:
    """Residuals, relative RMSE, chi2/nu and the lack-of-fit p-value of a calibrated model.

    With repeats the lack of fit is tested against the pure error (F test of the condition means),
    otherwise chi2 against chi2(nu).
    """
    pred = cal.prediction[meas.condition]
    res = meas.y - pred
    z = res / meas.sigma
    chi2 = float(np.sum(z**2))
    p = len(cal.theta)  # nuisances and effect parameters
    nu = dof(z.size, p)
    m = len(meas.conditions)
    if meas.noise_source == "repeats" and meas.pure_error_dof() > 0:
        counts = np.bincount(meas.condition, minlength=m)
        zbar = np.stack([np.bincount(meas.condition, z[:, k], minlength=m) for k in range(2)], 1) / counts[:, None]
        ss_lof = float(np.sum(counts[:, None] * zbar**2))
        ss_pe = chi2 - ss_lof
        df_lof, df_pe = dof(2 * m, p), 2 * meas.pure_error_dof()
        lof_p = float(stats.f.sf((ss_lof / df_lof) / (ss_pe / df_pe), df_lof, df_pe))
    else:
        lof_p = float(stats.chi2.sf(chi2, nu))
    rmse = np.sqrt(np.mean((res / meas.y) ** 2, axis=0))
    return Comparison(res, z, rmse, chi2, nu, lof_p)


def where(meas: Measurements, standardized: np.ndarray, alpha: float = ALPHA) -> list[WhereEntry]:
    """Which output and which input the residual depends on, strongest first.

    For each output the condition means of the standardised residual (variance 1/n_c under the
    model) are regressed on a quadratic in each input (log force, log frequency, temperature),
    weighted by the repeat count n_c. The explained weighted sum of squares is chi2(q) under
    "no dependence"; entries with p < alpha are returned with strength = the regression's R^2.
    """
    m = len(meas.conditions)
    counts = np.bincount(meas.condition, minlength=m).astype(float)
    out = []
    for k, output in enumerate(OUTPUTS):
        zbar = np.bincount(meas.condition, standardized[:, k], minlength=m) / counts
        mean = np.sum(counts * zbar) / counts.sum()
        ss_tot = float(np.sum(counts * (zbar - mean) ** 2))
        for name in CONDITION_COLUMNS:
            x = meas.conditions[name].to_numpy(float)
            x = x if name == "temperature_C" else np.log(x)
            levels = len(np.unique(x))
            if levels < 2:
                continue
            x = (x - x.mean()) / (x.std() or 1.0)
            X = np.stack([np.ones(m), x, x * x][: min(3, levels)], axis=1)
            w = np.sqrt(counts)
            beta = np.linalg.lstsq(X * w[:, None], zbar * w, rcond=None)[0]
            fit = X @ beta
            explained = float(np.sum(counts * (fit - mean) ** 2))
            p = float(stats.chi2.sf(explained, X.shape[1] - 1))
            if p < alpha:
                out.append(WhereEntry(output=output, input=name,
                                      strength=float(explained / ss_tot) if ss_tot else 0.0, p_value=p,
                                      slope=float(beta[1])))
    return sorted(out, key=lambda d: -d.strength)


def where_modal(meas: ModalMeasurements, z: np.ndarray, alpha: float = ALPHA) -> list[WhereEntry]:
    """Modes whose standardized residuals fail a chi2 test, and whether they trend with torque."""
    out = []
    for j in np.unique(meas.mode):
        sel = meas.mode == j
        p = float(stats.chi2.sf(np.sum(z[sel] ** 2), sel.sum()))
        if p < alpha:
            rho, p_trend = stats.spearmanr(meas.frame["torque_Nm"].to_numpy(float)[sel], z[sel])
            out.append(WhereEntry(output=f"frequency:mode{j}", input="torque_Nm" if p_trend < alpha else OFFSET,
                                  strength=float(rho) if p_trend < alpha else float(np.mean(z[sel])), p_value=p))
    return out
