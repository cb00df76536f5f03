"""The support's (and the rig's) diagnosis: :class:`SupportDiagnosis`, its JSON and its summary."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy import stats

from uq.diagnosis.calibration.verdicts import Verdict
from uq.diagnosis.measurements.support import OUTPUTS, Measurements
from uq.diagnosis.report.diagnosis import Diagnosis, smallest_lines, version_name
from uq.diagnosis.report.words import WORDS, change_words, one_blank, params_words, pct_words
from uq.diagnosis.screening.candidates import CandidateRow
from uq.diagnosis.screening.steps import TIE_BIC, TestPoint

OUT_INDEX = {output: k for k, output in enumerate(OUTPUTS)}


@dataclass(frozen=True, kw_only=True)
class SupportDiagnosis(Diagnosis):
    """The support's (or the rig's) diagnosis: also the smallest detectable sizes, ties and the comparisons."""

    measurements: Measurements = field(repr=False)  # (K, C) measurements, never modal ones
    smallest_detectable: dict
    tied: tuple
    discriminating_point: TestPoint | None
    comparisons: dict = field(repr=False)

    @property
    def note(self) -> str:
        return self.measurements.note

    def to_dict(self) -> dict:
        common = self.common_keys()
        return {
            "verdict": common["verdict"],
            "selected": common["selected"],
            "ranking": common["ranking"],
            "where": [d.to_dict() for d in self.where],
            "ladder": common["ladder"],
            "null_threshold_delta_bic": self.threshold,
            "identifiability": self.identifiability,
            "smallest_detectable": self.smallest_detectable,
            "tied": list(self.tied),
            "discriminating_point": self.discriminating_point.to_dict() if self.discriminating_point else None,
            "where_after": [d.to_dict() for d in self.where_final],
            "noise": {"source": self.noise_source, "note": self.note},
            "steps": common["steps"],
            "source": self.measurements.source,
            "rows": self.measurements.n,
            **self.open_keys(),
        }

    def to_frame(self) -> pd.DataFrame:
        """The ladder as a table."""
        return pd.DataFrame([{**r.to_dict(), "effects": version_name(r.effects)} for r in self.ladder])

    def describe_misfit(self, output: str) -> str:
        """'damping is under-predicted by 40 %-80 % (the 24 condition means), more when hot': the range of the
        condition means (the mean of each condition's repeats) against the calibrated baseline, all of them."""
        meas, k = self.measurements, OUT_INDEX[output]
        m = len(meas.conditions)
        counts = np.bincount(meas.condition, minlength=m)
        ybar = np.bincount(meas.condition, meas.y[:, k], minlength=m) / counts
        rel = ybar / self.calibrations[()].prediction[:, k] - 1.0
        lo, hi = float(rel.min()), float(rel.max())
        size = np.abs(rel)
        means = f"over the {m} condition means" if m > 1 else "at the one condition"
        if lo * hi > 0:
            sense = "under-predicted" if lo > 0 else "over-predicted"
            a, b = pct_words(min(abs(lo), abs(hi))), pct_words(max(abs(lo), abs(hi)))
            text = f"{output} is {sense} by {a if a == b else f'{a} to {b}'} ({means})"
        else:
            text = (f"{output} differs from the model by {pct_words(lo)} to +{pct_words(hi)} {means} "
                    f"(positive: measured above the model)")
        entries = [w for w in self.where if w.output == output]
        if entries:
            name = entries[0].input
            rho = stats.spearmanr(meas.conditions[name], size).statistic
            text += f", more {WORDS[name][0 if rho > 0 else 1]}"
        return text

    def summary(self) -> str:
        """The diagnosis in plain words (Markdown)."""
        lines = [f"# Diagnosis of {self.measurements.source}", "",
                 f"**{self.headline().text}.** (Verdict: {self.verdict}.)", ""] + self.check_lines()
        base, last = self.ladder[0], self.ladder[-1]
        if self.noise_source != "sigmas":
            lines += [f"Noise: {self.note}.", ""]
        if not (base.consistent and not self.where):  # an adequate baseline is the headline's own sentence
            misfit = [self.describe_misfit(o) for o in OUTPUTS]
            lines.append(f"Against the calibrated baseline, {misfit[0]}; {misfit[1]} "
                         f"(chi2/nu = {base.chi2_per_dof:.3g}).")
            if self.where:
                w = "; ".join(f"{e.output} vs {e.input} (strength {e.strength:.2f})" for e in self.where[:4])
                lines.append(f"The residual depends on: {w}.")
            lines.append("")
        for name in self.selected:
            lines += self._selected_lines(name)
        if self.tied:
            lines += self._tied_lines()
        if self.selected:
            stiffness = change_words(base.rmse_rel["stiffness"], last.rmse_rel["stiffness"])
            damping = change_words(base.rmse_rel["damping"], last.rmse_rel["damping"])
            lines += ["", f"The error {stiffness} (stiffness) and {damping} (damping); chi2/nu "
                      f"{change_words(base.chi2_per_dof, last.chi2_per_dof, pct=False)}, "
                      + ("consistent with the noise." if last.consistent else "still above the noise.")]
            if self.where_final:
                w = "; ".join(f"{e.output} vs {e.input}" for e in self.where_final[:3])
                lines.append(f"Structure remains in the residual: {w}.")
        elif self.verdict is Verdict.UNEXPLAINED:
            lines.append("No effect of the catalogue earns its place: the missing physics is not in the catalogue "
                         "in this form.")
        lines += self.open_lines() + smallest_lines(self.smallest_detectable, self.effect_parameters)
        return one_blank("\n".join(lines)) + "\n"

    def _selected_lines(self, name: str) -> list[str]:
        """The effect's figures from the step where it was selected (its parameters, delta BIC, delta CV there)."""
        row, step = self._step_row(name)
        params = params_words(row.params, self.effect_parameters.get(name, ()))
        cv = row.delta_cv
        cv_text = (f"cross-validated error {100 * cv:.0f} % lower" if cv is not None and cv >= 0 else
                   f"cross-validated error {100 * abs(cv):.0f} % higher" if cv is not None else
                   "cross-validated error not computed")
        check = self.configuration_check
        verb = ("is in play, beside another configuration" if check is not None and check.in_play else
                "explains it" if self.headline().text.startswith("Explained") else "is selected")  # the headline's rule
        lines = [f"- **{name}** {verb} (step {step}: {params}): delta BIC = {row.delta_bic:.1f} against a null "
                 f"threshold of {self.threshold:.1f}, {cv_text}."]
        for p, v in (row.limits.beyond_plausible if row.limits else {}).items():
            lines.append(f"  Present, but needs `{p.split('.', 1)[1]}` = {v:.3g} beyond its plausible range "
                         f"(refitted within its physical limit).")
        iota = max(self.identifiability[name].values())
        if iota < 0.1:
            lines.append(f"  Its signature is largely mimicked by the nuisance parameters (identifiability "
                         f"{iota:.2g} < 0.1): on this test matrix the call leans on their priors.")
        return lines

    def _tied_lines(self) -> list[str]:
        p = self.discriminating_point
        lines = [f"- {', '.join(self.tied)} explain the data equally well (delta BIC within {TIE_BIC:g})."]
        c = p.conditions if p else {}
        if p and p.separation_sigma >= 1.0:
            lines.append(f"  A test at {c['temperature_C']:.0f} °C, {c['force_N']:.0f} N, {c['frequency_Hz']:.0f} Hz "
                         f"would tell them apart: their {p.output} differs there by {p.separation_sigma:.1f} "
                         f"sigma of one measurement.")
        elif p:
            lines.append(f"  No condition in the rig's range separates them by more than {p.separation_sigma:.1f} "
                         f"sigma of one measurement (best: {c['temperature_C']:.0f} °C, {c['force_N']:.0f} N, "
                         f"{c['frequency_Hz']:.0f} Hz): many repeats there, or another kind of test, are needed.")
        return lines

    def _step_row(self, name: str) -> tuple[CandidateRow, int]:
        """The candidate row of ``name`` at the step that selected it, and that step's number (1-based)."""
        for i, step in enumerate(self.steps):
            for row in step.candidates:
                if row.effect == name and row.taken:
                    return row, i + 1
        return next(r for r in self.ranking if r.effect == name), 1
