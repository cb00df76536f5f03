"""What a diagnosis returns: :class:`Diagnosis`, one type for the three models, and what its JSON and words share.

``to_dict()`` follows the ``twinrig diagnose`` JSON contract of docs/measurements.md; ``summary()``
says the diagnosis in plain words (Markdown). :class:`~uq.diagnosis.report.support.SupportDiagnosis` is
the result for the support and the rig (``model="support"`` or ``"rig"``),
:class:`~uq.diagnosis.report.drivetrain.DrivetrainDiagnosis` for the drivetrain's modal frequencies.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from uq.diagnosis.calibration.adequacy import WhereEntry
from uq.diagnosis.calibration.mismatch import ConfigurationCheck
from uq.diagnosis.calibration.rungs import NominalFit, Rung
from uq.diagnosis.calibration.verdicts import Verdict
from uq.diagnosis.discrepancy.rows import DiscrepancyRow
from uq.diagnosis.measurements.modal import ModalMeasurements
from uq.diagnosis.measurements.support import Measurements
from uq.diagnosis.report.explain import Explanation, NuisanceShift
from uq.diagnosis.report.headline import Evidence, Headline, headline
from uq.diagnosis.report.words import (
    EXPLANATION_KINDS,
    SHIFT_SIGMA,
    by_evidence,
    hook_line,
    params_words,
    resemblance_words,
    sigma_words,
    unit_suffix,
    value_words,
)
from uq.diagnosis.screening.candidates import CandidateRow, Rejected, Step


def version_name(key: tuple[str, ...]) -> str:
    """How the words name a model version by its effects: "end_seals+full_film", or "baseline" for ``()``."""
    return "+".join(key) or "baseline"


@dataclass(frozen=True, kw_only=True)
class Diagnosis:
    """The result of :func:`uq.diagnosis.diagnose`, whichever the model.

    Attributes
    ----------
    model : "support", "rig" or "drivetrain"
    verdict : Verdict
        adequate, explained, incomplete, unexplained, ambiguous or mismatch
        (:mod:`uq.diagnosis.calibration.verdicts`, :mod:`uq.diagnosis.calibration.mismatch`)
    selected : tuple of str
        The effects added, in order.
    ranking : tuple of CandidateRow
        The candidates of the first step, best first (effect, params, delta_bic, identifiability, ...).
    where, where_final : list of WhereEntry
        Where the baseline's (the final model's) residual fails.
    ladder : tuple of Rung
        One rung per model version, baseline first.
    threshold : float
        The null threshold of delta BIC.
    identifiability : dict effect -> {parameter: iota}
    steps : tuple of Step
        Every selection step: its base effects and all its candidates.
    measurements : Measurements or ModalMeasurements
    calibrations : dict
        Each model version by its effects (a tuple; ``()`` for the baseline) -> its calibration.
    nominal : NominalFit
        The nominal model (nuisances at their priors' means) as a rung of the ladder.
    nuisances : tuple of NuisanceShift
        Every calibrated nuisance: value, prior, shift in sigma (final and baseline), what it may absorb.
    discrepancy, discrepancy_final : tuple of DiscrepancyRow
        The hook-level discrepancy on top of the baseline (and of the final model, while it misfits),
        best first.
    rejected : tuple of Rejected
        Candidates whose delta BIC against the noise beats the bar but that were not taken, with the reason.
    explanation : Explanation
        Which explanation (effect, nuisance shift, hook-level discrepancy) the evidence supports best.
    configuration_check : ConfigurationCheck
        Whether the data look like this configuration (:mod:`uq.diagnosis.calibration.judgement`): ``status``
        "consistent", "another configuration" or "unit slip" (then the verdict is ``mismatch``), "another
        configuration in play" (``ambiguous``) or "implausible nuisances", the statement, the unit slips, how
        far the nuisances would have to move, the final explanation's plausibility and what is in play.
    configuration : dict or None
        The diagnosed configuration's provenance (``Configuration.to_dict()``: source, sha256, text,
        from_reference); None for a model built in Python.
    not_applicable : tuple of str
        Candidates left out because they cannot act on this configuration (a signature that is not finite).
    effect_parameters : dict
        Each candidate's parameters (:class:`physics.effects.base.Parameter`: unit and bounds) by effect name:
        the words give every value with its unit, and a value on its bound as "0 (at its bound)".
    nuisance_parameters : tuple of Parameter
        The calibrated nuisances (unit and bounds): a nuisance on a bound of its box is said to sit there.
    """

    model: str
    verdict: Verdict
    selected: tuple[str, ...]
    ranking: tuple[CandidateRow, ...]
    where: list[WhereEntry]
    ladder: tuple[Rung, ...]
    threshold: float
    identifiability: dict
    steps: tuple[Step, ...]
    measurements: Measurements | ModalMeasurements = field(repr=False)
    calibrations: dict = field(repr=False)
    where_final: list[WhereEntry] = field(default_factory=list)
    nominal: NominalFit | None = None
    nuisances: tuple[NuisanceShift, ...] = ()
    discrepancy: tuple[DiscrepancyRow, ...] = ()
    discrepancy_final: tuple[DiscrepancyRow, ...] = ()
    rejected: tuple[Rejected, ...] = ()
    explanation: Explanation | None = None
    configuration_check: ConfigurationCheck | None = None
    configuration: dict | None = None
    not_applicable: tuple[str, ...] = ()
    effect_parameters: dict = field(default_factory=dict, repr=False)
    nuisance_parameters: tuple = field(default=(), repr=False)

    def evidence(self) -> Evidence:
        """What the headline may claim, read from the ladder's first and last rungs (the tables' own records)."""
        first, last = self.ladder[0], self.ladder[-1]
        iota = [max(self.identifiability[n].values()) for n in self.selected if self.identifiability.get(n)]
        check = self.configuration_check
        explanation = self.explanation
        return Evidence(baseline_chi2_nu=first.chi2_per_dof, baseline_consistent=first.consistent,
                        structured=bool(self.where), final_chi2_nu=last.chi2_per_dof,
                        final_consistent=last.consistent,
                        errors={k: (first.rmse_rel[k], last.rmse_rel[k]) for k in first.rmse_rel},
                        selected=tuple(self.selected), identifiability=min(iota) if iota else None,
                        tied=tuple(getattr(self, "tied", ()) or ()),
                        explanation_kind=explanation.best if explanation else "none",
                        explanation=explanation.statement if explanation else "",
                        check=check.statement if check is not None and not check.consistent else None,
                        in_play=check.statement if check is not None and check.in_play else None)

    def headline(self) -> Headline:
        """The report's first sentence and its status, by :func:`uq.diagnosis.report.headline.headline`."""
        return headline(self.verdict, self.evidence())

    def open_keys(self) -> dict:
        """The JSON keys that every model shares: nominal, nuisances, discrepancy (the contract's schema
        ``{hook, explains, delta_bic, input, shape: {x, y, y_std}, statement}``; the fit's degree, chi2/nu,
        unit and sign check under ``discrepancy_details``), rejected candidates and the explanation."""
        return {"nominal": self.nominal.to_dict() if self.nominal is not None else {},
                "nuisances": [n.to_dict() for n in self.nuisances],
                "discrepancy": [d.to_dict() for d in by_evidence(self.discrepancy)],
                "discrepancy_final": [d.to_dict() for d in by_evidence(self.discrepancy_final)],
                "discrepancy_details": [d.details() for d in by_evidence(self.discrepancy)],
                "rejected": [r.to_dict() for r in self.rejected],
                "explanation": self.explanation.to_dict() if self.explanation is not None else {},
                "configuration_check": self.configuration_check.to_dict() if self.configuration_check else {},
                "configuration": self.configuration, "not_applicable": list(self.not_applicable)}

    def common_keys(self) -> dict:
        """The JSON keys of the selection that every model shares: verdict, selected, ranking, ladder and steps."""
        return {"verdict": str(self.verdict), "selected": list(self.selected),
                "ranking": [r.to_dict() for r in self.ranking], "ladder": [r.to_dict() for r in self.ladder],
                "steps": [s.to_dict() for s in self.steps]}

    def open_lines(self) -> list[str]:
        """Nuisances, rejected candidates, the hook-level discrepancy and the best explanation, in words."""
        lines = []
        if self.nuisances:
            lines += ["", "Calibrated nuisances (value, prior, shift):", ""]
            bounds = {q.name: q for q in self.nuisance_parameters}
            shown = {n.name: value_words(n.value, bounds.get(n.name), 4) for n in self.nuisances}
            lines += [f"- {n.name} = " + (shown[n.name] if "at its bound" in shown[n.name] else
                                          f"{n.value:.4g}{unit_suffix(n.unit)}")
                      + f" (prior {n.prior:.4g} ± {n.prior_sd:.2g}{unit_suffix(n.unit)}, {sigma_words(n.shift_sigma)}; "
                      f"baseline {sigma_words(n.baseline_shift_sigma)})" for n in self.nuisances]
            lines += self._absorbing_lines()
        if self.nominal is not None:
            lines += ["", f"Against the nominal model (nuisances at their priors) chi2/nu = "
                      f"{self.nominal.chi2_per_dof:.3g}; against the calibrated baseline "
                      f"{self.ladder[0].chi2_per_dof:.3g}."]
        if self.not_applicable:
            lines += ["", f"Left out, they cannot act on this configuration: {', '.join(self.not_applicable)}."]
        beat = [r for r in self.rejected if r.delta_bic > self.threshold]
        below = [r for r in self.rejected if r.delta_bic <= self.threshold]
        if beat:
            lines += ["", f"Candidates that beat the null threshold (delta BIC {self.threshold:.1f}) but were not "
                      "taken:", ""]
            lines += [f"- {r.effect} (step {r.step}, delta BIC {r.delta_bic:.1f}): {r.reason}" for r in beat]
        if below:  # their delta BIC against the baseline is below the bar (often negative): it is no evidence
            lines += ["", "Better than the noise alone, but not better than the baseline (delta BIC against the "
                      f"baseline at or below the threshold {self.threshold:.1f}, so no evidence for them): "
                      + ", ".join(r.effect for r in below) + "."]
        for title, disc in (("Where the missing physics sits (a correction at each hook of the baseline: physical "
                             "ones first, each by its evidence)", self.discrepancy),
                            ("What is still missing beside the selected effects", self.discrepancy_final)):
            # a correction is listed where it has evidence (delta BIC > 0) and its band leaves out no correction
            listed = [d for d in by_evidence(disc) if d.significant and d.delta_bic > 0]
            if listed:
                lines += ["", f"{title}:", ""]
                lines += [hook_line(d) for d in listed]
                rest = len(disc) - len(listed)
                if rest:
                    lines += ["", f"{rest} other hook{'s' if rest > 1 else ''}: no evidence (delta BIC at or below "
                              "0) or a band that holds no correction."]
            elif disc:  # no hook with evidence and a significant correction: no discrepancy, said once
                lines += ["", f"{title}: no significant correction at any hook (no evidence, or a one-sigma band that "
                          "holds no correction over the whole range)."]
        if self.explanation is not None:
            kind = EXPLANATION_KINDS.get(self.explanation.best, self.explanation.best)
            lines += ["", f"**Best supported explanation** ({kind}): {self.explanation.statement}."]
        return lines

    def check_lines(self) -> list[str]:
        """The configuration check's statement where the headline does not say it (a false lead of the calibration,
        nuisances that fit only where they are implausible): said before anything else; empty otherwise."""
        check = self.configuration_check
        if check is None or not check.statement or not check.consistent or check.in_play:
            return []
        return [f"**{check.statement}**", ""]

    def _absorbing_lines(self) -> list[str]:
        """Said once: the nuisances still off their priors in the final model (they may absorb something),
        and, in one plain sentence, those that moved only in the baseline."""
        still = [n for n in self.nuisances if n.moved and abs(n.shift_sigma) > SHIFT_SIGMA]
        only_base = [n for n in self.nuisances if n.moved and n not in still]
        lines = []
        if still:
            lines += ["", "**Still off their priors in the final model, so they may be absorbing a missing change: "
                      + "; ".join(f"{n.name} ({sigma_words(n.shift_sigma)}, like {resemblance_words(n)})"
                                  for n in still)
                      + ".**"]
        if only_base:
            names = ", ".join(f"{n.name} ({sigma_words(n.baseline_shift_sigma)})" for n in only_base)
            back = "back within" if self.selected else "within"
            prior, are = ("its prior", "it is") if len(only_base) == 1 else ("their priors", "they are")
            lines += ["", f"In the baseline {names} moved off {prior} to absorb part of the misfit; in the final "
                      f"model {are} {back} {SHIFT_SIGMA:g} sigma."]
        return lines

    @property
    def final_key(self) -> tuple[str, ...]:
        """The key of the final model version in ``calibrations`` (``()``: the baseline)."""
        return tuple(self.selected)

    @property
    def noise_source(self) -> str:
        return self.measurements.noise_source

    def to_dict(self) -> dict:
        """The JSON contract of docs/measurements.md."""
        raise NotImplementedError

    def summary(self) -> str:
        raise NotImplementedError


def smallest_lines(smallest: dict, parameters: dict) -> list[str]:
    """The smallest size of each effect this test matrix could detect (``smallest``: effect -> its parameters'
    values), with the units of ``parameters`` (effect -> its Parameter objects); no lines where there is none."""
    sizes = {name: values for name, values in smallest.items() if values}
    if not sizes:
        return []
    return ["", "Smallest effect this test matrix could detect:", ""] + [
        f"- {name}: {params_words(values, parameters.get(name, ()))}" for name, values in sizes.items()]
