"""Why a candidate of a step is, or is not, taken: the gates a step must pass to earn its place."""
from __future__ import annotations

from uq.diagnosis.discrepancy.rows import DiscrepancyRow
from uq.diagnosis.screening.candidates import Candidate

MATERIAL = 0.05  # a step must lower chi2/nu by at least this fraction
# "very strong" evidence (Kass & Raftery): a correction this much better rules an effect out
DISCREPANCY_MARGIN = 10.0
CV_DOES_NOT_FALL = "the cross-validated error does not fall"


def step_gates(c: Candidate, threshold: float, chi2_nu_ref: float, best_disc: DiscrepancyRow | None) -> str | None:
    """Why candidate ``c`` is not taken; None when it earns its place.

    At the first step a hook-level correction that explains the data better by :data:`DISCREPANCY_MARGIN`
    rules the candidate out (known limit: two catalogue effects hidden together, each weaker than one
    free correction at the stronger one's hook, are then left to the discrepancy).
    """
    if c.delta_bic <= threshold:
        return f"delta BIC {c.delta_bic:.1f} does not beat the null threshold {threshold:.1f}"
    if not c.delta_cv > 0:
        return CV_DOES_NOT_FALL
    if c.chi2_nu > (1.0 - MATERIAL) * chi2_nu_ref:
        return f"chi2/nu does not fall materially ({chi2_nu_ref:.3g} -> {c.chi2_nu:.3g})"
    if c.at_limit:
        return f"needs {', '.join(c.at_limit)} beyond the physical limit"
    if best_disc is not None and best_disc.delta_bic > c.delta_bic + DISCREPANCY_MARGIN:
        return (f"a correction of {best_disc.hook} against {best_disc.input} explains the data far better "
                f"(delta BIC {best_disc.delta_bic:.0f} against {c.delta_bic:.0f}): the missing physics has "
                "another form")
    return None
