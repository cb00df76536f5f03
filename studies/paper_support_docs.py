"""The numbers of docs/support-model.md's three-levels table, from a run of the paper-support levels.

The table between the markers :data:`BEGIN` and :data:`END` of the document is written by
:func:`levels_block` from the levels themselves, so the document cannot drift from the runs; a test
compares the document's block with a fresh run. To rewrite it after a change of the model::

    python -m studies.paper_support_docs docs/support-model.md
"""
from __future__ import annotations

import sys
from pathlib import Path

from studies.paper_support import ACCEPT_CHANGE_PTS, ACCEPT_DAMPING, C30, C100, PAPER_CHANGE, ladder
from studies.paper_support_levels import Level
from studies.report_format import number

BEGIN = "<!-- levels table: written by `python -m studies.paper_support_docs docs/support-model.md` -->"
END = "<!-- end of the levels table -->"


def _signed(value: float, unit: str) -> str:
    """``-53`` -> ``"−53 %"`` (a true minus sign, as the document writes it)."""
    return f"{value:+.0f} {unit}".replace("-", "−")


def _damping(value: float, error_pct: float) -> str:
    return f"{number(value, 3)} ({_signed(error_pct, '%')})"


def levels_block(levels: dict[str, Level]) -> str:
    """The Markdown table (paper's test, then each level) and a sentence on level (c), between the markers."""
    steps = ladder(levels)
    rows = ["| level | C at 30 °C (N·s/m) | C at 100 °C (N·s/m) | change | f_n |", "|---|---|---|---|---|",
            f"| paper's test | {number(C30, 3)} | {number(C100, 3)} | {_signed(PAPER_CHANGE, '%')} | 39.25 Hz |"]
    for key, r in zip(levels, steps.itertuples()):
        name = levels[key].name
        if key == "c":
            notes = levels["c"].notes
            params = ", ".join(f"{k} = {v:.3g}" for k, v in notes["parameters"].items())
            name = (f"(c) (b) + {notes['selected']}, {params}" if notes["parameters"] else
                    "(c) (b) at the calibrated nuisances, no effect")
        rows.append(f"| {name} | {_damping(r.damping_30C_Ns_per_m, r.error_30C_pct)} | "
                    f"{_damping(r.damping_100C_Ns_per_m, r.error_100C_pct)} | "
                    f"{_signed(r.change_pct, '%')} ({_signed(r.change_error_pts, 'points')}) | "
                    f"{r.natural_frequency_Hz:.2f} Hz |")
    met = [levels[k].name for k, ok in zip(levels, steps.meets_acceptance) if ok]
    verdict = ((f"{', '.join(met)} meets" if met else "No level meets")
               + f" the acceptance (within {100 * ACCEPT_DAMPING:.0f} % of both damping values and "
               f"{ACCEPT_CHANGE_PTS:g} points of {_signed(PAPER_CHANGE, '%')}).")
    lines = [BEGIN, "", *rows, ""]
    if "c" in levels:
        notes = levels["c"].notes
        chosen = "no effect" if notes["selected"] == "none" else notes["selected"]
        lines.append(f"Level (c): the diagnosis on the paper's two damping values selects {chosen} "
                     f"(verdict {notes['verdict']}). {verdict}")
    else:
        lines.append(verdict)
    return "\n".join(lines + ["", END])


def document_block(text: str) -> str:
    """The block between :data:`BEGIN` and :data:`END` of a document's ``text`` (the markers included)."""
    if BEGIN not in text or END not in text:
        raise ValueError(f"the document has no levels table between {BEGIN!r} and {END!r}")
    start = text.index(BEGIN)
    return text[start: text.index(END, start) + len(END)]


def update(path, levels: dict[str, Level]) -> Path:
    """Rewrite the levels table of the document at ``path`` from ``levels``."""
    path = Path(path)
    text = path.read_text(encoding="utf-8")
    path.write_text(text.replace(document_block(text), levels_block(levels)), encoding="utf-8")
    return path


def reference_levels() -> dict[str, Level]:
    """The three levels on the reference configuration, as the study runs them."""
    from physics.rig import Rig
    from physics.support.model import SupportModel
    from studies.paper_support_levels import diagnosed_level, network_level, rig_level

    model = SupportModel.reference()
    levels = {"a": network_level(model), "b": rig_level(Rig(support=model))}
    levels["c"], _ = diagnosed_level(levels["b"])
    return levels


if __name__ == "__main__":
    print(f"wrote {update(sys.argv[1], reference_levels())}")
