"""Report of a diagnosis: plots (parity, residuals, candidates, ladder) and a summary in plain words.

Plot functions take a :class:`uq.diagnosis.selection.Diagnosis` and an optional ``ax`` and return the axes.
"""
from __future__ import annotations

import json
import os
from pathlib import Path

import matplotlib
import matplotlib.ticker

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from scipy import stats  # noqa: E402

from uq.diagnosis.measurements import CONDITION_COLUMNS  # noqa: E402

LABELS = {"temperature_C": "temperature [degC]", "force_N": "force [N]", "frequency_Hz": "frequency [Hz]"}
WORDS = {"temperature_C": ("when hot", "when cold"), "force_N": ("at high force", "at low force"),
         "frequency_Hz": ("at high frequency", "at low frequency")}
OUT_INDEX = {"stiffness": 0, "damping": 1}


def _final_key(d) -> str:
    return "+".join(d.selected) if d.selected else "baseline"


def plot_parity(d, output: str = "damping", ax=None):
    """Measured against predicted, baseline and final model."""
    ax = ax or plt.subplots(figsize=(4.5, 4.5))[1]
    k = OUT_INDEX[output]
    y = d.measurements.y[:, k]
    for key, marker in (("baseline", "o"), (_final_key(d), "s")):
        pred = d.calibrations[key].prediction[d.measurements.condition, k]
        ax.scatter(pred, y, s=12, marker=marker, alpha=0.6, label="baseline" if key == "baseline" else f"+ {key}")
        if key == _final_key(d):
            break
    lo, hi = y.min() * 0.9, y.max() * 1.1
    ax.plot([lo, hi], [lo, hi], "k--", lw=0.8)
    ax.set(xlabel=f"predicted {output}", ylabel=f"measured {output}", title=f"parity: {output}")
    ax.legend(fontsize=8)
    return ax


def plot_residuals(d, name: str, ax=None, key: str = "baseline"):
    """Standardised residuals of both outputs against one input."""
    ax = ax or plt.subplots(figsize=(5, 3.5))[1]
    z = d.comparisons[key].standardized
    x = d.measurements.frame[name].to_numpy(float)
    for k, output in enumerate(("stiffness", "damping")):
        ax.scatter(x, z[:, k], s=10, alpha=0.6, label=output)
    ax.axhline(0, color="k", lw=0.8)
    ax.set(xlabel=LABELS[name], ylabel="standardised residual", title=f"{key}: residual vs {name}")
    if name != "temperature_C":
        ax.set_xscale("log")
        ax.xaxis.set_major_formatter(matplotlib.ticker.ScalarFormatter())
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.legend(fontsize=8)
    return ax


def plot_candidates(d, ax=None):
    """delta BIC of each candidate against the baseline, with the null threshold."""
    ax = ax or plt.subplots(figsize=(6, 3.5))[1]
    names = [r["effect"] for r in d.ranking]
    values = np.array([r["delta_bic"] for r in d.ranking])
    shown = np.sign(values) * np.log10(1.0 + np.abs(values))
    colors = ["tab:green" if n in d.selected else "tab:gray" for n in names]
    ax.barh(names[::-1], shown[::-1], color=colors[::-1])
    ax.axvline(np.log10(1.0 + d.threshold), color="tab:red", ls="--", label=f"null threshold {d.threshold:.1f}")
    ax.set(xlabel="sign * log10(1 + |delta BIC|)", title="candidate effects")
    ax.legend(fontsize=8)
    return ax


def plot_ladder(d, ax=None):
    """Relative RMSE of K and C and chi2/nu along the ladder of model versions."""
    ax = ax or plt.subplots(figsize=(6, 3.5))[1]
    labels = ["baseline"] + ["+" + r["effects"][-1] for r in d.ladder[1:]]
    x = np.arange(len(labels))
    ax.plot(x, [100 * r["rmse_rel_stiffness"] for r in d.ladder], "o-", label="stiffness RMSE [%]")
    ax.plot(x, [100 * r["rmse_rel_damping"] for r in d.ladder], "s-", label="damping RMSE [%]")
    ax2 = ax.twinx()
    ax2.semilogy(x, [r["chi2_per_dof"] for r in d.ladder], "k^--", label="chi2/nu")
    ax2.axhline(1.0, color="k", lw=0.5)
    ax2.set_ylabel("chi2/nu")
    ax.set_xticks(x, labels)
    ax.set(ylabel="relative RMSE [%]", title="the error ladder")
    ax.legend(fontsize=8, loc="upper right")
    return ax


def _pct(a: float) -> str:
    return f"{100 * a:.0f} %" if abs(a) >= 0.1 else f"{100 * a:.1f} %"


def describe_misfit(d, output: str) -> str:
    """'damping is under-predicted by 40-80 %, more when hot' from the baseline's condition means."""
    meas, k = d.measurements, OUT_INDEX[output]
    m = len(meas.conditions)
    counts = np.bincount(meas.condition, minlength=m)
    ybar = np.bincount(meas.condition, meas.y[:, k], minlength=m) / counts
    rel = ybar / d.calibrations["baseline"].prediction[:, k] - 1.0
    lo, hi = np.percentile(rel, [10, 90])
    size = np.abs(rel)
    if lo * hi > 0:
        sense = "under-predicted" if lo > 0 else "over-predicted"
        text = f"{output} is {sense} by {_pct(min(abs(lo), abs(hi)))}–{_pct(max(abs(lo), abs(hi)))}"
    else:
        text = (f"{output} differs from the model by {_pct(lo)} to +{_pct(hi)} "
                f"(positive: measured above the model)")
    entries = [w for w in d.where if w["output"] == output]
    if entries:
        name = entries[0]["input"]
        rho = stats.spearmanr(meas.conditions[name], size).statistic
        text += f", more {WORDS[name][0 if rho > 0 else 1]}"
    return text


def summary_text(d) -> str:
    """The diagnosis in plain words (Markdown)."""
    lines = [f"# Diagnosis of {d.measurements.source}", "", f"**Verdict: {d.verdict}.**", ""]
    base, last = d.ladder[0], d.ladder[-1]
    if d.noise_source != "sigmas":
        lines += [f"Noise: {d.note}.", ""]
    if base["lack_of_fit_p"] > 0.01 and not d.where:
        lines.append(f"The baseline agrees with the measurements within the noise (chi2/nu = {base['chi2_per_dof']:.2f}).")
    else:
        misfit = [describe_misfit(d, o) for o in ("stiffness", "damping")]
        lines.append(f"Against the calibrated baseline, {misfit[0]}; {misfit[1]} (chi2/nu = {base['chi2_per_dof']:.1f}).")
        if d.where:
            w = "; ".join(f"{e['output']} vs {e['input']} (strength {e['strength']:.2f})" for e in d.where[:4])
            lines.append(f"The residual depends on: {w}.")
    lines.append("")
    for name in d.selected:
        row = _step_row(d, name)
        cal = d.calibrations[_final_key(d)]
        params = ", ".join(f"{k.split('.', 1)[1]} = {v:.3g} ± {s:.2g}" for k, v, s in
                           zip(cal.names, cal.theta, cal.sd) if k.startswith(name + "."))
        lines.append(f"- **{name}** explains it ({params}): delta BIC = {row['delta_bic']:.1f} against a null "
                     f"threshold of {d.threshold:.1f}, cross-validated error {100 * (row['delta_cv'] or 0):.0f} % lower.")
        iota = max(d.identifiability[name].values())
        if iota < 0.1:
            lines.append(f"  Its signature is largely mimicked by the nuisance parameters (identifiability "
                         f"{iota:.2f} < 0.1): on this test matrix the call leans on their priors.")
    if d.tied:
        p = d.discriminating_point
        lines.append(f"- {', '.join(d.tied)} explain the data equally well (delta BIC within 2).")
        if p and p["separation_sigma"] >= 1.0:
            lines.append(f"  A test at {p['temperature_C']:.0f} degC, {p['force_N']:.0f} N, {p['frequency_Hz']:.0f} Hz "
                         f"would tell them apart: their {p['output']} differs there by {p['separation_sigma']:.1f} "
                         f"sigma of one measurement.")
        elif p:
            lines.append(f"  No condition in the rig's range separates them by more than {p['separation_sigma']:.1f} "
                         f"sigma of one measurement (best: {p['temperature_C']:.0f} degC, {p['force_N']:.0f} N, "
                         f"{p['frequency_Hz']:.0f} Hz): many repeats there, or another kind of test, are needed.")
    if d.selected:
        consistent = last["lack_of_fit_p"] > 0.01
        lines += ["", f"The error falls from {_pct(base['rmse_rel_stiffness'])} to {_pct(last['rmse_rel_stiffness'])} "
                  f"(stiffness) and from {_pct(base['rmse_rel_damping'])} to {_pct(last['rmse_rel_damping'])} (damping); "
                  f"chi2/nu from {base['chi2_per_dof']:.1f} to {last['chi2_per_dof']:.2f}, "
                  + ("consistent with the noise." if consistent else "still above the noise.")]
        if d.where_final:
            w = "; ".join(f"{e['output']} vs {e['input']}" for e in d.where_final[:3])
            lines.append(f"Structure remains in the residual: {w}.")
    elif d.verdict == "unexplained":
        lines.append("No effect of the catalogue clears the bar: the missing physics is not in the catalogue.")
    lines += ["", "Smallest effect this test matrix could detect:", ""]
    for name, sizes in d.smallest_detectable.items():
        lines.append(f"- {name}: " + ", ".join(f"{k} = {v:.2g}" for k, v in sizes.items()))
    return "\n".join(lines) + "\n"


def _step_row(d, name: str) -> dict:
    for step in d.steps:
        for row in step["candidates"]:
            if row["effect"] == name and step["base"] == d.selected[: d.selected.index(name)]:
                return row
    return next(r for r in d.ranking if r["effect"] == name)


def _atomic_write(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def _save(fig, path: Path) -> None:
    tmp = path.with_name(path.stem + ".tmp" + path.suffix)
    fig.tight_layout()
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    os.replace(tmp, path)


def write_report(d, directory) -> Path:
    """Write parity, residual, candidate and ladder plots, summary.md and diagnosis.json to ``directory``."""
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(1, 2, figsize=(9, 4.5))
    plot_parity(d, "stiffness", axes[0])
    plot_parity(d, "damping", axes[1])
    _save(fig, out / "parity.png")
    for key, stem in (("baseline", "residuals_baseline"), (_final_key(d), "residuals_final")):
        fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
        for ax, name in zip(axes, CONDITION_COLUMNS):
            plot_residuals(d, name, ax, key)
        _save(fig, out / f"{stem}.png")
    fig, ax = plt.subplots(figsize=(6.5, 3.8))
    plot_candidates(d, ax)
    _save(fig, out / "candidates.png")
    fig, ax = plt.subplots(figsize=(6.5, 3.8))
    plot_ladder(d, ax)
    _save(fig, out / "ladder.png")
    _atomic_write(out / "summary.md", summary_text(d))
    _atomic_write(out / "diagnosis.json", json.dumps(d.to_dict(), indent=2))
    return out
