"""CLI of the drivetrain: ``twinrig modal drivetrain --torque T`` and ``twinrig study veering -o DIR``,
each on the reference drive unit or, with ``--config FILE``, on a user's (any subset of the keys of
``physics/drivetrain/reference.toml``; the others take the reference value)."""
from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from physics.drivetrain.ranges import REFERENCE, valid_torque_range
from physics.numerics.checks import InputError
from physics.numerics.files import atomic_write
from studies.cli.common import declare_outputs, output_parser

CONFIG_HELP = ("drivetrain configuration file: any subset of the keys of physics/drivetrain/reference.toml "
               "(`twinrig config init drivetrain` writes them all); keys it leaves out take the reference value "
               "(default: the reference drive unit)")


def add_config_option(parser: argparse.ArgumentParser) -> None:
    """``--config FILE``: the drive unit a drivetrain command builds (:func:`drivetrain_model`)."""
    parser.add_argument("--config", type=Path, metavar="FILE", help=CONFIG_HELP)


def drivetrain_model(args: argparse.Namespace):
    """The model of ``--config FILE`` (:meth:`DrivetrainModel.from_toml`), or the reference without it."""
    from physics.drivetrain import DrivetrainModel

    config = getattr(args, "config", None)
    return DrivetrainModel.from_toml(config) if config is not None else DrivetrainModel.reference()


def describe_configuration(model) -> str:
    """One line naming the configuration a command ran on (printed with its results)."""
    return f"configuration: {model.configuration_label()}"


def register(commands, studies) -> None:
    modal = commands.add_parser("modal", help="modal analysis of a model at a load point")
    models = modal.add_subparsers(dest="modal_model", metavar="MODEL")
    modal.set_defaults(func=lambda args: (modal.print_help(), 2)[1])
    p = models.add_parser("drivetrain", help="modes of the reduced e-bike drivetrain (a table)")
    low, high = valid_torque_range(REFERENCE)
    p.add_argument("--torque", type=float, required=True,
                   help=f"output (crank) torque [N m], inside the range of the freewheel and chain curves: {low:g} "
                   f"to {high:g} for the reference drive unit, the configuration's own with --config")
    add_config_option(p)
    p.add_argument("--max-frequency", type=float, default=10e3,
                   help="list modes up to this frequency [Hz] (default 10 kHz)")
    p.add_argument("--undamped-only", action="store_true",
                   help="damping ratios by modal projection instead of the state-space problem")
    p.add_argument("-o", "--output", help="also write the full table to this CSV file")
    p.add_argument("--csv", dest="output", default=argparse.SUPPRESS, help=argparse.SUPPRESS)
    declare_outputs(p, output="file")
    p.set_defaults(func=_modal)
    s = output_parser(studies, "veering", "load-dependent modes, veering surrogates, Sobol of the first torsional mode")
    s.add_argument("--n-train", type=int, default=64,
                   help="training parameter sets, at least 5 (default 64; a power of 2 for Sobol balance)")
    s.add_argument("--n-test", type=int, default=16, help="held-out parameter sets, at least 5 (default 16)")
    s.add_argument("--n-sobol", type=int, default=256, help="Saltelli base sample size, at least 5 (default 256)")
    s.add_argument("--seed", type=int, default=0, help="seed of the parameter samples and the surrogates")
    add_config_option(s)
    s.set_defaults(func=_study)


def _modal(args: argparse.Namespace) -> int:
    model = drivetrain_model(args)
    res = model.modal(torque_Nm=args.torque, damped=not args.undamped_only)
    table = res.to_frame()
    if args.output:
        atomic_write(args.output, table.to_csv(index=False))
    shown = table[table["frequency_Hz"] <= args.max_frequency].drop(columns=["torque_Nm"])
    with pd.option_context("display.max_rows", None, "display.width", 160):
        print(f"drivetrain modes at {args.torque:g} N m output torque ({model.n_dof} DOF; "
              f"{describe_configuration(model)}):")
        print(shown.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    return 0


def _study(args: argparse.Namespace) -> int:
    from studies.veering import run

    for name in ("n_train", "n_test", "n_sobol"):
        if getattr(args, name) < 5:
            raise InputError(f"--{name.replace('_', '-')} = {getattr(args, name)}; give at least 5")
    model = drivetrain_model(args)
    print(describe_configuration(model))
    summary = run(args.output, n_train=args.n_train, n_test=args.n_test, n_sobol=args.n_sobol, seed=args.seed,
                  model=model)
    return 1 if summary["targets_met"] is False else 0  # None: another drive unit, held to no targets
