"""``twinrig diagnose`` and ``twinrig study hidden-effect``.

    twinrig diagnose MEASUREMENTS.csv [--model support|rig|drivetrain] [--config MACHINE.toml] [--json OUT.json]
                     [-o DIR] [--effects FILE.py|package.module ...] [--only NAMES] [--exclude NAMES]
    twinrig study hidden-effect -o DIR [--effect NAME] [--seed S] [--source network|rig]
                                [--model support|drivetrain] [--config MACHINE.toml] [--effects ...]

``--config FILE`` is the user's machine (a support configuration for ``support`` and ``rig``, a
drivetrain configuration for ``drivetrain``; any subset of the reference's keys): the baseline, the
nuisance priors (centred on its values, widths from its ``[tolerances]``) and, for the study, the
machine that makes the data. Without it, the reference configuration.

``-o/--output DIR`` writes the report folder (plots, summary.md,
diagnosis.json); ``--json`` the diagnosis alone. The candidates are the model's catalogue
(:func:`physics.effects.catalogue`), the effects of the installed packages' entry-point group
``twinrig.effects`` and those of every ``--effects`` file or module, less ``--exclude``, or only
``--only`` (comma-separated names; both may repeat). How a file or module offers its effects:
docs/user-effects.md (:func:`physics.effects.plugins.effects_of`). The study is :mod:`studies.hidden_effect`.
"""
from __future__ import annotations

import argparse
from pathlib import Path

from physics.effects.plugins import user_effects
from physics.numerics.checks import InputError
from physics.numerics.files import atomic_write, strict_dumps
from studies.cli.common import declare_outputs
from studies.cli.configs import announce
from studies.cli.progress import Steps
from uq.diagnosis.selection import resolve_candidates
from uq.diagnosis.targets import as_target


def register(commands, studies) -> None:
    p = commands.add_parser("diagnose", help="compare the model with measurements and find the missing effect",
                            description="Compare the model with measurements, see where it fails and find the "
                            "missing effect. The CSV formats (support and rig: temperature_C, force_N, frequency_Hz, "
                            "stiffness_N_per_m, damping_Ns_per_m; drivetrain: torque_Nm, mode, frequency_Hz) are "
                            "described in docs/measurements.md; -o DIR writes the plots and report.html.")
    p.add_argument("measurements", type=Path,
                   help="CSV of identified K and C, or modal frequencies (docs/measurements.md)")
    p.add_argument("--model", default="support", choices=["support", "rig", "drivetrain"],
                   help="baseline: the force-controlled network (support), the rig's first harmonic (rig: "
                        "force_N is the shaker force) or the drivetrain (modal CSV: torque_Nm, mode, frequency_Hz)")
    add_config(p)
    p.add_argument("--json", dest="json_out", help="write the diagnosis as JSON here")
    p.add_argument("-o", "--output", dest="output",
                   help="write plots, summary.md, diagnosis.json and report.html into this folder")
    add_effect_options(p)
    p.add_argument("--only", action="append", default=[], metavar="NAMES",
                   help="try only these effects (comma-separated names)")
    p.add_argument("--exclude", action="append", default=[], metavar="NAMES",
                   help="do not try these effects (comma-separated names)")
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    p.add_argument("--keep-outliers", action="store_true",
                   help="keep repeats far off their condition's other repeats (refused by default) and warn")
    declare_outputs(p, json_out="file", output="folder")
    p.set_defaults(func=run_diagnose)

    s = studies.add_parser("hidden-effect", help="hide an effect in synthetic data, diagnose it, watch the error fall")
    s.add_argument("-o", "--output", required=True, help="output folder")
    s.add_argument("--effect", default=None,
                   help="a catalogue (or --effects) effect, 'none', 'rising_damping' or 'force_squared' "
                        "(default: the model's, end_seals for the support, clutch_lash for the drivetrain)")
    s.add_argument("--seed", type=int, default=0, help="seed of the synthetic measurements' noise")
    s.add_argument("--model", default="support", choices=["support", "drivetrain"],
                   help="hide a support effect or a drivetrain effect (modal frequencies against torque; "
                        "--effect clutch_lash, housing_fixation, mesh_load_stiffening or none)")
    s.add_argument("--source", default="network", choices=["network", "rig"],
                   help="make the data with the network model (default) or the virtual rig "
                        "(time domain + identification)")
    add_config(s)
    add_effect_options(s)
    declare_outputs(s, output="folder")
    s.set_defaults(func=run_hidden_effect)


def add_config(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--config", type=Path, metavar="FILE",
                        help="TOML configuration of your machine: a support file (physics/support/reference.toml's "
                        "keys) for --model support or rig, a drivetrain file for --model drivetrain; keys it leaves "
                        "out take the reference value (`twinrig config init`). Default: the reference")


def model_of(kind: str, config: Path | None):
    """The model the diagnosis runs on: ``kind`` ("support", "rig" or "drivetrain") from the configuration file
    ``config``, or the name itself (the reference) without one."""
    if config is None:
        return kind
    from physics.drivetrain import DrivetrainModel
    from physics.rig import Rig
    from physics.support import SupportModel

    model = {"support": SupportModel, "rig": Rig, "drivetrain": DrivetrainModel}[kind].from_toml(config)
    announce(as_target(model).provenance)
    return model


def add_effect_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--effects", action="append", default=[], metavar="FILE_OR_MODULE",
                        help="user effects: a Python file or an importable module (may repeat; docs/user-effects.md)")


def run_diagnose(args) -> int:
    from studies.diagnosis_report import write_report
    from uq.diagnosis import diagnose

    target = as_target(model_of(args.model, getattr(args, "config", None)))
    candidates = select(candidates_for(target, args.effects), args.only, args.exclude)
    fit = f"calibrate the baseline and {len(candidates)} candidate effects"
    with Steps("diagnose", {fit: 20, "write the report": 2 if args.output else 0.01},
               not getattr(args, "no_progress", False)) as step:
        measurements = target.read(args.measurements, outliers="keep" if args.keep_outliers else "refuse")
        step(fit)
        d = diagnose(measurements, model=target, candidates=candidates)
        step("write the report")
        if args.json_out:
            atomic_write(Path(args.json_out), strict_dumps(d.to_dict(), indent=2))
        if args.output:
            inputs = {"model": args.model, "only": ", ".join(args.only), "exclude": ", ".join(args.exclude),
                      "effects": ", ".join(args.effects)}
            read = getattr(measurements, "frame", None)  # the measurements hashed as read, when read
            sha = read.attrs.get("sha256") if read is not None else None
            files = [(args.measurements, sha) if sha else args.measurements] + [
                e for e in args.effects if Path(e).is_file()]
            write_report(d, args.output, inputs={k: v for k, v in inputs.items() if v}, files=files,
                         configuration=target.provenance)
    print(d.summary())
    return 0


def run_hidden_effect(args) -> int:
    from studies.hidden_effect import hidden_words, run, run_drivetrain

    source = getattr(args, "source", "network")
    model = getattr(args, "model", "support")
    kind = "drivetrain" if model == "drivetrain" else "rig" if source == "rig" else "support"
    machine = model_of(kind, getattr(args, "config", None))
    target = as_target(machine)
    effect = target.default_effect if args.effect is None else args.effect
    candidates = candidates_for(target, args.effects)
    if model == "drivetrain":
        result = run_drivetrain(args.output, effect, args.seed, candidates, model=target.model)
    else:
        result = run(args.output, effect, args.seed, source, candidates, model=target.model)
    d, hidden = result.diagnosis, result.hidden
    name = next(iter(hidden)) if hidden else effect
    outcome = "as expected" if result.as_expected else "NOT as expected"
    print(f"hidden: {hidden_words(hidden, target.catalogue()) or name} -> verdict {d.verdict}, "
          f"selected {list(d.selected)} ({result.expected}: {outcome})")
    print(d.summary())
    print(f"report in {Path(args.output)}")
    return 0


# -- user effects -----------------------------------------------------------------------------------
def candidates_for(model, sources=(), entry_points: bool = True) -> tuple:
    """The model's catalogue, then the effects of the entry-point group and of each source that fit the model
    (``model``: a model, its diagnosis target or the name of a reference configuration;
    :func:`physics.effects.plugins.user_effects` loads them)."""
    target = as_target(model)
    found = user_effects(sources, accepts=target.accepts, kind=target.kind, entry_points=entry_points)
    return resolve_candidates(target.catalogue() + found, target)  # names unique, the protocol offered


def select(pool: tuple, only, exclude) -> tuple:
    """``pool`` restricted to ``--only`` and less ``--exclude`` (comma-separated names; unknown names refused)."""
    known = [e.name for e in pool]
    only = [n.strip() for arg in only for n in arg.split(",") if n.strip()]
    exclude = [n.strip() for arg in exclude for n in arg.split(",") if n.strip()]
    unknown = sorted(set(only + exclude) - set(known))
    if unknown:
        raise InputError(f"--only/--exclude: unknown effect(s) {unknown}; known: {sorted(known)}")
    chosen = tuple(e for e in pool if (not only or e.name in only) and e.name not in exclude)
    if not chosen:
        raise InputError("--only/--exclude leave no effect to try")
    return chosen
