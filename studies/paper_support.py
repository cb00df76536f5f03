"""[Flexible supports, Figs. 12-18] at three levels, beside the paper's own figures (the main job).

The levels (:mod:`studies.paper_support_levels`): (a) the paper's force-controlled network, "the
paper's algorithm"; (b) the same support solved at the rig's own orbit (harmonic balance of the
rig, identified as on the rig); (c) level (b) with the effect the diagnosis selects on the paper's
own few numbers. ``run(output)`` writes one PNG per figure, ``error_ladder.png``, ``claims.csv`` /
``claims.md`` (every number the paper states, each level's value and a verdict per level) and
``ladder.csv`` (the errors against the paper's damping from (a) to (c)).
"""
from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
import pandas as pd

from physics.numerics.files import atomic_write
from physics.rig import Rig
from physics.support.model import SupportModel
from physics.support.reference import RIG_SWEEP_MASS_KG
from studies import html_report
from studies.figures import close_lines, figure, save
from studies.paper_support_levels import (
    FORCES_N,
    PAPER_DAMPING_NS_PER_M,
    TEMPERATURES_C,
    TEST_FREQUENCY_HZ,
    Level,
    diagnosed_level,
    network_level,
    rig_level,
)
from studies.report_format import number

C30, C100 = PAPER_DAMPING_NS_PER_M[30.0], PAPER_DAMPING_NS_PER_M[100.0]
PAPER_CHANGE = -51.0  # % damping change 30 -> 100 degC [Flexible supports, Sec. 4.2]
ACCEPT_DAMPING, ACCEPT_CHANGE_PTS = 0.20, 10.0  # the acceptance of the diagnosed level
T_SWEEP = f"{TEST_FREQUENCY_HZ:g} Hz, 1200 N, {TEMPERATURES_C[0]:g}-{TEMPERATURES_C[-1]:g} °C"
F_SWEEP = f"{TEST_FREQUENCY_HZ:g} Hz, 30 °C, {FORCES_N[0]:g}-{FORCES_N[-1]:g} N"
LEVEL_STYLE = {"a": dict(color="tab:blue", ls="-"), "b": dict(color="tab:red", ls="--"),
               "c": dict(color="tab:green", ls="-.")}


def _change(series: pd.Series) -> float:
    """Relative change from the first to the last value of a sweep."""
    return float(series.iloc[-1] / series.iloc[0] - 1.0)


# (quantity, unit, the paper's value, value of a level, relative tolerance, note); NaN: the paper gives no number
def _rows(level: Level) -> list[tuple]:
    T, F = level.temperature, level.force
    return [
        ("first natural frequency (1200 N, 30 degC)", "Hz", 39.25, level.natural_frequency_Hz, 0.01,
         "(a) by construction of m = 311.6 kg; (b), (c): the rig's own resonance with that mass"),
        ("bearing share of the deflection (1200 N, 30 degC)", "%", 23.0, 100 * T.bearing_share.iloc[0], 0.05, ""),
        ("SFD stiffness change 30 -> 100 degC", "%", -90.0, 100 * _change(T.sfd_stiffness_N_per_m), 0.05,
         "viscosity falls by about 85 %"),
        ("total stiffness change 30 -> 100 degC", "%", np.nan, 100 * _change(T.stiffness_N_per_m), np.nan,
         "the paper: 'marginal'"),
        ("bearing stiffness change 1200 -> 3200 N (secant)", "%", 240.0, 100 * _change(F.bearing_secant_N_per_m),
         0.1, "a secant cannot exceed the force ratio of the bearing's own load (+167 % in (a))"),
        ("bearing stiffness change 1200 -> 3200 N (tangent)", "%", 240.0, 100 * _change(F.bearing_tangent_N_per_m),
         0.1, "the tangent ([Flexible supports, Eq. 13]) grows less still"),
        ("SFD stiffness change 1200 -> 3200 N", "%", 15.0, 100 * _change(F.sfd_stiffness_N_per_m), 0.1,
         "K_sfd ~ eps / (1 - eps^2)^2 grows at least as fast as the orbit"),
        ("damping at 30 degC (test)", "N s/m", C30, T.damping_Ns_per_m.iloc[0], ACCEPT_DAMPING, ""),
        ("damping at 100 degC (test)", "N s/m", C100, T.damping_Ns_per_m.iloc[-1], ACCEPT_DAMPING, ""),
        ("damping change 30 -> 100 degC", "%", PAPER_CHANGE, 100 * _change(T.damping_Ns_per_m), np.nan,
         f"verdict: within {ACCEPT_CHANGE_PTS:g} percentage points"),
    ]


def _verdict(paper: float, value: float, tol: float, unit: str) -> str:
    if np.isnan(paper):
        return "the paper gives no number"
    if np.isnan(tol):  # a change in percent: judged in percentage points
        return "agrees" if abs(value - paper) <= ACCEPT_CHANGE_PTS else "DISAGREES"
    return "agrees" if abs(value - paper) <= tol * abs(paper) else "DISAGREES"


def claims(levels: dict[str, Level]) -> pd.DataFrame:
    """Every figure the paper states, each level's value and a verdict per level.

    ``levels`` maps "a", "b", "c" (any subset, "a" first) to :class:`Level`. The columns
    ``model`` and ``verdict`` are level (a)'s, ``model_b``/``verdict_b`` and ``model_c``/``verdict_c`` the others'.
    """
    frame = None
    for key, level in levels.items():
        rows = _rows(level)
        if frame is None:
            frame = pd.DataFrame([r[:3] for r in rows], columns=["quantity", "unit", "paper"])
            frame["tolerance"], frame["note"] = [r[4] for r in rows], [r[5] for r in rows]
        suffix = "" if key == "a" else f"_{key}"
        frame[f"model{suffix}"] = [r[3] for r in rows]
        frame[f"verdict{suffix}"] = [_verdict(r[2], r[3], r[4], r[1]) for r in rows]
    return frame


def ladder(levels: dict[str, Level]) -> pd.DataFrame:
    """The error ladder: each level's damping errors against the paper's numbers and its natural frequency."""
    rows = []
    for level in levels.values():
        C = level.temperature.damping_Ns_per_m
        e30, e100 = 100 * (C.iloc[0] / C30 - 1), 100 * (C.iloc[-1] / C100 - 1)
        change = 100 * _change(C)
        ok = abs(e30) <= 100 * ACCEPT_DAMPING and abs(e100) <= 100 * ACCEPT_DAMPING and \
            abs(change - PAPER_CHANGE) <= ACCEPT_CHANGE_PTS
        rows.append({"level": level.name, "damping_30C_Ns_per_m": C.iloc[0], "damping_100C_Ns_per_m": C.iloc[-1],
                     "error_30C_pct": e30, "error_100C_pct": e100, "change_pct": change,
                     "change_error_pts": change - PAPER_CHANGE, "natural_frequency_Hz": level.natural_frequency_Hz,
                     "meets_acceptance": ok})
    return pd.DataFrame(rows)


# -- figures ---------------------------------------------------------------------------------------
def _lines(ax, levels, sweep: str, x: str, column: str, scale: float):
    for key, level in levels.items():
        data = getattr(level, sweep)
        ax.plot(data[x], data[column] * scale, lw=2, label=level.name, **LEVEL_STYLE[key])
    ax.grid(alpha=0.3)


def plot_ladder(table: pd.DataFrame, ax=None):
    """Grouped bars of the damping errors per level with the acceptance bands; returns the axes."""
    ax = ax or figure(figsize=(7, 4.2))[1]
    x = np.arange(len(table))
    width = 0.27
    for k, (col, label) in enumerate([("error_30C_pct", "C at 30 °C (%)"), ("error_100C_pct", "C at 100 °C (%)"),
                                      ("change_error_pts", "change 30→100 °C (points)")]):
        bars = ax.bar(x + (k - 1) * width, table[col], width, label=label)
        ax.bar_label(bars, fmt="%.0f", fontsize=7)
    ax.axhspan(-100 * ACCEPT_DAMPING, 100 * ACCEPT_DAMPING, color="green", alpha=0.08, label="±20 % acceptance")
    for y in (-ACCEPT_CHANGE_PTS, ACCEPT_CHANGE_PTS):
        ax.axhline(y, color="tab:green", ls=":", lw=1.2, label="±10 points (change)" if y > 0 else None)
    ax.axhline(0, color="k", lw=0.6)
    ax.set_xticks(x, [textwrap.fill(name, 18) for name in table.level], fontsize=8)  # long names: two lines
    ax.set_ylabel("error against the paper's test (% or points)")
    ax.set_title(f"Error ladder against the paper's damping, {T_SWEEP}", fontsize=9)
    ax.legend(fontsize=7)
    return ax


def figures(levels: dict[str, Level]) -> dict:
    """[Flexible supports, Figs. 12-18] with every level, by name: matplotlib figures."""
    a = levels["a"]
    out: dict = {}

    def new(name: str, title: str):
        fig, ax = figure(figsize=(6.4, 4.2))
        ax.set_title(title, fontsize=9)
        out[name] = fig
        return ax

    ax = new("fig12_stiffness_vs_temperature", f"Fig. 12: stiffness against oil temperature, {T_SWEEP}")
    _lines(ax, levels, "temperature", "temperature_C", "stiffness_N_per_m", 1e-6)
    ax.set(xlabel="oil supply temperature (°C)", ylabel="stiffness K (MN/m)", ylim=(0, None))
    ax.legend(fontsize=8)
    note_close_lines(ax)
    ax = new("fig13_damping_vs_temperature", f"Fig. 13: damping against oil temperature, {T_SWEEP}")
    _lines(ax, levels, "temperature", "temperature_C", "damping_Ns_per_m", 1e-3)
    ax.plot([30, 100], [C30 * 1e-3, C100 * 1e-3], "o", ms=8, color="goldenrod", label="paper's test (4.9e4, 2.4e4)")
    ax.set(xlabel="oil supply temperature (°C)", ylabel="damping C (kN s/m)", ylim=(0, None))
    ax.legend(fontsize=8)
    ax = new("fig14_stiffness_vs_force", f"Fig. 14: stiffness against force, {F_SWEEP}")
    _lines(ax, levels, "force", "force_N", "stiffness_N_per_m", 1e-6)
    ax.axhline(a.force.stiffness_N_per_m.iloc[0] * 1e-6, ls=":", color="gray", label="(a) linear (K at 1200 N)")
    ax.set(xlabel="force amplitude (N)", ylabel="stiffness K (MN/m)")
    ax.legend(fontsize=8)
    ax = new("fig15_damping_vs_force", f"Fig. 15: damping against force, {F_SWEEP}")
    _lines(ax, levels, "force", "force_N", "damping_Ns_per_m", 1e-3)
    ax.set(xlabel="force amplitude (N)", ylabel="damping C (kN s/m)")
    ax.legend(fontsize=8)

    fig, (ax, ax_rig) = figure(1, 2, figsize=(10, 4.4), sharey=True)
    fig.suptitle(f"Fig. 16: component stiffness change with force, {F_SWEEP}", fontsize=9)
    out["fig16_component_stiffness_vs_force"] = fig
    F = a.force
    for column, label, color in [("bearing_secant_N_per_m", "bearing secant", "tab:blue"),
                                 ("bearing_tangent_N_per_m", "bearing tangent", "tab:cyan"),
                                 ("sfd_stiffness_N_per_m", "SFD film", "tab:orange"),
                                 ("stiffness_N_per_m", "assembly", "k")]:
        ax.plot(F.force_N, 100 * (F[column] / F[column].iloc[0] - 1), lw=2, color=color, label=f"(a) {label}")
    for key in ("b", "c"):
        rig = levels.get(key)
        if rig is None:
            continue
        for column, label, color in [("bearing_secant_N_per_m", "bearing secant", "tab:blue"),
                                     ("sfd_stiffness_N_per_m", "SFD film", "tab:orange")]:
            ax_rig.plot(rig.force.force_N, 100 * (rig.force[column] / rig.force[column].iloc[0] - 1), lw=1.5,
                        color=color, label=f"({key}) {label}", **{k: v for k, v in LEVEL_STYLE[key].items()
                                                                   if k != "color"})
    for axes, title in ((ax, "(a) the paper's network"), (ax_rig, "(b), (c) at the rig's own orbit")):
        axes.plot([3200], [240], "*", ms=14, color="crimson", label="paper: bearing +240 %")
        axes.plot([3200], [15], "P", ms=11, color="darkorange", markeredgecolor="k", label="paper: SFD film +15 %")
        axes.axhline(0, color="k", lw=0.5)
        axes.set(xlabel="force amplitude (N)", title=title)
        axes.grid(alpha=0.3)
        axes.legend(fontsize=7)
        note_close_lines(axes)
    ax.set_ylabel("change from 1200 N (%)")

    ax = new("fig17_parallel_branch_vs_temperature", f"Fig. 17: the parallel branch against temperature, {T_SWEEP}")
    T = a.temperature
    T = T.assign(cage_N_per_m=T.parallel_stiffness_N_per_m - T.sfd_stiffness_N_per_m)
    b = levels.get("b")
    ax.plot(T.temperature_C, T.sfd_stiffness_N_per_m * 1e-6, lw=2, color="tab:orange", label="(a) SFD film")
    ax.plot(T.temperature_C, T.cage_N_per_m * 1e-6, lw=3, ls="--", color="tab:purple", zorder=5,
            label="squirrel cage (constant)")
    ax.plot(T.temperature_C, T.parallel_stiffness_N_per_m * 1e-6, lw=2, color="tab:blue", label="(a) cage + film")
    if b is not None:
        ax.plot(b.temperature.temperature_C, b.temperature.sfd_stiffness_N_per_m * 1e-6, lw=1.5, ls="--",
                color="tab:red", label="(b) SFD film at the rig's orbit")
    ax.set(xlabel="oil supply temperature (°C)", ylabel="stiffness (MN/m)", ylim=(0, None))
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)

    ax = new("fig18_displacement_partition", f"Fig. 18: displacement partition against force, {F_SWEEP}")
    ax.stackplot(F.force_N, F.bearing_deflection_m * 1e6, F.sfd_orbit_m * 1e6,
                 labels=["(a) bearing deflection", "(a) cage/film orbit"], alpha=0.8)
    for key in ("b", "c"):
        if key in levels:
            rig = levels[key].force
            ax.plot(rig.force_N, (rig.bearing_deflection_m + rig.sfd_orbit_m) * 1e6, color="k", lw=1.5,
                    ls=LEVEL_STYLE[key]["ls"], label=f"({key}) bearing + journal orbit amplitudes at the rig")
    ax.set(xlabel="force amplitude (N)", ylabel="displacement amplitude (µm)", ylim=(0, None))
    # below the axes: inside, the legend would cover the filled partition
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.15), ncol=2, fontsize=8)
    note_close_lines(ax)
    for fig in out.values():
        fig.tight_layout()
    return out


def note_close_lines(ax, fraction: float = 0.02) -> None:
    """Say under the axes which curves lie on top of each other (within ``fraction`` of the y range)."""
    pairs = close_lines(ax, fraction)
    if pairs:
        words = "; ".join(f"{a} and {b}" for a, b in pairs)
        ax.annotate(textwrap.fill(f"On top of each other (within {100 * fraction:.0f} % of the axis): {words}.", 90),
                    (0.0, 0.0), xycoords="axes fraction", xytext=(0, -34), textcoords="offset points", va="top",
                    fontsize=7, color="0.3")


def _markdown(table: pd.DataFrame, steps: pd.DataFrame, notes: list[str]) -> str:
    keys = [k for k in ("", "_b", "_c") if f"model{k}" in table]
    head = " | ".join(f"level {k.strip('_') or 'a'} | verdict" for k in keys)
    lines = [f"| quantity | unit | paper | {head} | note |", "|---" * (4 + 2 * len(keys)) + "|"]
    for _, row in table.iterrows():
        paper = "-" if np.isnan(row.paper) else number(row.paper)
        cells = " | ".join(f"{number(row[f'model{k}'])} | {row[f'verdict{k}']}" for k in keys)
        lines.append(f"| {row.quantity} | {row.unit} | {paper} | {cells} | {row.note} |")
    lines += ["", "## Error ladder (damping against the paper's test, 1200 N, 40 Hz)", "",
              "| level | C 30 °C (N s/m) | C 100 °C (N s/m) | error 30 °C | error 100 °C | change | "
              "change error | f_n (Hz) | acceptance |", "|---|---|---|---|---|---|---|---|---|"]
    for r in steps.itertuples():
        lines.append(f"| {r.level} | {number(r.damping_30C_Ns_per_m, 3)} | {number(r.damping_100C_Ns_per_m, 3)} | "
                     f"{r.error_30C_pct:+.1f} % | {r.error_100C_pct:+.1f} % | {r.change_pct:+.1f} % | "
                     f"{r.change_error_pts:+.1f} pts | {r.natural_frequency_Hz:.2f} | "
                     f"{'met' if r.meets_acceptance else 'not met'} |")
    return "\n".join(lines + [""] + notes) + "\n"


def _notes(levels: dict[str, Level], diagnosis, sweep_mass: Level | None) -> list[str]:
    notes = ["The paper's own numbers are few: two damping values (30 and 100 °C at 1200 N, 40 Hz), a "
             "first natural frequency that fixes only K/m, the stiffness as 'marginal' over temperature and "
             "'hardening' with force without numbers. Against four nuisances (clearance, cage stiffness, bearing "
             "gap, moving mass) and the candidates' parameters that allows at most one effect parameter (with "
             "max_effects=2 no second candidate clears the bar), and it cannot tell effects that all raise the "
             "damping level apart: the identifiability of every candidate is far below 0.1 (the call leans on "
             "the priors)."]
    if diagnosis is not None:
        c = levels["c"]
        params = ", ".join(f"{k} = {v:.4g}" for k, v in c.notes["parameters"].items()) or "none"
        nuis = ", ".join(f"{k} = {v:.4g}" for k, v in c.notes["nuisances"].items())
        ranking = "; ".join(f"{r.effect} (delta BIC {r.delta_bic:.1f})" for r in diagnosis.ranking)
        chosen = (f"selects **{c.notes['selected']}** (verdict {c.notes['verdict']}), {params}"
                  if c.notes["parameters"] else
                  f"selects no effect (verdict {c.notes['verdict']}: no candidate clears the evidence bar on "
                  f"two numbers), so level (c) is level (b) with the calibrated nuisances")
        if not c.notes["parameters"] and c.notes.get("best_fit"):
            name, chi2_nu = c.notes["best_fit"]
            chosen += (f". Two numbers support no effect: the closest single candidate, {name}, still leaves "
                       f"chi2/nu {chi2_nu:.3g} (baseline {c.notes['baseline_chi2_per_dof']:.3g}), and the candidates "
                       f"cannot be told apart. Best supported: {c.notes['explanation']}")
        notes += ["", f"Level (c): diagnose(model='rig') {chosen}; calibrated nuisances {nuis}.", "",
                  f"Ranking of the candidates on these two points: {ranking}."]
    if sweep_mass is not None:
        C = sweep_mass.temperature.damping_Ns_per_m
        notes += ["", f"With the rig mass from the rig's own sweep ({RIG_SWEEP_MASS_KG:g} kg instead of 311.6 kg) "
                      f"the 40 Hz test sits on the resonance and the balance has several orbits; on its smallest "
                      f"the damping is {C.iloc[0]:.3g} -> {C.iloc[-1]:.3g} N s/m ({100 * _change(C):+.0f} %), "
                      f"f_n {sweep_mass.natural_frequency_Hz:.2f} Hz (docs/support-model.md)."]
    return notes


def run(output: str | Path, model: SupportModel | None = None, diagnose_level_c: bool = True) -> pd.DataFrame:
    """Run the study into the folder ``output``; return the claims table (three levels, or (a), (b))."""
    model = model or SupportModel.reference()
    out = Path(output)
    out.mkdir(parents=True, exist_ok=True)
    levels = {"a": network_level(model), "b": rig_level(Rig(support=model))}
    diagnosis = None
    if diagnose_level_c:
        levels["c"], diagnosis = diagnosed_level(levels["b"])
    sweep_mass = rig_level(Rig(support=model.with_(mass=RIG_SWEEP_MASS_KG)), f"(b) at {RIG_SWEEP_MASS_KG:g} kg")
    table = claims(levels)
    steps = ladder(levels)
    for name, fig in figures(levels).items():
        save(fig, out / f"{name}.png")
    save(plot_ladder(steps).figure, out / "error_ladder.png")
    for key, level in levels.items():
        atomic_write(out / f"sweep_temperature_{key}.csv", level.temperature.to_csv(index=False))
        atomic_write(out / f"sweep_force_{key}.csv", level.force.to_csv(index=False))
    atomic_write(out / "claims.csv", table.to_csv(index=False))
    atomic_write(out / "ladder.csv", steps.to_csv(index=False))
    atomic_write(out / "claims.md", _markdown(table, steps, _notes(levels, diagnosis, sweep_mass)))
    last = list(levels)[-1]  # the highest level run: (c), or (b) without the diagnosis
    column = "verdict" if last == "a" else f"verdict_{last}"
    verdicts = ", ".join(f"{n} {v}" for v, n in table[column].value_counts().items())
    html_report.write(out, f"Flexible supports, Figs. 12-18: the paper beside the model at {len(levels)} levels",
                      f"{len(table)} claims of the paper, level ({last}): {verdicts}",
                      contents=html_report.Contents(text_files=("claims.md",), tables=(), summary=None),
                      run=html_report.RunBlock(
                          inputs={"levels": ", ".join(f"({k})" for k in levels),
                                  "diagnosis of level (c)": "bootstrap seed 0, 200 replicates" if diagnose_level_c
                                  else "not run"},
                          seed=0 if diagnose_level_c else "none: no random draw", configuration=model.configuration))
    return table
