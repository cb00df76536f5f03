"""Model discrepancy and diagnosis: which physical effect is missing (DESIGN.md, "Diagnosis").

``diagnose(measurements, model="support")`` walks the ladder:

0. compare the calibrated baseline with the data (residuals, standardised residuals, relative
   RMSE of K and C, chi2/nu, lack of fit against the pure error of the repeats) and ``where``
   the residual depends on an input (a weighted quadratic regression of the condition-mean
   standardised residual on each input, chi-square tested; strength = its R^2);
1. screen the catalogue: signatures s_j = df/dphi_j at the neutral value (finite differences),
   the nuisance directions projected out, identifiability iota_j = |s~_j|^2 / |s_j|^2;
2. refit every candidate with the nuisances (:func:`uq.diagnosis.calibration.calibrate`); grouped
   cross-validation (leave one temperature or one force level out) and delta BIC; a candidate
   is accepted when its delta BIC beats the 95 % quantile of the best delta BIC over the whole
   catalogue on null data (a parametric bootstrap from the calibrated baseline, linearised
   about it so that a thousand replicates cost about a second, see :func:`null_threshold`),
   (and at least 2, "positive evidence"), its cross-validated error falls (computed for the
   candidates that clear the bar only; ``delta_cv`` is null for the others) and its parameters
   stay off the bounds of plausibility;
3. forward selection with a backward check (effects composed inside the physics);
4. a verdict: adequate, explained, incomplete, unexplained or ambiguous (with the test point
   that tells the tied candidates apart); the smallest detectable size of each effect.

The grouped cross-validation, the where test and the verdict rules are in their functions.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy import stats

from physics.effects.base import catalogue
from uq.diagnosis.calibration import Calibration, SupportForward, calibrate, reference_model
from uq.diagnosis.screening import (identifiability, nuisance_jacobian, null_threshold, signature,  # noqa: F401
                          smallest_detectable)
from uq.diagnosis.measurements import (CONDITION_COLUMNS, Measurements, check_validity, read_measurements,
                             validate_measurements)

ALPHA = 0.01  # significance of the adequacy and where tests
TIE_BIC = 2.0  # candidates closer than this in BIC explain the data equally well (Kass & Raftery)
MIN_DELTA_BIC = 2.0  # floor of the acceptance bar: at least "positive" evidence (Kass & Raftery)
OUTPUTS = ("stiffness", "damping")
CV_MAX_NFEV = 6  # the fold refits start at the full fit: a few trust-region steps suffice


@dataclass(frozen=True)
class Comparison:
    """Model against data. residual, standardized: (n, 2); rmse_rel: (2,) for (K, C)."""

    residual: np.ndarray
    standardized: np.ndarray
    rmse_rel: np.ndarray
    chi2: float
    dof: int
    lof_p: float

    @property
    def chi2_per_dof(self) -> float:
        return self.chi2 / self.dof

    @property
    def consistent(self) -> bool:
        return self.lof_p > ALPHA

    def to_frame(self) -> pd.DataFrame:
        return pd.DataFrame({"residual_stiffness": self.residual[:, 0], "residual_damping": self.residual[:, 1],
                             "z_stiffness": self.standardized[:, 0], "z_damping": self.standardized[:, 1]})


def compare(meas: Measurements, cal: Calibration) -> Comparison:
    """Residuals, relative RMSE, chi2/nu and the lack-of-fit p-value of a calibrated model.

    With repeats the lack of fit is tested against the pure error (F test of the condition means),
    otherwise chi2 against chi2(nu).
    """
    pred = cal.prediction[meas.condition]
    res = meas.y - pred
    z = res / meas.sigma
    chi2 = float(np.sum(z**2))
    p = len(cal.theta) - 0  # nuisances and effect parameters
    dof = max(z.size - p, 1)
    m = len(meas.conditions)
    if meas.noise_source == "repeats" and meas.pure_error_dof() > 0:
        counts = np.bincount(meas.condition, minlength=m)
        zbar = np.stack([np.bincount(meas.condition, z[:, k], minlength=m) for k in range(2)], 1) / counts[:, None]
        ss_lof = float(np.sum(counts[:, None] * zbar**2))
        ss_pe = chi2 - ss_lof
        df_lof, df_pe = max(2 * m - p, 1), 2 * meas.pure_error_dof()
        lof_p = float(stats.f.sf((ss_lof / df_lof) / (ss_pe / df_pe), df_lof, df_pe))
    else:
        lof_p = float(stats.chi2.sf(chi2, dof))
    rmse = np.sqrt(np.mean((res / meas.y) ** 2, axis=0))
    return Comparison(res, z, rmse, chi2, dof, lof_p)


def where(meas: Measurements, standardized: np.ndarray, alpha: float = ALPHA) -> list[dict]:
    """Which output and which input the residual depends on, strongest first.

    For each output the condition means of the standardised residual (variance 1/n_c under the
    model) are regressed on a quadratic in each input (log force, log frequency, temperature),
    weighted by the repeat count n_c. The explained weighted sum of squares is chi2(q) under
    "no dependence"; entries with p < alpha are returned with strength = the regression's R^2.
    """
    m = len(meas.conditions)
    counts = np.bincount(meas.condition, minlength=m).astype(float)
    out = []
    for k, output in enumerate(OUTPUTS):
        zbar = np.bincount(meas.condition, standardized[:, k], minlength=m) / counts
        mean = np.sum(counts * zbar) / counts.sum()
        ss_tot = float(np.sum(counts * (zbar - mean) ** 2))
        for name in CONDITION_COLUMNS:
            x = meas.conditions[name].to_numpy(float)
            x = x if name == "temperature_C" else np.log(x)
            levels = len(np.unique(x))
            if levels < 2:
                continue
            x = (x - x.mean()) / (x.std() or 1.0)
            X = np.stack([np.ones(m), x, x * x][: min(3, levels)], axis=1)
            w = np.sqrt(counts)
            beta = np.linalg.lstsq(X * w[:, None], zbar * w, rcond=None)[0]
            fit = X @ beta
            explained = float(np.sum(counts * (fit - mean) ** 2))
            p = float(stats.chi2.sf(explained, X.shape[1] - 1))
            if p < alpha:
                out.append({"output": output, "input": name, "strength": float(explained / ss_tot) if ss_tot else 0.0,
                            "p_value": p, "slope": float(beta[1])})
    return sorted(out, key=lambda d: -d["strength"])


# -- refits, cross-validation, selection ---------------------------------------------------------------
def cv_folds(meas: Measurements) -> list[np.ndarray]:
    """Leave one temperature level out, then one force level out (levels with a single value skipped)."""
    folds = []
    for name in ("temperature_C", "force_N"):
        values = meas.frame[name].to_numpy(float)
        levels = np.unique(values)
        if len(levels) > 1:
            folds += [values == v for v in levels]
    return folds


def grouped_cv(meas: Measurements, effects, full: Calibration, folds, forward=SupportForward) -> float:
    """Mean squared standardised prediction error of the left-out rows over the folds (``forward``: its class)."""
    fw = forward(meas.conditions, effects)
    total, count = 0.0, 0
    for held in folds:
        cal = calibrate(meas, effects, rows=~held, x0=full.theta, forward=fw, max_nfev=CV_MAX_NFEV)
        z = (meas.y[held] - cal.prediction[meas.condition[held]]) / meas.sigma[held]
        total += float(np.sum(z**2))
        count += z.size
    return total / count


@dataclass(frozen=True)
class Candidate:
    """A refit model version: effects, its calibration, delta BIC and relative delta CV against the reference."""

    effects: tuple
    cal: Calibration
    delta_bic: float
    cv: float
    delta_cv: float
    plausible: bool


def _plausible(cal: Calibration, fw_info) -> bool:
    """Effect parameters off their upper bounds (within 1 % of the range)."""
    for p, v in zip(fw_info, cal.theta):
        if p.kind == "effect" and v > p.bounds[1] - 0.01 * (p.bounds[1] - p.bounds[0]):
            return False
    return True


def _refit(meas, effects, ref: Calibration, ref_cv: float, folds, cv_above: float | None = None,
           forward=SupportForward) -> Candidate:
    """Refit with ``effects``; the grouped CV only where delta BIC exceeds ``cv_above`` (None: never)."""
    fw = forward(meas.conditions, effects)
    cal = calibrate(meas, effects, forward=fw)
    k = cal.n_effect_params - ref.n_effect_params
    delta_bic = float(ref.objective - cal.objective - k * np.log(cal.n_obs))
    with_cv = cv_above is not None and delta_bic > cv_above
    cv = grouped_cv(meas, effects, cal, folds, forward) if with_cv else np.nan
    return Candidate(tuple(e.name for e in effects), cal, delta_bic, cv, float((ref_cv - cv) / ref_cv),
                     _plausible(cal, fw.info))


# -- the diagnosis ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Diagnosis:
    """Result of :func:`diagnose`; ``to_dict()`` follows the ``twinrig diagnose`` JSON contract."""

    verdict: str
    selected: tuple
    ranking: list
    where: list
    ladder: list
    threshold: float
    identifiability: dict
    smallest_detectable: dict
    tied: tuple
    discriminating_point: dict | None
    steps: list
    noise_source: str
    note: str
    measurements: Measurements = field(repr=False)
    calibrations: dict = field(repr=False)
    comparisons: dict = field(repr=False)
    where_final: list = field(default_factory=list)

    def to_dict(self) -> dict:
        return {
            "verdict": self.verdict,
            "selected": list(self.selected),
            "ranking": self.ranking,
            "where": [{k: d[k] for k in ("output", "input", "strength", "p_value")} for d in self.where],
            "ladder": self.ladder,
            "null_threshold_delta_bic": self.threshold,
            "identifiability": self.identifiability,
            "smallest_detectable": self.smallest_detectable,
            "tied": list(self.tied),
            "discriminating_point": self.discriminating_point,
            "where_after": [{k: d[k] for k in ("output", "input", "strength", "p_value")} for d in self.where_final],
            "noise": {"source": self.noise_source, "note": self.note},
            "steps": self.steps,
            "source": self.measurements.source,
            "rows": self.measurements.n,
        }

    def to_frame(self) -> pd.DataFrame:
        """The ladder as a table."""
        return pd.DataFrame([{**d, "effects": "+".join(d["effects"]) or "baseline"} for d in self.ladder])


def _ladder_entry(effects, comp: Comparison) -> dict:
    return {"effects": list(effects), "rmse_rel_stiffness": float(comp.rmse_rel[0]),
            "rmse_rel_damping": float(comp.rmse_rel[1]), "chi2_per_dof": float(comp.chi2_per_dof),
            "lack_of_fit_p": float(comp.lof_p)}


def _discriminating_point(a: Calibration, b: Calibration, meas: Measurements, by_name: dict,
                          forward=SupportForward) -> dict | None:
    """The condition (within the rig's range) where the two fitted models differ most in units of the noise."""
    if forward is SupportForward:
        T, F, f = np.meshgrid(np.linspace(30, 100, 8), np.array([500, 1200, 2200, 3200.0]),
                              np.geomspace(20, 320, 9), indexing="ij")
    else:  # shaker-force tests on the rig: below its resonance (uq.diagnosis.forward_rig.rig_test_matrix)
        T, F, f = np.meshgrid(np.linspace(30, 80, 6), np.array([500, 1200, 2200.0]),
                              np.linspace(15, 30, 4), indexing="ij")
    grid = pd.DataFrame({"temperature_C": T.ravel(), "force_N": F.ravel(), "frequency_Hz": f.ravel()})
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


def catalogue_get(name):
    from physics.effects.base import get

    return get(name)


def diagnose(measurements, model: str = "support", effects=None, max_effects: int = 3, n_boot: int = 1000,
             rng=0) -> Diagnosis:
    """Diagnose which effect the baseline misses (module docstring).

    Parameters
    ----------
    measurements : DataFrame, Measurements or path to a CSV
    model : "support", "rig" or "drivetrain"
        The baseline: the force-controlled network model (force_N is the support's force), or
        the rig's first-harmonic model (force_N is the shaker force on a rig whose shaft mass
        amplifies the orbit; :mod:`uq.diagnosis.forward_rig`), both with the same effects.
    effects : sequence of effects or names, optional
        The candidates; default the whole registered catalogue (built-in and user effects).
    max_effects : int
        At most this many effects are added.
    n_boot : int
        Replicates of the (linearised) null bootstrap.
    rng : seed of the bootstrap.
    """
    if model == "drivetrain":  # modal frequencies against torque: uq.diagnosis.drivetrain (a dict)
        from uq.diagnosis.drivetrain import diagnose_drivetrain

        return diagnose_drivetrain(measurements, effects=effects, max_effects=max_effects, n_boot=n_boot, rng=rng)
    if model not in ("support", "rig"):
        raise ValueError(f"model = {model!r}; the diagnosis supports: ['support', 'rig', 'drivetrain']")
    if model == "rig":
        from uq.diagnosis.forward_rig import RigForward, RigValidity

        forward, validity = RigForward, RigValidity()
    else:
        forward, validity = SupportForward, reference_model()
    if isinstance(measurements, Measurements):
        meas = measurements
    elif isinstance(measurements, pd.DataFrame):
        meas = validate_measurements(measurements)
    else:
        meas = read_measurements(measurements)
    pool = list(catalogue("support")) if effects is None else [catalogue_get(e) if isinstance(e, str) else e
                                                            for e in effects]
    by_name = {e.name: e for e in pool}
    check_validity(meas, validity)
    folds = cv_folds(meas)
    base_fw = forward(meas.conditions, [])
    base = calibrate(meas, forward=base_fw)
    base_comp = compare(meas, base)
    base_cv = grouped_cv(meas, [], base, folds, forward)
    where_base = where(meas, base_comp.standardized)

    # screen: signatures, identifiability, null threshold, smallest detectable
    J = nuisance_jacobian(meas, base, base_fw)
    sigs = {e.name: signature(meas, base, e, forward) for e in pool}
    iota = {e.name: {q.name: float(v) for q, v in zip(e.parameters, identifiability(sigs[e.name], J))} for e in pool}
    u_hat = (base.theta - base_fw.mean) / base_fw.sd
    threshold, _ = null_threshold(J, u_hat, sigs, pool, base.n_obs, n_boot=n_boot, rng=rng)
    threshold = max(threshold, MIN_DELTA_BIC)
    smallest = {e.name: {q.name: float(v) for q, v in
                         zip(e.parameters, smallest_detectable(sigs[e.name], J, threshold, base.n_obs,
                                                               len(e.parameters)))} for e in pool}

    # forward selection with a backward check
    selected: list = []
    current, current_cv = base, base_cv
    ladder = [_ladder_entry([], base_comp)]
    calibrations, comparisons = {"baseline": base}, {"baseline": base_comp}
    steps, tied, point, ranking = [], (), None, []
    for _ in range(max_effects):
        remaining = [e for e in pool if e.name not in selected]
        if not remaining:
            break
        cands = [_refit(meas, [by_name[n] for n in selected] + [e], current, current_cv, folds, threshold, forward)
                 for e in remaining]
        cands.sort(key=lambda c: -c.delta_bic)
        rows = [{"effect": c.effects[-1],
                 "params": {k.split(".", 1)[1]: v for k, v in c.cal.params().items() if k.startswith(c.effects[-1] + ".")},
                 "delta_cv": None if np.isnan(c.delta_cv) else c.delta_cv, "delta_bic": c.delta_bic,
                 "identifiability": max(iota[c.effects[-1]].values()), "plausible": c.plausible} for c in cands]
        steps.append({"base": list(selected), "candidates": rows})
        if not ranking:
            ranking = rows
        good = [c for c in cands if c.delta_bic > threshold and c.delta_cv > 0 and c.plausible]
        if not good:
            break
        best = good[0]
        if not selected and len(good) > 1 and good[1].delta_bic > best.delta_bic - TIE_BIC:
            tied = tuple(c.effects[-1] for c in good if c.delta_bic > best.delta_bic - TIE_BIC)
            point = _discriminating_point(best.cal, good[1].cal, meas, by_name, forward)
        selected.append(best.effects[-1])
        current, current_cv = best.cal, best.cv
        # backward check: drop an earlier effect that the new set no longer needs
        for name in list(selected[:-1]):
            without = [by_name[n] for n in selected if n != name]
            cand = _refit(meas, without, current, current_cv, folds, forward=forward)
            if -cand.delta_bic < threshold:  # removing it costs less than the bar
                selected.remove(name)
                current = cand.cal
                current_cv = grouped_cv(meas, without, cand.cal, folds, forward)
        comp = compare(meas, current)
        key = "+".join(selected)
        calibrations[key], comparisons[key] = current, comp
        ladder.append(_ladder_entry(selected, comp))

    final_comp = compare(meas, current)
    where_final = where(meas, final_comp.standardized, alpha=ALPHA / 10)
    if not selected:
        verdict = "adequate" if base_comp.consistent else "unexplained"
    elif tied:
        verdict = "ambiguous"
    elif final_comp.consistent and not where_final:
        verdict = "explained"
    else:
        verdict = "incomplete"
    return Diagnosis(verdict, tuple(selected), ranking, where_base, ladder, float(threshold), iota, smallest, tied,
                     point, steps, meas.noise_source, meas.note, meas, calibrations, comparisons, where_final)
