"""``twinrig config init support|drivetrain -o FILE`` and ``twinrig config check FILE``, and the
``--config FILE`` option of every command that builds the support or the rig.

``config init`` writes the reference configuration as a template: every key with its unit, valid
range and where the reference value comes from; a user keeps the keys of their machine and deletes
the rest. ``config check`` loads a file as the commands do (strictly: an unknown key, a wrong type,
a value outside its physical range is one line naming the file, the key and the fix, exit 2) and
prints the resolved configuration, which keys came from the reference, and derived quantities.
"""
from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

import numpy as np

from physics.numerics.checks import InputError, OutsideValidity
from physics.numerics.files import atomic_write
from studies.cli.common import add_output

SUPPORT_TABLES = {"rig", "lubricant", "sfd", "bearing", "cage", "tolerances", "ranges"}


# -- the --config option ----------------------------------------------------------------------------
def add_config(parser: argparse.ArgumentParser, what: str = "support") -> None:
    """Add ``--config FILE``: the user's machine instead of the reference."""
    parser.add_argument("--config", type=Path, metavar="FILE",
                        help=f"TOML configuration of your {what} (any subset of `twinrig config init` keys; "
                        "default: the reference)")


def support_of(args: argparse.Namespace):
    """The support model of ``--config`` (the reference without one); says which keys took the reference."""
    from physics.support.model import SupportModel

    path = getattr(args, "config", None)
    if path is None:
        return SupportModel.reference()
    model = SupportModel.from_toml(path)
    announce(model.configuration)
    return model


def rig_of(args: argparse.Namespace, **changes):
    """The virtual rig on ``--config`` (the reference rig without one), with ``changes`` to its fields."""
    from physics.rig.model import Rig

    path = getattr(args, "config", None)
    if path is None:
        return Rig(**changes)
    rig = Rig.from_toml(path)
    announce(rig.support.configuration)
    return rig.with_(**changes)


def announce(configuration) -> None:
    """One line on stderr: the configuration file and how many keys took the reference value."""
    if configuration is None:
        return
    taken = configuration.from_reference
    print(f"configuration {configuration.source} (sha256 {configuration.sha256[:12]}): "
          f"{len(taken)} keys from the reference", file=sys.stderr)


# -- config init --------------------------------------------------------------------------------------
def support_template() -> str:
    """The support's reference configuration, every key annotated with its unit, range and source."""
    from physics.support.ranges import RANGES
    from physics.support.reference import REFERENCE_TOML

    lines = ["# A support configuration for twinrig: keep the keys of your machine, delete the others (a key",
             "# left out takes the reference value; `twinrig config check FILE` says which). SI units unless",
             "# a key names another. Each key: its reference value, then '# range [low, high] unit' and, after",
             "# the reference's own comment, where the value comes from (docs/support-model.md, the paper).", ""]
    table = ""
    for line in REFERENCE_TOML.read_text(encoding="utf-8").splitlines():
        head = re.match(r"^\[(\w+)\]", line)
        if head:
            table = head.group(1)
        key = re.match(r"^(\w+)\s*=", line)
        if key and f"{table}.{key.group(1)}" in RANGES:
            rng = RANGES[f"{table}.{key.group(1)}"]
            code, _, comment = line.partition("#")
            unit = "" if rng.unit in ("", "-") else f" {rng.unit}"
            line = f"{code.rstrip():<28} # {rng.meaning}, range {rng.describe().replace(unit, '')}{unit}" + (
                f"; {comment.strip()}" if comment.strip() else "")
        elif key and table == "lubricant" and key.group(1) == "viscosity_points":
            line += ("\n# two [degC, cSt] pairs (ASTM D341), or a table of more (least-squares Walther fit);"
                     "\n# ISO VG 2 to VG 460 (below 2 cSt: a warning)")
        elif key and table == "bearing" and key.group(1) == "type":
            line += ("\n# type = \"radial\": a deep-groove ball bearing, contact angle 0 (the keys below"
                     "\n#   but alpha0_deg; gap = the radial clearance per ball, half the diametral clearance)"
                     "\n# type = \"table\": a measured radial force-deflection curve, rising from the origin:"
                     "\n#   deflection_m = [5e-6, 10e-6, 20e-6]   # [m], range (0, 0.005]"
                     "\n#   force_N = [400.0, 1100.0, 3000.0]     # [N], range (0, 1e7]"
                     "\n# type = \"none\": no bearing (a damper test article on its centring spring alone)")
        lines.append(line)
    return "\n".join(lines) + "\n"


def drivetrain_template() -> str:
    """The drivetrain's reference configuration as a template: its own commented one
    (:func:`physics.drivetrain.ranges.drivetrain_template`) where physics.drivetrain offers it, else the file."""
    import importlib

    try:
        return importlib.import_module("physics.drivetrain.ranges").drivetrain_template()
    except (ModuleNotFoundError, AttributeError):
        from physics.drivetrain import model

        path = Path(model.__file__).with_name("reference.toml")
        return ("# A drivetrain configuration for twinrig: keep the keys of your drive unit, delete the others\n"
                "# (a key left out takes the reference value); SI units unless a key names another.\n\n"
                + path.read_text(encoding="utf-8"))


def _init(args: argparse.Namespace) -> int:
    text = support_template() if args.model == "support" else drivetrain_template()
    atomic_write(args.output, text)
    print(f"wrote {args.output}: the reference {args.model} configuration as a template; edit it, then "
          f"`twinrig config check {args.output}`")
    return 0


# -- config check -------------------------------------------------------------------------------------
def kind_of(path: Path) -> str:
    """``"support"`` or ``"drivetrain"``: which reference the file's tables (and, for a table both have, such as
    ``[tolerances]``, its keys) belong to."""
    from physics.drivetrain.ranges import REFERENCE as DRIVETRAIN
    from physics.numerics.config_files import read_config_text
    from physics.support.reference import REFERENCE as SUPPORT

    _, user = read_config_text(path)

    def fits(reference) -> int:
        return sum(1 for table, keys in user.items() if table in reference and (
            not hasattr(keys, "items") or not hasattr(reference[table], "items")
            or set(keys) <= set(reference[table])))
    if not user or (set(user) <= SUPPORT_TABLES and fits(SUPPORT) >= fits(DRIVETRAIN)):
        return "support"
    return "drivetrain"


def check_corners(model, source) -> None:
    """Evaluate the support at every corner of its sampled box (``[ranges]``): a range the model refuses at a
    corner (a force beyond the bearing's table, a gap beyond its validity) is refused by ``config check``, not
    later by ``dataset generate``. A corner where the network does not converge is refused the same way."""
    import itertools

    import pandas as pd

    from physics.support.network import ConvergenceError

    space = model.default_space()
    corners = pd.DataFrame(list(itertools.product(*(space[n].bounds for n in space.names))), columns=space.names)
    try:
        model.evaluate(corners)
    except (InputError, OutsideValidity, ConvergenceError) as error:
        raise InputError(f"{source}: [ranges]: the model refuses a corner of the sampled box ({error}); narrow "
                         "[ranges] to what the configuration's model takes (`dataset generate` samples all of it)"
                         ) from error


def _resolved(values, taken: set[str], prefix: str = "", unused: frozenset[str] = frozenset()) -> list[str]:
    lines = []
    for key, value in values.items():
        dotted = f"{prefix}{key}"
        if dotted in unused:
            continue
        if hasattr(value, "items"):
            lines.append(f"[{dotted}]")
            lines += _resolved(value, taken, f"{dotted}.", unused)
        else:
            shown = list(value) if isinstance(value, tuple) else value
            shown = [list(v) if isinstance(v, tuple) else v for v in shown] if isinstance(shown, list) else shown
            mark = "   (reference)" if dotted in taken else ""
            lines.append(f"  {key} = {shown!r}{mark}")
    return lines


def support_summary(model) -> list[str]:
    """Derived quantities of a support: Walther constants, bearing constants, the natural frequency at a point."""
    import pandas as pd

    lub, bearing = model.lubricant, model.bearing
    nu = lub.kinematic_viscosity(np.array([40.0, 100.0])) * 1e6
    lines = [f"oil: Walther A = {lub.A:.6g}, B = {lub.B:.6g}; {nu[0]:.4g} cSt at 40 degC, {nu[1]:.4g} cSt at 100 degC",
             f"damper: R = {model.sfd.R:g} m, L = {model.sfd.L:g} m (L/D = {model.sfd.L / (2 * model.sfd.R):.3g}), "
             f"c = {model.sfd.c:g} m (c/R = {model.sfd.c / model.sfd.R:.3g}), {model.sfd.flavour} film"]
    kind = type(bearing).__name__
    if hasattr(bearing, "K_n"):
        inner, outer = bearing.contacts
        lines.append(f"bearing: {kind}, Z = {bearing.Z}, Hertz ball constant K_n = {bearing.K_n:.6g} N/m^1.5 "
                     f"(inner {inner.load_constant:.4g}, outer {outer.load_constant:.4g}; ellipticity "
                     f"{inner.k:.3g}, {outer.k:.3g}), gap {bearing.gap:g} m, contact onset "
                     f"{float(bearing.contact_onset()):.3g} m")
    elif getattr(bearing, "rigid", False):
        lines.append("bearing: none (the series element is rigid: the damper on its centring spring alone)")
    else:
        lines.append(f"bearing: force-deflection table of {len(bearing.force_N)} points up to "
                     f"{bearing.force_N[-1]:g} N at {bearing.deflection_m[-1]:g} m (no fit gap)")
    ranges = dict(model.sampling_ranges) if model.sampling_ranges is not None else None
    if ranges is None:
        from physics.support.model import DEFAULT_RANGES

        ranges = dict(DEFAULT_RANGES)
    point = {"temperature_C": ranges["temperature_C"][0], "force_N": ranges["force_N"][0],
             "frequency_Hz": ranges["frequency_Hz"][0]}
    try:
        out = model.evaluate(pd.DataFrame({k: [v] for k, v in point.items()})).iloc[0]
        lines.append(f"at {point['temperature_C']:g} degC, {point['force_N']:g} N, {point['frequency_Hz']:g} Hz "
                     f"(the low corner of [ranges]): K = {out.stiffness_N_per_m:.6g} N/m, "
                     f"C = {out.damping_Ns_per_m:.6g} N s/m, eccentricity {out.eccentricity_ratio:.3g}, "
                     f"natural frequency {out.natural_frequency_Hz:.4g} Hz with {model.mass:g} kg")
    except (InputError, OutsideValidity) as error:
        lines.append(f"at the low corner of [ranges] the model refuses: {error}")
    return lines


def _check(args: argparse.Namespace) -> int:
    if args.modes < 1:
        raise InputError(f"--modes {args.modes}: give the number of drivetrain modes to print, 1 or more")
    kind = args.model or kind_of(args.file)
    if kind == "drivetrain":
        from physics.drivetrain.model import DrivetrainModel

        model = DrivetrainModel.from_toml(args.file)
        low = float(model.torque_range[0])
        table = model.modal(torque_Nm=low).to_frame()
        print(f"{args.file}: a drivetrain configuration")
        configuration = getattr(model, "configuration", None)
        if configuration is not None:
            print(f"keys from the reference ({len(configuration.from_reference)}): "
                  + (", ".join(configuration.from_reference) or "none"))
        print(f"first modes at the lowest torque, {low:g} N m:")
        print(table.head(args.modes).to_string(index=False, float_format=lambda v: f"{v:.5g}"))
        return 0
    from physics.support.config import not_applicable, read_support_config, support_from_config

    merged = read_support_config(args.file)
    from physics.support.model import SupportModel

    model = support_from_config(merged, SupportModel)
    check_corners(model, args.file)
    taken = set(model.configuration.from_reference)
    print(f"{args.file}: a support configuration, sha256 {model.configuration.sha256}")
    print(f"keys from the reference ({len(taken)}): " + (", ".join(sorted(taken)) or "none"))
    print("resolved configuration:")
    print("\n".join(_resolved(merged.values, taken, unused=frozenset(not_applicable(merged.values)))))
    print("derived:")
    print("\n".join("  " + line for line in support_summary(model)))
    return 0


def register(commands, studies) -> None:
    config = commands.add_parser("config", help="write a configuration template of your machine, or check one")
    sub = config.add_subparsers(dest="config_command", metavar="ACTION")
    config.set_defaults(func=lambda args: (config.print_help(), 2)[1])
    init = sub.add_parser("init", help="write the reference configuration as a commented template",
                          description="Write the reference configuration of the support or the drivetrain as a "
                          "TOML template: every key with its unit, valid range and source.")
    init.add_argument("model", choices=("support", "drivetrain"), help="which model's configuration")
    add_output(init, "the TOML file to write")
    init.set_defaults(func=_init)
    check = sub.add_parser("check", help="validate a configuration and print it resolved, with derived quantities",
                           description="Load a configuration as every command does, refuse what is wrong (one line "
                           "naming the file, the key and the fix), print the resolved values, the keys taken from "
                           "the reference and derived quantities.")
    check.add_argument("file", type=Path, help="TOML configuration file")
    check.add_argument("--model", choices=("support", "drivetrain"),
                       help="which model the file configures (default: told from its tables)")
    check.add_argument("--modes", type=int, default=6, help="drivetrain modes to print")
    check.set_defaults(func=_check)


__all__ = ["add_config", "announce", "drivetrain_template", "rig_of", "support_of",
           "support_template"]
