"""The words of a diagnosis: phrases the summaries share (a hook's correction, a change, a p-value, a unit)."""
from __future__ import annotations

import numpy as np

from uq.diagnosis.discrepancy.rows import DiscrepancyRow

WORDS = {"temperature_C": ("when hot", "when cold"), "force_N": ("at high force", "at low force"),
         "frequency_Hz": ("at high frequency", "at low frequency")}
# what kind of explanation uq.diagnosis.report.explain.best_explanation found, in words
EXPLANATION_KINDS = {"effect": "a catalogue effect", "discrepancy": "a correction at a hook of the baseline",
                     "nuisance shift": "a shift of the nuisances", "none": "no explanation"}


def by_evidence(entries: list[DiscrepancyRow]) -> list[DiscrepancyRow]:
    """Hook-level corrections, strongest evidence (delta BIC) first."""
    return sorted(entries, key=lambda d: -d.delta_bic)


WILD_FACTOR = 10.0  # a correction factor spanning more than this ratio is no physical change of one part


def hook_line(d: DiscrepancyRow) -> str:
    """One hook's correction in words; a factor that swings over decades is said to be no physical change."""
    head = (f"- {d.hook}: delta BIC {d.delta_bic:.1f}, explains {100 * d.explains:.0f} % of the chi2 excess"
            + ("" if d.physical else " (unphysical sign)"))
    y = np.asarray(d.shape.y, float)
    if d.shape.unit == "-" and y.size and (y.min() <= 0 or y.max() / y.min() > WILD_FACTOR):
        return (f"{head}: a factor from {y.min():.3g} to {y.max():.3g} over {d.input}, which no physical change "
                f"of {d.hook} makes; a sign that a mode is mis-assigned or the hook stands in for another.")
    return f"{head}: {d.statement}."


def unit_suffix(unit: str) -> str:
    """' m' after a value; nothing for a pure number ('-')."""
    return "" if unit in ("-", "", None) else f" {unit}"


def p_words(p: float) -> str:
    """A p-value in words: 'p < 0.001' below that (the digits below carry no meaning)."""
    return "p < 0.001" if p < 1e-3 else f"p = {p:.2g}"


def change_words(a: float, b: float, pct: bool = True) -> str:
    """'falls from 15 % to 2.1 %' or 'rises from ...': the words follow the numbers."""
    fmt = pct_words if pct else (lambda v: f"{v:.3g}")
    sense = "falls" if b < a else "rises" if b > a else "stays"
    return f"{sense} from {fmt(a)} to {fmt(b)}"


def pct_words(a: float) -> str:
    return f"{100 * a:.0f} %" if abs(a) >= 0.1 else f"{100 * a:.1f} %"
