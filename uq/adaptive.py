"""Adaptive design: a GP's training set grown in batches where its integrated variance falls most.

>>> settings = AdaptiveSettings(target_q2=0.999, batch=8, budget=200)
>>> result = adaptive_design(model, space, settings, seed=0)  # doctest: +SKIP
>>> result.inputs, result.outputs, result.history      # doctest: +SKIP

The loop (:func:`adaptive_design`):

1. an initial design of ``n_initial`` points is run (scrambled Sobol by default, ``sampler``), or the
   ``initial`` points and outputs of an earlier run are taken (an interrupted design goes on from
   its last batch);
2. a :class:`surrogates.GPSurrogate` is fitted to the outputs learnt (all of them in one batch);
3. its leave-one-out Q2 is computed in closed form from ``K^-1`` (:func:`uq.adaptive_imse.loo_residuals`,
   hyper-parameters of the full fit; residuals taken back to the outputs' units): the estimate
   of the generalisation error. The run stops when the smallest over the outputs reaches
   ``target_q2``, or when ``budget`` runs are spent;
4. otherwise the next ``batch`` points are chosen greedily among random candidates in the box
   (half of them on its faces, :func:`candidate_points`), each maximising the fall of the
   integrated posterior variance over a fixed Sobol set of integration points (each output's
   variance in its own units over its spread, :func:`output_weights`), the hyper-parameters held
   over the batch and the variance updated in closed form (:class:`uq.adaptive_imse.VariancePlan`;
   with ``criterion="loo-imse"`` each integration point's variance is first multiplied by the
   leave-one-out error field of :mod:`uq.adaptive_loo`);
   the batch is run (in this process or on a Dask scheduler, :func:`uq.datasets.evaluate`) and
   the loop returns to 2.

The history has one row per fit: ``runs``, the leave-one-out Q2 per output (``q2_loo_<name>``)
and its minimum ``q2_loo``, with a held-out ``test`` set the true Q2 (``q2_test_<name>``,
``q2_test``), the integrated variance ``imse`` (the criterion, summed over the outputs: with the
default weighting the GP's own estimate of ``sum (1 - Q2)``) and the seconds spent in the GP fit,
the design of the next batch and the model.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import pandas as pd
from tqdm.auto import tqdm

from physics.numerics.checks import InputError
from physics.numerics.sampling import unit_sample
from surrogates import GPSurrogate
from surrogates.validation import q2
from uq.adaptive_imse import VariancePlan, kernel_of, loo_residuals
from uq.adaptive_loo import error_field, loo_z2
from uq.datasets import Dataset, evaluate
from uq.protocols import require_model
from uq.space import ParameterSpace

SAMPLER = "adaptive-imse"
INITIAL_SAMPLERS = ("sobol", "lhs", "random")  # of physics.numerics.sampling.unit_sample
N_INTEGRATION = 1024  # scrambled Sobol integration points: the IMSE is their mean (a QMC estimate of the integral)
WEIGHTINGS = ("output", "latent")
CRITERIA = ("imse", "loo-imse")  # the integrated variance as it is, or recalibrated by uq.adaptive_loo's error field
CANDIDATES_PER_DIM = 256  # random candidates per input (at least 1024) drawn afresh for each batch
KERNELS = ("matern", "rbf")  # of surrogates.GPSurrogate


@dataclass(frozen=True)
class AdaptiveResult:
    """An adaptive design: its points, the model's outputs there, the history and the last GP.

    ``stopped`` is ``"target"`` (the estimated Q2 reached ``target_q2``) or ``"budget"``.
    """

    inputs: pd.DataFrame
    outputs: pd.DataFrame
    history: pd.DataFrame
    surrogate: GPSurrogate
    settings: dict
    stopped: str | None = None

    def dataset(self, model_description: dict | None = None, code_version: str | None = None) -> Dataset:
        """The points and outputs as a :class:`uq.datasets.Dataset`, the settings and history in its metadata."""
        meta = {"space": self.settings["space"], "model": model_description or {}, "n": len(self.inputs),
                "sampler": SAMPLER, "seed": self.settings["seed"], "chunk_size": self.settings["chunk_size"],
                "adaptive": {**{k: v for k, v in self.settings.items() if k not in ("space", "seed", "chunk_size")},
                             "stopped": self.stopped, "history": self.history.to_dict(orient="list")}}
        if code_version is not None:
            meta["code_version"] = code_version
        return Dataset(self.inputs, self.outputs, meta)


def positive_int(name: str, value) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise InputError(f"{name} = {value!r} must be a positive integer")
    return int(value)


@dataclass(frozen=True, kw_only=True)
class AcquisitionSettings:
    """Where the next batch goes: the criterion each candidate is scored by, and its quadrature.

    Attributes
    ----------
    criterion : {"imse", "loo-imse"}
        ``"imse"``: the integrated posterior variance; ``"loo-imse"``: each integration point's
        variance times the leave-one-out error field ``c(u)`` (:mod:`uq.adaptive_loo`: where the
        GP's leave-one-out errors exceed its variance, the batch goes there). The history's
        ``imse`` is then the recalibrated one.
    weighting : {"output", "latent"}
        ``"output"``: integrate each output's predictive variance in its own units over its
        variance in the box (:func:`output_weights`), so that the criterion is the expected
        ``sum (1 - Q2)`` the stopping rule watches; ``"latent"``: the GP's standardised
        variance as it is (the two agree for an output without a log transform).
    n_integration : int
        Integration points (a fixed scrambled Sobol set), >= 1.
    n_candidates : int, optional
        Random candidates drawn for each batch, >= 1 (default ``max(1024, 256 d)``).
    """

    criterion: str = "imse"
    weighting: str = "output"
    n_integration: int = N_INTEGRATION
    n_candidates: int | None = None

    def __post_init__(self) -> None:
        if self.criterion not in CRITERIA:
            raise InputError(f"criterion = {self.criterion!r}; choose one of {CRITERIA}")
        if self.weighting not in WEIGHTINGS:
            raise InputError(f"weighting = {self.weighting!r}; choose one of {WEIGHTINGS}")
        positive_int("n_integration", self.n_integration)
        if self.n_candidates is not None:
            positive_int("n_candidates", self.n_candidates)


@dataclass(frozen=True, kw_only=True)
class AdaptiveSettings:
    """The options of :func:`adaptive_design`: when it stops, how it grows, its GP and its acquisition.

    Attributes
    ----------
    target_q2 : float
        Stop when the smallest leave-one-out Q2 over the learnt outputs reaches it (> 0; at most 1
        to stop before the budget, above 1: never, run the whole budget) in ``patience`` fits in a row.
    batch : int
        Points per batch, >= 1 (the last one may be smaller, to end on the budget).
    budget : int
        Most model runs, the initial design included, >= 1.
    n_initial : int, optional
        Points of the initial design, 3 to ``budget`` (default ``max(4, 2 d)``, at most the budget).
    patience : int
        Fits in a row whose estimate must reach the target, >= 1 (default 2: the leave-one-out Q2
        of a few points in a rough response can pass a target by luck, e.g. 8 cage FE runs in 4-D
        estimated 0.999 where the held-out Q2 was 0.984; one batch more guards against it).
    sampler : {"sobol", "lhs", "random"}
        Sampler of the initial design (:func:`physics.numerics.sampling.unit_sample`; default
        scrambled Sobol). Not used where the design goes on from ``initial`` points.
    kernel : {"matern", "rbf"}
        The GP's kernel (:class:`surrogates.GPSurrogate`): Matern of smoothness ``nu``, or the
        squared exponential.
    nu : float, optional
        The Matern smoothness (default the GP's own 7/2).
    n_restarts : int
        L-BFGS restarts of the GP's hyper-parameter fit, >= 0.
    chunk_size : int
        Points per chunk when a batch runs (:func:`uq.datasets.evaluate`), >= 1.
    acquisition : AcquisitionSettings
        The criterion the next batch maximises and its integration points and candidates.
    """

    target_q2: float = 0.999
    batch: int = 8
    budget: int = 200
    n_initial: int | None = None
    patience: int = 2
    sampler: str = "sobol"
    kernel: str = "matern"
    nu: float | None = None
    n_restarts: int = 2
    chunk_size: int = 1000
    acquisition: AcquisitionSettings = AcquisitionSettings()

    def __post_init__(self) -> None:
        positive_int("budget", self.budget)
        positive_int("batch", self.batch)
        if self.n_initial is not None and not 3 <= positive_int("n_initial", self.n_initial) <= self.budget:
            raise InputError(f"n_initial = {self.n_initial} must be between 3 (a GP needs three points) and "
                             f"budget = {self.budget}")
        if isinstance(self.target_q2, bool) or not isinstance(self.target_q2, (int, float, np.number)) \
                or not float(self.target_q2) > 0.0:
            raise InputError(f"target_q2 = {self.target_q2!r} must be positive (at most 1 to stop before the budget)")
        positive_int("patience", self.patience)
        if self.sampler not in INITIAL_SAMPLERS:
            raise InputError(f"sampler = {self.sampler!r}; choose one of {INITIAL_SAMPLERS} for the initial design")
        if self.kernel not in KERNELS:
            raise InputError(f"kernel = {self.kernel!r}; choose one of {KERNELS}")
        if self.nu is not None and (isinstance(self.nu, bool) or not isinstance(self.nu, (int, float, np.number))
                                    or not float(self.nu) > 0.0):
            raise InputError(f"nu = {self.nu!r} must be a positive number (the Matern smoothness) or None")
        if isinstance(self.n_restarts, bool) or not isinstance(self.n_restarts, (int, np.integer)) \
                or self.n_restarts < 0:
            raise InputError(f"n_restarts = {self.n_restarts!r} must be an integer >= 0")
        positive_int("chunk_size", self.chunk_size)
        if not isinstance(self.acquisition, AcquisitionSettings):
            raise InputError(f"acquisition must be an AcquisitionSettings, got {type(self.acquisition).__name__}")


def adaptive_design(model, space: ParameterSpace, settings: AdaptiveSettings = AdaptiveSettings(), *, seed: int = 0,
                    outputs: list[str] | None = None, test=None, initial=None, scheduler=None, progress: bool = True,
                    on_batch=None) -> AdaptiveResult:
    """Grow a design batch by batch until the GP's leave-one-out Q2 reaches ``settings.target_q2`` (module docstring).

    Parameters
    ----------
    model
        ``evaluate(DataFrame) -> DataFrame`` or a callable ``f(X (n, d)) -> (n,) or (n, k)``, as
        :func:`uq.datasets.generate` takes.
    space : ParameterSpace
        Uniform or fixed parameters (the variance is integrated uniformly over the box).
    settings : AdaptiveSettings
        Target, batches, budget, initial design, GP and acquisition (:class:`AdaptiveSettings`).
    seed : int
        Seed of the initial design, the candidates, the integration points and the GP.
    outputs : list of str or callable, optional
        The outputs the GP learns and the stopping rule watches (default: all the model returns,
        but an ``iterations`` count), or ``f(names the model returns) -> names``; the dataset
        keeps every output.
    test : Dataset or (DataFrame, DataFrame), optional
        Held-out inputs and outputs: the history then holds the true Q2 after each fit.
    initial : Dataset or (DataFrame, DataFrame), optional
        Points already run and their outputs (an earlier design's dataset), in place of the initial
        Sobol design; they count towards the budget.
    scheduler
        Where the batches run (:func:`uq.datasets.evaluate`; None: in this process).
    progress : bool
        A tqdm bar over the runs, the estimated Q2 beside it.
    on_batch : callable, optional
        ``on_batch(result)`` after each fit with the :class:`AdaptiveResult` so far (the command
        line saves the dataset there, so an interrupted run keeps every finished batch).
    """
    require_model(model)
    check_space(space)
    if not isinstance(settings, AdaptiveSettings):
        raise InputError(f"settings must be an AdaptiveSettings, got {type(settings).__name__}")
    target_q2, patience = settings.target_q2, int(settings.patience)
    batch, budget = int(settings.batch), int(settings.budget)
    n_initial, sampler, chunk_size = settings.n_initial, settings.sampler, settings.chunk_size
    kernel, nu, n_restarts = settings.kernel, settings.nu, settings.n_restarts
    acquisition = settings.acquisition
    criterion, weighting = acquisition.criterion, acquisition.weighting
    n_integration, n_candidates = acquisition.n_integration, acquisition.n_candidates
    n_initial = positive_int("n_initial", n_initial if n_initial is not None else min(budget, max(4, 2 * space.dim)))
    if not 3 <= n_initial <= budget:
        raise InputError(f"n_initial = {n_initial} must be between 3 (a GP needs three points) and budget = {budget}")
    rng = np.random.default_rng(seed)
    U = unit_sample(int(n_integration), space.dim, "sobol", seed=rng)
    n_candidates = int(n_candidates or max(1024, CANDIDATES_PER_DIM * space.dim))
    X_test, y_test = split_test(test)
    record = {"space": space.to_dict(), "seed": seed, "chunk_size": int(chunk_size), "target_q2": float(target_q2),
                "batch": batch, "budget": budget, "n_initial": n_initial, "kernel": kernel,
                "n_restarts": int(n_restarts), "n_integration": int(n_integration), "n_candidates": n_candidates,
                "weighting": weighting, "patience": patience, "criterion": criterion,
                "initial_sampler": sampler if initial is None else "given"}

    start = time.perf_counter()
    if initial is None:
        inputs = space.from_unit(unit_sample(n_initial, space.dim, sampler, seed=rng))
        results = [evaluate(model, inputs, scheduler, chunk_size)]
    else:
        inputs, first = split_test(initial, "initial")
        inputs = space.check(inputs)  # the space's columns, within its bounds
        if not 3 <= len(inputs) <= budget:
            raise InputError(f"the initial design has {len(inputs)} points; give 3 to budget = {budget}")
        results = [first]
        record["n_initial"] = len(inputs)
    model_s, rows = time.perf_counter() - start, []
    names = list(outputs(list(results[0].columns)) if callable(outputs) else
                 outputs or [c for c in results[0].columns if c != "iterations"])
    missing = [c for c in names if c not in results[0].columns]
    if missing:
        raise InputError(f"the model has no outputs {missing}; it has {list(results[0].columns)}")
    gp_seed = int(rng.integers(2**31 - 1))
    with tqdm(total=budget, initial=len(inputs), unit="run", desc="adaptive design", disable=not progress) as bar:
        while True:
            y = pd.concat(results, ignore_index=True)
            start = time.perf_counter()
            gp = GPSurrogate(kernel=kernel, n_restarts_optimizer=n_restarts, random_state=gp_seed,
                             **({} if nu is None else {"nu": nu}))
            gp.fit(inputs, y[names], space=space)
            fit_s = time.perf_counter() - start
            row = {"runs": len(inputs), **scores(gp, inputs, y[names], "loo")}
            if X_test is not None:
                row.update(scores(gp, X_test, y_test[names], "test"))
            Z = gp_features(gp, inputs)
            estimates = [r["q2_loo"] for r in rows] + [row["q2_loo"]]
            reached = len(estimates) >= patience and min(estimates[len(estimates) - patience :]) >= target_q2
            done = reached or len(inputs) >= budget
            start = time.perf_counter()
            q = min(batch, budget - len(inputs))
            weights = output_weights(gp, space.from_unit(U)) if weighting == "output" else np.ones((len(names), len(U)))
            fitted = kernel_of(gp)
            if criterion == "loo-imse":
                weights = weights * error_field(fitted, Z, loo_z2(fitted, Z, latent(gp, y[names])), U)
            plan = VariancePlan(fitted, Z, U, candidate_points(rng, n_candidates, space.dim), weights)
            row["imse"] = float(plan.imse.sum())
            chosen = [] if done else plan.greedy(q)[0]
            row.update(fit_s=fit_s, design_s=time.perf_counter() - start, model_s=model_s)
            rows.append(row)
            result = AdaptiveResult(inputs, y, pd.DataFrame(rows), gp, record,
                                    ("target" if reached else "budget") if done else None)
            bar.set_postfix_str(f"Q2 LOO {row['q2_loo']:.5f}" + (f", test {row['q2_test']:.5f}" if X_test is not None
                                                                 else ""))
            if on_batch is not None:
                on_batch(result)
            if done:
                return result
            start = time.perf_counter()
            new = space.from_unit(plan.C[chosen])  # a uniform box: the GP's unit cube
            results.append(evaluate(model, new, scheduler, chunk_size))
            model_s = time.perf_counter() - start
            inputs = pd.concat([inputs, new], ignore_index=True)
            bar.update(len(new))


def candidate_points(rng: np.random.Generator, n: int, d: int, on_faces: float = 0.5) -> np.ndarray:
    """``n`` random candidates in the unit cube, a share ``on_faces`` of them on its faces.

    The IMSE's best next point often lies on a face or an edge of the box (the variance is
    largest there), where uniform candidates never fall: in each of those rows every
    coordinate is put on the face 0 or 1 with probability 1 / d."""
    u = rng.random((n, d))
    rows = rng.random(n) < on_faces
    snap = rows[:, None] & (rng.random((n, d)) < 1.0 / d)
    u[snap] = rng.integers(0, 2, int(snap.sum()))
    return u


def output_weights(gp: GPSurrogate, points: pd.DataFrame) -> np.ndarray:
    """Weights (k, m) that turn the GP's standardised variance at ``points`` into each output's
    variance in its own units over that output's variance across the points.

    A log output ``y = exp(m + s t)`` (latent mean ``m``, scale ``s``) has the predictive variance
    ``(s y)^2 var(t)`` to first order; an untransformed one ``s^2 var(t)``. Divided by the
    variance of the predicted output over the points, the integral is the expected ``1 - Q2``."""
    mean, _ = gp.predict_latent(points)
    weights = []
    for j, name in enumerate(gp.output_names_):
        y = np.exp(mean[name].to_numpy()) if gp.transforms_[name] == "log" else mean[name].to_numpy()
        slope = gp.y_scale_[j] * (y if gp.transforms_[name] == "log" else np.ones_like(y))
        weights.append(slope**2 / max(float(np.var(y)), 1e-300))
    return np.array(weights)


def scores(gp: GPSurrogate, X: pd.DataFrame, y: pd.DataFrame, kind: str) -> dict:
    """Q2 per output and its minimum: ``"loo"`` leave-one-out on the training data (closed form),
    ``"test"`` on held-out points."""
    if kind == "test":
        values = q2(y.to_numpy(dtype=float), gp.predict(X)[list(y.columns)].to_numpy())
    else:
        T = latent(gp, y)
        mu = (T - loo_residuals(kernel_of(gp), gp_features(gp, X), T)) * gp.y_scale_ + gp.y_mean_
        for j, name in enumerate(gp.output_names_):
            if gp.transforms_[name] == "log":
                mu[:, j] = np.exp(mu[:, j])
        values = q2(y.to_numpy(dtype=float), mu)
    per_output = {f"q2_{kind}_{name}": float(v) for name, v in zip(y.columns, values)}
    return {**per_output, f"q2_{kind}": float(np.min(values))}


def latent(gp: GPSurrogate, y: pd.DataFrame) -> np.ndarray:
    """The GP's standardised targets (n, k) of outputs ``y``."""
    T = np.column_stack([np.log(y[c]) if gp.transforms_[c] == "log" else y[c] for c in gp.output_names_])
    return (T - gp.y_mean_) / gp.y_scale_


def gp_features(gp: GPSurrogate, X: pd.DataFrame) -> np.ndarray:
    """Inputs on the GP's unit cube (its varying inputs scaled by its box)."""
    return (X[gp.features_].to_numpy(dtype=float) - gp.input_low_) / (gp.input_high_ - gp.input_low_)


def check_space(space: ParameterSpace) -> None:
    """Refuse a space that is not a uniform box (with at least one varying parameter)."""
    if not isinstance(space, ParameterSpace):
        raise InputError(f"space must be a ParameterSpace, got {type(space).__name__}")
    if space.dim < 1:
        raise InputError("the space has no varying parameter: nothing to design")
    bad = [f"{name} ({space[name].distribution})" for name in space.varying if space[name].distribution != "uniform"]
    if bad:
        raise InputError(f"an adaptive design integrates the variance uniformly over a box; the parameters {bad} "
                         "are not uniform: give them uniform bounds")


def split_test(data, what: str = "test") -> tuple[pd.DataFrame | None, pd.DataFrame | None]:
    """(inputs, outputs) of a set given as a Dataset or a pair of DataFrames (or None)."""
    if data is None:
        return None, None
    X, y = (data.inputs, data.outputs) if isinstance(data, Dataset) else data
    if len(X) != len(y) or len(X) < 2:
        raise InputError(f"the {what} set needs at least 2 rows and as many outputs as inputs; got {len(X)}, {len(y)}")
    return X.reset_index(drop=True), y.reset_index(drop=True)
