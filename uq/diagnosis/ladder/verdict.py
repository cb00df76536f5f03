"""The verdict of a diagnosis, decided in one place for every model kind."""
from __future__ import annotations

from collections.abc import Sequence

from uq.diagnosis.calibration.adequacy import WhereEntry
from uq.diagnosis.calibration.verdicts import Verdict


def decide_verdict(selected: Sequence[str], base_consistent: bool, final_consistent: bool,
                   where_after: Sequence[WhereEntry], tied: Sequence[str], configuration_consistent: bool) -> Verdict:
    """mismatch (the data do not look like this configuration: no effect is named) · adequate (nothing added,
    the baseline agrees) · unexplained (nothing added, it misfits) · ambiguous (tied candidates) · explained (the
    final model agrees and no structure remains in its residual) · incomplete."""
    if not configuration_consistent:
        return Verdict.MISMATCH
    if not selected:
        return Verdict.ADEQUATE if base_consistent else Verdict.UNEXPLAINED
    if tied:
        return Verdict.AMBIGUOUS
    return Verdict.EXPLAINED if final_consistent and not where_after else Verdict.INCOMPLETE
