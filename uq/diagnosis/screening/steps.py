"""The pieces of a selection step that need no model: folds, the misfit scale, the ranking of a step, ties.

A step refits every candidate on top of the effects selected so far (:func:`rank_step`, with the refit of
:mod:`uq.diagnosis.ladder.refit`); a candidate's delta BIC is weighed against the model-discrepancy variance
(:func:`misfit_scale`); :func:`best_of_step` takes the best candidate that passed its gates and finds those tied
with it, and :class:`TestPoint` is the condition that would tell tied candidates apart.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uq.diagnosis.measurements.support import CONDITION_COLUMNS, Measurements
from uq.diagnosis.screening.candidates import Candidate
from uq.diagnosis.screening.gates import Gate

CV_MAX_NFEV = 6  # the fold refits start at the full fit: a few trust-region steps suffice
TIE_BIC = 2.0  # candidates closer than this in BIC explain the data equally well (Kass & Raftery)


@dataclass(frozen=True, kw_only=True)
class TestPoint:
    """Where two fitted model versions differ most, for every model alike: the condition (column -> value), the
    output that differs there ("stiffness", "damping", "frequency:mode1") and by how many sigmas of one
    measurement."""

    __test__ = False  # not a pytest class

    conditions: dict[str, float]
    output: str
    separation_sigma: float

    def to_dict(self) -> dict:
        """The JSON's ``discriminating_point``: the condition's columns, separation_sigma, output."""
        return {**self.conditions, "separation_sigma": self.separation_sigma, "output": self.output}


# -- folds, the misfit scale, the ranking of a step -----------------------------------------------------
def cv_folds(meas: Measurements) -> list[np.ndarray]:
    """Leave one temperature level out, then one force level out (levels with a single value skipped).

    With a single temperature and a single force (a frequency sweep), leave one condition out; with
    a single condition there is no fold and the cross-validation gives NaN.
    """
    folds = []
    for name in CONDITION_COLUMNS[:2]:  # temperature, force
        values = meas.frame[name].to_numpy(float)
        levels = np.unique(values)
        if len(levels) > 1:
            folds += [values == v for v in levels]
    if not folds and len(meas.conditions) > 1:
        folds = [meas.condition == j for j in range(len(meas.conditions))]
    return folds


def misfit_scale(chi2_nu: float) -> float:
    """The model-discrepancy variance factor: while chi2/nu >> 1 the evidence is weighed against the remaining
    misfit (the noise variance times chi2/nu), not against the measurement noise alone; 1 for a model
    consistent with the noise."""
    return max(1.0, float(chi2_nu))


def rank_step(pool, selected: list, refit) -> list[Candidate]:
    """Refit every candidate not yet selected on top of ``selected``, best delta BIC first
    (``refit(effect) -> Candidate``)."""
    return sorted((refit(e) for e in pool if e.name not in selected), key=lambda c: -c.delta_bic)


def best_of_step(cands: list[Candidate], reasons: dict, first: bool):
    """(best, runner-up, tied names): the best candidate that passed its gates (``reasons``: effect -> the
    :class:`uq.diagnosis.screening.gates.Refusal`, None where it passed).

    ``best`` is None when none passed. On the ``first`` step, a candidate within :data:`TIE_BIC` of the
    best that passed too, or failed only because its cross-validated error did not fall (it fits the
    data as well; a spare parameter can cost it the held-out check), is tied with it: ``runner_up``
    is then the first of them (else None) and ``tied`` the names, the best first.
    """
    good = [c for c in cands if reasons[c.effect] is None]
    if not good:
        return None, None, ()
    best = good[0]
    near = [c for c in cands if c is not best and (reasons[c.effect] is None
                                                    or reasons[c.effect].gate is Gate.CV_DOES_NOT_FALL)
            and c.delta_bic > best.delta_bic - TIE_BIC] if first else []
    if not near:
        return best, None, ()
    return best, near[0], (best.effect,) + tuple(c.effect for c in near)
