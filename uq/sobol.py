"""Sobol sensitivity indices with SALib, on a model, a surrogate or a plain callable.

One call for all three (``sobol_indices``): Saltelli's cross-sampling (SALib's scrambled Sobol
sequence) in the unit cube, mapped through the space's distributions, evaluated in one batch,
analysed per output with SALib's estimators and bootstrap confidence intervals. With a
surrogate that can draw from its predictive distribution (GP posterior samples, ensemble
members), ``surrogate_draws`` repeats the analysis per draw: the spread of the indices that
the surrogate's own uncertainty allows.

The Ishigami function with 1024 base points (5120 evaluations) against its analytic indices:

>>> from uq.space import ParameterSpace
>>> box = ParameterSpace.uniform({f"x{i}": (-np.pi, np.pi) for i in (1, 2, 3)})
>>> result = sobol_indices(ishigami, box, n=1024, seed=0, n_resamples=20)
>>> S1, ST = ishigami_indices()
>>> np.round(ST, 3).tolist(), np.round(result.ST[0], 2).tolist()
([0.558, 0.442, 0.244], [0.56, 0.44, 0.24])
>>> bool(np.abs(result.S1[0] - S1).max() < 0.02 and np.abs(result.ST[0] - ST).max() < 0.01)
True
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from SALib.analyze import sobol as sobol_analyze
from SALib.sample import sobol as sobol_sample

from physics.numerics.checks import InputError
from uq.protocols import SamplingSurrogate, as_batch_function


@dataclass(frozen=True)
class SobolResult:
    """First-order and total indices, per output.

    Attributes
    ----------
    names : list of str
        Input names (the space's varying parameters), length d.
    outputs : list of str
        Output names, length k.
    S1, ST, S1_conf, ST_conf : ndarray (k, d)
        Indices and the half-widths of their bootstrap confidence intervals.
    S2 : ndarray (k, d, d) or None
        Second-order indices, when asked for.
    n_base : int
        Base sample size N; the model saw ``n_evaluations`` = N (d + 2) points (N (2d + 2) with S2).
    spread_S1, spread_ST : ndarray (draws, k, d) or None
        Indices recomputed for each surrogate draw.
    """

    names: list[str]
    outputs: list[str]
    S1: np.ndarray
    ST: np.ndarray
    S1_conf: np.ndarray
    ST_conf: np.ndarray
    n_base: int
    n_evaluations: int
    S2: np.ndarray | None = None
    spread_S1: np.ndarray | None = field(default=None, repr=False)
    spread_ST: np.ndarray | None = field(default=None, repr=False)

    def to_frame(self) -> pd.DataFrame:
        """One row per (output, input): S1, S1_conf, ST, ST_conf (and draw spreads when present)."""
        rows = []
        for i, out in enumerate(self.outputs):
            for j, name in enumerate(self.names):
                row = {"output": out, "input": name, "S1": self.S1[i, j], "S1_conf": self.S1_conf[i, j],
                       "ST": self.ST[i, j], "ST_conf": self.ST_conf[i, j]}
                if self.spread_ST is not None:
                    row["ST_draw_std"] = float(np.std(self.spread_ST[:, i, j]))
                    row["S1_draw_std"] = float(np.std(self.spread_S1[:, i, j]))
                rows.append(row)
        return pd.DataFrame(rows)


def _unit_problem(space) -> dict:
    return {"num_vars": space.dim, "names": list(space.varying), "bounds": [[0.0, 1.0]] * space.dim}


def bootstrap_seed(seed: int) -> int:
    """A non-zero seed for SALib's bootstrap: SALib takes ``seed=0`` as "no seed" (``if seed:``),
    which made the confidence intervals of the default ``seed=0`` differ from run to run."""
    return int(np.random.SeedSequence(seed).generate_state(1)[0]) or 1


def _analyse(problem: dict, Y: np.ndarray, second_order: bool, n_resamples: int, conf_level: float, seed: int):
    S1, ST, S1c, STc, S2 = [], [], [], [], []
    for column in Y.T:
        res = sobol_analyze.analyze(problem, column, calc_second_order=second_order,
                                    num_resamples=n_resamples, conf_level=conf_level, seed=bootstrap_seed(seed))
        S1.append(res["S1"]), ST.append(res["ST"]), S1c.append(res["S1_conf"]), STc.append(res["ST_conf"])
        if second_order:
            S2.append(res["S2"])
    return (np.array(S1), np.array(ST), np.array(S1c), np.array(STc), np.array(S2) if second_order else None)


MIN_BASE = 16  # below 16 base points the Saltelli estimators scatter by more than the indices' range [0, 1]
# indices may leave [0, 1] by estimator noise; by more than this and their CI half-width, n is too small
PLAUSIBLE_MARGIN = 0.05


def base_size(n) -> int:
    """``n`` as a whole power of two of at least :data:`MIN_BASE` (64.0 is taken as 64), else ValueError."""
    if isinstance(n, bool) or not isinstance(n, (int, np.integer, float, np.floating)) or not np.isfinite(n) \
            or float(n) != int(n):
        raise InputError(f"n = {n!r}: the base sample size must be a whole number, a power of two")
    n = int(n)
    if n < MIN_BASE or n & (n - 1):
        raise InputError(f"n = {n}: the base sample size must be a power of two (Sobol balance) of at least "
                         f"{MIN_BASE}; 1024 or more for indices to a few hundredths")
    return n


def _warn_unconverged(S1, ST, S1c, STc, n: int, inputs, outputs) -> None:
    """Warn when indices leave [0, 1] by more than their confidence half-width and a margin: too small an ``n``."""
    low = np.minimum(S1 + S1c, ST + STc) < -PLAUSIBLE_MARGIN
    high = np.maximum(S1 - S1c, ST - STc) > 1.0 + PLAUSIBLE_MARGIN
    wide = np.maximum(S1c, STc) > 0.5
    bad = low | high | wide
    if bad.any():
        k, j = (int(i) for i in np.argwhere(bad)[0])
        warnings.warn(f"Sobol indices not converged with n = {n}: for input {inputs[j]!r} of output "
                      f"{outputs[k]!r}, S1 = {S1[k, j]:.3g} +- {S1c[k, j]:.2g}, ST = {ST[k, j]:.3g} +- "
                      f"{STc[k, j]:.2g} (indices lie in [0, 1]); increase n", UserWarning, stacklevel=3)


def sobol_indices(
    model,
    space,
    n: int = 8192,
    seed: int = 0,
    outputs: list[str] | None = None,
    second_order: bool = False,
    n_resamples: int = 200,
    conf_level: float = 0.95,
    surrogate_draws: int = 0,
) -> SobolResult:
    """Sobol indices of ``model`` over ``space``.

    Parameters
    ----------
    model
        A :class:`uq.protocols.Model` (``evaluate(DataFrame) -> DataFrame``: a physics model, or a
        fitted surrogate, whose ``evaluate`` is its predictive mean), or a callable
        ``f(X (n, d)) -> (n,) or (n, k)`` on the space's columns in order.
    space : uq.space.ParameterSpace
    n : int
        Base sample size N, a power of two (Sobol sequence balance).
    outputs : list of str, optional
        Output columns to analyse (default: all numeric outputs of a model; all of a callable).
    second_order : bool
        Also compute S2 (costs N d more evaluations).
    n_resamples, conf_level
        Bootstrap of SALib's confidence intervals.
    surrogate_draws : int
        With a :class:`uq.protocols.SamplingSurrogate` (``sample_predictions(X, n_draws, seed)``),
        recompute the indices for that many draws of its predictive distribution (``spread_S1``,
        ``spread_ST``).
    """
    n = base_size(n)
    problem = _unit_problem(space)
    U = sobol_sample.sample(problem, n, calc_second_order=second_order, scramble=True, seed=seed)
    X = space.from_unit(U)
    evaluate, names = as_batch_function(model, space, outputs)
    Y = evaluate(X)
    S1, ST, S1c, STc, S2 = _analyse(problem, Y, second_order, n_resamples, conf_level, seed)
    _warn_unconverged(S1, ST, S1c, STc, n, list(space.varying), names)
    spread_S1 = spread_ST = None
    if surrogate_draws:
        if not isinstance(model, SamplingSurrogate):
            raise InputError("surrogate_draws needs a fitted surrogate with sample_predictions(X, n_draws, seed)")
        draws = np.asarray(model.sample_predictions(X, surrogate_draws, seed=seed))  # (draws, n, k_all)
        columns = list(model.output_names_)
        pick = [columns.index(o) for o in names]
        spreads = [_analyse(problem, d[:, pick], False, 2, conf_level, seed)[:2] for d in draws]
        spread_S1 = np.array([s[0] for s in spreads])
        spread_ST = np.array([s[1] for s in spreads])
    return SobolResult(names=list(space.varying), outputs=names, S1=S1, ST=ST, S1_conf=S1c, ST_conf=STc,
                       n_base=n, n_evaluations=len(U), S2=S2, spread_S1=spread_S1, spread_ST=spread_ST)


def convergence(model, space, sizes: list[int], seed: int = 0, outputs: list[str] | None = None) -> pd.DataFrame:
    """Indices against the base sample size: one row per (N, output, input), with the evaluations used."""
    frames = []
    for n in sizes:
        result = sobol_indices(model, space, n=n, seed=seed, outputs=outputs, n_resamples=100)
        frame = result.to_frame()
        frame.insert(0, "n_evaluations", result.n_evaluations)
        frame.insert(0, "n_base", n)
        frames.append(frame)
    return pd.concat(frames, ignore_index=True)


def ishigami(X: np.ndarray, a: float = 7.0, b: float = 0.1) -> np.ndarray:
    """Ishigami function on (n, 3) points in [-pi, pi]^3."""
    X = np.asarray(X, dtype=float)
    return np.sin(X[:, 0]) + a * np.sin(X[:, 1]) ** 2 + b * X[:, 2] ** 4 * np.sin(X[:, 0])


def ishigami_indices(a: float = 7.0, b: float = 0.1) -> tuple[np.ndarray, np.ndarray]:
    """Analytic (S1, ST) of the Ishigami function (Homma & Saltelli 1996)."""
    V1 = 0.5 * (1 + b * np.pi**4 / 5) ** 2
    V2 = a**2 / 8
    V13 = 8 * b**2 * np.pi**8 / 225
    V = V1 + V2 + V13
    return np.array([V1, V2, 0.0]) / V, np.array([V1 + V13, V2, V13]) / V
