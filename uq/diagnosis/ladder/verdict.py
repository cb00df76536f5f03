"""The verdict of a diagnosis, decided in one place for every model kind: the ladder's rule, then the judgement
of the configuration (another machine, or a missing effect?)."""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import Any

from uq.diagnosis.calibration import judgement
from uq.diagnosis.calibration.adequacy import WhereEntry
from uq.diagnosis.calibration.mismatch import ConfigurationCheck
from uq.diagnosis.calibration.plausibility import plausibility
from uq.diagnosis.calibration.rungs import Rung
from uq.diagnosis.calibration.verdicts import Verdict
from uq.diagnosis.ladder.protocol import Settled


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


def judge_configuration(verdict: Verdict, check: ConfigurationCheck, ladder: Sequence[Rung], fits: Sequence[Any],
                        nuisances: Sequence, nominal_chi2: float, settled: Settled,
                        evidence: Any) -> tuple[Verdict, ConfigurationCheck, list[Rung]]:
    """Is this the configuration at all (:mod:`uq.diagnosis.calibration.judgement`)? Every rung (``fits``: its
    calibration) carries the plausibility of its nuisances under their priors; where the early checks found
    nothing, the judgement weighs them against the reach fit and the rescue fits (``evidence``, an
    :class:`uq.diagnosis.ladder.ladder.Alternatives`: each made only when needed) and may turn the ladder's
    ``verdict`` into mismatch or ambiguous. A false lead of the baseline is said in the check's statement."""
    judged = [plausibility(nuisances, cal.theta) for cal in fits]
    rungs = [replace(r, plausibility=p.to_dict()) for r, p in zip(ladder, judged)]
    if check.consistent:
        weighed = [judgement.Weighed(effects=r.effects, chi2_per_dof=r.chi2_per_dof, consistent=r.consistent,
                                     plausibility=p) for r, p in zip(rungs, judged)]
        verdict, check = judgement.judge(verdict, weighed, nominal_chi2, evidence.reach, evidence.rescue)
    if settled.chi2_per_output is not None:
        lead = None if settled.lead is None else settled.lead.to_dict()
        rungs[0] = replace(rungs[0], plausibility={**(rungs[0].plausibility or {}),
                                                   "chi2_per_output": settled.chi2_per_output, "false_lead": lead})
    if settled.lead is not None and check.statement is None:
        check = replace(check, statement=settled.lead.statement + ".")
    return verdict, check, rungs
