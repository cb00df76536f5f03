"""The explanations that compete: effects, a shift of the nuisances, a hook-level discrepancy.

- :func:`nuisance_table`: every calibrated nuisance (a :class:`NuisanceShift`) with its prior and its
  shift in prior sigmas, for the baseline and the final model; a shift beyond :data:`SHIFT_SIGMA` is
  named with what it may be absorbing (the candidate effect and the discrepancy hook whose signature
  it resembles most);
- :func:`best_explanation`: which explanation the evidence supports best (an :class:`Explanation`);
  :func:`mismatch_explanation` the configuration's, when the data look like another machine's.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from uq.diagnosis.calibration.mismatch import FAR_SIGMA, ConfigurationCheck
from uq.diagnosis.calibration.verdicts import Verdict
from uq.diagnosis.discrepancy.rows import DiscrepancyRow
from uq.diagnosis.report.words import SHIFT_SIGMA, absorbing_words, by_evidence
from uq.diagnosis.screening.gates import DISCREPANCY_MARGIN


@dataclass(frozen=True, kw_only=True)
class NuisanceShift:
    """A calibrated nuisance: its unit, prior mean and sd, its value in the final model and in the baseline with
    their shifts in prior sigmas, and, once it has moved beyond SHIFT_SIGMA, the candidate effect and the hook
    whose signature its direction resembles most (None: none, or it has not moved); said in words by
    :func:`uq.diagnosis.report.words.absorbing_words`."""

    name: str
    unit: str
    prior: float
    prior_sd: float
    value: float
    shift_sigma: float
    baseline_value: float
    baseline_shift_sigma: float
    resembles_effect: str | None = None
    resembles_hook: str | None = None

    @property
    def moved(self) -> bool:
        """Off its prior by more than SHIFT_SIGMA, in the baseline or in the final model."""
        return max(abs(self.baseline_shift_sigma), abs(self.shift_sigma)) > SHIFT_SIGMA

    def to_dict(self) -> dict:
        """Every field, in order, with ``absorbing`` (what it may absorb, in words) before the resemblances."""
        out = asdict(self)
        like = {k: out.pop(k) for k in ("resembles_effect", "resembles_hook")}
        return {**out, "absorbing": absorbing_words(self), **like}


@dataclass(frozen=True, kw_only=True)
class Explanation:
    """Which explanation the evidence supports best: ``best`` "effect", "discrepancy", "nuisance shift", "none",
    or the status of a configuration check that failed; the statement and the nuisances shifted."""

    best: str
    statement: str
    shifted_nuisances: tuple[str, ...] = ()

    def to_dict(self) -> dict:
        return {"best": self.best, "statement": self.statement, "shifted_nuisances": list(self.shifted_nuisances)}


def nuisance_table(fw, base, final, J: np.ndarray, sigs: dict, hook_dirs: dict) -> list[NuisanceShift]:
    """One row per nuisance: value (final), baseline value, prior mean and sd, shifts in sigma, resemblances.

    ``J`` (rows, p_n) the nuisance directions, ``sigs`` effect -> signature (rows, k), ``hook_dirs``
    hook -> direction (rows,) of its constant correction: what a shifted nuisance resembles most (both
    empty: nothing is named, as for data that may come from another configuration).
    """
    rows = []
    for i, q in enumerate(fw.nuisances):
        shift_b = (base.theta[i] - q.neutral) / q.prior_sd
        shift_f = (final.theta[i] - q.neutral) / q.prior_sd
        effect = hook = None
        if max(abs(shift_b), abs(shift_f)) > SHIFT_SIGMA:
            effect = _most_alike(J[:, i], {k: v[:, 0] for k, v in sigs.items()})
            hook = _most_alike(J[:, i], hook_dirs)
        rows.append(NuisanceShift(name=q.name, unit=q.unit, prior=q.neutral, prior_sd=q.prior_sd,
                                  value=float(final.theta[i]), shift_sigma=float(shift_f),
                                  baseline_value=float(base.theta[i]), baseline_shift_sigma=float(shift_b),
                                  resembles_effect=effect, resembles_hook=hook))
    return rows


def _most_alike(v: np.ndarray, directions: dict) -> str | None:
    best, name = 0.0, None
    for k, d in directions.items():
        d = np.nan_to_num(np.asarray(d, float))
        c = abs(float(v @ d)) / (np.linalg.norm(v) * np.linalg.norm(d) + 1e-300)
        if c > best:
            best, name = c, k
    return name


def best_explanation(selected, verdict: Verdict, effect_bic: float, disc: list[DiscrepancyRow],
                     nuisances: list[NuisanceShift], threshold: float) -> Explanation:
    """Which explanation the evidence supports best: "effect", "discrepancy", "nuisance shift" or "none".

    The discrepancy that competes is the physical, significant one (its one-sigma band leaves out no correction
    somewhere) with the most evidence (delta BIC): a band that holds zero is no discrepancy at all."""
    top = next((d for d in by_evidence(disc) if d.physical and d.significant), None)
    shifted = tuple(n.name for n in nuisances if n.moved)
    if verdict is Verdict.ADEQUATE:  # the baseline agrees with the data: nothing to explain, or only shifted nuisances
        top = None
    if selected and (verdict is Verdict.EXPLAINED or top is None or effect_bic + DISCREPANCY_MARGIN >= top.delta_bic):
        kind, text = "effect", f"the effect(s) {', '.join(selected)} (delta BIC {effect_bic:.0f})"
    elif top is not None and top.delta_bic > threshold:
        kind, text = "discrepancy", (f"a missing change at the {top.hook} hook (delta BIC {top.delta_bic:.0f}, "
                                     f"{100 * top.explains:.0f} % of the chi2 excess): {top.statement}")
    elif shifted:
        kind, text = "nuisance shift", f"a shift of the nuisances {', '.join(shifted)} beyond {SHIFT_SIGMA:g} sigma"
    else:
        kind = "none"
        text = "nothing: the baseline agrees with the data" if verdict is Verdict.ADEQUATE else "nothing clear"
    return Explanation(best=kind, statement=text, shifted_nuisances=shifted)


def mismatch_explanation(check: ConfigurationCheck) -> Explanation:
    """The explanation of a mismatch: the configuration, not an effect; the nuisances that moved beyond
    :data:`uq.diagnosis.calibration.mismatch.FAR_SIGMA`."""
    # a check that is not consistent, or that names explanations in play, always carries its statement
    assert check.statement is not None, f"a configuration check {check.status!r} without a statement"
    return Explanation(best=check.status, statement=check.statement,
                       shifted_nuisances=tuple(m.name for m in check.moves if abs(m.shift_sigma) > FAR_SIGMA))
