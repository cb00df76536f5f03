"""Why a candidate of a step is, or is not, taken: the gates a step must pass to earn its place.

Each :class:`Gate` carries its words (a template the step's numbers fill); :func:`step_gates` returns the first
gate a candidate fails as a :class:`Refusal` (the gate and its sentence), or None when it earns its place. The
ladder decides by the gate, the reports say the sentence.
"""
from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

from uq.diagnosis.discrepancy.rows import DiscrepancyRow
from uq.diagnosis.screening.candidates import Candidate

MATERIAL = 0.05  # a step must lower chi2/nu by at least this fraction
# "very strong" evidence (Kass & Raftery): a correction this much better rules an effect out
DISCREPANCY_MARGIN = 10.0


class Gate(Enum):
    """The gates of a step, in the order they are tried, each with the words of its refusal."""

    NULL_THRESHOLD = "delta BIC {delta_bic:.1f} does not beat the null threshold {threshold:.1f}"
    CV_DOES_NOT_FALL = "the cross-validated error does not fall"
    NOT_MATERIAL = "chi2/nu does not fall materially ({ref:.3g} -> {chi2_nu:.3g})"
    PHYSICAL_LIMIT = "needs {names} beyond the physical limit"
    DISCREPANCY_BETTER = ("a correction of {hook} against {input} explains the data far better "
                          "(delta BIC {disc_bic:.0f} against {delta_bic:.0f}): the missing physics has another form")

    def words(self, **numbers) -> str:
        """The refusal in words, the template filled with ``numbers``."""
        return self.value.format(**numbers)


@dataclass(frozen=True)
class Refusal:
    """A gate a candidate failed and the sentence that says why (the JSON's ``reason``)."""

    gate: Gate
    reason: str


def refuse(gate: Gate, **numbers) -> Refusal:
    return Refusal(gate, gate.words(**numbers))


def step_gates(c: Candidate, threshold: float, chi2_nu_ref: float, best_disc: DiscrepancyRow | None) -> Refusal | None:
    """The first gate candidate ``c`` fails; None when it earns its place.

    At the first step a hook-level correction that explains the data better by :data:`DISCREPANCY_MARGIN`
    rules the candidate out (known limit: two catalogue effects hidden together, each weaker than one
    free correction at the stronger one's hook, are then left to the discrepancy).
    """
    if c.delta_bic <= threshold:
        return refuse(Gate.NULL_THRESHOLD, delta_bic=c.delta_bic, threshold=threshold)
    if not c.delta_cv > 0:
        return refuse(Gate.CV_DOES_NOT_FALL)
    if c.chi2_nu > (1.0 - MATERIAL) * chi2_nu_ref:
        return refuse(Gate.NOT_MATERIAL, ref=chi2_nu_ref, chi2_nu=c.chi2_nu)
    if c.at_limit:
        return refuse(Gate.PHYSICAL_LIMIT, names=", ".join(c.at_limit))
    if best_disc is not None and best_disc.delta_bic > c.delta_bic + DISCREPANCY_MARGIN:
        return refuse(Gate.DISCREPANCY_BETTER, hook=best_disc.hook, input=best_disc.input,
                      disc_bic=best_disc.delta_bic, delta_bic=c.delta_bic)
    return None
