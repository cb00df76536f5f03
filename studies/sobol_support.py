"""Which input drives the support's stiffness, damping and natural frequency.

Sobol indices over the six sampled inputs (temperature, force, frequency, clearance, K_sc, gap)
from the direct model, from a GP and from an NN ensemble trained on small datasets, with
bootstrap intervals and the surrogates' own uncertainty; convergence against the sample size;
and the damping's indices per temperature slice (what dominates cold and hot).
"""
from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path

import matplotlib
import numpy as np
import pandas as pd
from tqdm import tqdm

from physics.numerics.files import atomic_write
from physics.support.model import SupportModel
from studies import html_report
from studies.figures import figure, label, save
from studies.surrogate_costs import verdict
from surrogates import EnsembleSurrogate, GPSurrogate
from uq.datasets import generate
from uq.sobol import SobolResult, convergence, sobol_indices
from uq.space import ParameterSpace

OUTPUTS = ["stiffness_N_per_m", "damping_Ns_per_m", "natural_frequency_Hz"]
SHORT = {"temperature_C": "T", "force_N": "F", "frequency_Hz": "f", "clearance_m": "c",
         "cage_stiffness_N_per_m": "K_sc", "bearing_gap_m": "gap"}


def with_fixed(space: ParameterSpace, name: str, value: float) -> ParameterSpace:
    """The same space with one parameter held at ``value``."""
    return ParameterSpace(tuple(
        replace(p, distribution="fixed", low=None, high=None, mean=None, std=None, median=None, sigma=None, value=value)
        if p.name == name else p for p in space.parameters
    ))


def _tagged(result: SobolResult, method: str, model_evaluations: int) -> pd.DataFrame:
    frame = result.to_frame()
    frame.insert(0, "method", method)
    frame["model_evaluations"] = model_evaluations
    return frame


def plot_indices(frame: pd.DataFrame, output: str, ax=None):
    """Grouped bars of ST (filled) and S1 (hatched) with their intervals, one group per input.

    The error bar of ST is the half-width of its bootstrap 95 % interval (SALib's ``ST_conf``),
    combined in quadrature with twice the spread over the surrogate's posterior draws where the
    frame has it (``ST_draw_std``); the legend says which."""
    ax = ax if ax is not None else figure(figsize=(7, 4))[1]
    data = frame[frame.output == output]
    methods = list(dict.fromkeys(data.method))
    inputs = list(dict.fromkeys(data.input))
    width = 0.8 / len(methods)
    x = np.arange(len(inputs))
    for i, method in enumerate(methods):
        rows = data[data.method == method].set_index("input").loc[inputs]
        error, bars = rows.ST_conf.to_numpy(), "bootstrap 95 %"
        if "ST_draw_std" in rows and rows.ST_draw_std.notna().any():
            error = np.hypot(error, 2 * rows.ST_draw_std.fillna(0).to_numpy())
            bars = "bootstrap 95 % and 2 std over surrogate draws, in quadrature"
        ax.bar(x + i * width, rows.ST, width, yerr=error, capsize=2, label=f"ST {method} (bars: {bars})", alpha=0.85)
        ax.bar(x + i * width, rows.S1, width * 0.5, hatch="//", fill=False, edgecolor="k")
    ax.set_xticks(x + 0.4 - width / 2, [SHORT.get(name, name) for name in inputs])
    ax.set_xlabel("input")
    ax.set_ylabel("Sobol index, filled ST, hatched S1 (-)")
    ax.set_title(f"what drives the {words(output)} over the sampled space", fontsize=10)
    ax.legend(fontsize=8)
    ax.grid(axis="y", alpha=0.3)
    return ax


def plot_convergence(frame: pd.DataFrame, output: str, ax=None):
    """ST against the model evaluations, one line per input, with the bootstrap band."""
    ax = ax if ax is not None else figure(figsize=(6, 4))[1]
    data = frame[frame.output == output]
    for name, rows in data.groupby("input", sort=False):
        ax.plot(rows.n_evaluations, rows.ST, marker="o", label=SHORT.get(name, name))
        ax.fill_between(rows.n_evaluations, rows.ST - rows.ST_conf, rows.ST + rows.ST_conf, alpha=0.15)
    ax.set_xscale("log")
    ax.set_xlabel("model evaluations (-)")
    ax.set_ylabel("total Sobol index ST (-)")
    ax.set_title(f"convergence of ST of the {words(output)} (direct model)", fontsize=10)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return ax


def run(output: str | Path, n: int = 8192, n_gp: int = 512, n_nn: int = 2000, nn: bool = True,
        seed: int = 0, draws: int = 8, progress: bool = True, model: SupportModel | None = None) -> pd.DataFrame:
    """Run the study into the folder ``output`` and return the indices table (all methods).

    ``model``: the support to study (default the reference), over its :meth:`~SupportModel.default_space`.

    ``progress``: one bar over the steps, weighted by their model (or surrogate) evaluations."""
    out = Path(output)
    out.mkdir(parents=True, exist_ok=True)
    model = SupportModel.reference() if model is None else model
    space = model.default_space()
    d = len(space.varying)
    saltelli = n * (d + 2)  # evaluations of one Saltelli design
    steps = {"direct Sobol": saltelli, "GP: train, Sobol": saltelli + 20 * n_gp,
             "NN: train, Sobol": saltelli + 50 * n_nn if nn else 0, "convergence": 2 * saltelli,
             "damping per temperature": 3 * saltelli // 4, "figures": saltelli // 8}
    bar = tqdm(total=sum(steps.values()), desc="sobol-support", unit="eval", unit_scale=True, disable=not progress)

    def step(name):
        bar.set_postfix_str(name)
        return steps[name]

    with bar:
        cost = step("direct Sobol")
        direct = sobol_indices(model, space, n=n, seed=seed, outputs=OUTPUTS, n_resamples=100)
        tables = [_tagged(direct, "direct", direct.n_evaluations)]
        bar.update(cost)
        cost = step("GP: train, Sobol")
        train = generate(model, space, n=n_gp, sampler="sobol", seed=seed + 1, progress=False)
        start = time.perf_counter()
        gp = GPSurrogate().fit(train.inputs, train.outputs[OUTPUTS], space=space)
        fit_s = time.perf_counter() - start
        # direct model or GP, whichever costs less (docs/surrogate-costs.md), timed on the same points
        probe = space.sample(min(saltelli, 4096), seed=seed)
        c_model, c_pred = (_seconds_per_point(f, probe) for f in (model.evaluate,
                                                                    lambda X: gp.predict(X, return_std=True)))
        decision = verdict("support network", direct.n_evaluations, c_model, n_gp, fit_s, c_pred)
        through_gp = sobol_indices(gp, space, n=n, seed=seed, n_resamples=100, surrogate_draws=draws)
        tables.append(_tagged(through_gp, f"GP ({n_gp} runs)", n_gp))
        bar.update(cost)
        if nn:
            cost = step("NN: train, Sobol")
            train_nn = generate(model, space, n=n_nn, sampler="sobol", seed=seed + 2, progress=False)
            ensemble = EnsembleSurrogate().fit(train_nn.inputs, train_nn.outputs[OUTPUTS], space=space)
            through_nn = sobol_indices(ensemble, space, n=n, seed=seed, n_resamples=100,
                                       surrogate_draws=ensemble.n_members)
            tables.append(_tagged(through_nn, f"NN ensemble ({n_nn} runs)", n_nn))
            bar.update(cost)
        indices = pd.concat(tables, ignore_index=True)
        atomic_write(out / "indices.csv", indices.to_csv(index=False))

        cost = step("convergence")
        sizes = [2**k for k in range(7, int(np.log2(n)) + 1)]
        conv = convergence(model, space, sizes, seed=seed, outputs=OUTPUTS)
        atomic_write(out / "convergence.csv", conv.to_csv(index=False))
        bar.update(cost)

        cost = step("damping per temperature")
        slices = []
        T_param = next(p for p in space.parameters if p.name == "temperature_C")
        for T in (T_param.low, 0.5 * (T_param.low + T_param.high), T_param.high):  # 30, 65, 100 degC: the reference
            res = sobol_indices(model, with_fixed(space, "temperature_C", T), n=n // 4, seed=seed,
                                outputs=["damping_Ns_per_m"], n_resamples=100)
            slices.append(res.to_frame().assign(temperature_C=T))
        slices = pd.concat(slices, ignore_index=True)
        atomic_write(out / "damping_by_temperature.csv", slices.to_csv(index=False))
        bar.update(cost)

        cost = step("figures")
        for name in OUTPUTS:
            fig, axes = figure(1, 2, figsize=(13, 4.2))
            plot_indices(indices, name, axes[0])
            plot_convergence(conv, name, axes[1])
            fig.tight_layout()
            save(fig, out / f"sobol_{name}.png")
        save(plot_slices(slices).figure, out / "damping_by_temperature.png")
        bar.update(cost)
    top = direct.to_frame().loc[lambda f: f.output == "stiffness_N_per_m"].set_index("input").ST
    html_report.write(out, "Sobol indices of the support's K, C and f_n",
                      f"the {words(top.idxmax())} drives the stiffness "
                      f"(direct model: ST = {top.max():.2f}; next {top.drop(top.idxmax()).max():.2f}). "
                      f"Headline from the direct model, the surrogates beside it for comparison: "
                      f"{decision.sentence()}",
                      contents=html_report.Contents(tables=["indices.csv", "damping_by_temperature.csv"]),
                      run=html_report.RunBlock(inputs=dict(n=n, n_gp=n_gp, n_nn=n_nn if nn else 0,
                                                           surrogate_draws=draws),
                                               seed=seed, configuration=model.configuration))
    return indices


def _seconds_per_point(function, points: pd.DataFrame) -> float:
    start = time.perf_counter()
    function(points)
    return (time.perf_counter() - start) / len(points)


def plot_slices(slices: pd.DataFrame, ax=None):
    """ST of the damping per input (grouped bars with their bootstrap intervals), one bar per
    temperature slice; returns the axes."""
    ax = ax if ax is not None else figure(figsize=(7, 4))[1]
    temperatures = sorted(slices.temperature_C.unique())
    inputs = list(dict.fromkeys(slices.input))
    width = 0.8 / len(temperatures)
    x = np.arange(len(inputs))
    colours = plt_colours(len(temperatures))
    for i, T in enumerate(temperatures):
        rows = slices[slices.temperature_C == T].set_index("input").loc[inputs]
        ax.bar(x + (i - (len(temperatures) - 1) / 2) * width, rows.ST, width, yerr=rows.ST_conf, capsize=2,
               color=colours[i], label=f"{T:g} °C")
    ax.set_xticks(x, [SHORT.get(name, name) for name in inputs])
    ax.set_xlabel("input (temperature held fixed in each slice)")
    ax.set_ylabel("total Sobol index ST of C (-)")
    ax.set_title("what drives the damping C, cold and hot (bars: 95 % bootstrap interval)", fontsize=10)
    ax.legend(title="oil temperature", fontsize=8, title_fontsize=8)
    ax.grid(axis="x", visible=False)
    ax.figure.tight_layout()
    return ax


def words(output: str) -> str:
    """``"stiffness_N_per_m"`` -> ``"stiffness K"`` (the output's name in a title)."""
    return label(output).rsplit(" (", 1)[0]


def plt_colours(n: int) -> list:
    """``n`` colours from cold (blue) to hot (red)."""
    return [matplotlib.colormaps["coolwarm"](v) for v in np.linspace(0.0, 1.0, n)]
