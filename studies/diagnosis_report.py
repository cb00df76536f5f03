"""Report of a diagnosis: plots (parity, residuals, candidates, ladder, discrepancy), summary.md and diagnosis.json.

Plot functions take a :class:`uq.diagnosis.Diagnosis` (the support's, the rig's or the drivetrain's)
and an optional ``ax`` and return the axes; the summary in plain words is the diagnosis's own
``summary()``. Every axis has its unit, every plot a legend and the test matrix in its title.
"""
from __future__ import annotations

import textwrap
from pathlib import Path

import matplotlib.ticker
import numpy as np
from matplotlib.patches import Patch

from physics.numerics.files import atomic_write, strict_dumps
from studies import html_report
from studies.figures import figure, save
from uq.diagnosis import DrivetrainDiagnosis
from uq.diagnosis.measurements.support import CONDITION_COLUMNS, OUTPUTS
from uq.diagnosis.report.diagnosis import version_name
from uq.diagnosis.report.words import by_evidence, mode_words, params_words

LABELS = {"temperature_C": "supply temperature (°C)", "force_N": "force amplitude (N)",
          "frequency_Hz": "excitation frequency (Hz)", "torque_Nm": "output torque (N m)"}
UNITS = {"stiffness": "N/m", "damping": "N s/m", "frequency": "Hz"}
# the parity plots' scales: no 1e7 offset on the axes
SCALED = {"stiffness": (1e6, "MN/m"), "damping": (1e3, "kN s/m"), "frequency": (1.0, "Hz")}
OUT_INDEX = {output: k for k, output in enumerate(OUTPUTS)}
COLORS = {"selected": "tab:green", "rejected": "tab:orange", "below": "tab:gray"}
# tick labels of measured levels (2, 3.5, 6.1, ... N m): three significant digits, not 3.49736
TICKS = matplotlib.ticker.FuncFormatter(lambda v, _: f"{v:.0f}" if abs(v) >= 100 else f"{v:.3g}")
# the minor ticks of a log axis over few decades: 2 and 5 of each decade labelled, the rest left bare (no crowding)
TWO_FIVE = matplotlib.ticker.FuncFormatter(
    lambda v, _: f"{v:.3g}" if v > 0 and round(v / 10 ** np.floor(np.log10(v)), 6) in (2.0, 5.0) else "")


def matrix(d) -> str:
    """The test matrix in words for the titles: '72 rows, 30-100 °C, 1200-3200 N, 20-320 Hz'."""
    f = d.measurements.frame
    if isinstance(d, DrivetrainDiagnosis):
        return f"{d.measurements.n} rows, {f['torque_Nm'].min():.3g}-{f['torque_Nm'].max():.3g} N m"
    return (f"{d.measurements.n} rows, {f['temperature_C'].min():.0f}-{f['temperature_C'].max():.0f} °C, "
            f"{f['force_N'].min():.0f}-{f['force_N'].max():.0f} N, "
            f"{f['frequency_Hz'].min():.0f}-{f['frequency_Hz'].max():.0f} Hz")


def _predictions(d, key: tuple, k: int) -> np.ndarray:
    cal = d.calibrations[key]
    if isinstance(d, DrivetrainDiagnosis):
        return cal.prediction
    return cal.prediction[d.measurements.condition, k]


def plot_parity(d, output: str = "damping", ax=None):
    """Measured against predicted (MN/m, kN s/m or Hz), baseline and final model, with the line of equality."""
    ax = ax or figure(figsize=(4.5, 4.5))[1]
    output = "frequency" if isinstance(d, DrivetrainDiagnosis) else output
    k = OUT_INDEX.get(output, 0)
    y = d.measurements.y if output == "frequency" else d.measurements.y[:, k]
    keys = [()] + ([d.final_key] if d.final_key else [])
    scale, unit = SCALED[output]
    for key, marker in zip(keys, ("o", "s")):
        ax.scatter(_predictions(d, key, k) / scale, y / scale, s=12, marker=marker, alpha=0.6,
                   label="calibrated baseline" if not key else f"+ {version_name(key)}")
    lo, hi = y.min() * 0.9 / scale, y.max() * 1.1 / scale
    ax.plot([lo, hi], [lo, hi], "k--", lw=0.8, label="measured = predicted")
    if output == "frequency" and hi / lo > 20:  # modes over decades (16 Hz to 1.4 kHz): on a linear axis the
        # lowest is crushed into the origin
        ax.set(xscale="log", yscale="log")
        for axis in (ax.xaxis, ax.yaxis):
            axis.set_major_formatter(TICKS)
    ax.set(xlabel=f"predicted {output} ({unit})", ylabel=f"measured {output} ({unit})",
           title=f"parity: {output}\n{matrix(d)}")
    ax.legend(fontsize=8)
    return ax


def plot_residuals(d, name: str, ax=None, key: tuple = ()):
    """Standardised residuals against one input, ticks at the measured levels."""
    ax = ax or figure(figsize=(5, 3.5))[1]
    x = d.measurements.frame[name].to_numpy(float)
    if isinstance(d, DrivetrainDiagnosis):
        z = d.calibrations[key].standardized
        for j in np.unique(d.measurements.mode):
            sel = d.measurements.mode == j
            ax.scatter(x[sel], z[sel], s=10, alpha=0.6, label=mode_words(j))  # counted from 1
    else:
        z = d.comparisons[key].standardized
        for k, output in enumerate(OUTPUTS):
            ax.scatter(x, z[:, k], s=10, alpha=0.6, label=output)
    ax.axhline(0, color="k", lw=0.8)
    ax.set(xlabel=LABELS[name], ylabel="standardised residual (σ)",
           title=f"{version_name(key)} model: residuals")
    levels = np.unique(x)
    if name != "temperature_C":
        ax.set_xscale("log")
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    if len(levels) <= 8:
        ax.set_xticks(levels)
    else:
        ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(6) if name == "temperature_C" else
                                   matplotlib.ticker.LogLocator(subs=(1.0, 2.0, 5.0)))
    ax.xaxis.set_major_formatter(TICKS)
    if len(levels) > 5:
        ax.tick_params(axis="x", labelrotation=45)
    ax.legend(fontsize=8, ncol=2)
    return ax


def candidate_status(d) -> dict:
    """The first step's candidates: name -> ("selected" | "rejected" | "below", reason)."""
    out = {}
    for r in d.ranking:
        name = r.effect
        if name in d.selected:
            out[name] = ("selected", "")
        elif r.delta_bic > d.threshold:
            out[name] = ("rejected", r.reason or "")
        else:
            out[name] = ("below", "")
    return out


def plot_candidates(d, ax=None):
    """delta BIC [-] of each first-step candidate (symmetric log axis), the null threshold where it is; each
    candidate that beat it but was not taken carries a number at its bar, its reason listed under the axes."""
    ax = ax or figure(figsize=(7, 3.8))[1]
    names = [r.effect for r in d.ranking][::-1]
    values = np.array([r.delta_bic for r in d.ranking])[::-1]
    status = candidate_status(d)
    ax.barh(names, values, color=[COLORS[status[n][0]] for n in names])
    ax.set_xscale("symlog", linthresh=10.0)
    threshold = ax.axvline(d.threshold, color="tab:red", ls="--", label=f"null threshold {d.threshold:.1f}")
    low, high = min(values.min(), 0.0), max(values.max(), d.threshold)
    ax.set_xlim(low * 1.6 if low < 0 else -1.0, high * 4.0)  # room for the numbers right of the longest bar
    reasons = []
    for i in range(len(names) - 1, -1, -1):  # numbered from the top bar down, as the ranking reads
        kind, reason = status[names[i]]
        if kind == "rejected":
            reasons.append(f"({len(reasons) + 1}) {names[i]}: {reason or 'not taken'}")
            ax.annotate(f"({len(reasons)})", (values[i], i), xytext=(4, 0), textcoords="offset points",
                        va="center", fontsize=8)
    if reasons:
        ax.annotate("\n".join(textwrap.fill(r, 110, subsequent_indent="    ") for r in reasons), (0.0, 0.0),
                    xycoords="axes fraction", xytext=(0, -40), textcoords="offset points", va="top", fontsize=7)
    handles = [Patch(color=COLORS["selected"], label="selected"),
               Patch(color=COLORS["rejected"], label="beats the bar, not taken (reason below)"),
               Patch(color=COLORS["below"], label="below the bar"), threshold]
    ax.set(xlabel="delta BIC against the calibrated baseline (symmetric log axis)",
           title=f"candidate effects, first step ({matrix(d)})")
    ax.legend(handles=handles, fontsize=7, loc="lower right")
    return ax


def plot_ladder(d, axes=None):
    """The error ladder in two panels: (left) relative RMSE [%] of each output, (right) chi2/nu [-] on a log
    axis with the noise level chi2/nu = 1, along the model versions; returns the two axes."""
    if axes is None:
        axes = figure(1, 2, figsize=(9.5, 3.8))[1]
    ax, ax2 = axes
    labels = ["baseline"] + ["+ " + r.effects[-1] for r in d.ladder[1:]]
    x = np.arange(len(labels))
    if isinstance(d, DrivetrainDiagnosis):
        ax.plot(x, [100 * r.rmse_rel["frequency"] for r in d.ladder], "o-", label="frequency")
    else:
        ax.plot(x, [100 * r.rmse_rel["stiffness"] for r in d.ladder], "o-", label="stiffness")
        ax.plot(x, [100 * r.rmse_rel["damping"] for r in d.ladder], "s-", label="damping")
    ax2.semilogy(x, [r.chi2_per_dof for r in d.ladder], "k^-", label="chi²/ν")
    ax2.axhline(1.0, color="tab:green", ls="--", lw=1.0, label="chi²/ν = 1: the noise")
    chi2 = [r.chi2_per_dof for r in d.ladder]
    # room above the highest point for the legend, on both panels: no point under a legend or on the frame
    ax2.set_ylim(min(0.5, 0.5 * min(chi2)), max(2.0, max(chi2)) * 4.0)
    ax2.yaxis.set_major_formatter(TICKS)  # 0.6, 2, 4, not 6 x 10^-1
    low, high = ax2.get_ylim()
    ax2.yaxis.set_minor_formatter(TWO_FIVE if high / low < 30 else matplotlib.ticker.NullFormatter())
    rmse = [100 * v for r in d.ladder for v in r.rmse_rel.values()]
    for a in axes:
        a.set_xticks(x, [textwrap.fill(t, 16) for t in labels])
        a.set_xlim(-0.3, len(labels) - 0.7)
        a.set_xlabel("model version")
        a.legend(fontsize=8, loc="upper right")
    ax.set(ylabel="relative RMSE (%)", ylim=(0, 1.45 * max(rmse)), title="relative RMSE")
    ax2.set(ylabel="chi²/ν (-)", title="chi²/ν against the noise")
    ax.figure.suptitle(f"the error ladder ({matrix(d)})", fontsize=10)
    return axes


def plot_discrepancy(d, ax=None, which: int = 0):
    """The hook-level correction with the strongest evidence (``which``: the next ones) against its input,
    with its one-sigma band."""
    ax = ax or figure(figsize=(6, 3.8))[1]
    entry = by_evidence(d.discrepancy)[which]
    shape = entry.shape
    x, y, s = (np.asarray(v, float) for v in (shape.x, shape.y, shape.y_std))
    unit = shape.unit
    ax.plot(x, y, "-", color="tab:blue", label=f"correction at {entry.hook}")
    ax.fill_between(x, y - s, y + s, color="tab:blue", alpha=0.25, label="± one sigma")
    ax.axhline(0.0 if unit != "-" else 1.0, color="k", lw=0.6, label="no correction (the model)")
    if entry.input != "temperature_C":
        ax.set_xscale("log")
        ax.xaxis.set_major_formatter(TICKS)
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        levels = np.unique(d.measurements.frame[entry.input].to_numpy(float))
        if len(levels) <= 8:  # a log axis inside one decade has no decade tick: label the measured levels
            ax.set_xticks(levels)
    ylabel = f"factor on {entry.hook} (-)" if unit == "-" else f"{entry.hook} ({unit})"
    head = (f"where the missing physics sits: {entry.hook}, {100 * entry.explains:.0f} % of the chi2 excess"
            if entry.significant else f"no significant discrepancy: the band at {entry.hook} holds "
                                      f"{'zero' if unit != '-' else 'x1'} everywhere")
    ax.set(xlabel=LABELS[entry.input], ylabel=ylabel, title=f"{head}\n({matrix(d)})")
    ax.legend(fontsize=8)
    return ax


def write_report(d, directory, *, title: str | None = None, truth: str | None = None, inputs: dict | None = None,
                 files=(), seed=0, configuration=None) -> Path:
    """Write summary.md, diagnosis.json, the plots and report.html to ``directory``.

    ``title`` defaults to "Diagnosis of the MODEL model: FILE"; ``truth`` (what a study hid in the data),
    ``inputs`` (settings), ``files`` (input files, hashed), ``seed`` (the bootstrap's: 0 by default) and
    ``configuration`` (the model's, None for the reference) go into the report's run block.
    """
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    write_plots(d, out)
    atomic_write(out / "summary.md", d.summary().rstrip("\n") + "\n")
    atomic_write(out / "diagnosis.json", strict_dumps(d.to_dict(), indent=2))
    result = d.to_dict()
    # each parameter with its unit; chi2/nu is the ladder's (one value per model version, in the ladder's table)
    ranking = [{**{k: v for k, v in r.items() if k != "chi2_per_dof"},
                "params": params_words(r["params"], d.effect_parameters.get(r["effect"], ()))}
               for r in result["ranking"]]
    tables = html_report.records({"the error ladder": ladder_rows(result["ladder"]),
                                  "candidate effects, first step": ranking})
    source = Path(str(d.measurements.source)).name
    said = d.headline()
    html_report.write(out, title or f"Diagnosis of the {d.model} model: {source}",
                      f"{said.text} (verdict: {d.verdict})",
                      status=said.status, truth=truth,
                      contents=html_report.Contents(frames=tables, tables=(), summary=None, captions=captions(d)),
                      run=html_report.RunBlock(inputs=inputs, files=files, seed=seed, configuration=configuration))
    return out


def captions(d) -> dict:
    """One sentence per figure of :func:`write_plots`: what it shows."""
    drive = isinstance(d, DrivetrainDiagnosis)
    outputs = "modal frequencies" if drive else "stiffness and damping"
    inputs = "the torque" if drive else "each test condition (temperature, force, frequency)"
    found = {"parity.png": f"The measured {outputs} against the predicted ones, for the calibrated baseline"
                           + (f" and the model with {', '.join(d.selected)}." if d.selected else "."),
             "residuals_baseline.png": f"The calibrated baseline's standardised residuals against {inputs}.",
             "candidates.png": "The evidence (delta BIC against the calibrated baseline) of each candidate effect at "
                               "the first step, against the null threshold.",
             "ladder.png": "The relative error and chi2/nu of each model version, from the baseline to the final "
                           "model.",
             "discrepancy.png": "The correction at the hook with the most evidence against its input, with its "
                                "one-sigma band" + ("." if by_evidence(d.discrepancy) and
                                                    by_evidence(d.discrepancy)[0].significant else
                                                    ": the band holds no correction, so it is no significant "
                                                    "discrepancy.")}
    if d.selected:
        found["residuals_final.png"] = (f"The standardised residuals of the model with {', '.join(d.selected)} "
                                        f"against {inputs}.")
    return found


def ladder_rows(ladder: list) -> list[dict]:
    """The ladder's rungs for a table: the model version in words first."""
    return [{"model version": "baseline" if not r["effects"] else "+ " + " + ".join(r["effects"]),
             **{k: v for k, v in r.items() if k != "effects"}} for r in ladder]


def write_plots(d, out: Path) -> None:
    """parity.png, residuals_baseline.png, residuals_final.png (only with a selected effect: otherwise it is the
    baseline's), candidates.png, ladder.png, discrepancy.png."""
    drive = isinstance(d, DrivetrainDiagnosis)
    fig, axes = figure(1, 1 if drive else 2, figsize=(4.8 if drive else 9.5, 4.5), squeeze=False)
    for ax, output in zip(axes[0], ("frequency",) if drive else OUTPUTS):
        plot_parity(d, output, ax)
    fig.tight_layout()  # panels side by side: no label runs into its neighbour's ticks
    save(fig, out / "parity.png")
    inputs = ("torque_Nm",) if drive else CONDITION_COLUMNS
    versions = [((), "residuals_baseline")] + ([(d.final_key, "residuals_final")] if d.selected else [])
    for key, stem in versions:
        fig, axes = figure(1, len(inputs), figsize=(4.5 * len(inputs), 3.8), squeeze=False)
        for ax, name in zip(axes[0], inputs):
            plot_residuals(d, name, ax, key)
        fig.tight_layout()
        save(fig, out / f"{stem}.png")
    fig = plot_ladder(d)[0].figure
    fig.tight_layout()
    save(fig, out / "ladder.png")
    plots = [("candidates", plot_candidates)]
    if d.discrepancy:
        plots.append(("discrepancy", plot_discrepancy))
    for stem, plot in plots:
        fig, ax = figure(figsize=(7.5, 4.2))
        plot(d, ax)
        save(fig, out / f"{stem}.png")
