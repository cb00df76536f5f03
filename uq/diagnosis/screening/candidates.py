"""The candidates of a selection step: the refit (:class:`Candidate`) and what the JSON says of it.

A step refits every candidate effect on top of those selected so far (:mod:`uq.diagnosis.screening.steps`)
and judges it (:mod:`uq.diagnosis.screening.gates`); :class:`CandidateRow` is a judged candidate as the
JSON's ``ranking`` and ``steps`` list it, :class:`Step` one step, :class:`Rejected` a candidate whose
evidence beat the bar against the noise alone but that the step did not take. Each record's ``to_dict()``
is its entry of the JSON contract (docs/measurements.md).
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from uq.diagnosis.calibration.evidence import Fitted


@dataclass(frozen=True, kw_only=True)
class Candidate:
    """A refit model version: its effects (the candidate last), its calibration, delta BIC (weighed against the
    model-discrepancy variance) and the relative fall of the grouped cross-validated error against the
    reference (``delta_cv``, NaN where not computed); chi2/nu, delta BIC against the noise alone, the
    parameters it needs beyond the plausible range (name -> value) and those on their physical limit, and the
    effect objects of the refit (with widened bounds where it needed them)."""

    effects: tuple[str, ...]
    cal: Fitted
    delta_bic: float
    cv: float = np.nan
    delta_cv: float = np.nan
    plausible: bool = True
    chi2_nu: float = np.nan
    delta_bic_noise: float = np.nan
    beyond: dict[str, float] = field(default_factory=dict)
    at_limit: tuple[str, ...] = ()
    used: tuple = ()

    @property
    def effect(self) -> str:
        """The name of the candidate effect (the last one added)."""
        return self.effects[-1]


@dataclass(frozen=True, kw_only=True)
class LimitCheck:
    """A candidate's parameters against their plausible ranges: all within them (``plausible``), the values
    beyond them after the refit within the physical limits, and the parameters left on a physical limit."""

    plausible: bool
    beyond_plausible: dict[str, float]
    at_physical_limit: tuple[str, ...]

    def to_dict(self) -> dict:
        return {"plausible": self.plausible, "beyond_plausible": self.beyond_plausible,
                "at_physical_limit": list(self.at_physical_limit)}


@dataclass(frozen=True, kw_only=True)
class CandidateRow:
    """A judged candidate of a step: its fitted parameters, delta CV (None where not computed), delta BIC
    (weighed, and against the noise alone), chi2/nu, the identifiability of its best parameter, its limit
    check (None where the target refits no parameter within a physical limit: the drivetrain), and why it
    is not taken (``reason``; None when it is)."""

    effect: str
    params: dict[str, float]
    delta_cv: float | None
    delta_bic: float
    delta_bic_noise: float
    chi2_per_dof: float
    identifiability: float
    limits: LimitCheck | None = None
    reason: str | None = None

    @property
    def taken(self) -> bool:
        return self.reason is None

    @classmethod
    def judged(cls, c: Candidate, iota: dict, reason: str | None, limits: bool) -> CandidateRow:
        """The row of candidate ``c`` (``iota``: effect -> {parameter: identifiability}; ``limits``: whether the
        target checks physical limits, :mod:`uq.diagnosis.calibration.limits`)."""
        name = c.effect
        return cls(effect=name, params=c.cal.effect_params(name),
                   delta_cv=None if np.isnan(c.delta_cv) else c.delta_cv, delta_bic=c.delta_bic,
                   delta_bic_noise=c.delta_bic_noise, chi2_per_dof=float(c.chi2_nu),
                   identifiability=max(iota[name].values()),
                   limits=LimitCheck(plausible=c.plausible, beyond_plausible=c.beyond,
                                     at_physical_limit=c.at_limit) if limits else None,
                   reason=reason)

    def to_dict(self) -> dict:
        return {"effect": self.effect, "params": self.params, "delta_cv": self.delta_cv, "delta_bic": self.delta_bic,
                "delta_bic_noise": self.delta_bic_noise, "chi2_per_dof": self.chi2_per_dof,
                "identifiability": self.identifiability, **(self.limits.to_dict() if self.limits else {}),
                "taken": self.taken, "reason": self.reason}


@dataclass(frozen=True, kw_only=True)
class Step:
    """One selection step: the effects it built on, its candidates best first, and the model-discrepancy
    variance factor that weighed their evidence (None where the JSON does not report it: the drivetrain)."""

    base: tuple[str, ...]
    candidates: tuple[CandidateRow, ...]
    misfit_scale: float | None = None

    def to_dict(self) -> dict:
        out = {"base": list(self.base), "candidates": [c.to_dict() for c in self.candidates]}
        return out if self.misfit_scale is None else {**out, "misfit_scale": self.misfit_scale}


@dataclass(frozen=True, kw_only=True)
class Rejected:
    """A candidate whose evidence against the noise alone beat the bar but that step ``step`` (1-based) did not
    take, with its delta BIC and the reason."""

    effect: str
    step: int
    delta_bic: float
    reason: str

    def to_dict(self) -> dict:
        return asdict(self)  # every field, in order: the contract's keys


def judge_step(selected, cands: list[Candidate], reasons: dict, iota: dict, limits: bool,
               misfit_scale: float | None = None) -> Step:
    """The step that refitted ``cands`` (best first) on top of ``selected``, each with its refusal (effect -> a
    :class:`uq.diagnosis.screening.gates.Refusal`, whose ``reason`` the row says, or None where it was taken)."""
    return Step(base=tuple(selected), candidates=tuple(
        CandidateRow.judged(c, iota, None if reasons[c.effect] is None else reasons[c.effect].reason, limits)
        for c in cands), misfit_scale=misfit_scale)


def rejected_candidates(steps, threshold: float) -> list[Rejected]:
    """Candidates with evidence above ``threshold`` (against the noise alone) that a step did not take."""
    return [Rejected(effect=r.effect, step=i + 1, delta_bic=r.delta_bic, reason=r.reason)
            for i, step in enumerate(steps) for r in step.candidates if not r.taken and r.delta_bic_noise > threshold]


def first_selected_bic(ranking, selected: list) -> float:
    """The delta BIC of the first selected effect in the first step's ranking (0 when none is selected)."""
    return next((r.delta_bic for r in ranking if selected and r.effect == selected[0]), 0.0)
