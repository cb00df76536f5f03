"""Rig runs over the rig's operating box, and the learning curves of the multi-fidelity acceptance.

The box (:func:`rig_space`) covers the paper's test conditions with the scatter of
:func:`uq.montecarlo.scatter_space` (temperature 29.5-100.5 degC, shaker force 1140-3360 N at
40 Hz, clearance +-3 %, cage stiffness +-7.5 %, record length 0.225-0.525 s), so one surrogate
serves the Sobol indices over the box and the Monte Carlo scatter at every condition.

The multi-fidelity acceptance (:func:`learning_curves`, :func:`matching_ratios`): per seed a
scrambled Sobol sequence of ``n_pool`` clean rig runs (the first ``n`` of it are the design of
size ``n``, nested); a fixed test set of random rig runs, the same for every seed. The rig-only
GP (:class:`surrogates.gp.GPSurrogate`) at ``n_H`` runs and each multi-fidelity variant at
``n_H'`` runs are scored by the held-out RMSE of ln K and ln C (the relative error). The smallest
``n_H'`` whose RMSE is at most the rig-only GP's for both K and C matches it; the ratio
``n_H / n_H'`` is the saving in rig runs. The low fidelity's own evaluations (one per training
run and per prediction point) are counted apart: they cost microseconds.
"""
from __future__ import annotations

import time
import warnings

import numpy as np
import pandas as pd

from physics.rig import Rig, with_one_step_count
from surrogates import GPSurrogate
from surrogates.multifidelity import MultiFidelitySurrogate
from uq.datasets import Dataset
from uq.montecarlo import OUTPUTS, SURROGATE_INPUTS, record_samples, rig_identify
from uq.space import Parameter, ParameterSpace

FREQUENCY_HZ = 40.0
RIG_SIZES = (16, 32, 64, 128)
MF_SIZES = (3, 4, 5, 6, 8, 10, 12, 16, 24, 32, 48, 64, 96, 128)
# name -> (low fidelity, method); None: the rig-only GP
VARIANTS = {
    "rig-only GP": None,
    "AR(1), harmonic balance": ("rig-harmonic-balance", "ar1"),
    "NARGP, harmonic balance": ("rig-harmonic-balance", "nargp"),
    "AR(1), support network": ("support-network", "ar1"),
    "NARGP, support network": ("support-network", "nargp"),
}


def rig_space(rig: Rig | None = None) -> ParameterSpace:
    """Uniform box of :data:`uq.montecarlo.SURROGATE_INPUTS` about the rig's nominal clearance and cage; the
    temperature and force boxes about the paper's test matrix, or a configuration file's own ``[ranges]``."""
    rig = rig or Rig()
    c, k = rig.support.sfd.c, rig.support.cage.K_sc
    (T_low, T_high), (F_low, F_high) = _configured(rig, "temperature_C", (29.5, 100.5)), \
        _configured(rig, "force_N", (1140.0, 3360.0))
    P = Parameter
    return ParameterSpace((
        P("temperature_C", "uniform", "degC", low=T_low, high=T_high),
        P("force_N", "uniform", "N", low=F_low, high=F_high),
        P("clearance_m", "uniform", "m", low=0.97 * c, high=1.03 * c),
        P("cage_stiffness_N_per_m", "uniform", "N/m", low=0.925 * k, high=1.075 * k),
        P("record_length_s", "uniform", "s", low=0.225, high=0.525),
    ))


def _configured(rig: Rig, name: str, default: tuple[float, float]) -> tuple[float, float]:
    """The range a configuration file set for ``name`` in its ``[ranges]``, else ``default``."""
    configuration = rig.support.configuration
    if configuration is None or f"ranges.{name}" in configuration.from_reference or not rig.support.sampling_ranges:
        return default
    return dict(rig.support.sampling_ranges)[name]


def fixed_step_rig(space: ParameterSpace, rig: Rig | None = None) -> Rig:
    """``rig`` with its integrator steps per sample fixed at the most any corner of ``space`` needs
    (:func:`physics.rig.step_counts`; the stiffest states lie at the corners: hot, high force, small
    clearance, soft cage), unless the rig fixes them already. A rig of its own choice takes each
    condition's count, an integer, so that K and C would jump where it steps (2 to 3 at this
    box's hot corners, ~2e-3 of their spread): a jump no smooth surrogate fits."""
    rig = rig or Rig()
    ranges = {p.name: (p.low, p.high) for p in space.parameters if p.name in ("temperature_C", "force_N",
                                                                             "clearance_m", "cage_stiffness_N_per_m")}
    corners = np.array(np.meshgrid(*ranges.values(), indexing="ij")).reshape(len(ranges), -1)
    conditions = dict(zip(ranges, corners), frequency_Hz=np.full(corners.shape[1], FREQUENCY_HZ))
    return with_one_step_count(rig, conditions)


def rig_runs(space: ParameterSpace, n: int, seed: int = 0, sampler: str = "sobol", rig: Rig | None = None,
             progress: bool = False) -> tuple[Dataset, float]:
    """``n`` clean rig runs (ideal sensors, time domain plus identification) over ``space``, one batch.

    The record length is taken to whole 256-sample blocks before the run (the input recorded is
    the length run). Returns the dataset (inputs :data:`SURROGATE_INPUTS`, outputs K and C) and
    the wall time of the runs [s].
    """
    (dataset,), wall = rig_batches(space, [(n, seed, sampler)], rig, progress)
    return dataset, wall


def rig_batches(space: ParameterSpace, designs, rig: Rig | None = None,
                progress: bool = False) -> tuple[list[Dataset], float]:
    """Several designs ``(n, seed, sampler)`` of :func:`rig_runs` simulated in one batch.

    The rig's time integration costs about the same per call up to a hundred or so conditions
    (a fixed number of time steps, each vectorised over the batch), so one call for all designs
    is cheaper than one each. Returns the datasets and the wall time of the one call [s].
    """
    rig = fixed_step_rig(space, rig)
    frames = []
    for n, seed, sampler in designs:
        with warnings.catch_warnings():  # scipy's Sobol balance note for n not a power of two
            warnings.simplefilter("ignore", UserWarning)
            X = space.sample(n, sampler=sampler, seed=seed)
        X["record_length_s"] = record_samples(X["record_length_s"], rig.sample_rate_Hz) / rig.sample_rate_Hz
        frames.append(X[list(SURROGATE_INPUTS)])
    X = pd.concat(frames, ignore_index=True)
    start = time.perf_counter()
    y = rig_identify(X.assign(frequency_Hz=FREQUENCY_HZ), rig, progress=progress)[list(OUTPUTS)]
    wall = time.perf_counter() - start
    out, first = [], 0
    for (n, seed, sampler), frame in zip(designs, frames):
        model = {"name": "rig chain (time domain + identification, ideal sensors)", "frequency_Hz": FREQUENCY_HZ}
        if rig.support.configuration is not None:  # the machine the runs describe
            model["config"] = {"configuration": rig.support.configuration.to_dict()}
        meta = {"space": space.to_dict(), "model": model,
                "n": n, "sampler": sampler, "seed": seed}
        out.append(Dataset(frame.reset_index(drop=True), y.iloc[first:first + n].reset_index(drop=True), meta))
        first += n
    return out, wall


def make(variant, seed: int = 0):
    """An unfitted surrogate of a :data:`VARIANTS` entry (a name or its value)."""
    spec = VARIANTS[variant] if isinstance(variant, str) else variant
    if spec is None:
        return GPSurrogate(random_state=seed)
    return MultiFidelitySurrogate(low_fidelity=spec[0], method=spec[1], random_state=seed)


def log_rmse(surrogate, test: Dataset) -> np.ndarray:
    """Held-out RMSE of ln y per output (a relative error), shape (k,)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        mean = surrogate.predict(test.inputs)[list(OUTPUTS)].to_numpy()
    return np.sqrt(np.mean(np.log(mean / test.outputs[list(OUTPUTS)].to_numpy()) ** 2, axis=0))


def _score(name: str, seed: int, pool: Dataset, n: int, test: Dataset, space: ParameterSpace) -> dict:
    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        model = make(name, seed).fit(pool.inputs.iloc[:n], pool.outputs.iloc[:n], space=space)
    fit_s = time.perf_counter() - start
    err = log_rmse(model, test)
    return {"seed": seed, "variant": name, "rig_runs": n, "rmse_lnK": err[0], "rmse_lnC": err[1], "fit_s": fit_s}


def learning_curves(pools: dict[int, Dataset], test: Dataset, space: ParameterSpace, variants=tuple(VARIANTS),
                    rig_sizes=RIG_SIZES, mf_sizes=MF_SIZES) -> pd.DataFrame:
    """Held-out RMSE of ln K and ln C per seed (``pools``: seed -> Sobol runs), variant and size.

    The rig-only GP runs at every ``rig_sizes``; a multi-fidelity variant runs up ``mf_sizes``
    (at most half the largest rig-only size) and stops at the first size that matches the
    rig-only GP at its largest size for both outputs: the sizes above cannot change the ratios.
    """
    rows = []
    for seed, pool in pools.items():
        reference = [_score("rig-only GP", seed, pool, n, test, space) for n in rig_sizes if n <= len(pool)]
        best = reference[-1]
        rows += reference
        for name in (v for v in variants if VARIANTS[v] is not None):
            for n in (s for s in mf_sizes if s <= min(len(pool), max(rig_sizes) // 2)):
                rows.append(_score(name, seed, pool, n, test, space))
                if rows[-1]["rmse_lnK"] <= best["rmse_lnK"] and rows[-1]["rmse_lnC"] <= best["rmse_lnC"]:
                    break
    return pd.DataFrame(rows)


def matching_ratios(curves: pd.DataFrame) -> pd.DataFrame:
    """Per seed, multi-fidelity variant and rig-only size n_H: the smallest n_H' that matches, and n_H / n_H'.

    Unmatched (NaN) where no tried size matched; ``ratio_below`` then bounds its ratio from above
    (n_H over the largest size tried)."""
    rows = []
    reference = curves[curves.variant == "rig-only GP"]
    for (seed, name), mf in curves[curves.variant != "rig-only GP"].groupby(["seed", "variant"], sort=False):
        for _, ref in reference[reference.seed == seed].iterrows():
            ok = mf[(mf.rmse_lnK <= ref.rmse_lnK) & (mf.rmse_lnC <= ref.rmse_lnC)]
            n_mf = int(ok.rig_runs.min()) if len(ok) else np.nan
            rows.append({"seed": seed, "variant": name, "rig_only_runs": int(ref.rig_runs),
                         "rig_only_rmse_lnK": ref.rmse_lnK, "rig_only_rmse_lnC": ref.rmse_lnC,
                         "mf_runs_to_match": n_mf, "ratio": ref.rig_runs / n_mf,
                         "ratio_below": ref.rig_runs / mf.rig_runs.max() if np.isnan(n_mf) else np.nan})
    return pd.DataFrame(rows)


def ratio_summary(ratios: pd.DataFrame) -> pd.DataFrame:
    """Mean, std, min and max over seeds of the ratio per variant and n_H (NaN: not matched)."""
    g = ratios.groupby(["variant", "rig_only_runs"], sort=False)
    return g.agg(seeds=("seed", "nunique"), mf_runs_median=("mf_runs_to_match", "median"),
                 ratio_mean=("ratio", "mean"), ratio_std=("ratio", "std"), ratio_min=("ratio", "min"),
                 ratio_max=("ratio", "max"), unmatched=("ratio", lambda r: int(r.isna().sum())),
                 ratio_below=("ratio_below", "max")).reset_index()


def acceptance(seeds=(0, 1, 2, 3, 4), n_pool: int = 128, n_test: int = 256, variants=tuple(VARIANTS),
               rig: Rig | None = None) -> dict[str, pd.DataFrame]:
    """The whole acceptance: rig runs, learning curves, ratios (tables ``curves``, ``ratios``,
    ``summary``, ``costs``)."""
    rig = rig or Rig()
    space = rig_space(rig)
    designs = [(n_test, 10_000, "random")] + [(n_pool, seed, "sobol") for seed in seeds]
    (test, *pools), wall = rig_batches(space, designs, rig)
    pools = dict(zip(seeds, pools))
    curves = learning_curves(pools, test, space, variants, mf_sizes=tuple(s for s in MF_SIZES if s <= n_pool))
    ratios = matching_ratios(curves)
    runs = n_test + n_pool * len(seeds)
    costs = pd.DataFrame([{"rig_runs": runs, "rig_wall_s": wall, "rig_s_per_run": wall / runs}])
    return {"curves": curves, "ratios": ratios, "summary": ratio_summary(ratios), "costs": costs}
