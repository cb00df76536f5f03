"""Sobol indices and Monte Carlo scatter of the rig-identified K and C through a multi-fidelity surrogate.

The rig's whole chain (time-domain simulation plus impedance identification) costs about 0.1-0.3 s
per run; a Sobol analysis over the rig's box or a Monte Carlo scatter at the paper's conditions
needs 10^4-10^5 evaluations. A :class:`surrogates.multifidelity.MultiFidelitySurrogate` trained on
``n_rig`` rig runs (a Sobol design over :func:`studies.multifidelity_runs.rig_space`) with a cheap
model evaluated directly (default the rig's first-harmonic balance, AR(1) co-kriging; the support
network with NARGP is the other choice) stands in for it:

- held-out check on ``n_test`` random rig runs, beside a rig-only GP on the same runs and the
  low fidelity alone (``holdout.csv``, ``holdout.png``);
- Sobol indices of K and C over the box (``indices.csv``, ``sobol.png``), through the
  multi-fidelity surrogate, the rig-only GP and the low fidelity alone;
- Monte Carlo scatter of the identified K and C at the paper's conditions
  (:func:`uq.montecarlo.surrogate_scatter`, ``n_mc`` samples per condition) against the whole
  chain at ``n_chain`` samples per condition (``scatter.csv``, ``scatter_clouds.png``);
- costs and the verdict (:mod:`studies.surrogate_costs`): whether the surrogate or the rig chain
  was used and why (``costs.csv``, the report's headline).

The training and test runs are written as datasets (``rig_runs.parquet``, ``rig_test_runs.parquet``)
that ``twinrig surrogate train --kind multifidelity`` and ``surrogate validate`` take.
"""
from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pandas as pd

from physics.numerics.checks import InputError
from physics.numerics.configuration import summary_of
from physics.numerics.files import atomic_write
from physics.rig import Rig
from studies import html_report
from studies.figures import figure, label, save
from studies.multifidelity_runs import FREQUENCY_HZ, rig_batches, rig_space
from studies.scatter import plot_clouds
from studies.sobol_support import plot_indices
from studies.surrogate_costs import verdict
from surrogates import GPSurrogate
from surrogates.multifidelity import LOW_FIDELITIES, MultiFidelitySurrogate
from surrogates.multifidelity import METHODS as FIDELITY_METHODS
from surrogates.validation import q2, validate
from uq.montecarlo import OUTPUTS, SEED_CONDITIONS, draw, scatter_space, surrogate_scatter, whole_chain_scatter
from uq.sobol import MIN_BASE, sobol_indices

NAMES = {"rig-harmonic-balance": "harmonic balance", "support-network": "support network"}
METHODS = {"ar1": "AR(1)", "nargp": "NARGP"}
TICKS = {"temperature_C": "T", "force_N": "F", "clearance_m": "c", "cage_stiffness_N_per_m": "K_sc",
         "record_length_s": "record"}


class LowFidelity:
    """The surrogate's low fidelity as a model (``evaluate``), for the Sobol indices of the cheap model alone."""

    def __init__(self, surrogate: MultiFidelitySurrogate):
        self.surrogate = surrogate

    def evaluate(self, points: pd.DataFrame) -> pd.DataFrame:
        return self.surrogate.low_fidelity_values(points)


def box_title(space) -> str:
    """The operating box in words: ``29.5-100.5 °C, 1140-3360 N, 40 Hz``."""
    (t0, t1), (f0, f1) = space["temperature_C"].bounds, space["force_N"].bounds
    return f"{t0:g}-{t1:g} °C, {f0:g}-{f1:g} N shaker force, {FREQUENCY_HZ:g} Hz"


def holdout_table(models: dict, low: pd.DataFrame, test) -> pd.DataFrame:
    """Per model and output: Q2, RMSE, relative RMSE and the 68 / 95 % coverage on the test runs."""
    rows = []
    truth = test.outputs[list(OUTPUTS)]
    for name, model in models.items():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            metrics = validate(model, test.inputs, truth).metrics
        for out, m in metrics.iterrows():
            rows.append({"model": name, "output": out, "q2": m.q2, "rmse": m.rmse,
                         "rel_rmse": m.rmse / float(truth[out].abs().mean()),
                         "coverage_68": m.coverage_68, "coverage_95": m.coverage_95})
    for out in OUTPUTS:
        err = np.sqrt(np.mean((low[out] - truth[out]) ** 2))
        rows.append({"model": "low fidelity alone", "output": out, "q2": float(q2(truth[out], low[out])),
                     "rmse": err, "rel_rmse": err / float(truth[out].abs().mean()),
                     "coverage_68": np.nan, "coverage_95": np.nan})
    return pd.DataFrame(rows)


def plot_holdout(test, predictions: dict, title: str):
    """|relative error| of each model at the held-out rig runs against the rig's K and C (log axis)."""
    fig, axes = figure(1, 2, figsize=(12, 4.4))
    for ax, out, scale in zip(axes, OUTPUTS, (1e-6, 1e-3)):
        truth = test.outputs[out].to_numpy()
        for (name, pred), marker in zip(predictions.items(), "os^"):
            err = np.abs(pred[out].to_numpy() / truth - 1.0)
            ax.scatter(truth * scale, np.maximum(err, 1e-9), s=14, marker=marker, alpha=0.8,
                       label=f"{name}: RMS {np.sqrt(np.mean(err**2)):.1e}")
        ax.set_yscale("log")
        ax.set_xlabel(label(out, scale, "rig-identified " + ("K" if out.startswith("stiff") else "C")))
        ax.set_ylabel("|prediction / rig - 1| (-)")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def scatter_table(chain, mc, same) -> pd.DataFrame:
    """Per condition and output: the whole chain's and the surrogate's mean and std, and their ratios."""
    c, m, s = chain.to_frame(), mc.to_frame(), same.to_frame()
    table = c[["condition", "temperature_C", "force_N", "frequency_Hz", "output", "mean", "std"]].rename(
        columns={"mean": "chain_mean", "std": "chain_std"})
    table["surrogate_mean"], table["surrogate_std"] = m["mean"].to_numpy(), m["std"].to_numpy()
    table["mean_ratio"] = table.surrogate_mean / table.chain_mean
    table["std_ratio"] = table.surrogate_std / table.chain_std
    table["same_samples_mean_ratio"] = s["mean"].to_numpy() / table.chain_mean
    table["same_samples_std_ratio"] = s["std"].to_numpy() / table.chain_std
    table["chain_std_rel_error"] = 1.0 / np.sqrt(2.0 * (chain.n - 1))  # of a std from n samples
    return table


@dataclass(frozen=True, kw_only=True)
class MultiFidelitySettings:
    """The study's budgets and its surrogate (:func:`run`).

    Attributes
    ----------
    n_rig : int
        Rig runs (a Sobol design) the surrogates are trained on, >= 3.
    n_test : int
        Random held-out rig runs of the check, >= 4.
    low_fidelity : str or callable
        The cheap model evaluated directly: ``"rig-harmonic-balance"`` (default), ``"support-network"``
        or a callable (:class:`surrogates.multifidelity.MultiFidelitySurrogate`).
    method : {"ar1", "nargp"}
        AR(1) co-kriging or NARGP.
    n_sobol : int
        Saltelli base sample size of the Sobol indices, a power of two >= 16 (:data:`uq.sobol.MIN_BASE`).
    n_mc : int
        Monte Carlo samples per condition through the surrogate, >= 5.
    n_chain : int
        Whole-chain rig runs per condition the scatter is checked against, >= 5, or 0 to leave the check out.
    """

    n_rig: int = 16
    n_test: int = 64
    low_fidelity: str = "rig-harmonic-balance"
    method: str = "ar1"
    n_sobol: int = 1024
    n_mc: int = 5000
    n_chain: int = 20

    def __post_init__(self) -> None:
        for name, least in (("n_rig", 3), ("n_test", 4), ("n_mc", 5)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < least:
                raise InputError(f"{name} = {value!r}: give a whole number of at least {least}")
        n_chain = self.n_chain
        if isinstance(n_chain, bool) or not isinstance(n_chain, (int, np.integer)) or (n_chain != 0 and n_chain < 5):
            raise InputError(f"n_chain = {n_chain!r}: give at least 5, or 0 to leave the whole-chain check out")
        n = self.n_sobol
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < MIN_BASE or n & (n - 1):
            raise InputError(f"n_sobol = {n!r}: give a power of two of at least {MIN_BASE}")
        if not callable(self.low_fidelity) and self.low_fidelity not in LOW_FIDELITIES:
            raise InputError(f"low_fidelity = {self.low_fidelity!r}; choose one of {sorted(LOW_FIDELITIES)} "
                             "or give a callable")
        if self.method not in FIDELITY_METHODS:
            raise InputError(f"method = {self.method!r}; choose one of {FIDELITY_METHODS}")


def run(output: str | Path, settings: MultiFidelitySettings = MultiFidelitySettings(), *, seed: int = 0,
        conditions: pd.DataFrame = SEED_CONDITIONS, rig: Rig | None = None, progress: bool = True) -> dict:
    """Run the study into the folder ``output``; returns its tables (``holdout``, ``indices``, ``scatter``,
    ``costs``, ``coefficients``). ``settings``: the budgets and the surrogate (:class:`MultiFidelitySettings`);
    ``conditions``: those of the Monte Carlo scatter (default the paper's)."""
    if not isinstance(settings, MultiFidelitySettings):
        raise InputError(f"settings must be a MultiFidelitySettings, got {type(settings).__name__}")
    n_rig, n_test, low_fidelity, method = settings.n_rig, settings.n_test, settings.low_fidelity, settings.method
    n_sobol, n_mc, n_chain = settings.n_sobol, settings.n_mc, settings.n_chain
    out = Path(output)
    out.mkdir(parents=True, exist_ok=True)
    rig = rig or Rig()
    space = rig_space(rig)
    (train, test), rig_s = rig_batches(space, [(n_rig, seed, "sobol"), (n_test, seed + 1, "random")], rig, progress)
    train.save(out / "rig_runs.parquet")
    test.save(out / "rig_test_runs.parquet")
    c_rig = rig_s / (n_rig + n_test)  # per run in this batch (the rig's cost per call barely grows with the batch)

    start = time.perf_counter()
    configuration = rig.support.configuration  # the low fidelity runs this machine's rig (None: the reference)
    mf = MultiFidelitySurrogate(low_fidelity=low_fidelity, method=method, random_state=seed,
                                rig_config=None if configuration is None else configuration.text)
    mf.fit(train.inputs, train.outputs, space=space)
    t_fit = time.perf_counter() - start
    gp = GPSurrogate(random_state=seed).fit(train.inputs, train.outputs, space=space)
    low_words = NAMES.get(low_fidelity, low_fidelity)
    mf_name = f"multi-fidelity ({METHODS.get(method, method)}, {low_words}; {n_rig} rig runs)"
    gp_name = f"rig-only GP ({n_rig} rig runs)"
    low_name = f"{low_words} alone"
    low_test = mf.low_fidelity_values(test.inputs)
    holdout = holdout_table({mf_name: mf, gp_name: gp}, low_test, test).replace({"low fidelity alone": low_name})

    probe = space.sample(2048, sampler="random", seed=seed + 6)
    start = time.perf_counter()
    mf.predict(probe, return_std=True)
    c_pred = (time.perf_counter() - start) / len(probe)  # mean and std, the low fidelity included
    through_mf = sobol_indices(mf, space, n=n_sobol, seed=seed, outputs=list(OUTPUTS), n_resamples=100)
    frames = []
    for name, model in ((mf_name, None), (gp_name, gp), (low_name, LowFidelity(mf))):
        result = through_mf if model is None else sobol_indices(model, space, n=n_sobol, seed=seed,
                                                                outputs=list(OUTPUTS), n_resamples=100)
        frames.append(result.to_frame().assign(method=name, rig_runs=0 if name == low_name else n_rig))
    indices = pd.concat(frames, ignore_index=True)

    sspace = scatter_space(rig.support.sfd.c, rig.support.cage.K_sc)
    mass, fs = rig.support.mass, rig.sample_rate_Hz
    mc = replace(surrogate_scatter(mf, draw(sspace, conditions, n_mc, seed=seed + 2), conditions, mass,
                                   fs, seed=seed + 3, model_evaluations=n_rig), method="multi-fidelity surrogate")
    scatter, chain, chain_s = mc.to_frame(), None, np.nan
    if n_chain:
        chain_inputs = draw(sspace, conditions, n_chain, seed=seed + 4)
        start = time.perf_counter()
        chain = whole_chain_scatter(chain_inputs, conditions, rig=rig, seed=seed + 5, progress=progress)
        chain_s = time.perf_counter() - start
        same = surrogate_scatter(mf, chain_inputs, conditions, mass, fs, seed=seed + 5, model_evaluations=n_rig)
        scatter = scatter_table(chain, mc, same)

    n_eval = through_mf.n_evaluations + n_mc * len(conditions)
    decision = verdict("rig chain", n_eval, c_rig, n_rig, t_fit, c_pred)
    costs = pd.DataFrame([{**decision.to_dict(), "rig_runs_test": n_test, "whole_chain_runs": n_chain * len(conditions),
                           "whole_chain_s_per_run": chain_s / max(n_chain * len(conditions), 1),
                           "low_fidelity": low_fidelity, "method": method}])
    tables = {"holdout": holdout, "indices": indices, "scatter": scatter, "costs": costs,
              "coefficients": pd.DataFrame(mf.coefficients_).T.rename_axis("output").reset_index()}
    for name, frame in tables.items():
        atomic_write(out / f"{name}.csv", frame.to_csv(index=False))

    box = box_title(space)
    save(plot_holdout(test, {mf_name: mf.predict(test.inputs), gp_name: gp.predict(test.inputs),
                             low_name: low_test},
                     f"{n_test} held-out rig runs over {box}"), out / "holdout.png")
    fig, axes = figure(1, 2, figsize=(14, 4.6))
    for ax, name in zip(axes, OUTPUTS):
        plot_indices(indices, name, ax)
        ax.set_xticklabels([TICKS.get(n, n) for n in dict.fromkeys(indices.input)])
        ax.set_title(f"Sobol indices of the rig-identified {'K' if name.startswith('stiff') else 'C'} over {box}",
                     fontsize=9)
    fig.tight_layout()
    save(fig, out / "sobol.png")
    columns = (len(conditions) + 1) // 2
    fig, axes = figure(2, columns, figsize=(3.8 * columns + 0.5, 7), squeeze=False)
    plot_clouds([mc] if chain is None else [chain, mc], axes.ravel())
    against = "" if chain is None else "whole chain against "
    fig.suptitle(f"identified K and C, Monte Carlo of the test's uncertainties: {against}the multi-fidelity "
                 f"surrogate ({n_rig} rig runs)", fontsize=10)
    fig.tight_layout()
    save(fig, out / "scatter_clouds.png")

    mf_row = holdout[holdout.model == mf_name].set_index("output")
    gp_row = holdout[holdout.model == gp_name].set_index("output")
    if chain is None:
        check = "no whole-chain check of the scatter (n_chain = 0)"
    else:
        worst = scatter.loc[(scatter.same_samples_std_ratio - 1).abs().idxmax()]
        off = abs(worst.same_samples_std_ratio - 1)
        check = f"the scatter's std on the whole chain's own samples within {off:.1%} of the chain's"
    headline = (f"{mf_name}: held-out relative RMSE of K {mf_row.rel_rmse.iloc[0]:.1e} and C "
                f"{mf_row.rel_rmse.iloc[1]:.1e} (rig-only GP on the same runs: {gp_row.rel_rmse.iloc[0]:.1e}, "
                f"{gp_row.rel_rmse.iloc[1]:.1e}); {check}. {decision.sentence()}.")
    html_report.write(out, "Multi-fidelity surrogate of the rig chain: Sobol indices and Monte Carlo scatter",
                      headline, contents=html_report.Contents(tables=["holdout.csv", "coefficients.csv", "scatter.csv",
                                                                      "costs.csv", "indices.csv"]),
                      run=html_report.RunBlock(inputs=dict(n_rig=n_rig, n_test=n_test, low_fidelity=low_fidelity,
                                                           method=method, n_sobol=n_sobol, n_mc=n_mc, n_chain=n_chain,
                                                           **summary_of(rig.support.configuration)), seed=seed))
    return tables
