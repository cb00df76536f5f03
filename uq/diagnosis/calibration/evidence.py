"""The two measures of fit the whole diagnosis uses, each written once: chi2/nu and delta BIC.

- :func:`chi2_per_dof`: chi2 over the residuals less every fitted parameter (nuisances and effect
  parameters alike), at least 1. Every calibration, rung, ranking and gate reads it through here
  (:attr:`uq.diagnosis.calibration.fit.Calibration.chi2_per_dof`), so one model version has one chi2/nu.
- :func:`delta_bic`: the evidence for a model version over a reference, (chi2 drop) / scale + (prior
  penalty drop) - k ln n, with k the parameters it adds and n the residuals; ``scale`` is the
  model-discrepancy variance factor (1 against the noise alone,
  :func:`uq.diagnosis.screening.steps.misfit_scale` while chi2/nu >> 1). The linearised screens (the null
  bootstrap, the hook-level discrepancy) pass their chi2 gain with no penalty drop.
- :class:`Fitted`: what they (and the ladder) read of a calibrated model version, whatever its kind.
"""
from __future__ import annotations

from typing import Protocol

import numpy as np


def dof(n_obs: int, n_params: int) -> int:
    """nu = n_obs - n_params, at least 1."""
    return max(n_obs - n_params, 1)


def chi2_per_dof(chi2: float, n_obs: int, n_params: int) -> float:
    """chi2 / nu (:func:`dof`)."""
    return chi2 / dof(n_obs, n_params)


def delta_bic(chi2_drop, k: int, n_obs: int, scale: float = 1.0, prior_drop=0.0):
    """Delta BIC of a model version with ``k`` more parameters whose chi2 is ``chi2_drop`` lower (and its prior
    penalty ``prior_drop`` lower) than the reference's, over ``n_obs`` residuals; arrays broadcast."""
    return chi2_drop / scale + prior_drop - k * np.log(n_obs)


def calibrated_delta_bic(ref, cal, k: int, scale: float = 1.0) -> float:
    """:func:`delta_bic` of calibration ``cal`` over ``ref`` (both with ``chi2``, ``penalty`` and ``n_obs``)."""
    return float(delta_bic(ref.chi2 - cal.chi2, k, cal.n_obs, scale, ref.penalty - cal.penalty))


class Fitted(Protocol):
    """A calibrated model version: the MAP parameters and what the evidence reads of them (read-only: the
    calibrations are frozen)."""

    @property
    def names(self) -> tuple[str, ...]: ...

    @property
    def theta(self) -> np.ndarray: ...

    @property
    def chi2(self) -> float: ...

    @property
    def penalty(self) -> float: ...

    @property
    def effects(self) -> tuple[str, ...]: ...

    @property
    def owners(self) -> tuple[str, ...]:  # "" for a nuisance, the effect's name for an effect parameter
        ...

    @property
    def n_obs(self) -> int: ...

    @property
    def chi2_per_dof(self) -> float: ...

    def effect_params(self, effect: str) -> dict[str, float]: ...
