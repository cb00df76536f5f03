"""``twinrig rig simulate|sweep``, ``twinrig identify`` and ``twinrig study rig-vs-model``.

    twinrig rig simulate CONDITIONS.csv -o DIR [--duration S] [--preset ideal|seed] [--force-noise N]
                         [--disp-noise M] [--sensitivity-error E] [--disp-delay S] [--lag-residual R]
                         [--adc-bits B] [--repeats R] [--seed S]
    twinrig rig sweep -o DIR [--temperature T] [--force F] [--f0 F0] [--f1 F1] [--duration S]
    twinrig identify DIR -o OUT.csv [--discard S]
    twinrig study rig-vs-model -o DIR [--duration S]
"""
from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd

from physics.numerics.checks import InputError
from physics.numerics.configuration import summary_of
from physics.numerics.frames import line_of, numeric_cells, read_csv_cells
from physics.rig import LINEAR_COLUMNS, Rig, simulate
from physics.rig.raw_files import identify_directory, write_frame, write_test
from physics.rig.sensors import Sensors, measure
from studies.cli.common import declare_outputs, output_parser
from studies.cli.configs import add_config, rig_of
from studies.cli.support import require_physical

CONDITION_COLUMNS = ("temperature_C", "force_N", "frequency_Hz")
OPTIONAL_COLUMNS = ("clearance_m", "cage_stiffness_N_per_m", "bearing_gap_m", "repeat", *LINEAR_COLUMNS)


def read_conditions(path: Path) -> pd.DataFrame:
    """The conditions CSV: temperature_C, force_N, frequency_Hz (+ optional columns), checked."""
    path = Path(path)
    frame = read_csv_cells(path, CONDITION_COLUMNS)
    unknown = [c for c in frame.columns if c not in CONDITION_COLUMNS + OPTIONAL_COLUMNS]
    if unknown:
        raise InputError(f"{path}: unknown column(s) {unknown}; allowed {list(CONDITION_COLUMNS + OPTIONAL_COLUMNS)}")
    if frame.empty:
        raise InputError(f"{path}: no conditions")
    frame = numeric_cells(frame)  # errors name the file, the line and the column
    require_physical(frame, path)  # the parameter columns through the support's table of ranges
    return frame


def sensors_from_args(args) -> Sensors:
    base = Sensors.seed_rig() if args.preset == "seed" else Sensors()
    changes = {k: getattr(args, k) for k in ("force_noise_N", "disp_noise_m", "disp_delay_s", "lag_residual_rad",
                                              "adc_bits") if getattr(args, k) is not None}
    if args.sensitivity_error is not None:
        changes.update(force_sensitivity_error=args.sensitivity_error, disp_sensitivity_error=args.sensitivity_error)
    return replace(base, **changes)


def simulate_to_directory(conditions: pd.DataFrame, directory: Path, rig: Rig, sensors: Sensors, duration_s: float,
                          repeats: int = 1, seed: int | None = 0, progress: bool = True) -> list[Path]:
    """Simulate every condition (one batch), pass it ``repeats`` times through the sensors, write raw files."""
    cond = {c: conditions[c].to_numpy() for c in conditions.columns if c != "repeat"}
    record = simulate(rig, cond, duration_s, progress=progress)
    rng = np.random.default_rng(seed)
    paths = []
    for r in range(1, repeats + 1):  # repeats of the whole batch: independent sensor draws
        meas = measure(sensors, record.time_s, record.force_N, record.disp_m, record.velocity_m_per_s,
                       cond["frequency_Hz"], rng)
        for k in range(len(conditions)):  # writing files: one per test
            row = conditions.iloc[k]
            meta = {"temperature_C": float(row.temperature_C), "force_N": float(row.force_N),
                    "frequency_Hz": float(row.frequency_Hz), "sample_rate_Hz": rig.sample_rate_Hz,
                    "mass_kg": rig.support.mass, "phase_lag_rad": float(meas.phase_lag_rad[k]),
                    "repeat": int(row.repeat) if "repeat" in conditions.columns else r,
                    **summary_of(rig.support.configuration)}
            stem = f"test_{k:03d}_r{r}" if repeats > 1 or "repeat" not in conditions.columns else \
                f"test_{k:03d}_r{meta['repeat']}"
            paths.append(write_test(directory, stem, record.time_s, meas.force_N[k], meas.disp_m[k], meta))
    return paths


def _simulate(args) -> int:
    conditions = read_conditions(args.conditions)
    sensors = sensors_from_args(args)
    rig = rig_of(args, settle_s=args.settle)
    nyquist = 0.5 * rig.sample_rate_Hz
    above = conditions["frequency_Hz"].to_numpy() >= nyquist
    if above.any():
        row = int(np.argmax(above))
        raise InputError(f"{args.conditions}: {line_of(conditions, row)}, column 'frequency_Hz': "
                        f"{conditions['frequency_Hz'].iloc[row]:g} Hz is at or above the Nyquist frequency "
                        f"{nyquist:g} Hz of the rig's {rig.sample_rate_Hz:g} Hz sampling")
    paths = simulate_to_directory(conditions, Path(args.output), rig, sensors, args.duration,
                                  args.repeats, args.seed, progress=not args.quiet)
    print(f"wrote {len(paths)} raw tests to {args.output}")
    return 0


def _identify(args) -> int:
    frame = identify_directory(Path(args.directory), discard_s=args.discard, exclude=Path(args.output))
    write_frame(frame, Path(args.output))
    print(f"identified {len(frame)} tests -> {args.output}")
    return 0


def _sweep(args) -> int:
    from studies.rig_vs_model import run_sweep

    summary = run_sweep(Path(args.output), args.temperature, args.force, args.f0, args.f1, args.duration)
    print(json.dumps(summary, indent=2))
    return 0


def _study(args) -> int:
    from studies.rig_vs_model import run

    table = run(Path(args.output), duration_s=args.duration, sweep_duration_s=args.sweep_duration, rig=rig_of(args))
    print(rig_vs_model_text(table))
    print(f"all {len(table.columns)} columns in {Path(args.output) / 'rig_vs_model.csv'}; report.html beside it")
    return 0


def rig_vs_model_text(table: pd.DataFrame) -> str:
    """K [MN/m] and C [kN s/m] per condition: the network, the network at the rig's orbit, the rig (± 1 sigma)."""
    compact = pd.DataFrame({
        "T [°C]": table.temperature_C, "F [N]": table.force_N, "f [Hz]": table.frequency_Hz,
        "K model": 1e-6 * table.model_stiffness_N_per_m, "K at orbit": 1e-6 * table.hb_stiffness_N_per_m,
        "K rig": 1e-6 * table.rig_stiffness_N_per_m, "± K": 1e-6 * table.rig_stiffness_sigma,
        "C model": 1e-3 * table.model_damping_Ns_per_m, "C at orbit": 1e-3 * table.hb_damping_Ns_per_m,
        "C rig": 1e-3 * table.rig_damping_Ns_per_m, "± C": 1e-3 * table.rig_damping_sigma,
    })
    return ("K [MN/m] and C [kN s/m]: network model (force controlled), network at the rig's orbit (harmonic "
            "balance), virtual rig identified (mean ± 1 sigma of the sensor repeats)\n"
            + compact.to_string(index=False, float_format=lambda v: f"{v:.4g}"))


def add_conditions(parser: argparse.ArgumentParser) -> None:
    """Add ``--conditions CSV``: the test conditions of a rig study on your machine (default the paper's)."""
    parser.add_argument("--conditions", type=Path, metavar="CSV",
                        help="test conditions (temperature_C, force_N, frequency_Hz) for your machine "
                        "(default: the paper's test matrix)")


def conditions_of(args: argparse.Namespace, default):
    """The ``--conditions`` CSV read and checked as `rig simulate` reads it, else ``default``."""
    if getattr(args, "conditions", None) is None:
        return default
    return read_conditions(args.conditions)[list(CONDITION_COLUMNS)].reset_index(drop=True)


def register(commands, studies) -> None:
    rig = commands.add_parser("rig", help="the virtual test rig: simulate raw tests, run a sweep")
    sub = rig.add_subparsers(dest="rig_command", metavar="RIG_COMMAND")
    rig.set_defaults(func=lambda args: (rig.print_help(), 2)[1])

    sim = sub.add_parser("simulate", help="simulate the conditions of a CSV and write raw rig files")
    sim.add_argument("conditions", type=Path,
                     help="CSV with temperature_C, force_N, frequency_Hz (optional repeat, ...)")
    sim.add_argument("-o", "--output", required=True, help="output directory of the raw files")
    sim.add_argument("--duration", type=float, default=1.0, help="recorded seconds per test (default 1.0)")
    sim.add_argument("--settle", type=float, default=0.3, help="discarded start-up seconds (default 0.3)")
    sim.add_argument("--preset", choices=("ideal", "seed"), default="ideal",
                     help="sensor chain: ideal, or like the paper's rig (1 %% linearity, noise, lag, 24 bit)")
    sim.add_argument("--force-noise", dest="force_noise_N", type=float, help="force noise std per sample [N]")
    sim.add_argument("--disp-noise", dest="disp_noise_m", type=float, help="displacement noise std per sample [m]")
    sim.add_argument("--sensitivity-error", type=float, help="bound of the uniform gain error of every channel [-]")
    sim.add_argument("--disp-delay", dest="disp_delay_s", type=float, help="lag of the probes behind the force [s]")
    sim.add_argument("--lag-residual", dest="lag_residual_rad", type=float,
                     help="calibration error std of the lag [rad]")
    sim.add_argument("--adc-bits", type=int, help="ADC resolution (quantisation); default none")
    sim.add_argument("--repeats", type=int, default=1, help="sensor repeats of every condition (default 1)")
    sim.add_argument("--seed", type=int, default=0, help="seed of the sensor noise (default 0)")
    sim.add_argument("--quiet", action="store_true", help="no progress bar")
    add_config(sim, "support and rig")
    declare_outputs(sim, output="folder")
    sim.set_defaults(func=_simulate)

    sw = output_parser(sub, "sweep", "swept-sine test: waterfall figure and first natural frequency")
    sw.add_argument("--temperature", type=float, default=30.0, help="oil supply temperature [degC]")
    sw.add_argument("--force", type=float, default=1200.0, help="force amplitude [N]")
    sw.add_argument("--f0", type=float, default=20.0, help="start frequency [Hz]")
    sw.add_argument("--f1", type=float, default=320.0, help="end frequency [Hz]")
    sw.add_argument("--duration", type=float, default=30.0, help="sweep duration [s] (default 30: 10 Hz/s)")
    sw.set_defaults(func=_sweep)

    ident = commands.add_parser("identify", help="identify K and C from a directory of raw rig files")
    ident.add_argument("directory", type=Path, help="directory of <stem>.csv + <stem>.json raw tests")
    ident.add_argument("-o", "--output", required=True, help="identified CSV")
    ident.add_argument("--discard", type=float, default=0.0, help="start-up seconds to drop (default 0)")
    declare_outputs(ident, output="file")
    ident.set_defaults(func=_identify)

    st = output_parser(studies, "rig-vs-model", "rig-identified K and C beside the network model (paper's test matrix)")
    st.add_argument("--duration", type=float, default=0.5, help="recorded seconds per test (default 0.5)")
    st.add_argument("--sweep-duration", type=float, default=30.0,
                    help="duration of the 20-320 Hz sweep at 30 degC, 1200 N, up and down (default 30 s: "
                         "10 Hz/s, a few minutes); 0 skips it")
    add_config(st, "support and rig")
    st.set_defaults(func=_study)


__all__ = ["add_conditions", "argparse", "conditions_of", "read_conditions", "register", "simulate_to_directory"]
