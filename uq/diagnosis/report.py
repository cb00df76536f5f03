"""What a diagnosis returns: :class:`Diagnosis` (one type for the three models), its JSON and its words.

``to_dict()`` follows the ``twinrig diagnose`` JSON contract of docs/measurements.md; ``summary()``
says the diagnosis in plain words (Markdown). :class:`SupportDiagnosis` is the result for the
support and the rig (``model="support"`` or ``"rig"``), :class:`DrivetrainDiagnosis` for the
drivetrain's modal frequencies.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy import stats

from uq.diagnosis.adequacy import ALPHA

WORDS = {"temperature_C": ("when hot", "when cold"), "force_N": ("at high force", "at low force"),
         "frequency_Hz": ("at high frequency", "at low frequency")}
OUT_INDEX = {"stiffness": 0, "damping": 1}
WHERE_KEYS = ("output", "input", "strength", "p_value")


@dataclass(frozen=True, kw_only=True)
class Diagnosis:
    """The result of :func:`uq.diagnosis.diagnose`, whichever the model.

    Attributes
    ----------
    model : "support", "rig" or "drivetrain"
    verdict : adequate, explained, incomplete, unexplained or ambiguous
    selected : tuple of str
        The effects added, in order.
    ranking : list of dict
        The candidates of the first step, best first (effect, params, delta_bic, identifiability, ...).
    where, where_final : list of dict
        Where the baseline's (the final model's) residual fails.
    ladder : list of dict
        One rung per model version, baseline first.
    threshold : float
        The null threshold of delta BIC.
    identifiability : dict effect -> {parameter: iota}
    steps : list of dict
        Every selection step: its base effects and all its candidates.
    measurements : Measurements or ModalMeasurements
    calibrations : dict
        ``"baseline"`` and each model version ("+".join(effects)) -> its calibration.
    """

    model: str
    verdict: str
    selected: tuple
    ranking: list
    where: list
    ladder: list
    threshold: float
    identifiability: dict
    steps: list
    measurements: object = field(repr=False)
    calibrations: dict = field(repr=False)
    where_final: list = field(default_factory=list)

    @property
    def final_key(self) -> str:
        return "+".join(self.selected) if self.selected else "baseline"

    @property
    def noise_source(self) -> str:
        return self.measurements.noise_source

    def to_dict(self) -> dict:
        raise NotImplementedError

    def summary(self) -> str:
        raise NotImplementedError


@dataclass(frozen=True, kw_only=True)
class SupportDiagnosis(Diagnosis):
    """The support's (or the rig's) diagnosis: also the smallest detectable sizes, ties and the comparisons."""

    smallest_detectable: dict
    tied: tuple
    discriminating_point: dict | None
    comparisons: dict = field(repr=False)

    @property
    def note(self) -> str:
        return self.measurements.note

    def to_dict(self) -> dict:
        return {
            "verdict": self.verdict,
            "selected": list(self.selected),
            "ranking": self.ranking,
            "where": [{k: d[k] for k in WHERE_KEYS} for d in self.where],
            "ladder": self.ladder,
            "null_threshold_delta_bic": self.threshold,
            "identifiability": self.identifiability,
            "smallest_detectable": self.smallest_detectable,
            "tied": list(self.tied),
            "discriminating_point": self.discriminating_point,
            "where_after": [{k: d[k] for k in WHERE_KEYS} for d in self.where_final],
            "noise": {"source": self.noise_source, "note": self.note},
            "steps": self.steps,
            "source": self.measurements.source,
            "rows": self.measurements.n,
        }

    def to_frame(self) -> pd.DataFrame:
        """The ladder as a table."""
        return pd.DataFrame([{**d, "effects": "+".join(d["effects"]) or "baseline"} for d in self.ladder])

    def describe_misfit(self, output: str) -> str:
        """'damping is under-predicted by 40-80 %, more when hot' from the baseline's condition means."""
        meas, k = self.measurements, OUT_INDEX[output]
        m = len(meas.conditions)
        counts = np.bincount(meas.condition, minlength=m)
        ybar = np.bincount(meas.condition, meas.y[:, k], minlength=m) / counts
        rel = ybar / self.calibrations["baseline"].prediction[:, k] - 1.0
        lo, hi = np.percentile(rel, [10, 90])
        size = np.abs(rel)
        if lo * hi > 0:
            sense = "under-predicted" if lo > 0 else "over-predicted"
            text = f"{output} is {sense} by {_pct(min(abs(lo), abs(hi)))}–{_pct(max(abs(lo), abs(hi)))}"
        else:
            text = (f"{output} differs from the model by {_pct(lo)} to +{_pct(hi)} "
                    f"(positive: measured above the model)")
        entries = [w for w in self.where if w["output"] == output]
        if entries:
            name = entries[0]["input"]
            rho = stats.spearmanr(meas.conditions[name], size).statistic
            text += f", more {WORDS[name][0 if rho > 0 else 1]}"
        return text

    def summary(self) -> str:
        """The diagnosis in plain words (Markdown)."""
        lines = [f"# Diagnosis of {self.measurements.source}", "", f"**Verdict: {self.verdict}.**", ""]
        base, last = self.ladder[0], self.ladder[-1]
        if self.noise_source != "sigmas":
            lines += [f"Noise: {self.note}.", ""]
        if base["lack_of_fit_p"] > ALPHA and not self.where:
            lines.append(f"The baseline agrees with the measurements within the noise "
                         f"(chi2/nu = {base['chi2_per_dof']:.2f}).")
        else:
            misfit = [self.describe_misfit(o) for o in ("stiffness", "damping")]
            lines.append(f"Against the calibrated baseline, {misfit[0]}; {misfit[1]} "
                         f"(chi2/nu = {base['chi2_per_dof']:.1f}).")
            if self.where:
                w = "; ".join(f"{e['output']} vs {e['input']} (strength {e['strength']:.2f})" for e in self.where[:4])
                lines.append(f"The residual depends on: {w}.")
        lines.append("")
        for name in self.selected:
            lines += self._selected_lines(name)
        if self.tied:
            lines += self._tied_lines()
        if self.selected:
            consistent = last["lack_of_fit_p"] > ALPHA
            lines += ["", f"The error falls from {_pct(base['rmse_rel_stiffness'])} to "
                      f"{_pct(last['rmse_rel_stiffness'])} (stiffness) and from {_pct(base['rmse_rel_damping'])} to "
                      f"{_pct(last['rmse_rel_damping'])} (damping); chi2/nu from {base['chi2_per_dof']:.1f} to "
                      f"{last['chi2_per_dof']:.2f}, "
                      + ("consistent with the noise." if consistent else "still above the noise.")]
            if self.where_final:
                w = "; ".join(f"{e['output']} vs {e['input']}" for e in self.where_final[:3])
                lines.append(f"Structure remains in the residual: {w}.")
        elif self.verdict == "unexplained":
            lines.append("No effect of the catalogue clears the bar: the missing physics is not in the catalogue.")
        lines += ["", "Smallest effect this test matrix could detect:", ""]
        for name, sizes in self.smallest_detectable.items():
            lines.append(f"- {name}: " + ", ".join(f"{k} = {v:.2g}" for k, v in sizes.items()))
        return "\n".join(lines) + "\n"

    def _selected_lines(self, name: str) -> list[str]:
        row = self._step_row(name)
        cal = self.calibrations[self.final_key]
        params = ", ".join(f"{k.split('.', 1)[1]} = {v:.3g} ± {s:.2g}" for k, v, s in
                           zip(cal.names, cal.theta, cal.sd) if k.startswith(name + "."))
        lines = [f"- **{name}** explains it ({params}): delta BIC = {row['delta_bic']:.1f} against a null "
                 f"threshold of {self.threshold:.1f}, cross-validated error "
                 f"{100 * (row['delta_cv'] or 0):.0f} % lower."]
        iota = max(self.identifiability[name].values())
        if iota < 0.1:
            lines.append(f"  Its signature is largely mimicked by the nuisance parameters (identifiability "
                         f"{iota:.2f} < 0.1): on this test matrix the call leans on their priors.")
        return lines

    def _tied_lines(self) -> list[str]:
        p = self.discriminating_point
        lines = [f"- {', '.join(self.tied)} explain the data equally well (delta BIC within 2)."]
        if p and p["separation_sigma"] >= 1.0:
            lines.append(f"  A test at {p['temperature_C']:.0f} degC, {p['force_N']:.0f} N, {p['frequency_Hz']:.0f} Hz "
                         f"would tell them apart: their {p['output']} differs there by {p['separation_sigma']:.1f} "
                         f"sigma of one measurement.")
        elif p:
            lines.append(f"  No condition in the rig's range separates them by more than {p['separation_sigma']:.1f} "
                         f"sigma of one measurement (best: {p['temperature_C']:.0f} degC, {p['force_N']:.0f} N, "
                         f"{p['frequency_Hz']:.0f} Hz): many repeats there, or another kind of test, are needed.")
        return lines

    def _step_row(self, name: str) -> dict:
        for step in self.steps:
            for row in step["candidates"]:
                # NOTE: step["base"] is a list and never equals the tuple, so the ranking's row is what this
                # returns; kept as it was (comparing lists would change the summary of a multi-effect diagnosis)
                if row["effect"] == name and step["base"] == self.selected[: self.selected.index(name)]:
                    return row
        return next(r for r in self.ranking if r["effect"] == name)


@dataclass(frozen=True, kw_only=True)
class DrivetrainDiagnosis(Diagnosis):
    """The drivetrain's diagnosis of modal frequencies against torque (no cross-validation, no ties)."""

    model: str = "drivetrain"

    def to_dict(self) -> dict:
        base, final = self.calibrations["baseline"], self.calibrations[self.final_key]
        return {"verdict": self.verdict, "selected": list(self.selected), "ranking": self.ranking,
                "where": self.where, "ladder": self.ladder, "null_threshold_delta_bic": self.threshold,
                "identifiability": self.identifiability, "where_after": self.where_final, "steps": self.steps,
                "noise": {"source": self.noise_source}, "source": self.measurements.source,
                "rows": self.measurements.n, "model": "drivetrain",
                "parameters": {"baseline": base.params() | dict(zip(base.names, map(float, base.theta))),
                               "final": dict(zip(final.names, map(float, final.theta)))}}

    def summary(self) -> str:
        """The diagnosis in plain words."""
        first, last = self.ladder[0], self.ladder[-1]
        lines = [f"drivetrain diagnosis of {self.measurements.source} ({self.measurements.n} rows): "
                 f"verdict {self.verdict}"]
        for w in self.where:
            lines.append(f"  {w['output']} misfits (p = {w['p_value']:.2g}), depends on {w['input']}")
        if self.selected:
            lines.append(f"  explained by: {', '.join(self.selected)}")
        lines.append(f"  relative RMSE of the frequencies {first['rmse_rel_frequency']:.3%} -> "
                     f"{last['rmse_rel_frequency']:.3%}, chi2/nu {first['chi2_per_dof']:.3g} -> "
                     f"{last['chi2_per_dof']:.3g}" + (" (consistent with the noise)" if last["lack_of_fit_p"] > ALPHA
                                                     else ""))
        return "\n".join(lines)


def _pct(a: float) -> str:
    return f"{100 * a:.0f} %" if abs(a) >= 0.1 else f"{100 * a:.1f} %"
