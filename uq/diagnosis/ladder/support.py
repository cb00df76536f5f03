"""The support (and the rig) as a kind of the ladder: K and C identified at test conditions.

:class:`SupportCase` implements :class:`uq.diagnosis.ladder.protocol.Diagnosable` for a
:class:`uq.diagnosis.targets.SupportTarget` or ``RigTarget`` (whose forward model, nuisances, hook corrections,
design grid and validity check it carries) and its :class:`~uq.diagnosis.measurements.support.Measurements`:
folds leave one temperature or one force level out, the screen is the nuisance Jacobian and each effect's
signature at the calibrated baseline, the record a :class:`uq.diagnosis.report.support.SupportDiagnosis`.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Any, ClassVar

import numpy as np
import pandas as pd

from uq.diagnosis.calibration import judgement, leads, mismatch
from uq.diagnosis.calibration import slips as unit_slips
from uq.diagnosis.calibration.adequacy import WhereEntry, compare, where
from uq.diagnosis.calibration.fit import Calibration, calibrate
from uq.diagnosis.calibration.mismatch import ConfigurationCheck
from uq.diagnosis.calibration.plausibility import Plausibility, per_output_chi2, plausibility
from uq.diagnosis.calibration.rungs import NominalFit, Rung, support_nominal, support_rung
from uq.diagnosis.discrepancy.support import hook_discrepancy
from uq.diagnosis.ladder.protocol import Screening, Settled
from uq.diagnosis.measurements.support import OUTPUT_COLUMNS, OUTPUTS, Measurements, check_validity
from uq.diagnosis.report.support import SupportDiagnosis
from uq.diagnosis.screening.signatures import nuisance_jacobian, signature
from uq.diagnosis.screening.steps import CV_MAX_NFEV, cv_folds


@dataclass(frozen=True, eq=False)
class SupportCase:
    """A support or rig target with its measurements, as the ladder sees it."""

    meas: Measurements
    target: Any  # a SupportTarget or RigTarget (uq.diagnosis.targets)
    folds: list[np.ndarray] = field(init=False)
    limit_refits: ClassVar[bool] = True
    reports_misfit_scale: ClassVar[bool] = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "folds", cv_folds(self.meas))

    @property
    def kind(self) -> str:
        return self.target.kind

    def check_validity(self) -> None:
        check_validity(self.meas, self.target.check)

    def forward(self, effects: Sequence):
        return self.target.forward(self.meas.conditions, list(effects))

    def calibrate(self, effects: Sequence, forward=None, x0: np.ndarray | None = None) -> Calibration:
        return calibrate(self.meas, effects, forward=forward or self.forward(effects), x0=x0)

    def held_out(self, effects: Sequence, full: Calibration, held: np.ndarray, forward) -> np.ndarray:
        meas = self.meas
        cal = calibrate(meas, effects, rows=~held, x0=full.theta, forward=forward, max_nfev=CV_MAX_NFEV)
        return (meas.y[held] - cal.prediction[meas.condition[held]]) / meas.sigma[held]

    @cached_property
    def baseline_forward(self):
        return self.forward(())

    def screen(self, base: Calibration, pool: Sequence) -> Screening:
        fw = self.baseline_forward
        return Screening(J=nuisance_jacobian(self.meas, base, fw),
                         signatures={e.name: signature(self.meas, base, e, self.target.forward) for e in pool},
                         u_hat=(base.theta - fw.mean) / fw.sd)

    @cached_property
    def nominal_prediction(self) -> np.ndarray:
        """(K, C) of the nominal model (every nuisance at its prior's mean, no effect) at each condition."""
        return self.baseline_forward.predict(self.baseline_forward.mean)

    def nominal(self) -> NominalFit:
        return support_nominal(self.meas, self.nominal_prediction)

    def slip_check(self, nominal: NominalFit) -> ConfigurationCheck:
        """A unit slip of an output (:func:`uq.diagnosis.calibration.mismatch.unit_slips`) or a slip of units and
        columns (:mod:`uq.diagnosis.calibration.slips`), checked before any effect is screened."""
        slips = mismatch.unit_slips(self.meas.y, self.nominal_prediction[self.meas.condition], OUTPUT_COLUMNS)
        slips = slips or [s for s in (unit_slips.find(self.meas.frame, self.target, nominal.chi2_per_dof),) if s]
        return (mismatch.check(nominal.chi2_per_dof, slips, [], {}) if slips
                else mismatch.consistent(nominal.chi2_per_dof))

    def reach_fit(self, base: Calibration) -> judgement.ReachFit:
        """The baseline with its nuisances free in a wide box
        (:func:`uq.diagnosis.calibration.mismatch.reach_nuisances`)."""
        fw = self.target.forward(self.meas.conditions, [],
                                 nuisances=mismatch.reach_nuisances(self.baseline_forward.nuisances))
        cal = calibrate(self.meas, forward=fw, x0=base.theta)
        return judgement.ReachFit(chi2_per_dof=cal.chi2_per_dof, moves=tuple(mismatch.moves(fw.nuisances, cal.theta)))

    def settle_baseline(self, base: Calibration, judged: Plausibility) -> Settled:
        """The calibrated baseline, checked for a false lead (:mod:`uq.diagnosis.calibration.leads`): where one
        nuisance move spoils an output the nominal model fitted to absorb another's misfit, the baseline calibrated
        with those nuisances held at their priors; where the spoiled output is still spoiled (the others took over
        the move), with every nuisance held: the nominal model. The ladder climbs from ``base`` as calibrated; the
        residual, the hook-level discrepancy and the nuisance table are read from the held one (``seen``)."""
        meas, fw = self.meas, self.baseline_forward
        z_nominal = (meas.y - self.nominal_prediction[meas.condition]) / meas.sigma
        chi2 = {"nominal": per_output_chi2(z_nominal, OUTPUTS),
                "calibrated": per_output_chi2(compare(meas, base).standardized, OUTPUTS)}
        lead = leads.find(chi2["nominal"], chi2["calibrated"], judged)
        if lead is None:
            return Settled(base=base, chi2_per_output=chi2, lead=None)
        for names in (lead.nuisances, tuple(q.name for q in fw.nuisances)):
            held = self.target.forward(meas.conditions, [], leads.held(fw.nuisances, names))
            seen = calibrate(meas, forward=held)
            spoiled = per_output_chi2(compare(meas, seen).standardized, OUTPUTS)[lead.spoiled]
            if spoiled < leads.SPOIL * max(chi2["nominal"][lead.spoiled], 1.0):
                break
        return Settled(base=base, chi2_per_output=chi2, lead=replace(lead, held=names), seen=seen)

    def rescue_fits(self, pool: Sequence) -> list[judgement.Weighed]:
        """Each candidate effect calibrated from the priors (not from the calibrated baseline), as weighed."""
        out = []
        for e in pool:
            cal = self.calibrate([e])
            comp = compare(self.meas, cal)
            out.append(judgement.Weighed(effects=(e.name,), chi2_per_dof=cal.chi2_per_dof, consistent=comp.consistent,
                                         plausibility=plausibility(self.baseline_forward.nuisances, cal.theta)))
        return out

    def discrepancy(self, cal: Calibration, effects: Sequence, scale: float) -> tuple[list, dict]:
        fw = self.forward(effects)
        k = len(fw.nuisances)
        J = nuisance_jacobian(self.meas, cal, fw)[:, :k]
        u_hat = (cal.theta - fw.mean)[:k] / fw.sd[:k]
        return hook_discrepancy(self.meas, cal, list(effects), J, u_hat, scale, self.target)

    def design_grid(self) -> pd.DataFrame:
        return self.target.design_grid()

    def predict_grid(self, grid: pd.DataFrame, effects: Sequence, theta: np.ndarray) -> np.ndarray:
        return self.target.forward(grid, list(effects)).predict(theta)

    def relative_noise(self) -> np.ndarray:
        return np.median(self.meas.sigma / self.meas.y, axis=0)

    def output_name(self, j: int) -> str:
        return OUTPUTS[j]

    def rung(self, cal: Calibration, cv_error: float) -> Rung:
        return support_rung(cal.effects, compare(self.meas, cal), cv_error)

    def where(self, cal: Calibration, alpha: float) -> list[WhereEntry]:
        return where(self.meas, compare(self.meas, cal).standardized, alpha=alpha)

    def record(self, **fields: Any) -> SupportDiagnosis:
        comparisons = {key: compare(self.meas, cal) for key, cal in fields["calibrations"].items()}
        return SupportDiagnosis(model=self.target.kind, configuration=self.target.configuration,
                                measurements=self.meas, comparisons=comparisons, **fields)
