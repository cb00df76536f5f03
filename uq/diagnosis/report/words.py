"""The words of a diagnosis: phrases the summaries share (a hook's correction, a change, a p-value, a unit)."""
from __future__ import annotations

import re
from collections.abc import Iterable

import numpy as np

from uq.diagnosis.discrepancy.rows import DiscrepancyRow
from uq.diagnosis.discrepancy.shapes import quantity

WORDS = {"temperature_C": ("when hot", "when cold"), "force_N": ("at high force", "at low force"),
         "frequency_Hz": ("at high frequency", "at low frequency")}
# what kind of explanation uq.diagnosis.report.explain.best_explanation found, in words
EXPLANATION_KINDS = {"effect": "a catalogue effect", "discrepancy": "a correction at a hook of the baseline",
                     "nuisance shift": "a shift of the nuisances", "none": "no explanation"}


SHIFT_SIGMA = 2.0  # a nuisance moved further than this from its prior's mean is reported as absorbing something


def resemblance_words(n) -> str:
    """What a moved nuisance (a :class:`uq.diagnosis.report.explain.NuisanceShift`) resembles: "end_seals" or
    "end_seals or a correction of film_C"; without a resemblance, its whole :func:`absorbing_words`."""
    if not (n.resembles_effect or n.resembles_hook):
        return absorbing_words(n) or ""
    return f"{n.resembles_effect}" + (f" or a correction of {n.resembles_hook}" if n.resembles_hook else "")


def absorbing_words(n) -> str | None:
    """What a moved nuisance may be absorbing, in a sentence (None while it has not moved)."""
    if not n.moved:
        return None
    head = f"{n.name} moved {n.baseline_shift_sigma:+.1f} sigma from its prior: "
    if n.resembles_effect or n.resembles_hook:
        return head + "it may be absorbing a missing change like " + resemblance_words(n)
    return head + "the data may not come from this configuration"


def by_evidence(entries: Iterable[DiscrepancyRow]) -> list[DiscrepancyRow]:
    """Hook-level corrections in the one order every output lists them (the summary, the JSON, the figure): the
    physical and significant ones first (the best-supported explanation is the first of them), each group by
    its evidence (delta BIC), strongest first."""
    return sorted(entries, key=lambda d: (not (d.physical and d.significant), -d.delta_bic))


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


def one_blank(text: str) -> str:
    """Markdown with at most one blank line between blocks (a section left out leaves no gap)."""
    return re.sub(r"\n{3,}", "\n\n", text)


def mode_words(label: int) -> str:
    """A measured mode in words, counted from 1 as engineers count (the CSV's label 0 is "mode 1")."""
    return f"mode {int(label) + 1}"


def output_words(output: str) -> str:
    """An output of ``where`` in words: ``"frequency:mode0"`` -> ``"the frequency of mode 1"``; others as given."""
    head, _, label = output.partition(":mode")
    return f"the {head} of {mode_words(int(label))}" if label.isdigit() else output


def unit_suffix(unit: str) -> str:
    """' m' after a value; nothing for a pure number ('-')."""
    return "" if unit in ("-", "", None) else f" {unit}"


def p_words(p: float) -> str:
    """A p-value in words: 'p < 0.001' below that (the digits below carry no meaning)."""
    return "p < 0.001" if p < 1e-3 else f"p = {p:.2g}"


def change_words(a: float, b: float, pct: bool = True) -> str:
    """'falls from 15 % to 2.1 %' or 'rises from ...': the words follow the numbers as written; two that read
    alike get a digit more ('falls from 1.03 % to 0.976 %'), and 'stays at 2.04 %' where they still do."""
    fmt = pct_words if pct else (lambda v: f"{v:.3g}")
    if fmt(a) == fmt(b):  # one more digit tells them apart (1.03 % and 0.976 %), or they are alike
        fmt = (lambda v: f"{100 * v:.3g} %") if pct else (lambda v: f"{v:.4g}")
    if fmt(a) == fmt(b):
        return f"stays at {fmt(a)}"
    sense = "falls" if b < a else "rises"
    return f"{sense} from {fmt(a)} to {fmt(b)}"


def sigma_words(shift: float) -> str:
    """A shift in prior sigmas with its sign, '+2.3 sigma'; one that rounds to zero is '0.0 sigma' (no '-0.0')."""
    text = f"{shift:+.1f}"
    return f"{'0.0' if text in ('+0.0', '-0.0') else text} sigma"


AT_BOUND = 1e-6  # a value within this fraction of its range (or of its prior sd) from a bound sits on it


def value_words(value: float, parameter=None, digits: int = 3) -> str:
    """A fitted value with its unit, SI-prefixed (``parameter``: a :class:`physics.effects.base.Parameter`, or
    None: a pure number): ``"3 MN/m"``; a value on a bound of the parameter's range, as the optimiser leaves a
    numerical zero (3.3e-22), is that bound: ``"0 (at its bound)"``."""
    unit = getattr(parameter, "unit", "-") or "-"
    if parameter is not None:
        low, high = parameter.bounds
        scale = np.ptp([low, high]) if np.isfinite(high - low) else parameter.prior_sd
        for bound in (low, high):
            if np.isfinite(bound) and abs(value - bound) <= AT_BOUND * scale:
                shown = "0" if bound == 0 else (f"{bound:.{digits}g}" if unit == "-" else quantity(bound, unit, digits))
                return f"{shown}{'' if unit == '-' or bound != 0 else ' ' + unit} (at its bound)"
    return f"{value:.{digits}g}" if unit == "-" else quantity(value, unit, digits)


def params_words(params: dict, parameters=()) -> str:
    """``"K_o = 3 MN/m, K_q = 780 kN/m"``: each fitted value of an effect by :func:`value_words` (``parameters``:
    the effect's :class:`~physics.effects.base.Parameter` objects, matched by name)."""
    known = {q.name: q for q in parameters}
    return ", ".join(f"{k} = {value_words(v, known.get(k))}" for k, v in params.items())


def pct_words(a: float) -> str:
    return f"{100 * a:.0f} %" if abs(a) >= 0.1 else f"{100 * a:.1f} %"
