"""The hit table: each case of :data:`tests.uq.diagnosis.generator.CASES` diagnosed and judged.

    PYTHONPATH=$PWD python -m tests.uq.diagnosis.hits [substring]

Rules (the issue's "How to test it"): a catalogue form is a hit when its true effect is selected
first and the verdict is ``explained``; another form or size when the true effect is selected
first, or the verdict is ``incomplete`` (or ``unexplained``) with the top ``discrepancy`` hook where
the effect acts; outside the catalogue when the verdict is neither ``adequate`` nor ``explained``, no
catalogue effect is selected and the top hook is the right one; null data when the verdict is
``adequate`` with nothing selected. Every case also needs a ladder whose chi2/nu and
cross-validated error never rise.
"""
from __future__ import annotations

import itertools
import sys
import time

from tests.uq.diagnosis.generator import CASES, Case


def top_hook(out: dict) -> str | None:
    disc = out.get("discrepancy") or []
    return disc[0]["hook"] if disc else None


def ladder_never_rises(out: dict) -> bool:
    """chi2/nu and (where recorded) the cross-validated error fall at every rung (0.1 % slack for rounding)."""
    rungs = out["ladder"]
    for a, b in itertools.pairwise(rungs):
        if b["chi2_per_dof"] > a["chi2_per_dof"] * 1.001:
            return False
        if a.get("cv_error") is not None and b.get("cv_error") is not None and b["cv_error"] > a["cv_error"] * 1.001:
            return False
    return True


def judge(case: Case, out: dict) -> tuple[bool, str]:
    """(hit, why) of one diagnosis (its ``to_dict()``) against the case's truth."""
    sel, verdict, hook = out["selected"], out["verdict"], top_hook(out)
    first = sel[0] if sel else None
    if not ladder_never_rises(out):
        return False, "a ladder step raises chi2/nu or the CV error"
    if case.kind == "null":
        return (verdict == "adequate" and not sel), f"verdict {verdict}, selected {sel}"
    if case.kind == "catalogue form":
        return (first in case.true_effects and verdict == "explained"), f"verdict {verdict}, selected {sel}"
    if case.kind in ("other form", "other size"):
        if first in case.true_effects:
            return True, f"true effect first ({first}), verdict {verdict}"
        ok = verdict in ("incomplete", "unexplained") and hook in case.hooks
        return ok, f"verdict {verdict}, selected {sel}, top hook {hook}"
    ok = verdict not in ("adequate", "explained") and not sel and hook in case.hooks
    return ok, f"verdict {verdict}, selected {sel}, top hook {hook}"


def run(pattern: str = "", seed: int = 0) -> list[tuple]:
    from uq.diagnosis import diagnose

    rows = []
    for name, case in CASES.items():
        if pattern not in name:
            continue
        t = time.perf_counter()
        out = diagnose(case.make(seed), model=case.model).to_dict()
        hit, why = judge(case, out)
        rows.append((name, hit, why, time.perf_counter() - t))
        print(f"| {name} | {'HIT' if hit else 'miss'} | {why} | {rows[-1][3]:.0f} s |", flush=True)
    return rows


if __name__ == "__main__":
    run(sys.argv[1] if len(sys.argv) > 1 else "")
