"""Run-up study of the reduced drivetrain [E-bike drive units, Secs. 2.4 and 3.2-3.3]: Campbell diagrams at
low and high torque side by side with the predicted resonance crossings, the averaged order
spectrum, the steady-state spectrum at 1000 rpm, the torsional resonance passing (Fig. 7b
analogue) and the bearing-force spectrum of the run-up (Fig. 8b analogue).
"""
from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
import scipy.signal as ss

from physics.drivetrain import DrivetrainModel, signals
from physics.drivetrain.runup import Excitation, Ramp, RunUp, drivetrain_drive, simulate_runup
from physics.numerics.files import atomic_write
from studies import html_report
from studies.figures import figure, save, signal_label, signal_unit

COLOURS = ("tab:blue", "tab:red")  # low and high torque

# signals searched for resolved crossings: the torque signal, the paper's P5,z, two bearing forces
CROSSING_SIGNALS = ("freewheel_torque", "P5:axial", "bearing:output:3:y", "bearing:rotor:2:y")
FLOOR = 1e-4  # the order spectrum's lowest decade shown, of the normalised amplitude


@dataclass(frozen=True)
class RunupConfig:
    """Settings of the study (defaults: the paper's run-up and analyses).

    Attributes
    ----------
    torques_Nm : tuple of float
        Output torques of the low- and high-torque run-ups [N m].
    n_end_rpm, duration_s : float
        Ramp 0 -> n_end in duration_s (seed: 10 s) [1/min, s].
    fs_Hz : float
        Output rate (seed: 20 kHz).
    steady_rpm, steady_s : float
        Speed and length of the steady-state run [1/min, s].
    signal : str
        Signal of the Campbell diagram and spectra (seed: P5,z, the axial acceleration at P5).
    force_signal, torque_signal : str
        Bearing force of the Fig. 8b analogue, torque of the Fig. 7b analogue.
    resolution_Hz, order_resolution : float
        Spectrogram / spectrum resolution (25 Hz) and order resolution (0.005).
    max_order : float
        Highest order of the order spectrum.
    f_max_Hz : float
        Modes above are not used for crossings.
    scheme : str
        Integrator: "hht" (the seed's HHT-alpha, alpha = 0.3) or "chung-hulbert" (rho_inf = 0.8).
    noise_Nm : float
        Broadband motor-torque noise of the steady run [N m] (standard deviation at fs), which
        makes its spectrum show the resonances. The run-up is noise free, like the paper's
        simulation: noise would lift the order tracks of weakly seen modes into false peaks.
    """

    torques_Nm: tuple[float, float] = (5.0, 80.0)
    n_end_rpm: float = 5000.0
    duration_s: float = 10.0
    fs_Hz: float = 20_000.0
    steady_rpm: float = 1000.0
    steady_s: float = 4.0
    signal: str = "P5:axial"
    force_signal: str = "bearing:output:3:y"
    torque_signal: str = "freewheel_torque"
    resolution_Hz: float = 25.0
    order_resolution: float = 0.005
    max_order: float = 30.0
    f_max_Hz: float = 5000.0
    scheme: str = "hht"
    noise_Nm: float = 0.05
    excitation: Excitation = field(default_factory=Excitation)

    @classmethod
    def quick(cls) -> RunupConfig:
        """A short check: 3 s ramp at 10 kHz, order resolution 0.01."""
        return cls(duration_s=3.0, fs_Hz=10_000.0, steady_s=1.5, order_resolution=0.01, f_max_Hz=4000.0)


@dataclass(frozen=True)
class LoadCase:
    """One torque: modes, run-up, steady run, analyses and crossings."""

    torque_Nm: float
    modes: pd.DataFrame
    runup: RunUp
    steady: RunUp
    campbell: signals.Campbell
    order_spectrum: signals.Spectrum
    steady_spectrum: signals.Spectrum
    crossings: pd.DataFrame
    wall_s: float


def run_load_case(model: DrivetrainModel, torque: float, cfg: RunupConfig, progress: bool = False) -> LoadCase:
    ramp = Ramp(0.0, cfg.n_end_rpm, 0.0, cfg.duration_s)
    modes = model.modal(torque_Nm=torque)
    drive = drivetrain_drive(model, torque)
    start = time.perf_counter()
    run = simulate_runup(drive, ramp, cfg.excitation, fs_Hz=cfg.fs_Hz, scheme=cfg.scheme, progress=progress)
    wall = time.perf_counter() - start
    steady_exc = Excitation(**{**asdict(cfg.excitation), "noise_Nm": cfg.noise_Nm})
    steady = simulate_runup(drive, Ramp.steady(cfg.steady_rpm, cfg.steady_s), steady_exc, fs_Hz=cfg.fs_Hz, seed=0,
                            scheme=cfg.scheme)
    x = run.signal(cfg.signal)
    f, zeta = modes.frequency_Hz, modes.damping_ratio
    keep = f <= cfg.f_max_Hz
    predicted = signals.predicted_crossings(
        f[keep], run.orders.order.unique(), (0.06 * cfg.n_end_rpm, cfg.n_end_rpm), zeta[keep], ramp.alpha
    )
    tables = []
    for name in CROSSING_SIGNALS:
        mc = signals.measured_crossings(
            run.signal(name), run.fs_Hz, run.angle_rad, run.speed_rpm, predicted, run.orders.order
        )
        tables.append(mc.assign(signal=name))
    crossings = pd.concat(tables, ignore_index=True).assign(torque_Nm=torque)
    tail = steady.t >= min(0.5, cfg.steady_s / 3)
    return LoadCase(
        torque_Nm=torque,
        modes=modes.to_frame(),
        runup=run,
        steady=steady,
        campbell=signals.campbell(x, run.fs_Hz, run.speed_rpm, cfg.resolution_Hz),
        order_spectrum=signals.order_spectrum(x, run.fs_Hz, run.angle_rad, cfg.order_resolution, cfg.max_order),
        steady_spectrum=signals.spectrum(steady.signal(cfg.signal)[tail], steady.fs_Hz, cfg.resolution_Hz),
        crossings=crossings,
        wall_s=wall,
    )


# ------------------------------------------------------------------ plots
def plot_campbell(case: LoadCase, cfg: RunupConfig, ax=None):
    """Spectrogram (dB) against rotor speed with order lines, mode lines and the crossings."""
    ax = ax if ax is not None else figure()[1]
    cb = case.campbell
    sel = cb.frequency_Hz <= cfg.f_max_Hz
    level = cb.power_dB[sel]
    mesh = ax.pcolormesh(
        cb.speed_rpm,
        cb.frequency_Hz[sel],
        level,
        shading="nearest",
        cmap="viridis",
        vmin=level.max() - 80.0,
        vmax=level.max(),
    )
    n = np.array([0.0, cfg.n_end_rpm])
    for order in case.runup.orders.order.unique():
        ax.plot(n, order * n / 60, "w--", lw=0.6, alpha=0.7)
    for fk in case.modes.frequency_Hz[case.modes.frequency_Hz <= cfg.f_max_Hz]:
        ax.axhline(fk, color="w", lw=0.3, alpha=0.4)
    c = case.crossings[case.crossings.signal == cfg.signal]
    ax.plot(c.speed_rpm, c.frequency_Hz, "o", mfc="none", mec="tab:red", ms=4, label="predicted (f = order n / 60)")
    ok = c[c.resolved]
    ax.plot(ok.measured_rpm, ok.frequency_Hz, "x", color="tab:orange", ms=6, label="resolved run-up peak")
    ax.set(
        xlim=(0, cfg.n_end_rpm),
        ylim=(0, cfg.f_max_Hz),
        xlabel="rotor speed [1/min]",
        ylabel="frequency [Hz]",
        title=f"{signal_label(cfg.signal)}, T = {case.torque_Nm:g} N m",
    )
    ax.legend(loc="upper left", fontsize=7)
    ax.figure.colorbar(mesh, ax=ax, label="power [dB]")
    return ax


def plot_order_spectrum(cases: list[LoadCase], ax=None):
    """Min-max normalised RMS order amplitude (rotor = order 1), on a log scale down to 1e-4 of the peak.

    On a linear scale the mesh order's peak hides every other order and the torques' curves lie on top
    of each other; in decades the sidebands, the chain orders and the torques' differences read. Each
    later torque is drawn dashed so that an earlier one underneath stays visible."""
    ax = ax if ax is not None else figure()[1]
    for i, case in enumerate(cases):
        s = case.order_spectrum
        ax.semilogy(s.frequency, np.maximum(signals.minmax_normalise(s.rms), FLOOR), lw=0.8,
                    ls="-" if i == 0 else (0, (4, 2)), color=COLOURS[i % len(COLOURS)],
                    label=f"T = {case.torque_Nm:g} N m")
    ax.set(
        xlabel="order [-]",
        ylabel="normalised RMS amplitude [-]",
        ylim=(FLOOR, 2.0),
        title=f"averaged order spectrum (resolution {cases[0].order_spectrum.resolution:g})",
    )
    ax.legend(loc="upper left")
    return ax


def plot_steady_spectrum(cases: list[LoadCase], cfg: RunupConfig, ax=None):
    """Steady-state spectrum at cfg.steady_rpm with the modal frequencies of each load point."""

    def curve(case):
        s = case.steady_spectrum
        return s.frequency[s.frequency <= cfg.f_max_Hz], s.rms[s.frequency <= cfg.f_max_Hz]

    ax = _per_case(cases, ax, curve, log=True, xlabel="frequency [Hz]",
                   ylabel=f"{signal_label(cfg.signal)}, RMS ({signal_unit(cfg.signal)})",
                   title=f"steady state at {cfg.steady_rpm:g} 1/min (RBW {cfg.resolution_Hz:g} Hz); dotted: modes")
    for case, colour in zip(cases, COLOURS):
        for fk in case.modes.frequency_Hz[case.modes.frequency_Hz <= cfg.f_max_Hz]:
            ax.axvline(fk, color=colour, lw=0.4, ls=":")
    return ax


def _per_case(cases: list[LoadCase], ax, curve, log: bool = False, **labels):
    """One line per load case (``curve(case) -> (x, y)``) in the low / high colours, labelled by torque."""
    ax = ax if ax is not None else figure()[1]
    for case, colour in zip(cases, COLOURS):
        x, y = curve(case)
        (ax.semilogy if log else ax.plot)(x, y, color=colour, lw=0.8, label=f"T = {case.torque_Nm:g} N m")
    ax.set(**labels)
    ax.legend()
    return ax


def plot_torsional_resonance(cases: list[LoadCase], cfg: RunupConfig, ax=None):
    """Fig. 7b analogue: the order-1 amplitude of the torque signal against excitation frequency."""
    bw = max(0.2 * cfg.n_end_rpm / 60 / 10, 2.0)

    def curve(case):
        run = case.runup
        f_rot = run.speed_rpm / 60
        amp = signals.order_track(run.signal(cfg.torque_signal), run.fs_Hz, run.angle_rad, 1.0, bw)
        return f_rot[f_rot > 5], amp[f_rot > 5]

    ax = _per_case(
        cases,
        ax,
        curve,
        xlabel="excitation frequency, order 1 [Hz]",
        ylabel=f"{signal_label(cfg.torque_signal)}, order 1 ({signal_unit(cfg.torque_signal)})",
        title="first torsional mode passing (dotted: modal frequency)",
    )
    for case, colour in zip(cases, COLOURS):
        ax.axvline(case.modes.frequency_Hz.iloc[0], color=colour, ls=":", lw=0.8)
    return ax


def plot_bearing_force_spectrum(cases: list[LoadCase], cfg: RunupConfig, ax=None):
    """Fig. 8b analogue: spectrum of a bearing force over the whole run-up, low vs high torque."""

    def curve(case):
        run = case.runup
        f, P = ss.welch(run.signal(cfg.force_signal), run.fs_Hz, nperseg=int(run.fs_Hz / cfg.resolution_Hz),
                        scaling="spectrum")
        return f[f <= cfg.f_max_Hz], np.sqrt(P[f <= cfg.f_max_Hz])

    return _per_case(cases, ax, curve, log=True, xlabel="frequency [Hz]",
                     ylabel=f"{signal_label(cfg.force_signal)}, RMS (N)",
                     title="bearing force over the run-up")


# ------------------------------------------------------------------ the study
def run(output: str | Path, cfg: RunupConfig = RunupConfig(), model: DrivetrainModel | None = None,
        progress: bool = True) -> dict:
    """Run both load cases, write figures, tables and ``summary.json`` into ``output``; return the summary."""
    out = Path(output)
    out.mkdir(parents=True, exist_ok=True)
    model = model or DrivetrainModel.reference()
    model.spring_rates(np.asarray(cfg.torques_Nm, float))  # both load points valid before anything runs
    cases = [run_load_case(model, T, cfg, progress) for T in cfg.torques_Nm]
    fig, axes = figure(1, 2, figsize=(13, 5), sharey=True)
    for case, ax in zip(cases, axes):
        plot_campbell(case, cfg, ax)
    fig.tight_layout()
    save(fig, out / "campbell.png")
    for name, plot in (
        ("order_spectrum", lambda ax: plot_order_spectrum(cases, ax)),
        ("steady_spectrum", lambda ax: plot_steady_spectrum(cases, cfg, ax)),
        ("torsional_resonance", lambda ax: plot_torsional_resonance(cases, cfg, ax)),
        ("bearing_force_spectrum", lambda ax: plot_bearing_force_spectrum(cases, cfg, ax)),
    ):
        fig, ax = figure(figsize=(8, 4.5))
        plot(ax)
        fig.tight_layout()
        save(fig, out / f"{name}.png")
    crossings = pd.concat([c.crossings for c in cases], ignore_index=True)
    atomic_write(out / "crossings.csv", crossings.to_csv(index=False))
    atomic_write(out / "modes.csv", pd.concat([c.modes for c in cases], ignore_index=True).to_csv(index=False))
    resolved = crossings[crossings.resolved]
    summary = {
        "config": {k: v for k, v in asdict(cfg).items() if k != "excitation"} | {"excitation": asdict(cfg.excitation)},
        "load_cases": [
            {
                "torque_Nm": c.torque_Nm,
                "first_mode_Hz": float(c.modes.frequency_Hz.iloc[0]),
                "simulated_s": cfg.duration_s,
                "wall_s": c.wall_s,
                "simulated_per_wall": cfg.duration_s / c.wall_s,
                "resolved_crossings": int(c.crossings.resolved.sum()),
                "max_abs_deviation": float(np.abs(c.crossings.deviation[c.crossings.resolved]).max())
                if c.crossings.resolved.any()
                else None,
            }
            for c in cases
        ],
        "resolved_crossings_within_2_percent": bool((np.abs(resolved.deviation) < 0.02).all()),
        "paper_wall_s_for_10_s": 19 * 3600 + 34 * 60,  # the source paper's own run time, for comparison
        "configuration": model.configuration.to_dict() if model.configuration else None,
    }
    atomic_write(out / "summary.json", json.dumps(summary, indent=2, default=float))
    html_report.write(out, "Drivetrain run-up at low and high torque",
                      f"{len(resolved)} resolved resonance crossings, "
                      f"{'all' if summary['resolved_crossings_within_2_percent'] else 'NOT all'} within 2 % of the "
                      "predicted speed", status="ok" if summary["resolved_crossings_within_2_percent"] else "warning",
                      run=html_report.RunBlock(  # the excitation's noise: seed 0
                          inputs=summary["config"] | {"configuration": model.configuration_label()}, seed=0,
                          configuration=model.configuration))
    return summary
