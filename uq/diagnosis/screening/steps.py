"""The steps of the ladder that every model shares: refits, grouped cross-validation, the ranking of a step.

A step refits every candidate on top of the effects selected so far (:func:`rank_step`); a candidate
is a :class:`~uq.diagnosis.screening.candidates.Candidate` with its delta BIC weighed against the
model-discrepancy variance (:func:`misfit_scale`), its delta BIC against the noise alone, its grouped
cross-validated error (:func:`grouped_cv`) and its parameters beyond the plausible range, refitted within their physical
limit (:func:`refit`, :mod:`uq.diagnosis.calibration.limits`).
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from uq.diagnosis.calibration.adequacy import OUTPUTS
from uq.diagnosis.calibration.fit import Calibration, calibrate
from uq.diagnosis.calibration.forward_support import SupportForward, design_grid
from uq.diagnosis.calibration.limits import on_bound, widened
from uq.diagnosis.measurements.support import Measurements
from uq.diagnosis.screening.candidates import Candidate
from uq.diagnosis.screening.gates import CV_DOES_NOT_FALL

CV_MAX_NFEV = 6  # the fold refits start at the full fit: a few trust-region steps suffice
TIE_BIC = 2.0  # candidates closer than this in BIC explain the data equally well (Kass & Raftery)


# -- refits, cross-validation, selection ---------------------------------------------------------------
def cv_folds(meas: Measurements) -> list[np.ndarray]:
    """Leave one temperature level out, then one force level out (levels with a single value skipped).

    With a single temperature and a single force (a frequency sweep), leave one condition out; with
    a single condition there is no fold and :func:`grouped_cv` gives NaN (no cross-validation).
    """
    folds = []
    for name in ("temperature_C", "force_N"):
        values = meas.frame[name].to_numpy(float)
        levels = np.unique(values)
        if len(levels) > 1:
            folds += [values == v for v in levels]
    if not folds and len(meas.conditions) > 1:
        folds = [meas.condition == j for j in range(len(meas.conditions))]
    return folds


def grouped_cv(meas: Measurements, effects, full: Calibration, folds, forward=SupportForward, fw=None) -> float:
    """Mean squared standardised prediction error of the left-out rows over the folds (``forward``: a factory
    (conditions, effects) -> forward model, e.g. a target's ``forward``; ``fw``: a forward model to reuse, e.g.
    one whose box was widened to the physical limits)."""
    fw = fw or forward(meas.conditions, effects)
    total, count = 0.0, 0
    for held in folds:
        cal = calibrate(meas, effects, rows=~held, x0=full.theta, forward=fw, max_nfev=CV_MAX_NFEV)
        z = (meas.y[held] - cal.prediction[meas.condition[held]]) / meas.sigma[held]
        total += float(np.sum(z**2))
        count += z.size
    return total / count if count else float("nan")  # no fold: cross-validation is not possible


def misfit_scale(chi2_nu: float) -> float:
    """The model-discrepancy variance factor: while chi2/nu >> 1 the evidence is weighed against the remaining
    misfit (the noise variance times chi2/nu), not against the measurement noise alone; 1 for a model
    consistent with the noise."""
    return max(1.0, float(chi2_nu))


def refit(meas, effects, ref: Calibration, ref_cv: float, folds, cv_above: float | None = None,
          forward=SupportForward, scale: float = 1.0) -> Candidate:
    """Refit with ``effects``; the grouped CV only where delta BIC exceeds ``cv_above`` (None: never).

    An effect parameter whose fit sits on its plausible bound is refitted within its physical limit
    (:mod:`uq.diagnosis.calibration.limits`) before the comparison; ``scale``: :func:`misfit_scale` of the reference.
    """
    fw = forward(meas.conditions, effects)
    cal = calibrate(meas, effects, forward=fw)
    beyond, at_limit = {}, ()
    edge = on_bound(fw, cal.theta)
    if edge:
        plausible = dict(zip(fw.names, zip(fw.lower, fw.upper)))
        effects = widened(effects, edge)
        fw = forward(meas.conditions, effects)
        cal = calibrate(meas, effects, forward=fw, x0=cal.theta)
        beyond = {n: float(v) for n, v in zip(fw.names, cal.theta)
                  if n in edge and not plausible[n][0] <= v <= plausible[n][1]}
        at_limit = tuple(on_bound(fw, cal.theta))
    k = cal.n_effect_params - ref.n_effect_params
    log_n = np.log(cal.n_obs)
    noise = float(ref.objective - cal.objective - k * log_n)
    delta_bic = float((ref.chi2 - cal.chi2) / scale + ref.penalty - cal.penalty - k * log_n)
    with_cv = cv_above is not None and delta_bic > cv_above
    cv = grouped_cv(meas, effects, cal, folds, forward, fw) if with_cv else np.nan
    chi2_nu = cal.chi2 / max(cal.n_obs - len(cal.theta), 1)
    return Candidate(effects=tuple(e.name for e in effects), cal=cal, delta_bic=delta_bic, cv=cv,
                     delta_cv=float((ref_cv - cv) / ref_cv), plausible=not beyond, chi2_nu=chi2_nu,
                     delta_bic_noise=noise, beyond=beyond, at_limit=at_limit, used=tuple(effects))


def rank_step(pool, selected: list, refit) -> list[Candidate]:
    """Refit every candidate not yet selected on top of ``selected``, best delta BIC first
    (``refit(effect) -> Candidate``)."""
    return sorted((refit(e) for e in pool if e.name not in selected), key=lambda c: -c.delta_bic)


def best_of_step(cands: list[Candidate], reasons: dict, first: bool):
    """(best, runner-up, tied names): the best candidate that passed its gates (``reasons`` None).

    ``best`` is None when none passed. On the ``first`` step, a candidate within :data:`TIE_BIC` of the
    best that passed too, or failed only because its cross-validated error did not fall (it fits the
    data as well; a spare parameter can cost it the held-out check), is tied with it: ``runner_up``
    is then the first of them (else None) and ``tied`` the names, the best first.
    """
    good = [c for c in cands if reasons[c.effect] is None]
    if not good:
        return None, None, ()
    best = good[0]
    near = [c for c in cands if c is not best and reasons[c.effect] in (None, CV_DOES_NOT_FALL)
            and c.delta_bic > best.delta_bic - TIE_BIC] if first else []
    if not near:
        return best, None, ()
    return best, near[0], (best.effect,) + tuple(c.effect for c in near)


def discriminating_point(a: Calibration, b: Calibration, meas: Measurements, by_name: dict,
                          forward=SupportForward, grid: pd.DataFrame | None = None) -> dict | None:
    """The condition of ``grid`` (default the support's :func:`uq.diagnosis.calibration.forward_support.design_grid`)
    where the two fitted models differ most in units of the noise."""
    grid = design_grid() if grid is None else grid
    rel = np.median(meas.sigma / meas.y, axis=0)
    preds = []
    for cal in (a, b):
        fw = forward(grid, [by_name[n] for n in cal.effects])
        preds.append(fw.predict(cal.theta))
    gap = np.abs(preds[0] - preds[1]) / (rel * np.abs(preds[0]))
    score = np.nanmax(gap, axis=1)
    if not np.isfinite(score).any():
        return None
    i = int(np.nanargmax(score))
    return {**{k: float(grid[k].iloc[i]) for k in grid.columns}, "separation_sigma": float(score[i]),
            "output": OUTPUTS[int(np.nanargmax(gap[i]))]}


