"""What the ladder asks of a model kind: three protocols, one per object it handles.

The ladder (:class:`uq.diagnosis.ladder.ladder.Ladder`), its refits, cross-validation and test point
(:mod:`uq.diagnosis.ladder.refit`) and its verdict (:func:`uq.diagnosis.ladder.verdict.decide_verdict`) are
written once against these; a model kind is one module that implements :class:`Diagnosable`
(:mod:`uq.diagnosis.ladder.support` for the support and the rig, :mod:`uq.diagnosis.ladder.drivetrain` for the
drivetrain's modal frequencies).

- :class:`Fitted`: a calibration (:class:`uq.diagnosis.calibration.fit.Calibration`, ``ModalCalibration``),
  defined beside the evidence it is read by (:mod:`uq.diagnosis.calibration.evidence`);
- :class:`Forward`: a forward model over a parameter vector (``SupportForward``, ``RigForward``,
  ``DrivetrainForward``), nuisances first, then the effects' parameters;
- :class:`Diagnosable`: a target with its measurements: forward models and calibrations of an effect set, the
  held-out error of a fold, the screening at the baseline, the nominal fit, the false-lead guard, the slip
  check and the reach fit, the hook-level discrepancy, the grid that tells tied candidates apart, the rungs and
  ``where`` tests, and the diagnosis record it returns.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol

import numpy as np
import pandas as pd

from uq.diagnosis.calibration.adequacy import WhereEntry
from uq.diagnosis.calibration.evidence import Fitted
from uq.diagnosis.calibration.judgement import ReachFit, Weighed
from uq.diagnosis.calibration.leads import FalseLead
from uq.diagnosis.calibration.mismatch import ConfigurationCheck
from uq.diagnosis.calibration.plausibility import Plausibility
from uq.diagnosis.calibration.rungs import NominalFit, Rung
from uq.diagnosis.discrepancy.rows import DiscrepancyRow


class Forward(Protocol):
    """A forward model: the parameter vector's arrays and predictions for a batch of parameter sets."""

    names: tuple[str, ...]
    nuisances: tuple
    effects: tuple
    mean: np.ndarray
    sd: np.ndarray
    lower: np.ndarray
    upper: np.ndarray

    def predict(self, theta: np.ndarray) -> np.ndarray: ...


@dataclass(frozen=True)
class Screening:
    """The baseline's screen: the nuisance directions J (rows, p_n) per prior sd, each effect's signature
    (rows, k), and the calibrated nuisances in prior sds."""

    J: np.ndarray
    signatures: dict[str, np.ndarray]
    u_hat: np.ndarray


@dataclass(frozen=True)
class Settled:
    """The calibrated baseline the ladder starts from, ``base``; the one its residual, hook-level discrepancy and
    nuisance table are read from, ``seen``: calibrated with a false ``lead``'s nuisances held at their priors
    where one was found (:mod:`uq.diagnosis.calibration.leads`), else ``base``; and the per-output chi2
    per point of the nominal model and of the first calibration (``{"nominal": ..., "calibrated": ...}``; None
    for a kind with one output)."""

    base: Any
    chi2_per_output: dict[str, dict[str, float]] | None
    lead: FalseLead | None
    seen: Any = None  # the baseline the residual, the discrepancy and the nuisance table are read from

    def __post_init__(self) -> None:
        if self.seen is None:
            object.__setattr__(self, "seen", self.base)


class Diagnosable(Protocol):
    """A model kind with its measurements, as the ladder sees it."""

    kind: str  # "support", "rig", "drivetrain"
    limit_refits: ClassVar[bool]  # a parameter on its plausible bound is refitted within its physical limit
    reports_misfit_scale: ClassVar[bool]  # each step's JSON gives the misfit scale that weighed its evidence
    folds: list[np.ndarray]  # the grouped cross-validation's held-out rows

    def check_validity(self) -> None:
        """Refuse test conditions where the baseline is invalid (a MeasurementError naming the row)."""

    def forward(self, effects: Sequence) -> Forward: ...

    def calibrate(self, effects: Sequence, forward: Forward | None = None, x0: np.ndarray | None = None) -> Fitted: ...

    def held_out(self, effects: Sequence, full: Fitted, held: np.ndarray, forward: Forward) -> np.ndarray:
        """Standardised prediction errors of the ``held`` rows, refitted without them from ``full``."""

    def screen(self, base: Fitted, pool: Sequence) -> Screening: ...

    def nominal(self) -> NominalFit: ...

    def settle_baseline(self, base: Fitted, judged: Plausibility) -> Settled:
        """The calibrated baseline checked for a false lead (``judged``: its nuisances' plausibility)."""

    def slip_check(self, nominal: NominalFit) -> ConfigurationCheck:
        """A slip of units or columns, before any effect is screened (``consistent`` where none)."""

    def reach_fit(self, base: Fitted) -> ReachFit:
        """The baseline with its nuisances free in a wide box: how far they would go, and the fit there."""

    def rescue_fits(self, pool: Sequence) -> list[Weighed]:
        """Each candidate effect (and a kind's own hook corrections) calibrated from the priors, as weighed."""

    def discrepancy(self, cal: Fitted, effects: Sequence, scale: float) -> tuple[list[DiscrepancyRow], dict]:
        """The hook-level corrections on top of ``cal``, best first, and each hook's direction (rows,)."""

    def design_grid(self) -> pd.DataFrame:
        """Conditions within the model's range where tied candidates are told apart."""

    def predict_grid(self, grid: pd.DataFrame, effects: Sequence, theta: np.ndarray) -> np.ndarray:
        """Predictions (g, outputs) at the grid's conditions."""

    def relative_noise(self) -> np.ndarray:
        """One measurement's relative sigma per output (broadcast against :meth:`predict_grid`)."""

    def output_name(self, j: int) -> str: ...

    def rung(self, cal: Fitted, cv_error: float) -> Rung: ...

    def where(self, cal: Fitted, alpha: float) -> list[WhereEntry]: ...

    def record(self, **fields: Any) -> Any:
        """The diagnosis of this kind (:class:`uq.diagnosis.report.diagnosis.Diagnosis`) from the ladder's fields."""
