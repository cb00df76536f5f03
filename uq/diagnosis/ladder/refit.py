"""The ladder's refits, written once for every model kind (:class:`uq.diagnosis.ladder.protocol.Diagnosable`).

- :func:`refit`: a model version with a set of effects, its delta BIC over a reference (weighed by the
  model-discrepancy variance, and against the noise alone), its grouped cross-validated error where its
  evidence clears a bar, and, where the target refits within physical limits, its parameters on their
  plausible bound refitted within the physical limit (:mod:`uq.diagnosis.calibration.limits`);
- :func:`cross_validate`: the mean squared standardised error of the held-out rows over the target's folds;
- :func:`test_point`: the condition of the target's design grid where two fitted model versions differ most in
  units of one measurement's noise (what to measure to tell tied candidates apart).
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from uq.diagnosis.calibration.evidence import calibrated_delta_bic
from uq.diagnosis.calibration.limits import on_bound, widened
from uq.diagnosis.ladder.protocol import Diagnosable, Fitted, Forward
from uq.diagnosis.screening.candidates import Candidate
from uq.diagnosis.screening.steps import TestPoint


def n_effect_params(cal: Fitted) -> int:
    """The effect parameters of a calibration (the vector's flag, not their names)."""
    return sum(map(bool, cal.owners))


def cross_validate(target: Diagnosable, effects: Sequence, full: Fitted, forward: Forward) -> float:
    """Mean squared standardised prediction error of the left-out rows over ``target.folds`` (NaN without a fold)."""
    total, count = 0.0, 0
    for held in target.folds:
        z = target.held_out(effects, full, held, forward)
        total += float(np.sum(z**2))
        count += z.size
    return total / count if count else float("nan")  # no fold: cross-validation is not possible


def refit(target: Diagnosable, effects: Sequence, ref: Fitted, ref_cv: float, cv_above: float | None = None,
          scale: float = 1.0) -> Candidate:
    """Refit with ``effects``; the grouped CV only where delta BIC exceeds ``cv_above`` (None: never).

    ``scale``: :func:`uq.diagnosis.screening.steps.misfit_scale` of the reference.
    """
    effects = tuple(effects)
    fw = target.forward(effects)
    cal = target.calibrate(effects, forward=fw)
    beyond: dict[str, float] = {}
    at_limit: tuple[str, ...] = ()
    edge = on_bound(fw, cal.theta) if target.limit_refits else []
    if edge:
        plausible = dict(zip(fw.names, zip(fw.lower, fw.upper)))
        effects = widened(effects, edge)
        fw = target.forward(effects)
        cal = target.calibrate(effects, forward=fw, x0=cal.theta)
        beyond = {n: float(v) for n, v in zip(fw.names, cal.theta)
                  if n in edge and not plausible[n][0] <= v <= plausible[n][1]}
        at_limit = tuple(on_bound(fw, cal.theta))
    k = n_effect_params(cal) - n_effect_params(ref)
    delta_bic = calibrated_delta_bic(ref, cal, k, scale)
    with_cv = cv_above is not None and delta_bic > cv_above
    cv = cross_validate(target, effects, cal, fw) if with_cv else np.nan
    return Candidate(effects=tuple(e.name for e in effects), cal=cal, delta_bic=delta_bic, cv=cv,
                     delta_cv=float((ref_cv - cv) / ref_cv), plausible=not beyond, chi2_nu=cal.chi2_per_dof,
                     delta_bic_noise=calibrated_delta_bic(ref, cal, k), beyond=beyond, at_limit=at_limit,
                     used=effects)


def test_point(target: Diagnosable, a: Fitted, b: Fitted, by_name: dict) -> TestPoint | None:
    """The condition of the target's design grid where the fitted ``a`` and ``b`` differ most, in units of one
    measurement's noise (None where they differ nowhere finitely)."""
    grid = target.design_grid()
    p0, p1 = (target.predict_grid(grid, [by_name[n] for n in cal.effects], cal.theta) for cal in (a, b))
    gap = np.abs(p0 - p1) / (target.relative_noise() * np.abs(p0))
    score = np.nanmax(gap, axis=1)
    if not np.isfinite(score).any():
        return None
    i = int(np.nanargmax(score))
    return TestPoint(conditions={k: float(grid[k].iloc[i]) for k in grid.columns},
                     output=target.output_name(int(np.nanargmax(gap[i]))), separation_sigma=float(score[i]))
