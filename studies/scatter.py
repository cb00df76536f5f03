"""How much the identified K and C of the paper's protocol scatter ([Flexible supports, Sec. 3.3]).

At the paper's test conditions (40 Hz; 30, 50, 65, 80, 100 degC at 1200 N; 1200, 2200, 3200 N at
30 degC), the uncertainties of :func:`uq.montecarlo.scatter_space` are propagated

- through the whole chain (virtual rig in the time domain, sensors, identification), ``n_chain``
  samples per condition in one rig batch;
- through a GP trained on ``n_train`` clean rig runs per condition, with the sensors applied
  analytically, ``n_surrogate`` samples per condition; the same GP is also evaluated on the
  whole chain's own samples (a like-for-like comparison free of Monte Carlo noise).

Written to ``out``: ``summary.csv`` (mean, std, cv, 95 % interval per condition, output and
method), ``comparison.csv`` (surrogate std over whole-chain std), ``convergence.csv``,
``repeats.csv`` (what five repeats show), ``dominance.csv`` (first-order variance share per
input), ``samples_whole_chain.csv``, and the figures ``scatter_clouds.png`` (K-C clouds with
95 % ellipses per condition) and ``convergence.png``.
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from scipy import stats

from physics.numerics.configuration import summary_of
from physics.numerics.files import atomic_write
from physics.rig import Rig
from studies import html_report
from studies.figures import condition, figure, label, save
from studies.surrogate_costs import verdict
from surrogates import GPSurrogate
from uq.montecarlo import (
    OUTPUTS,
    SEED_CONDITIONS,
    Scatter,
    draw,
    scatter_space,
    surrogate_scatter,
    surrogate_space,
    training_runs,
    whole_chain_scatter,
)


def ellipse(values: np.ndarray, level: float = 0.95, n_points: int = 100) -> np.ndarray:
    """The ``level`` ellipse of a bivariate normal fitted to ``values`` (n, 2): points (n_points, 2)."""
    mean, cov = values.mean(axis=0), np.cov(values, rowvar=False)
    radius = np.sqrt(stats.chi2.ppf(level, 2))
    t = np.linspace(0.0, 2.0 * np.pi, n_points)
    return mean + radius * np.column_stack([np.cos(t), np.sin(t)]) @ np.linalg.cholesky(cov).T


def plot_clouds(scatters: list[Scatter], axes=None):
    """One panel per condition: K-C samples and the 95 % ellipse of each method [MN/m, kN s/m]."""
    n_cond = scatters[0].values.shape[0]
    if axes is None:
        axes = figure(2, (n_cond + 1) // 2, figsize=(3.6 * ((n_cond + 1) // 2), 7))[1].ravel()
    cond = scatters[0].conditions
    for i in range(n_cond):
        ax = axes[i]
        for s, colour in zip(scatters, ("C0", "C1", "C2")):
            v = s.values[i] * [1e-6, 1e-3]
            many = len(v) > 500
            ax.scatter(v[:2000, 0], v[:2000, 1], s=3 if many else 9, alpha=0.25 if many else 0.8, color=colour,
                       zorder=1 if many else 3)
            e = ellipse(v)
            ax.plot(e[:, 0], e[:, 1], color=colour, label=f"{s.method} (n={s.n})")
        ax.set_title(condition(cond.temperature_C[i], cond.force_N[i], cond.frequency_Hz[i]), fontsize=9)
        ax.set_xlabel(label("stiffness_N_per_m", 1e-6, "identified K"), fontsize=8)
        ax.set_ylabel(label("damping_Ns_per_m", 1e-3, "identified C"), fontsize=8)
        ax.tick_params(labelsize=7)
    axes[0].legend(fontsize=7)
    for ax in axes[n_cond:]:
        ax.set_visible(False)
    return axes


def plot_convergence(conv: pd.DataFrame, reference: pd.DataFrame, axes=None):
    """Mean and std against the sample count, relative to the surrogate's largest-n values, per
    method (line style) and condition (colour, named in the legend); returns the axes (2, 2)."""
    if axes is None:
        axes = figure(2, 2, figsize=(11, 7))[1]
    conditions = reference.drop_duplicates("condition").set_index("condition")
    styles = {"surrogate": ("-", "."), "whole-chain": ("--", "o")}
    for j, out in enumerate(OUTPUTS):
        ref = reference[reference.output == out].set_index("condition")
        for (method, c), rows in conv[conv.output == out].groupby(["method", "condition"]):
            line, marker = styles.get(method, (":", "x"))
            colour = f"C{c % 10}"
            axes[0, j].plot(rows.n, rows["mean"] / ref.loc[c, "mean"] - 1, line, marker=marker, ms=3,
                            color=colour)
            axes[1, j].plot(rows.n, rows["std"] / ref.loc[c, "std"], line, marker=marker, ms=3,
                            color=colour)
        name = "K" if out.startswith("stiffness") else "C"
        axes[0, j].set_ylabel(f"mean of {name} / reference - 1 (-)")
        axes[1, j].set_ylabel(f"std of {name} / reference (-)")
        axes[1, j].axhspan(0.9, 1.1, color="0.9", zorder=0)
        axes[0, j].set_title(f"{'stiffness K' if name == 'K' else 'damping C'}: convergence of the mean",
                             fontsize=10)
        axes[1, j].set_title(f"{'stiffness K' if name == 'K' else 'damping C'}: convergence of the std",
                             fontsize=10)
        for ax in axes[:, j]:
            ax.set_xscale("log")
            ax.set_xlabel("samples per condition (-)")
    handles = [Line2D([], [], color=f"C{c % 10}", lw=2, label=f"{row.temperature_C:g} °C, {row.force_N:g} N")
               for c, row in conditions.iterrows()]
    handles += [Line2D([], [], color="k", ls=line, marker=marker, ms=3, label=method)
                for method, (line, marker) in styles.items() if method in set(conv.method)]
    handles.append(Patch(color="0.9", label="±10 % of the reference std"))
    axes[0, 0].figure.legend(handles=handles, fontsize=8, loc="center left", bbox_to_anchor=(1.0, 0.5),
                             title="condition / method", title_fontsize=8, handlelength=3.5)
    axes[0, 0].figure.suptitle("Monte Carlo convergence; reference: the surrogate's mean and std at its "
                               "largest sample", fontsize=11)
    return axes


def run(output: str | Path, n_chain: int = 200, n_train: int = 16, n_surrogate: int = 20000, seed: int = 0,
        conditions: pd.DataFrame = SEED_CONDITIONS, rig: Rig | None = None, progress: bool = True) -> dict:
    """Run the study into the folder ``output``; returns the tables (``summary``, ``comparison``, ...) and timings."""
    out = Path(output)
    out.mkdir(parents=True, exist_ok=True)
    rig = rig or Rig()
    space = scatter_space(rig.support.sfd.c, rig.support.cage.K_sc)
    timing = {}
    t0 = time.perf_counter()
    X, y = training_runs(space, conditions, n_train, rig=rig, seed=seed + 1, progress=progress)
    t1 = time.perf_counter()
    gp = GPSurrogate().fit(X, y, space=surrogate_space(X))
    timing["surrogate_fit_s"] = time.perf_counter() - t1
    timing["surrogate_training_s"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    inputs = draw(space, conditions, n_chain, seed=seed + 2)
    chain = whole_chain_scatter(inputs, conditions, rig=rig, seed=seed + 3, progress=progress)
    timing["whole_chain_s"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    mass = rig.support.mass
    big = surrogate_scatter(gp, draw(space, conditions, n_surrogate, seed=seed + 4), conditions, mass,
                            rig.sample_rate_Hz, seed=seed + 5, model_evaluations=len(X))
    timing["surrogate_mc_s"] = time.perf_counter() - t0
    same = surrogate_scatter(gp, inputs, conditions, mass, rig.sample_rate_Hz, seed=seed + 3,
                             model_evaluations=len(X))

    summary = pd.concat([chain.to_frame(), big.to_frame()], ignore_index=True)
    c, b_, s = chain.to_frame(), big.to_frame(), same.to_frame()
    comparison = c[["condition", "temperature_C", "force_N", "output", "mean", "std"]].rename(
        columns={"mean": "chain_mean", "std": "chain_std"})
    comparison["surrogate_std"] = b_["std"].to_numpy()
    comparison["std_ratio"] = comparison.surrogate_std / comparison.chain_std
    comparison["same_samples_std_ratio"] = s["std"].to_numpy() / comparison.chain_std
    comparison["mean_ratio"] = b_["mean"].to_numpy() / comparison.chain_mean
    # a Monte Carlo std of n samples has a relative standard error of about 1 / sqrt(2 (n - 1))
    comparison["chain_std_rel_error"] = 1.0 / np.sqrt(2.0 * (chain.n - 1))
    conv = pd.concat([chain.convergence(), big.convergence()], ignore_index=True)
    repeats = pd.concat([chain.repeats().to_frame().assign(method=chain.method),
                         big.repeats().to_frame().assign(method=big.method)], ignore_index=True)
    dominance = pd.concat([chain.dominance(space).to_frame().assign(method=chain.method),
                           big.dominance(space, n_bins=20).to_frame().assign(method=big.method)], ignore_index=True)
    named = conditions.reset_index(drop=True)[["temperature_C", "force_N"]].rename_axis("condition").reset_index()
    dominance = dominance.merge(named, on="condition", how="left")  # the condition by its values, not its number
    # surrogate or whole chain for the big Monte Carlo (docs/surrogate-costs.md), from this run's costs
    decision = verdict("rig chain", n_surrogate * len(conditions), timing["whole_chain_s"] / chain.model_evaluations,
                       len(X), timing["surrogate_fit_s"], timing["surrogate_mc_s"] / (n_surrogate * len(conditions)))
    timing.update(verdict=decision.use, break_even=decision.break_even)
    tables = {"summary": summary, "comparison": comparison, "convergence": conv, "repeats": repeats,
              "dominance": dominance, "samples_whole_chain": chain.samples_frame(),
              "timing": pd.DataFrame([{**timing, "rig_runs_chain": chain.model_evaluations,
                                       "rig_runs_training": len(X)}])}
    for name, frame in tables.items():
        atomic_write(out / f"{name}.csv", frame.to_csv(index=False))

    fig, axes = figure(2, (len(conditions) + 1) // 2, figsize=(15, 7))
    plot_clouds([chain, big], axes.ravel())
    fig.tight_layout()
    save(fig, out / "scatter_clouds.png")
    fig, axes = figure(2, 2, figsize=(11, 7))
    plot_convergence(conv, big.to_frame(), axes)
    fig.tight_layout()
    save(fig, out / "convergence.png")
    worst = comparison.loc[(comparison.std_ratio - 1).abs().idxmax()]
    html_report.write(out, "Monte Carlo scatter of the identified K and C",
                      f"the surrogate's std of K and C lies within {abs(worst.std_ratio - 1):.0%} of the whole chain's "
                      f"(worst: {worst.output} at {worst.temperature_C:g} °C, {worst.force_N:g} N; the chain's own "
                      f"std is uncertain by ±{worst.chain_std_rel_error:.0%}). {decision.sentence()}",
                      contents=html_report.Contents(tables=["summary.csv", "comparison.csv", "dominance.csv",
                                                            "timing.csv"]),
                      run=html_report.RunBlock(inputs=dict(n_chain=n_chain, n_train=n_train, n_surrogate=n_surrogate,
                                                           **summary_of(rig.support.configuration)), seed=seed))
    return tables
