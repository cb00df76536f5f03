"""Accuracy and calibration of a surrogate on held-out data, and cross-validation.

Metrics per output (:func:`validate`):

- ``q2`` = 1 - sum (y - mu)^2 / sum (y - mean y)^2 on held-out points, original units;
- ``q2_latent``: the same in the surrogate's transformed space (Q^2 of ln C for a log output);
- ``rmse``, ``max_abs_error`` (original units) and ``max_rel_error``;
- ``coverage_68``, ``coverage_95``: share of points inside the central 68.27 % / 95 % predictive
  intervals the surrogate states. A :class:`surrogates.base.Surrogate` states them in its latent
  space as ``m +- multiplier * s`` (``exp`` of it for a log output), the multiplier from its
  :meth:`~surrogates.base.Surrogate.interval_multipliers` (the Gaussian's 1.0 / 1.96, or a GP's
  leave-one-out calibrated ones); for any other object with ``predict(X, return_std=True)``
  mean +- z std is used;
- ``coverage_68_gaussian``, ``coverage_95_gaussian``: the same for the plain Gaussian intervals
  ``m +- 1.0 s`` and ``m +- 1.96 s`` (equal to the above unless the surrogate calibrates).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats
from sklearn.base import clone
from sklearn.model_selection import KFold, LeaveOneOut

from physics.numerics.checks import InputError
from surrogates.base import Surrogate

LEVELS = (0.6827, 0.95)


def q2(y_true: np.ndarray, y_pred: np.ndarray) -> np.ndarray:
    """Predictivity coefficient per column: 1 - SSE / SST (arrays (n,) or (n, k))."""
    y_true, y_pred = np.asarray(y_true, dtype=float), np.asarray(y_pred, dtype=float)
    sse = np.sum((y_true - y_pred) ** 2, axis=0)
    sst = np.sum((y_true - y_true.mean(axis=0)) ** 2, axis=0)
    return 1.0 - sse / sst


def rmse(y_true: np.ndarray, y_pred: np.ndarray) -> np.ndarray:
    """Root-mean-square error per column."""
    return np.sqrt(np.mean((np.asarray(y_true, float) - np.asarray(y_pred, float)) ** 2, axis=0))


def coverage(z: np.ndarray, level: float, multipliers=None) -> np.ndarray:
    """Share of standardised residuals ``z = (y - mu) / sigma`` inside the central ``level`` interval,
    ``|z| <= multiplier``: the Gaussian's ``z_{(1 + level) / 2}`` unless ``multipliers`` (one per
    column of ``z``) are given."""
    half = stats.norm.ppf(0.5 + 0.5 * level) if multipliers is None else np.asarray(multipliers, float)
    return np.mean(np.abs(np.asarray(z, float)) <= half, axis=0)


def calibration_curve(z: np.ndarray, levels: np.ndarray | None = None, multipliers=None) -> pd.DataFrame:
    """Observed against nominal coverage of central intervals (data of a calibration plot).

    Parameters
    ----------
    z : ndarray (n,) or (n, k)
        Standardised residuals.
    levels : ndarray, optional
        Nominal levels in (0, 1); default 0.05, 0.10, ..., 0.95 and 0.99.
    multipliers : callable, optional
        ``level -> (k,)`` half-widths in stds (a surrogate's ``interval_multipliers``); default
        the Gaussian's.

    Returns
    -------
    DataFrame, index ``nominal``, one column of observed coverage per output column of ``z``.
    """
    levels = np.append(np.arange(0.05, 0.951, 0.05), 0.99) if levels is None else np.asarray(levels, float)
    z = np.asarray(z, float).reshape(len(z), -1)
    observed = np.array([coverage(z, level, None if multipliers is None else multipliers(level)) for level in levels])
    return pd.DataFrame(observed, index=pd.Index(levels, name="nominal"))


def interval(surrogate, X: pd.DataFrame, level: float = 0.95) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(lower, upper) bounds of the central ``level`` predictive interval at ``X``, original units.

    For a :class:`Surrogate`, ``m +- multiplier * s`` in its latent space with the surrogate's
    :meth:`~surrogates.base.Surrogate.interval_multipliers` (``exp`` of the latent bounds for a
    log output); mean +- z std for any other object with ``predict(X, return_std=True)``."""
    half = stats.norm.ppf(0.5 + 0.5 * level)
    if isinstance(surrogate, Surrogate):
        m, s = surrogate.predict_latent(X)
        half = surrogate.interval_multipliers(level)
        lower, upper = m - half * s, m + half * s
        for name in lower.columns:
            if surrogate.transforms_[name] == "log":
                lower[name], upper[name] = np.exp(lower[name]), np.exp(upper[name])
        return lower, upper
    mean, std = surrogate.predict(X, return_std=True)
    return mean - half * std, mean + half * std


@dataclass(frozen=True)
class ValidationResult:
    """Metrics of a surrogate on held-out data.

    Attributes
    ----------
    metrics : DataFrame, one row per output: q2, q2_latent, rmse, max_abs_error, max_rel_error,
        coverage_68, coverage_95 (of the surrogate's intervals), coverage_68_gaussian,
        coverage_95_gaussian (of the plain Gaussian ones), n
    calibration : DataFrame, :func:`calibration_curve` with the output names as columns
    z : DataFrame (n, k), standardised residuals in the latent space
    """

    metrics: pd.DataFrame
    calibration: pd.DataFrame
    z: pd.DataFrame

    def to_frame(self) -> pd.DataFrame:
        return self.metrics

    def to_dict(self) -> dict:
        """``{output: {metric: value}}`` (what ``metadata.json`` stores)."""
        return {name: {k: float(v) for k, v in row.items()} for name, row in self.metrics.iterrows()}


def validate(surrogate, X: pd.DataFrame, y: pd.DataFrame) -> ValidationResult:
    """Compare ``surrogate`` predictions at ``X`` with the true outputs ``y`` (DataFrames)."""
    y = y.to_frame() if isinstance(y, pd.Series) else y
    names = list(getattr(surrogate, "output_names_", y.columns))
    missing = [c for c in names if c not in y.columns]
    if missing:
        raise InputError(f"the validation data lack the outputs {missing}; they have {list(y.columns)}")
    y = y[names]
    truth = y.to_numpy(dtype=float)
    if not np.all(np.isfinite(truth)):
        row, col = np.argwhere(~np.isfinite(truth))[0]
        raise InputError(f"validation output {names[col]!r} is {truth[row, col]} at row {y.index[row]!r}")
    mean = surrogate.predict(X)[names].to_numpy()
    if isinstance(surrogate, Surrogate):  # a Gaussian in its latent space
        m, sd = surrogate.predict_latent(X)
        latent, latent_mean = _latent_truth(y, names, surrogate.transforms_), m[names].to_numpy()
        z = (latent - latent_mean) / sd[names].to_numpy()
        order = [surrogate.output_names_.index(c) for c in names]

        def multipliers(level):
            return surrogate.interval_multipliers(level)[order]

    else:
        _, sd = surrogate.predict(X, return_std=True)
        latent, latent_mean = truth, mean
        z = (truth - mean) / sd[names].to_numpy()
        multipliers = None
    return _result(names, truth, mean, latent, latent_mean, z, y.index, multipliers)


def cross_validate(surrogate, X: pd.DataFrame, y: pd.DataFrame, cv: int | str = 5, seed=None, space=None):
    """k-fold (``cv`` an int) or leave-one-out (``cv="loo"``) validation of an unfitted surrogate.

    Each fold fits a clone of ``surrogate`` on the other folds; the out-of-fold predictions are
    scored together with :func:`validate`'s metrics. ``seed`` (int, Generator or None) shuffles
    the k folds. The coverages are those of the Gaussian intervals (each fold's model would
    calibrate its own, so one set of multipliers does not hold for the pooled residuals).

    Returns
    -------
    ValidationResult over all points (each predicted by the model that did not see it).
    """
    y = y.to_frame() if isinstance(y, pd.Series) else y
    if cv == "loo":
        splitter = LeaveOneOut()
    elif isinstance(cv, (int, np.integer)) and not isinstance(cv, bool) and 2 <= cv <= len(X):
        state = int(np.random.default_rng(seed).integers(2**31 - 1))
        splitter = KFold(n_splits=int(cv), shuffle=True, random_state=state)
    else:
        raise InputError(f"cv = {cv!r}: give a number of folds in [2, {len(X)}] or 'loo'")
    X, y = X.reset_index(drop=True), y.reset_index(drop=True)
    results = []
    for train, test in splitter.split(X):
        model = clone(surrogate).fit(X.iloc[train], y.iloc[train], space=space)
        results.append((test, model, validate(model, X.iloc[test], y.iloc[test])))
    # pool the out-of-fold predictions (index order restored)
    mean = pd.concat([model.predict(X.iloc[test]) for test, model, _ in results]).sort_index()
    latent = pd.concat([model.predict_latent(X.iloc[test])[0] for test, model, _ in results]).sort_index()
    z = pd.concat([res.z for _, _, res in results]).sort_index()
    names = list(mean.columns)
    latent_true = _latent_truth(y, names, results[0][1].transforms_)
    return _result(names, y[names].to_numpy(float), mean.to_numpy(), latent_true, latent.to_numpy(), z.to_numpy(),
                   y.index)


def _result(names, truth, mean, latent_true, latent_mean, z, index, multipliers=None) -> ValidationResult:
    """Assemble the metrics table from truth and predictions (arrays (n, k)); ``multipliers``:
    ``level -> (k,)`` interval half-widths in stds (None: the Gaussian's)."""

    def gaussian(level):  # no multipliers of its own: the Gaussian's
        return None

    stated = gaussian if multipliers is None else multipliers
    error = np.abs(truth - mean)
    metrics = pd.DataFrame(
        {
            "q2": q2(truth, mean),
            "q2_latent": q2(latent_true, latent_mean),
            "rmse": rmse(truth, mean),
            "max_abs_error": error.max(axis=0),
            "max_rel_error": (error / np.abs(truth).clip(np.finfo(float).tiny)).max(axis=0),
            "coverage_68": coverage(z, LEVELS[0], stated(LEVELS[0])),
            "coverage_95": coverage(z, LEVELS[1], stated(LEVELS[1])),
            "coverage_68_gaussian": coverage(z, LEVELS[0]),
            "coverage_95_gaussian": coverage(z, LEVELS[1]),
            "n": float(len(truth)),
        },
        index=pd.Index(names, name="output"),
    )
    calibration = calibration_curve(z, multipliers=multipliers)
    calibration.columns = names
    return ValidationResult(metrics, calibration, pd.DataFrame(z, columns=names, index=index))


def _latent_truth(y: pd.DataFrame, names, transforms) -> np.ndarray:
    return np.column_stack([np.log(y[c]) if transforms.get(c) == "log" else y[c] for c in names])
