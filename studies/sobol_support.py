"""Which input drives the support's stiffness, damping and natural frequency.

Sobol indices over the six sampled inputs (temperature, force, frequency, clearance, K_sc, gap)
from the direct model, from a GP and from an NN ensemble trained on small datasets, with
bootstrap intervals and the surrogates' own uncertainty; convergence against the sample size;
and the damping's indices per temperature slice (what dominates cold and hot).
"""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd

from physics.numerics.files import atomic_write
from physics.support.model import SupportModel
from studies.figures import figure, save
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
    """Grouped bars of ST (filled) and S1 (hatched) with their intervals, one group per input."""
    ax = ax if ax is not None else figure(figsize=(7, 4))[1]
    data = frame[frame.output == output]
    methods = list(dict.fromkeys(data.method))
    inputs = list(dict.fromkeys(data.input))
    width = 0.8 / len(methods)
    x = np.arange(len(inputs))
    for i, method in enumerate(methods):
        rows = data[data.method == method].set_index("input").loc[inputs]
        error = rows.ST_conf.to_numpy()
        if "ST_draw_std" in rows and rows.ST_draw_std.notna().any():
            error = np.hypot(error, 2 * rows.ST_draw_std.fillna(0).to_numpy())
        ax.bar(x + i * width, rows.ST, width, yerr=error, capsize=2, label=f"ST {method}", alpha=0.85)
        ax.bar(x + i * width, rows.S1, width * 0.5, hatch="//", fill=False, edgecolor="k")
    ax.set_xticks(x + 0.4 - width / 2, [SHORT.get(name, name) for name in inputs])
    ax.set_ylabel("Sobol index (hatched: S1)")
    ax.set_title(output, fontsize=10)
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
    ax.set_xlabel("model evaluations")
    ax.set_ylabel("ST")
    ax.set_title(f"convergence: {output}", fontsize=10)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return ax


def run(output: str | Path, n: int = 8192, n_gp: int = 512, n_nn: int = 2000, nn: bool = True,
        seed: int = 0, draws: int = 8) -> pd.DataFrame:
    """Run the study into the folder ``output`` and return the indices table (all methods)."""
    out = Path(output)
    out.mkdir(parents=True, exist_ok=True)
    model = SupportModel.reference()
    space = model.default_space()
    direct = sobol_indices(model, space, n=n, seed=seed, outputs=OUTPUTS, n_resamples=100)
    tables = [_tagged(direct, "direct", direct.n_evaluations)]

    train = generate(model, space, n=n_gp, sampler="sobol", seed=seed + 1, progress=False)
    gp = GPSurrogate().fit(train.inputs, train.outputs[OUTPUTS], space=space)
    through_gp = sobol_indices(gp, space, n=n, seed=seed, n_resamples=100, surrogate_draws=draws)
    tables.append(_tagged(through_gp, f"GP ({n_gp} runs)", n_gp))
    if nn:
        train_nn = generate(model, space, n=n_nn, sampler="sobol", seed=seed + 2, progress=False)
        ensemble = EnsembleSurrogate().fit(train_nn.inputs, train_nn.outputs[OUTPUTS], space=space)
        through_nn = sobol_indices(ensemble, space, n=n, seed=seed, n_resamples=100,
                                   surrogate_draws=ensemble.n_members)
        tables.append(_tagged(through_nn, f"NN ensemble ({n_nn} runs)", n_nn))
    indices = pd.concat(tables, ignore_index=True)
    atomic_write(out / "indices.csv", indices.to_csv(index=False))

    sizes = [2**k for k in range(7, int(np.log2(n)) + 1)]
    conv = convergence(model, space, sizes, seed=seed, outputs=OUTPUTS)
    atomic_write(out / "convergence.csv", conv.to_csv(index=False))

    slices = []
    for T in (30.0, 65.0, 100.0):
        res = sobol_indices(model, with_fixed(space, "temperature_C", T), n=n // 4, seed=seed,
                            outputs=["damping_Ns_per_m"], n_resamples=100)
        slices.append(res.to_frame().assign(temperature_C=T))
    slices = pd.concat(slices, ignore_index=True)
    atomic_write(out / "damping_by_temperature.csv", slices.to_csv(index=False))

    for name in OUTPUTS:
        fig, axes = figure(1, 2, figsize=(13, 4.2))
        plot_indices(indices, name, axes[0])
        plot_convergence(conv, name, axes[1])
        fig.tight_layout()
        save(fig, out / f"sobol_{name}.png")
    save(plot_slices(slices).figure, out / "damping_by_temperature.png")
    return indices


def plot_slices(slices: pd.DataFrame, ax=None):
    """ST of the damping per input, one line per temperature slice; returns the axes."""
    ax = ax if ax is not None else figure(figsize=(7, 4))[1]
    for T, rows in slices.groupby("temperature_C"):
        ax.plot([SHORT.get(name, name) for name in rows.input], rows.ST, marker="o", label=f"{T:g} degC")
    ax.set_ylabel("ST of damping")
    ax.set_title("what drives the damping, cold and hot", fontsize=10)
    ax.legend()
    ax.grid(alpha=0.3)
    ax.figure.tight_layout()
    return ax
