"""The headline of a diagnosis: one rule that states a verdict only as strong as its evidence.

:func:`headline` takes the diagnosis' verdict and its :class:`Evidence` (the ladder's first and last
rungs, the selected effects and how identifiable they are, the best-supported explanation, the
configuration check) and returns a :class:`Headline`: the sentence a report opens with and the colour of
its box. Every number in it is read from the same records as the tables beneath it (the ladder's rungs).

- "explained" only when the baseline was not adequate, an effect passed every gate (it was selected) and
  the error fell (:data:`ERROR_FALL`); with an adequate baseline a selected effect is "not established";
- a failed configuration check (another configuration, a unit slip) is said first and alone; effects in play
  beside another configuration are "ambiguous", with both named;
- without a selected effect the headline names the best-supported explanation, whatever its kind.
"""
from __future__ import annotations

from dataclasses import dataclass

from uq.diagnosis.calibration.verdicts import Verdict
from uq.diagnosis.report.words import EXPLANATION_KINDS, change_words

ERROR_FALL = 0.9  # "the error fell": some output's relative RMSE falls below this fraction of the baseline's
LEANS_ON_PRIORS = 0.1  # identifiability below this: the call leans on the nuisances' priors


@dataclass(frozen=True, kw_only=True)
class Evidence:
    """What a headline may claim: the baseline's and the final model's chi2/nu and lack-of-fit verdicts, the
    relative RMSE of each output before and after (output -> (baseline, final)), whether the baseline's residual
    has structure, the selected effects and their least identifiability (None: none selected), the tied
    candidates, the best-supported explanation (its kind and statement) and a failed configuration check's
    statement (None when the data look like the configuration), and the check's statement where effects and another
    configuration both stay in play (None otherwise)."""

    baseline_chi2_nu: float
    baseline_consistent: bool
    structured: bool
    final_chi2_nu: float
    final_consistent: bool
    errors: dict
    selected: tuple[str, ...] = ()
    identifiability: float | None = None
    tied: tuple[str, ...] = ()
    explanation_kind: str = "none"
    explanation: str = ""
    check: str | None = None
    in_play: str | None = None

    @property
    def baseline_adequate(self) -> bool:
        """The baseline agrees with the data within the noise and its residual shows no structure."""
        return self.baseline_consistent and not self.structured

    @property
    def error_fell(self) -> bool:
        """Some output's error fell below :data:`ERROR_FALL` of the baseline's, and chi2/nu fell."""
        return (self.final_chi2_nu < self.baseline_chi2_nu
                and any(after < ERROR_FALL * before for before, after in self.errors.values()))

    def error_words(self) -> str:
        """'the error of stiffness falls from 3.5 % to 1.0 %, of damping from 16 % to 2.0 %'."""
        parts = [f"{name} {change_words(before, after)}" for name, (before, after) in self.errors.items()]
        return "the error of " + ", of ".join(parts)


@dataclass(frozen=True)
class Headline:
    """The sentence a report opens with (the verdict's name goes beside it), and its status ("ok" or "warning":
    the colour of its box)."""

    text: str
    status: str


def headline(verdict: Verdict, evidence: Evidence) -> Headline:
    """The headline of a diagnosis with ``verdict`` (a :class:`Verdict` or its name) on ``evidence`` (module
    docstring for the rule)."""
    verdict, e = Verdict(verdict), evidence
    chi2 = f"chi2/nu {e.baseline_chi2_nu:.3g}"
    names = ", ".join(e.selected)
    if e.check:
        return Headline(f"{e.check.rstrip('.')}: no effect is diagnosed", "warning")
    if e.baseline_adequate and not e.selected:
        return Headline(f"Nothing is missing: the baseline agrees with the measurements within the noise ({chi2})",
                        "ok")
    if e.baseline_adequate:
        weak = (f"; the call leans on the priors (identifiability {e.identifiability:.2g})"
                if e.identifiability is not None and e.identifiability < LEANS_ON_PRIORS else "")
        return Headline(f"Not established: the baseline already agrees with the measurements within the noise "
                        f"({chi2}); {names} is selected, but {e.error_words()}{weak}", "warning")
    if e.in_play:
        return Headline(f"Ambiguous: {e.in_play.rstrip('.')}", "warning")
    if e.selected and e.error_fell and verdict is Verdict.EXPLAINED:
        text = (f"Explained by {names}: {e.error_words()}; chi2/nu "
                f"{change_words(e.baseline_chi2_nu, e.final_chi2_nu, pct=False)}"
                + (", consistent with the noise" if e.final_consistent else ""))
        if e.identifiability is not None and e.identifiability < LEANS_ON_PRIORS:
            return Headline(text + f"; the call leans on the priors (identifiability {e.identifiability:.2g})",
                            "warning")
        return Headline(text, "ok")
    if e.tied:
        return Headline(f"Ambiguous: {', '.join(e.tied)} explain the data equally well ({chi2} for the baseline)",
                        "warning")
    if e.selected:
        still = "" if e.final_consistent else f", still above the noise (chi2/nu {e.final_chi2_nu:.3g})"
        return Headline(f"Partly explained by {names}: {e.error_words()}{still}", "warning")
    kind = EXPLANATION_KINDS.get(e.explanation_kind, e.explanation_kind)
    if e.explanation_kind in ("none", ""):
        return Headline(f"Unexplained: the baseline misfits the measurements ({chi2}) and no explanation stands "
                        "out", "warning")
    return Headline(f"No catalogue effect earns its place ({chi2}); best supported, {kind}: {e.explanation}",
                    "warning")
