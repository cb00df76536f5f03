"""Study: the virtual rig's identified K and C beside the network model over the paper's test matrix.

Matrix ([Flexible supports, Table 1]): 30-100 degC at 1200 N, and 1200 / 2200 / 3200 N at 30 degC,
all at 40 Hz, five repeats with the paper-like sensor chain (:meth:`Sensors.seed_rig`). Three numbers per
condition:

- the network model (``SupportModel``): force controlled, the support carries the shaker force F;
- the rig's first-harmonic balance (``physics.rig.harmonic_balance``): the same components at
  the orbit the rig actually runs, which the shaft mass amplifies near resonance;
- the rig itself, time-domain, identified as on the real rig (``physics.rig.identification``).

The difference model -> harmonic balance is the dynamic amplification of the orbit (at 40 Hz,
next to the 39.25 Hz resonance, the support carries about three times F, the journal runs at
eps ~ 0.7-0.9, and the film's K and C grow with eps); harmonic balance -> rig is what the
first harmonic leaves out (ball-pass ripple, harmonics of the nonlinear film and balls, the
sensors). ``run_sweep`` runs the paper's 20-320 Hz swept-sine test (waterfall, [Flexible supports, Fig. 10]).
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from physics.numerics.files import atomic_write
from physics.numerics.spectra import amplitude_spectrum
from physics.rig import Rig, harmonic_balance, simulate
from physics.rig.identification import identify
from physics.rig.sensors import Sensors, measure
from physics.rig.sweep import (
    mean_of_directions,
    model_natural_frequency,
    natural_frequency,
    sweep_test,
    tracked_response,
    waterfall,
)
from physics.support import network
from physics.support.model import POINT_COLUMNS
from studies import html_report
from studies.figures import condition, figure, label, save

SEED_MATRIX = pd.DataFrame({
    "temperature_C": [30.0, 40.0, 50.0, 60.0, 70.0, 80.0, 90.0, 100.0, 30.0, 30.0],
    "force_N": [1200.0] * 8 + [2200.0, 3200.0],
    "frequency_Hz": [40.0] * 10,
})


def compare(conditions: pd.DataFrame, rig: Rig, duration_s: float, sensors: Sensors, repeats: int = 5,
            seed: int = 0, progress: bool = True) -> tuple[pd.DataFrame, object]:
    """One row per condition: model, harmonic balance, rig (mean and std over sensor repeats), harmonics."""
    cond = {c: conditions[c].to_numpy(dtype=float) for c in POINT_COLUMNS}
    record = simulate(rig, cond, duration_s, progress=progress)
    model = network.solve(rig.support, cond["temperature_C"], cond["force_N"], cond["frequency_Hz"])
    hb = harmonic_balance(rig, cond)
    omega = 2 * np.pi * cond["frequency_Hz"]
    Z_hb = cond["force_N"] / hb.shaft_phasor
    clean = identify(record.force_N, record.disp_m, record.sample_rate_Hz, cond["frequency_Hz"], record.mass_kg)
    rng = np.random.default_rng(seed)
    K_rep, C_rep = [], []
    for _ in range(repeats):  # sensor repeats of the whole batch
        meas = measure(sensors, record.time_s, record.force_N, record.disp_m, record.velocity_m_per_s,
                       cond["frequency_Hz"], rng)
        ident = identify(meas.force_N, meas.disp_m, record.sample_rate_Hz, cond["frequency_Hz"], record.mass_kg,
                         meas.phase_lag_rad)
        K_rep.append(ident.stiffness_N_per_m[:, 0])
        C_rep.append(ident.damping_Ns_per_m[:, 0])
    K_rep, C_rep = np.array(K_rep), np.array(C_rep)
    freqs, spec = amplitude_spectrum(record.disp_m[:, :, 0], record.sample_rate_Hz, axis=1)
    fundamental = np.abs(np.take_along_axis(spec, np.argmin(np.abs(freqs[None, :] - cond["frequency_Hz"][:, None]),
                                                              axis=1)[:, None], axis=1))[:, 0]

    def line(k):
        idx = np.argmin(np.abs(freqs[None, :] - k * cond["frequency_Hz"][:, None]), axis=1)
        return np.abs(spec[np.arange(len(idx)), idx]) / fundamental

    table = pd.DataFrame({
        **{k: v for k, v in cond.items()},
        "model_stiffness_N_per_m": model.stiffness_N_per_m,
        "model_damping_Ns_per_m": model.damping_Ns_per_m,
        "model_eccentricity_ratio": model.eccentricity_ratio,
        "hb_stiffness_N_per_m": Z_hb.real + rig.support.mass * omega**2,
        "hb_damping_Ns_per_m": Z_hb.imag / omega,
        "hb_eccentricity_ratio": np.abs(hb.journal_phasor) / rig.support.sfd.c,
        "hb_support_force_N": np.abs(hb.K_b * (hb.shaft_phasor - hb.journal_phasor)),
        "hb_film_temperature_C": hb.film_temperature_C,
        "rig_clean_stiffness_N_per_m": clean.stiffness_N_per_m[:, 0],
        "rig_clean_damping_Ns_per_m": clean.damping_Ns_per_m[:, 0],
        "rig_clean_stiffness_y_N_per_m": clean.stiffness_N_per_m[:, 1],
        "rig_stiffness_N_per_m": K_rep.mean(axis=0),
        "rig_stiffness_sigma": K_rep.std(axis=0, ddof=1) if repeats > 1 else np.nan,
        "rig_damping_Ns_per_m": C_rep.mean(axis=0),
        "rig_damping_sigma": C_rep.std(axis=0, ddof=1) if repeats > 1 else np.nan,
        "rig_max_eccentricity_ratio": record.max_eccentricity_ratio,
        "rig_film_temperature_C": record.film_temperature_C,
        "harmonic_2": line(2), "harmonic_3": line(3),
        "ball_pass_ripple": line(rig.support.bearing.Z),
    })
    return table, record


def plot_against(table: pd.DataFrame, x: str, y: str, ax=None):
    """Model, harmonic balance and rig (mean +- 1 sigma) of output ``y`` ('stiffness' or 'damping') against ``x``."""
    ax = ax or figure(figsize=(5, 3.5))[1]
    unit, scale = ("N_per_m", 1e-6) if y == "stiffness" else ("Ns_per_m", 1e-3)  # MN/m, kN s/m
    ax.plot(table[x], scale * table[f"model_{y}_{unit}"], "o-", label="network model (force controlled)")
    ax.plot(table[x], scale * table[f"hb_{y}_{unit}"], "s--", label="network at the rig's orbit (harmonic balance)")
    ax.errorbar(table[x], scale * table[f"rig_{y}_{unit}"], yerr=scale * table[f"rig_{y}_sigma"], fmt="^",
                capsize=3, label="virtual rig, identified (mean ± 1 σ of 5 repeats)")
    ax.set_xlabel(label(x))
    ax.set_ylabel(label(f"{y}_{unit}", scale))
    fixed = table.drop(columns=x)
    ax.set_title(f"{y}, at " + condition(**{c: fixed[c].iloc[0] for c in POINT_COLUMNS
                                           if c != x and fixed[c].nunique() == 1}), fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    return ax


def plot_signals(record, k: int = 0, ax=None, conditions: pd.DataFrame | None = None):
    """Force and displacement of test ``k`` ([Flexible supports, Fig. 11]): the first 0.1 s, the
    force on the left axis, the displacement on the right, one legend for both; the title names
    row ``k`` of ``conditions`` (the batch's conditions) when given; returns the force axes."""
    ax = ax or figure(figsize=(6, 3.5))[1]
    n = min(record.time_s.size, int(0.1 * record.sample_rate_Hz))
    force = ax.plot(record.time_s[:n], record.force_N[k, :n, 0], "C0", label="shaker force, x (left axis)")
    ax2 = ax.twinx()
    ax2.grid(False)
    disp = ax2.plot(record.time_s[:n], 1e6 * record.disp_m[k, :n, 0], "C1",
                    label="shaft displacement, x (right axis)")
    ax.set_xlabel(label("time_s"))
    ax.set_ylabel(label("force_N", what="shaker force"), color="C0")
    ax2.set_ylabel(label("disp_m", 1e6), color="C1")
    ax.legend(handles=force + disp, fontsize=7, loc="upper right")
    at = "" if conditions is None else ", " + condition(
        **{c: float(conditions[c].iloc[k]) for c in POINT_COLUMNS})
    ax.set_title(f"virtual rig signals{at}", fontsize=10)
    return ax


def plot_waterfall(wf, k: int = 0, ax=None):
    """Amplitude-frequency-time map ([Flexible supports, Fig. 10]), log colour scale."""
    ax = ax or figure(figsize=(6, 4))[1]
    amp = np.maximum(wf.amplitude_m[k] * 1e6, 1e-6)
    mesh = ax.pcolormesh(wf.frequency_Hz, wf.time_s, np.log10(amp), shading="auto")
    ax.plot(wf.excitation_Hz[k], wf.time_s, "w:", lw=0.8, label="excitation")
    ax.set_xlabel(label("frequency_Hz"))
    ax.set_ylabel(label("time_s"))
    ax.figure.colorbar(mesh, ax=ax, label="log10 of the amplitude in µm (-)")
    return ax


def run(output: str | Path, duration_s: float = 0.5, sweep_duration_s: float = 0.0, progress: bool = True,
        conditions: pd.DataFrame | None = None, rig: Rig | None = None) -> pd.DataFrame:
    """Write the comparison table, figures and a summary into the folder ``output``; returns the table.

    ``sweep_duration_s`` > 0 adds the swept-sine test of :func:`run_sweep` (up and down).
    """
    output = Path(output)
    output.mkdir(parents=True, exist_ok=True)
    conditions = SEED_MATRIX if conditions is None else conditions
    rig = rig or Rig()
    table, record = compare(conditions, rig, duration_s, Sensors.seed_rig(), progress=progress)
    atomic_write(output / "rig_vs_model.csv", table.to_csv(index=False))
    thermal = table[table.force_N == 1200.0]
    load = table[table.temperature_C == 30.0]
    for name, frame, x in (("temperature", thermal, "temperature_C"), ("force", load, "force_N")):
        fig, axes = figure(1, 2, figsize=(10, 3.8))
        plot_against(frame, x, "stiffness", axes[0])
        plot_against(frame, x, "damping", axes[1])
        fig.tight_layout()
        save(fig, output / f"rig_vs_model_{name}.png")
    fig, ax = figure(figsize=(6, 3.5))
    plot_signals(record, 0, ax, conditions)
    fig.tight_layout()
    first = conditions.iloc[0]
    save(fig, output / f"signals_{first.frequency_Hz:g}Hz_{first.force_N:g}N.png")
    atomic_write(output / "README.md", summary_text(table))
    if sweep_duration_s > 0:
        run_sweep(output, 30.0, 1200.0, 20.0, 320.0, sweep_duration_s, progress=progress, report=False)
    r = table.iloc[0]
    html_report.write(output, "Virtual rig against the network model",
                      f"at {condition(r.temperature_C, r.force_N, r.frequency_Hz)} the rig identifies K "
                      f"{r.rig_stiffness_N_per_m / r.model_stiffness_N_per_m - 1:+.0%} and C "
                      f"{r.rig_damping_Ns_per_m / r.model_damping_Ns_per_m - 1:+.0%} against the force-controlled "
                      f"network; the network at the rig's orbit agrees within "
                      f"{abs(r.rig_clean_stiffness_N_per_m / r.hb_stiffness_N_per_m - 1):.1e} (K)",
                      contents=html_report.Contents(summary="sweep_summary.json"),
                      run=html_report.RunBlock(inputs=dict(duration_s=duration_s, sweep_duration_s=sweep_duration_s,
                                                           conditions=len(conditions)),
                                               seed=0, configuration=rig.support.configuration))  # the sensors' noise
    return table


def summary_text(table: pd.DataFrame) -> str:
    r = table.iloc[0]
    return (
        "# Virtual rig vs network model (40 Hz)\n\n"
        f"At 30 degC, 1200 N the network model gives K = {r.model_stiffness_N_per_m:.4g} N/m, "
        f"C = {r.model_damping_Ns_per_m:.4g} N s/m at a journal orbit eps = {r.model_eccentricity_ratio:.3f}. "
        f"The rig identifies K = {r.rig_stiffness_N_per_m:.4g} N/m, C = {r.rig_damping_Ns_per_m:.4g} N s/m: "
        f"40 Hz lies next to the resonance, the shaft mass amplifies the orbit and the support carries "
        f"{r.hb_support_force_N:.0f} N instead of {r.force_N:.0f} N; the journal runs at eps = "
        f"{r.hb_eccentricity_ratio:.3f}, where the pi film is much stiffer and more damping. The network evaluated "
        f"at that orbit (harmonic balance) gives K = {r.hb_stiffness_N_per_m:.4g}, C = {r.hb_damping_Ns_per_m:.4g}: "
        "it accounts for the whole difference but for "
        f"{abs(r.rig_clean_stiffness_N_per_m / r.hb_stiffness_N_per_m - 1):.1e} (K) and "
        f"{abs(r.rig_clean_damping_Ns_per_m / r.hb_damping_Ns_per_m - 1):.1e} (C), what the harmonics leave "
        f"(2nd / 3rd harmonic {r.harmonic_2:.1e} / {r.harmonic_3:.1e} of the fundamental, ball-pass ripple "
        f"{r.ball_pass_ripple:.1e}). The journal mass (2 kg) is part of the rig, not of the network model.\n\n"
        "Columns of rig_vs_model.csv: model_* (force-controlled network), hb_* (network at the rig's orbit), "
        "rig_clean_* (rig, ideal sensors), rig_* (mean of 5 repeats through the paper-like sensor chain, with sigma).\n"
    )


def run_sweep(output: str | Path, temperature_C: float = 30.0, force_N: float = 1200.0, f0: float = 20.0,
              f1: float = 320.0, duration_s: float = 30.0, progress: bool = True, rig: Rig | None = None,
              report: bool = True) -> dict:
    """The swept-sine test: waterfall figure, tracked K and C, f_n beside the model's; returns the summary
    (and, with ``report``, writes the folder's ``report.html``)."""
    output = Path(output)
    output.mkdir(parents=True, exist_ok=True)
    rig = rig or Rig()
    record = sweep_test(rig, dict(temperature_C=[temperature_C], force_N=[force_N]), f0, f1, duration_s,
                        both_directions=True, progress=progress)
    wf = waterfall(record)
    response = tracked_response(record)
    per_direction = natural_frequency(response)
    fn = mean_of_directions(per_direction).iloc[0]  # up_Hz: the paper's protocol; down_Hz: the hysteresis
    atomic_write(output / "sweep_response.csv", response.to_frame().to_csv(index=False))
    fig, axes = figure(1, 2, figsize=(11, 4))
    plot_waterfall(wf, 0, axes[0])
    axes[1].semilogy(response.frequency_Hz[0], 1e6 * response.amplitude_m[0], label="up")
    axes[1].semilogy(response.frequency_Hz[1], 1e6 * response.amplitude_m[1], label="down")
    axes[1].axvline(fn.up_Hz, color="k", ls=":", label=f"f_n = {fn.up_Hz:.2f} Hz (up sweep)")
    axes[1].set_xlabel(label("frequency_Hz"))
    axes[1].set_ylabel(label("orbit_amplitude_m", 1e6))
    axes[1].legend()
    axes[0].set_title(f"swept sine {f0:g}-{f1:g} Hz, up and down, {condition(temperature_C, force_N)}", fontsize=10)
    axes[1].set_title("orbit amplitude tracked at the excitation frequency", fontsize=10)
    fig.tight_layout()
    save(fig, output / "sweep_waterfall.png")
    model = rig.support
    # the support force at the rig's resonance: harmonic balance at the rig's f_n
    hb = harmonic_balance(rig, dict(temperature_C=temperature_C, force_N=force_N, frequency_Hz=fn.up_Hz))
    support_force = float(np.abs(hb.K_b * (hb.shaft_phasor - hb.journal_phasor))[0])
    summary = {
        "temperature_C": temperature_C, "force_N": force_N, "sweep_Hz": [f0, f1], "duration_s": duration_s,
        "rig_natural_frequency_Hz": float(fn.up_Hz),
        "rig_natural_frequency_down_sweep_Hz": float(fn.down_Hz),
        "rig_peak_frequency_Hz": float(fn.peak_frequency_Hz),
        "support_force_at_resonance_N": support_force,
        "model_natural_frequency_at_shaker_force_Hz": float(model_natural_frequency(model, temperature_C, force_N)[0]),
        "model_natural_frequency_at_support_force_Hz": float(model_natural_frequency(model, temperature_C,
                                                                                      support_force)[0]),
    }
    atomic_write(output / "sweep_summary.json", json.dumps(summary, indent=2))
    if report:
        html_report.write(output, "Swept-sine test of the virtual rig",
                          f"rig f_n = {fn.up_Hz:.2f} Hz (up sweep), model at the support force "
                          f"{summary['model_natural_frequency_at_support_force_Hz']:.2f} Hz",
                          contents=html_report.Contents(summary="sweep_summary.json"),
                          run=html_report.RunBlock(inputs=dict(f0_Hz=f0, f1_Hz=f1, duration_s=duration_s), seed=0,
                                                   configuration=model.configuration))
    return summary


__all__ = ["SEED_MATRIX", "compare", "plot_against", "plot_signals", "plot_waterfall", "run", "run_sweep",
           "summary_text"]
