"""The drivetrain as a kind of the ladder: modal frequencies against torque.

:class:`DrivetrainCase` implements :class:`uq.diagnosis.ladder.protocol.Diagnosable` for a
:class:`uq.diagnosis.targets.DrivetrainTarget` and its
:class:`~uq.diagnosis.measurements.modal.ModalMeasurements`: folds leave one block of neighbouring torques out
(:func:`modal_folds`, the held-out modes assigned among themselves), the screen is each effect's signature
with the measured modes assigned at the baseline, the telling-apart grid is the valid torque range, the record a
:class:`uq.diagnosis.report.drivetrain.DrivetrainDiagnosis`.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Any, ClassVar

import numpy as np
import pandas as pd

from uq.diagnosis.calibration import judgement, mismatch
from uq.diagnosis.calibration import slips as unit_slips
from uq.diagnosis.calibration.adequacy import WhereEntry, where_modal
from uq.diagnosis.calibration.fit import ModalCalibration, calibrate_modal
from uq.diagnosis.calibration.forward_drivetrain import DrivetrainForward, assign_modes, note_reassigned, pick_modes
from uq.diagnosis.calibration.mismatch import ConfigurationCheck
from uq.diagnosis.calibration.plausibility import Plausibility, plausibility
from uq.diagnosis.calibration.rungs import NominalFit, Rung, modal_nominal, modal_rung
from uq.diagnosis.discrepancy.drivetrain import RateCorrection, hooks, modal_discrepancy
from uq.diagnosis.ladder.protocol import Screening, Settled
from uq.diagnosis.measurements.modal import TORQUE_COLUMN, ModalMeasurements
from uq.diagnosis.report.drivetrain import DrivetrainDiagnosis
from uq.diagnosis.screening.steps import CV_MAX_NFEV

N_FOLDS = 4  # blocks of neighbouring torques left out in turn
N_GRID = 20  # torques of the grid that tells tied candidates apart
RESCUE_GROUPS = ("mesh", "freewheel", "chain", "housing")  # the hooks also tried from the priors (their rates)


def modal_folds(meas: ModalMeasurements) -> list[np.ndarray]:
    """Leave one block of neighbouring torque levels out ((up to) N_FOLDS blocks of the sorted torques)."""
    blocks = np.array_split(np.arange(len(meas.torques)), min(N_FOLDS, len(meas.torques)))
    return [np.isin(meas.condition, b) for b in blocks if len(b)]


def subset(meas: ModalMeasurements, rows: np.ndarray) -> ModalMeasurements:
    return replace(meas, frame=meas.frame[rows], sigma=meas.sigma[rows], condition=meas.condition[rows],
                   mode=meas.mode[rows])


@dataclass(frozen=True, eq=False)
class DrivetrainCase:
    """A drivetrain target with its modal measurements, as the ladder sees it."""

    meas: ModalMeasurements
    target: Any  # a DrivetrainTarget (uq.diagnosis.targets)
    folds: list[np.ndarray] = field(init=False)
    kind: ClassVar[str] = "drivetrain"
    limit_refits: ClassVar[bool] = False  # its candidates are refitted in their plausible ranges only
    reports_misfit_scale: ClassVar[bool] = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "folds", modal_folds(self.meas))

    @property
    def n_modes(self) -> int:
        return int(self.meas.mode.max()) + 1

    def check_validity(self) -> None:
        """The reader has checked the torques against the model's range; nothing is left to check."""

    def forward(self, effects: Sequence) -> DrivetrainForward:
        return self.target.forward(self.meas.torques, self.n_modes, list(effects))

    def calibrate(self, effects: Sequence, forward=None, x0: np.ndarray | None = None) -> ModalCalibration:
        return calibrate_modal(self.meas, list(effects), x0=x0, model=self.target.model, forward=forward)

    def held_out(self, effects: Sequence, full: ModalCalibration, held: np.ndarray, forward) -> np.ndarray:
        """Refit without the held-out torques; their modes assigned among themselves."""
        cal = calibrate_modal(subset(self.meas, ~held), list(effects), max_nfev=CV_MAX_NFEV, x0=full.theta,
                              model=self.target.model)
        f = forward.predict(cal.theta, sorted_only=True)[0]
        out = subset(self.meas, held)
        return (out.y - pick_modes(out, f, assign_modes(out, f))) / out.sigma

    def screen(self, base: ModalCalibration, pool: Sequence) -> Screening:
        """Each effect's signature per unit of its parameters at the calibrated baseline, all in one batch, the
        measured modes assigned at the baseline (a re-assignment is warned about once, here)."""
        meas = self.meas
        fw0 = self.forward(pool)
        k0 = len(fw0.nuisances)
        theta0 = np.r_[base.theta, fw0.mean[k0:]]
        steps = fw0.vector.typical[k0:]
        thetas = np.tile(theta0, (1 + len(steps), 1))
        thetas[1:, k0:] += np.diag(steps)
        preds = fw0.predict(thetas, sorted_only=True)
        idx = assign_modes(meas, preds[0])
        note_reassigned(meas, idx)
        f0 = pick_modes(meas, preds[0], idx) / meas.sigma
        sig_all = np.stack([(pick_modes(meas, p, idx) / meas.sigma - f0) / d for p, d in zip(preds[1:], steps)],
                           axis=1)
        bounds = np.cumsum([0] + [len(e.parameters) for e in pool])
        return Screening(J=-base.jac[:, :k0],  # d(f / sigma) / du: the support's convention
                         signatures={e.name: sig_all[:, bounds[i] : bounds[i + 1]] for i, e in enumerate(pool)},
                         u_hat=(base.theta - fw0.mean[:k0]) / fw0.sd[:k0])

    @cached_property
    def nominal_rows(self) -> np.ndarray:
        """The nominal drivetrain's frequency at each row (its modes assigned)."""
        fw = self.forward(())
        f = fw.predict(fw.mean, sorted_only=True)[0]
        return pick_modes(self.meas, f, assign_modes(self.meas, f))

    def nominal(self) -> NominalFit:
        return modal_nominal(self.meas, self.nominal_rows)

    def slip_check(self, nominal: NominalFit) -> ConfigurationCheck:
        """A unit slip of the frequencies (:func:`uq.diagnosis.calibration.mismatch.unit_slips`) or a slip of units
        and columns (:mod:`uq.diagnosis.calibration.slips`), before any effect is screened."""
        slips = mismatch.unit_slips(self.meas.y[:, None], self.nominal_rows[:, None], ("frequency_Hz",))
        slips = slips or [s for s in (unit_slips.find(self.meas.frame, self.target, nominal.chi2_per_dof),) if s]
        return (mismatch.check(nominal.chi2_per_dof, slips, [], {}) if slips
                else mismatch.consistent(nominal.chi2_per_dof))

    def reach_fit(self, base: ModalCalibration) -> judgement.ReachFit:
        """The baseline with its scales free in a wide box
        (:func:`uq.diagnosis.calibration.mismatch.reach_nuisances`)."""
        reach = mismatch.reach_nuisances(self.target.nuisances)
        cal = calibrate_modal(self.meas, model=self.target.model, nuisances=reach, x0=base.theta)
        return judgement.ReachFit(chi2_per_dof=cal.chi2_per_dof, moves=tuple(mismatch.moves(reach, cal.theta)))

    def rescue_fits(self, pool: Sequence) -> list[judgement.Weighed]:
        """Each candidate effect, and the rate correction of each spring group of :data:`RESCUE_GROUPS` (a constant
        factor, :func:`uq.diagnosis.discrepancy.drivetrain.hooks`), calibrated from the priors (not from the
        calibrated baseline), as weighed."""
        meas, model = self.meas, self.target.model
        rates = [h for h in hooks(model, (float(meas.torques.min()), float(meas.torques.max())))
                 if isinstance(h, RateCorrection) and h.group.split(":")[0] in RESCUE_GROUPS]
        fits = [(e, calibrate_modal(meas, [e], model=model)) for e in (*pool, *rates)]
        return [judgement.Weighed(effects=(e.name,), chi2_per_dof=c.chi2_per_dof, consistent=False,
                                  plausibility=plausibility(self.target.nuisances, c.theta)) for e, c in fits]

    def settle_baseline(self, base: ModalCalibration, judged: Plausibility) -> Settled:
        """The calibrated baseline as it is: one output (the frequency) leaves no other output to spoil."""
        return Settled(base=base, chi2_per_output=None, lead=None)

    def discrepancy(self, cal: ModalCalibration, effects: Sequence, scale: float) -> tuple[list, dict]:
        return modal_discrepancy(self.meas, cal, list(effects), scale, self.target.model), {}

    def design_grid(self) -> pd.DataFrame:
        lo, hi = self.target.model.valid_torque_range
        torques = self.meas.torques
        return pd.DataFrame({TORQUE_COLUMN: np.geomspace(max(torques.min() / 2, lo), min(torques.max() * 1.5, hi),
                                                         N_GRID)})

    def predict_grid(self, grid: pd.DataFrame, effects: Sequence, theta: np.ndarray) -> np.ndarray:
        torques = grid[TORQUE_COLUMN].to_numpy(float)
        fw = self.target.forward(torques, self.n_modes, list(effects))
        return fw.predict(theta, sorted_only=True)[0][:, : self.n_modes]

    def relative_noise(self) -> np.ndarray:
        return np.asarray(float(np.median(self.meas.sigma / self.meas.y)))

    def output_name(self, j: int) -> str:
        return f"frequency:mode{j}"

    def rung(self, cal: ModalCalibration, cv_error: float) -> Rung:
        return modal_rung(self.meas, cal, cv_error)

    def where(self, cal: ModalCalibration, alpha: float) -> list[WhereEntry]:
        return where_modal(self.meas, cal.standardized, alpha)

    def record(self, **fields: Any) -> DrivetrainDiagnosis:
        return DrivetrainDiagnosis(configuration=self.target.configuration, measurements=self.meas, **fields)
