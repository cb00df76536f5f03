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

from uq.diagnosis.calibration.adequacy import ALPHA
from uq.diagnosis.report.explain import SHIFT_SIGMA

WORDS = {"temperature_C": ("when hot", "when cold"), "force_N": ("at high force", "at low force"),
         "frequency_Hz": ("at high frequency", "at low frequency")}
OUT_INDEX = {"stiffness": 0, "damping": 1}
WHERE_KEYS = ("output", "input", "strength", "p_value")
DETAIL_KEYS = ("hook", "degree", "chi2_per_dof", "physical")


def contract_entry(d: dict) -> dict:
    """A hook-level discrepancy as the JSON contract has it."""
    return {"hook": d["hook"], "explains": d["explains"], "delta_bic": d["delta_bic"], "input": d["input"],
            "shape": {k: d["shape"][k] for k in ("x", "y", "y_std")}, "statement": d["statement"]}


# what kind of explanation uq.diagnosis.report.explain.best_explanation found, in words
EXPLANATION_KINDS = {"effect": "a catalogue effect", "discrepancy": "a correction at a hook of the baseline",
                     "nuisance shift": "a shift of the nuisances", "none": "no explanation"}

@dataclass(frozen=True, kw_only=True)
class Diagnosis:
    """The result of :func:`uq.diagnosis.diagnose`, whichever the model.

    Attributes
    ----------
    model : "support", "rig" or "drivetrain"
    verdict : adequate, explained, incomplete, unexplained, ambiguous or mismatch
        (:mod:`uq.diagnosis.calibration.mismatch`)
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
    nominal : dict
        The nominal model (nuisances at their priors' means) as a rung of the ladder.
    nuisances : list of dict
        Every calibrated nuisance: value, prior, shift in sigma (final and baseline), what it may absorb.
    discrepancy, discrepancy_final : list of dict
        The hook-level discrepancy on top of the baseline (and of the final model, while it misfits),
        best first: ``{hook, explains, delta_bic, input, shape: {x, y, y_std}, statement}``.
    rejected : list of dict
        Candidates whose delta BIC against the noise beats the bar but that were not taken, with the reason.
    explanation : dict
        Which explanation (effect, nuisance shift, hook-level discrepancy) the evidence supports best.
    configuration_check : dict
        Whether the data look like this configuration (:mod:`uq.diagnosis.calibration.mismatch`): ``status``
        "consistent", "another configuration" or "unit slip" (then the verdict is ``mismatch``), the
        statement, the unit slips and how far the nuisances would have to move.
    configuration : dict or None
        The diagnosed configuration's provenance (``Configuration.to_dict()``: source, sha256, text,
        from_reference); None for a model built in Python.
    not_applicable : tuple of str
        Candidates left out because they cannot act on this configuration (a signature that is not finite).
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
    nominal: dict = field(default_factory=dict)
    nuisances: list = field(default_factory=list)
    discrepancy: list = field(default_factory=list)
    discrepancy_final: list = field(default_factory=list)
    rejected: list = field(default_factory=list)
    explanation: dict = field(default_factory=dict)
    configuration_check: dict = field(default_factory=dict)
    configuration: dict | None = None
    not_applicable: tuple = ()

    def open_keys(self) -> dict:
        """The JSON keys that every model shares: nominal, nuisances, discrepancy (the contract's schema
        ``{hook, explains, delta_bic, input, shape: {x, y, y_std}, statement}``; the fit's degree, chi2/nu,
        unit and sign check under ``discrepancy_details``), rejected candidates and the explanation."""
        return {"nominal": self.nominal, "nuisances": self.nuisances,
                "discrepancy": [contract_entry(d) for d in self.discrepancy],
                "discrepancy_final": [contract_entry(d) for d in self.discrepancy_final],
                "discrepancy_details": [{k: d[k] for k in DETAIL_KEYS if k in d} | {"unit": d["shape"]["unit"]}
                                        for d in self.discrepancy],
                "rejected": self.rejected, "explanation": self.explanation,
                "configuration_check": self.configuration_check, "configuration": self.configuration,
                "not_applicable": list(self.not_applicable)}

    def open_lines(self) -> list[str]:
        """Nuisances, rejected candidates, the hook-level discrepancy and the best explanation, in words."""
        lines = []
        if self.nuisances:
            lines += ["", "Calibrated nuisances (value, prior, shift):", ""]
            lines += [f"- {n['name']} = {n['value']:.4g}{_unit(n['unit'])} (prior {n['prior']:.4g} ± "
                      f"{n['prior_sd']:.2g}, {n['shift_sigma']:+.1f} sigma; baseline {n['baseline_shift_sigma']:+.1f} "
                      f"sigma)" for n in self.nuisances]
            lines += self._absorbing_lines()
        if self.nominal:
            lines += ["", f"Against the nominal model (nuisances at their priors) chi2/nu = "
                      f"{self.nominal['chi2_per_dof']:.3g}; against the calibrated baseline "
                      f"{self.ladder[0]['chi2_per_dof']:.3g}."]
        if self.not_applicable:
            lines += ["", f"Left out, they cannot act on this configuration: {', '.join(self.not_applicable)}."]
        beat = [r for r in self.rejected if r["delta_bic"] > self.threshold]
        below = [r for r in self.rejected if r["delta_bic"] <= self.threshold]
        if beat:
            lines += ["", f"Candidates that beat the null threshold (delta BIC {self.threshold:.1f}) but were not "
                      "taken:", ""]
            lines += [f"- {r['effect']} (step {r['step']}, delta BIC {r['delta_bic']:.1f}): {r['reason']}"
                      for r in beat]
        if below:
            lines += ["", "Better than the noise alone, but not better than the baseline (delta BIC below the "
                      f"threshold {self.threshold:.1f}): "
                      + ", ".join(f"{r['effect']} ({r['delta_bic']:.1f})" for r in below) + "."]
        for title, disc in (("Where the missing physics sits (a correction at each hook of the baseline, strongest "
                             "evidence first)", self.discrepancy),
                            ("What is still missing beside the selected effects", self.discrepancy_final)):
            if disc:
                lines += ["", f"{title}:", ""]
                lines += [_hook_line(d) for d in by_evidence(disc)]
        if self.explanation:
            kind = EXPLANATION_KINDS.get(self.explanation["best"], self.explanation["best"])
            lines += ["", f"**Best supported explanation** ({kind}): {self.explanation['statement']}."]
        return lines

    def check_lines(self) -> list[str]:
        """The configuration check's warning, said before anything else (empty when the data look like it)."""
        statement = self.configuration_check.get("statement")
        return [f"**{statement}**", ""] if statement else []

    def _absorbing_lines(self) -> list[str]:
        """Said once: the nuisances still off their priors in the final model (they may absorb something),
        and, in one plain sentence, those that moved only in the baseline."""
        still = [n for n in self.nuisances if n["absorbing"] and abs(n["shift_sigma"]) > SHIFT_SIGMA]
        only_base = [n for n in self.nuisances if n["absorbing"] and n not in still]
        lines = []
        if still:
            lines += ["", "**Still off their priors in the final model, so they may be absorbing a missing change: "
                      + "; ".join(f"{n['name']} ({n['shift_sigma']:+.1f} sigma, like "
                                  f"{n['absorbing'].split('absorbing a missing change like ', 1)[-1]})" for n in still)
                      + ".**"]
        if only_base:
            names = ", ".join(f"{n['name']} ({n['baseline_shift_sigma']:+.1f} sigma)" for n in only_base)
            back = "back within" if self.selected else "within"
            lines += ["", f"In the baseline {names} moved off their priors to absorb part of the misfit; in the final "
                      f"model they are {back} {SHIFT_SIGMA:g} sigma."]
        return lines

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
            **self.open_keys(),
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
        lines += self.check_lines()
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
            lines += ["", f"The error {_change(base['rmse_rel_stiffness'], last['rmse_rel_stiffness'])} (stiffness) "
                      f"and {_change(base['rmse_rel_damping'], last['rmse_rel_damping'])} (damping); chi2/nu "
                      f"{_change(base['chi2_per_dof'], last['chi2_per_dof'], pct=False)}, "
                      + ("consistent with the noise." if consistent else "still above the noise.")]
            if self.where_final:
                w = "; ".join(f"{e['output']} vs {e['input']}" for e in self.where_final[:3])
                lines.append(f"Structure remains in the residual: {w}.")
        elif self.verdict == "unexplained":
            lines.append("No effect of the catalogue earns its place: the missing physics is not in the catalogue "
                         "in this form.")
        lines += self.open_lines()
        lines += ["", "Smallest effect this test matrix could detect:", ""]
        for name, sizes in self.smallest_detectable.items():
            lines.append(f"- {name}: " + ", ".join(f"{k} = {v:.2g}" for k, v in sizes.items()))
        return "\n".join(lines) + "\n"

    def _selected_lines(self, name: str) -> list[str]:
        """The effect's figures from the step where it was selected (its parameters, delta BIC, delta CV there)."""
        row, step = self._step_row(name)
        params = ", ".join(f"{k} = {v:.3g}" for k, v in row["params"].items())
        cv = row["delta_cv"]
        cv_text = (f"cross-validated error {100 * cv:.0f} % lower" if cv is not None and cv >= 0 else
                   f"cross-validated error {100 * abs(cv):.0f} % higher" if cv is not None else
                   "cross-validated error not computed")
        lines = [f"- **{name}** explains it (step {step}: {params}): delta BIC = {row['delta_bic']:.1f} against a null "
                 f"threshold of {self.threshold:.1f}, {cv_text}, chi2/nu {row['chi2_per_dof']:.3g} at that step."]
        for p, v in (row.get("beyond_plausible") or {}).items():
            lines.append(f"  Present, but needs `{p.split('.', 1)[1]}` = {v:.3g} beyond its plausible range "
                         f"(refitted within its physical limit).")
        iota = max(self.identifiability[name].values())
        if iota < 0.1:
            lines.append(f"  Its signature is largely mimicked by the nuisance parameters (identifiability "
                         f"{iota:.2f} < 0.1): on this test matrix the call leans on their priors.")
        return lines

    def _tied_lines(self) -> list[str]:
        p = self.discriminating_point
        lines = [f"- {', '.join(self.tied)} explain the data equally well (delta BIC within 2)."]
        if p and p["separation_sigma"] >= 1.0:
            lines.append(f"  A test at {p['temperature_C']:.0f} °C, {p['force_N']:.0f} N, {p['frequency_Hz']:.0f} Hz "
                         f"would tell them apart: their {p['output']} differs there by {p['separation_sigma']:.1f} "
                         f"sigma of one measurement.")
        elif p:
            lines.append(f"  No condition in the rig's range separates them by more than {p['separation_sigma']:.1f} "
                         f"sigma of one measurement (best: {p['temperature_C']:.0f} °C, {p['force_N']:.0f} N, "
                         f"{p['frequency_Hz']:.0f} Hz): many repeats there, or another kind of test, are needed.")
        return lines

    def _step_row(self, name: str) -> tuple[dict, int]:
        """The candidate row of ``name`` at the step that selected it, and that step's number (1-based)."""
        for i, step in enumerate(self.steps):
            for row in step["candidates"]:
                if row["effect"] == name and row.get("taken"):
                    return row, i + 1
        return next(r for r in self.ranking if r["effect"] == name), 1


@dataclass(frozen=True, kw_only=True)
class DrivetrainDiagnosis(Diagnosis):
    """The drivetrain's diagnosis of modal frequencies against torque: also smallest sizes, ties, the torque
    that tells tied candidates apart."""

    model: str = "drivetrain"
    smallest_detectable: dict = field(default_factory=dict)
    tied: tuple = ()
    discriminating_point: dict | None = None

    def to_dict(self) -> dict:
        base, final = self.calibrations["baseline"], self.calibrations[self.final_key]
        return {"verdict": self.verdict, "selected": list(self.selected), "ranking": self.ranking,
                "where": self.where, "ladder": self.ladder, "null_threshold_delta_bic": self.threshold,
                "identifiability": self.identifiability, "where_after": self.where_final, "steps": self.steps,
                "smallest_detectable": self.smallest_detectable, "tied": list(self.tied),
                "discriminating_point": self.discriminating_point,
                "noise": {"source": self.noise_source}, "source": self.measurements.source,
                "rows": self.measurements.n, "model": "drivetrain",
                "parameters": {"baseline": base.params() | dict(zip(base.names, map(float, base.theta))),
                               "final": dict(zip(final.names, map(float, final.theta)))}, **self.open_keys()}

    def summary(self) -> str:
        """The diagnosis in plain words."""
        first, last = self.ladder[0], self.ladder[-1]
        lines = [f"# Drivetrain diagnosis of {self.measurements.source}", "",
                 f"**Verdict: {self.verdict}** ({self.measurements.n} rows).", ""] + self.check_lines()
        if self.where:
            lines += ["Where the baseline misfits:", ""]
            lines += [f"- {w['output']} ({_p(w['p_value'])}): " + ("a constant offset" if w["input"].startswith("none")
                                                                  else f"depends on {w['input']}")
                      for w in self.where]
            lines.append("")
        if self.selected:
            lines.append(f"Explained by: **{', '.join(self.selected)}**.")
        if self.tied:
            p = self.discriminating_point
            lines.append(f"{', '.join(self.tied)} explain the data equally well (delta BIC within 2); a test at "
                         f"{p['torque_Nm']:.3g} N m would separate them by {p['separation_sigma']:.1f} sigma "
                         f"(mode {p['mode']}).")
        rmse = _change(first['rmse_rel_frequency'], last['rmse_rel_frequency'])
        lines.append(f"The relative RMSE of the frequencies {rmse}"
                     f", chi2/nu {_change(first['chi2_per_dof'], last['chi2_per_dof'], pct=False)}"
                     + (", consistent with the noise." if last["lack_of_fit_p"] > ALPHA else "."))
        return "\n".join(lines + self.open_lines()) + "\n"


def by_evidence(entries: list) -> list:
    """Hook-level corrections, strongest evidence (delta BIC) first."""
    return sorted(entries, key=lambda d: -d["delta_bic"])


WILD_FACTOR = 10.0  # a correction factor spanning more than this ratio is no physical change of one part


def _hook_line(d: dict) -> str:
    """One hook's correction in words; a factor that swings over decades is said to be no physical change."""
    head = (f"- {d['hook']}: delta BIC {d['delta_bic']:.1f}, explains {100 * d['explains']:.0f} % of the chi2 excess"
            + ("" if d.get("physical", True) else " (unphysical sign)"))
    y = np.asarray(d["shape"]["y"], float)
    if d["shape"].get("unit", "-") == "-" and y.size and (y.min() <= 0 or y.max() / y.min() > WILD_FACTOR):
        return (f"{head}: a factor from {y.min():.3g} to {y.max():.3g} over {d['input']}, which no physical change "
                f"of {d['hook']} makes; a sign that a mode is mis-assigned or the hook stands in for another.")
    return f"{head}: {d['statement']}."


def _unit(unit: str) -> str:
    """' m' after a value; nothing for a pure number ('-')."""
    return "" if unit in ("-", "", None) else f" {unit}"


def _p(p: float) -> str:
    """A p-value in words: 'p < 0.001' below that (the digits below carry no meaning)."""
    return "p < 0.001" if p < 1e-3 else f"p = {p:.2g}"


def _change(a: float, b: float, pct: bool = True) -> str:
    """'falls from 15 % to 2.1 %' or 'rises from ...': the words follow the numbers."""
    fmt = _pct if pct else (lambda v: f"{v:.3g}")  # noqa: E731
    sense = "falls" if b < a else "rises" if b > a else "stays"
    return f"{sense} from {fmt(a)} to {fmt(b)}"


def _pct(a: float) -> str:
    return f"{100 * a:.0f} %" if abs(a) >= 0.1 else f"{100 * a:.1f} %"
