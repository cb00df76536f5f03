"""``twinrig study runup``: the drivetrain run-up at low and high torque ([E-bike drive units, Figs. 5, 7b, 8b])."""
from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

from physics.numerics.checks import InputError
from studies.cli.common import declare_outputs
from studies.cli.drivetrain import add_config_option, describe_configuration, drivetrain_model


def register(commands, studies) -> None:
    runup = studies.add_parser(
        "runup",
        help="drivetrain run-up: Campbell diagram, order spectrum, resonance crossings at low and high torque",
        description="Simulate the reduced drivetrain's run-up ([E-bike drive units, Eqs. 25-26]) at two output "
        "torques and write the Campbell diagrams with the predicted crossings, the averaged order spectrum, the "
        "steady-state spectrum, the torsional resonance (Fig. 7b) and the bearing-force spectrum (Fig. 8b) into DIR.",
    )
    runup.add_argument("-o", "--output", type=Path, default=Path("out/runup"), help="output folder")
    runup.add_argument("--torques", type=float, nargs=2, metavar=("LOW", "HIGH"),
                       help="output torques [N m] (default 5 80)")
    runup.add_argument("--n-end", type=float, help="top rotor speed [1/min] (default 5000)")
    runup.add_argument("--duration", type=float, help="ramp duration [s] (default 10)")
    runup.add_argument("--fs", type=float, help="output rate [Hz] (default 20000)")
    runup.add_argument("--signal", help="signal of the Campbell diagram and spectra (default P5:axial)")
    runup.add_argument("--integrator", choices=("hht", "chung-hulbert"),
                       help="time integrator (default hht: the seed's HHT-alpha, alpha = 0.3)")
    runup.add_argument("--quick", action="store_true", help="a short check: 3 s at 10 kHz, order resolution 0.01")
    add_config_option(runup)
    declare_outputs(runup, output="folder")
    runup.set_defaults(func=study_runup)


def study_runup(args) -> int:
    from studies.runup import CROSSING_SIGNALS, RunupConfig, run

    cfg = RunupConfig.quick() if args.quick else RunupConfig()
    changes = {"torques_Nm": tuple(args.torques) if args.torques else None, "n_end_rpm": args.n_end,
               "duration_s": args.duration, "fs_Hz": args.fs, "signal": args.signal,
               "scheme": args.integrator}
    cfg = replace(cfg, **{k: v for k, v in changes.items() if v is not None})
    if cfg.torques_Nm[0] >= cfg.torques_Nm[1]:
        raise InputError(f"--torques: give LOW < HIGH; got {cfg.torques_Nm[0]:g} {cfg.torques_Nm[1]:g}")
    known = CROSSING_SIGNALS + tuple(f"P{p}:{a}" for p in (2, 3, 5) for a in ("axial", "y", "z"))
    if cfg.signal not in known and not cfg.signal.startswith("bearing:"):
        raise InputError(f"--signal {cfg.signal!r}: use a sensor (P2/P3/P5 with :axial, :y, :z), a bearing force "
                        "or freewheel_torque")
    model = drivetrain_model(args)
    print(describe_configuration(model))
    summary = run(args.output, cfg, model=model)
    print(json.dumps(summary["load_cases"], indent=2))
    print(f"figures and tables in {args.output}")
    return 0
