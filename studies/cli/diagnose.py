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
docs/user-effects.md (:func:`effects_of`). The study is :mod:`studies.hidden_effect`.
"""
from __future__ import annotations

import argparse
import importlib
import importlib.metadata
import importlib.util
import sys
import traceback
from pathlib import Path

from physics.effects import BaseEffect, DrivetrainEffect, Effect
from physics.numerics.checks import InputError
from physics.numerics.files import atomic_write, strict_dumps
from studies.cli.common import declare_outputs
from studies.cli.configs import announce
from studies.cli.progress import Steps
from uq.diagnosis.selection import resolve_candidates
from uq.diagnosis.targets import as_target

ENTRY_POINT_GROUP = "twinrig.effects"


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
    s.add_argument("--effect", default="end_seals",
                   help="a catalogue (or --effects) effect, 'none', 'rising_damping' or 'force_squared' "
                        "(default end_seals)")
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
    try:
        if model == "drivetrain":
            effect = "clutch_lash" if args.effect == "end_seals" else args.effect  # the support's default
            result = run_drivetrain(args.output, effect, args.seed, candidates_for(target, args.effects),
                                    model=target.model)
        else:
            result = run(args.output, args.effect, args.seed, source, candidates_for(target, args.effects),
                         model=target.model)
    except InputError as error:
        raise InputError(f"--effect: {error}") from error
    d, hidden = result.diagnosis, result.hidden
    name = next(iter(hidden)) if hidden else args.effect
    outcome = "as expected" if result.as_expected else "NOT as expected"
    print(f"hidden: {hidden_words(hidden, target.catalogue()) or name} -> verdict {d.verdict}, "
          f"selected {list(d.selected)} ({result.expected}: {outcome})")
    print(d.summary())
    print(f"report in {Path(args.output)}")
    return 0


# -- user effects -----------------------------------------------------------------------------------
def candidates_for(model, sources=(), entry_points: bool = True) -> tuple:
    """The model's catalogue, then the effects of the entry-point group and of each source that fit the model
    (``model``: a model, its diagnosis target or the name of a reference configuration)."""
    target = as_target(model)
    found = []
    if entry_points:
        for ep in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP):
            try:
                obj = ep.load()
            except Exception as error:  # a broken plug-in is the user's to fix: name it
                raise InputError(f"entry point {ep.name!r} of {ENTRY_POINT_GROUP!r} ({ep.value}) fails to load: "
                                f"{error}") from None
            found += [e for e in effects_of(obj, f"entry point {ep.name!r}") if target.accepts(e)]
    for source in sources:
        effects = [e for e in effects_of(load_source(source), source) if target.accepts(e)]
        if not effects:
            raise InputError(f"--effects {source}: no effect for the {target.kind} model in it (docs/user-effects.md)")
        found += effects
    return resolve_candidates(target.catalogue() + tuple(found), target)  # names unique, the protocol offered


def load_source(source: str):
    """A module from a Python file (``*.py`` or an existing path) or an importable dotted name."""
    path = Path(source)
    if source.endswith(".py") or path.exists():
        if path.is_dir():
            raise InputError(f"--effects {source}: is a folder; give a Python file (*.py) or an importable module")
        if not path.is_file():
            raise InputError(f"--effects {source}: no such file")
        name = f"twinrig_user_effects.{path.stem}"
        spec = importlib.util.spec_from_file_location(name, path)
        if spec is None or spec.loader is None:
            raise InputError(f"--effects {source}: not a Python file (give a *.py file)")
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module  # dataclasses resolve their module while the file runs
        try:
            spec.loader.exec_module(module)
        except BaseException as error:  # noqa: BLE001 - the user's file: any failure is named with its place
            sys.modules.pop(name, None)
            if isinstance(error, KeyboardInterrupt):
                raise
            raise InputError(f"--effects {source}: {_failure(error, path)}") from None
        return module
    try:
        return importlib.import_module(source)
    except ModuleNotFoundError as error:
        if error.name and source.startswith(error.name):
            raise InputError(f"--effects {source}: neither a Python file nor an importable module ({error})") from None
        raise InputError(f"--effects {source}: importing it fails: {error}") from None
    except Exception as error:  # noqa: BLE001 - the user's module
        raise InputError(f"--effects {source}: importing it fails: {_failure(error, None)}") from None


def _failure(error: BaseException, path: Path | None) -> str:
    """What went wrong in a user's effects file, with the file and line."""
    if isinstance(error, SyntaxError):
        return f"{error.filename or path}, line {error.lineno}: {type(error).__name__}: {error.msg}"
    frames = traceback.extract_tb(error.__traceback__)
    mine = [f for f in frames if path is None or Path(f.filename).resolve() == path.resolve()] or frames
    where = f"{mine[-1].filename}, line {mine[-1].lineno}: " if mine else ""
    return f"{where}{type(error).__name__}: {error}"


def effects_of(obj, origin: str) -> list:
    """The effects an object offers (docs/user-effects.md).

    A module: its ``EFFECTS`` sequence if it has one, else every effect instance at its top level
    and every effect class defined in it (instantiated without arguments); a sequence: its
    items; a class: an instance; an instance: itself.
    """
    if isinstance(obj, type(sys)):
        if hasattr(obj, "EFFECTS"):
            items = list(obj.EFFECTS)
        else:
            items = [v for v in vars(obj).values() if is_effect(v) or (
                isinstance(v, type) and issubclass(v, (BaseEffect, DrivetrainEffect)) and v.__module__ == obj.__name__)]
    elif isinstance(obj, (list, tuple)):
        items = list(obj)
    else:
        items = [obj]
    out = []
    for item in items:
        try:
            effect = item() if isinstance(item, type) else item
        except Exception as error:  # noqa: BLE001 - the user's class
            raise InputError(f"{origin}: making {item.__name__}() fails: {_failure(error, None)}") from None
        if not is_effect(effect):
            raise InputError(f"{origin}: {item!r} is not an effect (a BaseEffect or DrivetrainEffect, or an object "
                            "with a name, parameters and the hooks of physics.effects.Effect)")
        if not any(e == effect for e in out):
            out.append(effect)
    return out


def is_effect(obj) -> bool:
    return isinstance(obj, (Effect, DrivetrainEffect)) and not isinstance(obj, type)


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
