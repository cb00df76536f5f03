"""The drivetrain's physical ranges, written once: what every key of ``reference.toml`` means, its
unit, the range a real drive unit has and where the reference value comes from.

:func:`check_config` holds a whole configuration to this table and to the relations between keys
(shaft nodes in increasing order, a bore smaller than its shaft, balls that fit their pitch circle,
curve tables that rise, a load range the curves cover); :class:`~physics.drivetrain.model.DrivetrainModel`
runs it when it is built, so a configuration file (:meth:`~physics.drivetrain.model.DrivetrainModel.from_toml`)
and a constructor call are refused alike, with one line naming the key, the range and, where a value
reads as a unit slip, what it would be in metres. :func:`drivetrain_template` writes the reference as a
commented template (``twinrig config init drivetrain``).

A pattern ``shafts.*.d`` stands for the key ``d`` of every shaft table (rotor, intermediate, output).
"""
from __future__ import annotations

import fnmatch
from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from physics.numerics.checks import InputError
from physics.numerics.files import read_toml
from physics.numerics.ranges import PhysicalRange, check

REFERENCE_TOML = Path(__file__).with_name("reference.toml")
REFERENCE = read_toml(REFERENCE_TOML)
"""The reference configuration, read only: one mapping per table (``[shafts]`` and ``[bearings]`` hold one
table per shaft)."""

CURVES = ("freewheel.torque", "freewheel.stiffness", "chain.tension", "chain.stiffness")
"""The curve tables: arrays of any length (at least 3 points), the load strictly increasing."""

_TARGETS = "chosen to meet the targets of docs/drivetrain-model.md"
_CATALOGUE = "catalogue geometry of the bearing named above the table"
_TABLE_NOTES = {
    "reduction": "Craig-Bampton reduction of the shafts",
    "gears": "two spur-gear stages: z1 (rotor pinion) - z2, z3 (intermediate pinion) - z4 (output gear)",
    "shafts.rotor": "interface nodes: bearing A, rotor stack, bearing B, pinion z1",
    "shafts.intermediate": "interface nodes: bearing C, pinion z3, gear z2, bearing D",
    "shafts.output": "interface nodes: bearing E, freewheel / chainring seat, gear z4, bearing F",
    "rotor_stack": "rigid inertia on the rotor shaft's second node",
    "chainring": "rigid body: chainring carrier and crank sleeve, behind the freewheel",
    "housing": "rigid housing on a bushing to the test rig",
    "bearings.rotor": "two per shaft, 6001-like",
    "bearings.intermediate": "6002-like",
    "bearings.output": "thin section 61806-like",
    "freewheel": "clamping-body freewheel: torque -> torsional stiffness (Akima spline through the points)",
    "clutch": "rider claw clutch in series with the freewheel: F = k u^b per claw",
    "slide_bearing": "chainring on the output shaft, radial contact F = k u^b at the chain pull",
    "chain": "tension -> axial stiffness (Akima spline through the points)",
    "damping": "stiffness-proportional damping C_e = beta_e K_e per element",
    "load": "the load point is the output (crank) torque",
    "tolerances": "widths of the diagnosis' nuisance priors, centred on this configuration's scales (1)",
}


@dataclass(frozen=True)
class Key:
    """One key of the table: its physical range and the source of its reference value."""

    range: PhysicalRange
    source: str


def _k(name: str, meaning: str, unit: str, low: float, high: float, source: str, *, low_open: bool = False) -> Key:
    return Key(PhysicalRange(name, meaning, unit, low, high, low_open), source)


KEYS: tuple[Key, ...] = (
    _k("material.E", "Young's modulus of the shafts", "Pa", 5e10, 5e11, "structural steel"),
    _k("material.nu", "Poisson's ratio of the shafts", "-", 0.0, 0.5, "structural steel", low_open=True),
    _k("material.rho", "density of the shafts and gears", "kg/m^3", 1e3, 2e4, "structural steel"),
    _k("reduction.n_modes", "fixed-interface modes per shaft", "-", 1, 20,
       "model setting: docs/drivetrain-model.md, Craig-Bampton verification"),
    _k("reduction.n_elements", "beam elements per shaft before reduction", "-", 2, 200, "model setting"),
    _k("gears.z", "teeth of z1, z2, z3, z4", "-", 6, 400, _TARGETS + " (i_total = 25)"),
    _k("gears.module", "module of z1-z4", "m", 1e-4, 1e-2, "small spur gears of a mid-drive motor"),
    _k("gears.face_width", "face width of z1-z4", "m", 1e-3, 0.1, "small spur gears of a mid-drive motor"),
    _k("gears.pressure_angle_deg", "pressure angle", "deg", 10.0, 35.0, "ISO 53 standard profile (20 deg)"),
    _k("gears.solidity", "web mass factor of z1-z4 (share of a solid disc)", "-", 0.0, 1.0, _TARGETS,
       low_open=True),
    _k("gears.mesh_c_max", "saturated mesh stiffness per face width", "N/m^2", 1e9, 1e11,
       "ISO 6336-1 (about 2e10 N/m^2 for solid steel spur gears, less for thin rims)"),
    _k("gears.mesh_w_ref", "load per face width where mesh stiffening saturates", "N/m", 1e3, 1e7,
       "ISO 6336-1 (100 N/mm)"),
    _k("gears.stage2_angle_deg", "direction of the output-shaft centre from the intermediate shaft", "deg",
       -180.0, 180.0, "layout of the drive unit"),
    _k("shafts.*.x", "axial position of an interface node", "m", -0.5, 0.5, "layout of the drive unit"),
    _k("shafts.*.d", "shaft outer diameter", "m", 2e-3, 0.2, _TARGETS),
    _k("shafts.*.d_inner", "shaft bore diameter (0: solid)", "m", 0.0, 0.2, _TARGETS),
    _k("shafts.*.bearings", "interface nodes (0-3) of the shaft's two bearings", "-", 0, 3, "layout of the drive unit"),
    _k("rotor_stack.mass", "mass of the rotor lamination stack", "kg", 1e-3, 20.0, _TARGETS, low_open=True),
    _k("rotor_stack.J_polar", "polar inertia of the rotor stack", "kg m^2", 0.0, 1.0, _TARGETS, low_open=True),
    _k("rotor_stack.J_diametral", "diametral inertia of the rotor stack", "kg m^2", 0.0, 1.0, _TARGETS,
       low_open=True),
    _k("chainring.mass", "mass of the chainring carrier and crank sleeve", "kg", 1e-3, 10.0, _TARGETS),
    _k("chainring.J_polar", "polar inertia of the chainring body", "kg m^2", 0.0, 1.0, _TARGETS, low_open=True),
    _k("chainring.J_diametral", "diametral inertia of the chainring body", "kg m^2", 0.0, 1.0, _TARGETS,
       low_open=True),
    _k("chainring.radius", "chainring pitch radius", "m", 0.02, 0.25,
       "38 teeth, 1/2 in pitch: 12.7 mm / (2 sin(pi / 38))"),
    _k("housing.mass", "housing mass", "kg", 0.05, 100.0, _TARGETS),
    _k("housing.J", "housing inertias about x, y, z", "kg m^2", 0.0, 10.0, _TARGETS, low_open=True),
    _k("housing.k_translation", "bushing stiffness in x, y, z", "N/m", 1e4, 1e11, _TARGETS),
    _k("housing.k_rotation", "bushing stiffness about x, y, z", "N m/rad", 10.0, 1e9, _TARGETS),
    _k("bearings.*.Z", "balls per bearing", "-", 3, 60, _CATALOGUE),
    _k("bearings.*.D_w", "ball diameter", "m", 5e-4, 0.05, _CATALOGUE),
    _k("bearings.*.d_m", "pitch diameter", "m", 3e-3, 0.5, _CATALOGUE),
    _k("bearings.*.alpha_deg", "contact angle under the preload", "deg", 0.0, 60.0,
       "a deep-groove bearing held axially (10-20 deg)", low_open=True),
    _k("bearings.*.preload_N", "axial preload", "N", 0.0, 1e5, "wave-spring preload of small bearings",
       low_open=True),
    _k("freewheel.torque", "freewheel curve: torque points", "N m", 0.0, 1e4,
       "measured-style curve [E-bike drive units, Sec. 2.2], " + _TARGETS),
    _k("freewheel.stiffness", "freewheel curve: torsional stiffness at the torque points", "N m/rad", 0.0, 1e8,
       "measured-style curve [E-bike drive units, Sec. 2.2], " + _TARGETS, low_open=True),
    _k("freewheel.k_axial", "freewheel seat axial stiffness", "N/m", 1e4, 1e11, _TARGETS),
    _k("freewheel.k_tilt", "freewheel seat tilt stiffness", "N m/rad", 10.0, 1e9, _TARGETS),
    _k("clutch.k", "claw contact constant of F = k u^b", "N/m^b", 1e6, 1e14, "Hertz line contact of steel claws"),
    _k("clutch.b", "claw contact exponent of F = k u^b", "-", 1.0, 3.0, "Hertz contact (1 to 1.5)"),
    _k("clutch.n_claws", "claws of the rider clutch", "-", 1, 48, "layout of the drive unit"),
    _k("clutch.radius", "radius at which the claws carry the torque", "m", 2e-3, 0.1, "layout of the drive unit"),
    _k("slide_bearing.k", "contact constant of F = k u^b", "N/m^b", 1e6, 1e14, "Hertz contact of steel on steel"),
    _k("slide_bearing.b", "contact exponent of F = k u^b", "-", 1.0, 3.0, "Hertz contact (1 to 1.5)"),
    _k("chain.tension", "chain curve: tension points", "N", 0.0, 1e5, "[E-bike drive units, Fig. A1] style"),
    _k("chain.stiffness", "chain curve: axial stiffness at the tension points", "N/m", 0.0, 1e9,
       "[E-bike drive units, Fig. A1] style: slack take-up, then steel", low_open=True),
    _k("damping.*", "stiffness-proportional damping factor beta (C = beta K)", "s", 0.0, 1e-3,
       _TARGETS + " (0.2 % on the first torsional mode)"),
    _k("tolerances.*", "one standard deviation of the diagnosis' nuisance prior on a stiffness scale", "-", 0.0, 1.0,
       "how well a drive unit's stiffnesses are known (5 %)", low_open=True),
    _k("load.torque_range", "output (crank) torques the studies cover", "N m", 0.0, 1e4,
       "[E-bike drive units]: current drives give at least 100 N m", low_open=True),
)
_BY_PATTERN = {key.range.name: key for key in KEYS}


def key_of(dotted: str) -> Key | None:
    """The :class:`Key` of a dotted key (``"shafts.rotor.d"``), or None (a flag such as ``reduction.timoshenko``)."""
    if dotted in _BY_PATTERN:
        return _BY_PATTERN[dotted]
    return next((key for pattern, key in _BY_PATTERN.items() if fnmatch.fnmatchcase(dotted, pattern)), None)


def range_of(dotted: str) -> PhysicalRange | None:
    """The :class:`~physics.numerics.ranges.PhysicalRange` of a dotted key, named by that key; or None."""
    key = key_of(dotted)
    return None if key is None else replace(key.range, name=dotted)


def leaves(config: Mapping[str, Any], prefix: str = "") -> list[tuple[str, Any]]:
    """(dotted key, value) of every value of a nested configuration, in file order."""
    out = []
    for name, value in config.items():
        dotted = f"{prefix}.{name}" if prefix else name
        out += leaves(value, dotted) if isinstance(value, Mapping) else [(dotted, value)]
    return out


def check_value(dotted: str, value: Any, where: str = "") -> None:
    """Hold one value (a number or an array) to its range; an array is named by its entry (``gears.z[2]``)."""
    rng = range_of(dotted)
    if rng is None or isinstance(value, bool):
        return
    if isinstance(value, (list, tuple)):
        for index, item in enumerate(value):
            check(replace(rng, name=f"{dotted}[{index}]"), item, where=where)
    else:
        check(rng, value, where=where)


def _refuse(where: str, message: str) -> None:
    raise InputError(f"{where}{message}")


def check_relations(config: Mapping[str, Any], where: str = "") -> None:
    """Refuse the relations between keys a drive unit cannot have (each key in range already)."""
    for shaft, spec in config["shafts"].items():
        x = np.asarray(spec["x"], float)
        if np.any(np.diff(x) <= 0):
            _refuse(where, f"shafts.{shaft}.x = {list(spec['x'])} m: the interface nodes must be in increasing "
                    "order along the shaft (bearing, seat, seat, bearing as in reference.toml)")
        if spec["d_inner"] >= spec["d"]:
            _refuse(where, f"shafts.{shaft}.d_inner = {spec['d_inner']:g} m is not below shafts.{shaft}.d = "
                    f"{spec['d']:g} m; give a bore smaller than the shaft (0 for a solid shaft)")
        nodes = list(spec["bearings"])
        if len(nodes) != 2 or nodes[0] == nodes[1] or any(not float(n).is_integer() for n in nodes):
            _refuse(where, f"shafts.{shaft}.bearings = {nodes}: give the two different interface nodes "
                    f"(0 to {len(x) - 1}) that carry the shaft's bearings")
    for shaft, b in config["bearings"].items():
        if b["D_w"] >= b["d_m"] / 2:
            _refuse(where, f"bearings.{shaft}.D_w = {b['D_w']:g} m is not below half the pitch diameter "
                    f"bearings.{shaft}.d_m = {b['d_m']:g} m; check both (ball and pitch diameters in m)")
        if b["Z"] * b["D_w"] >= np.pi * b["d_m"]:
            _refuse(where, f"bearings.{shaft}: Z = {b['Z']} balls of D_w = {b['D_w']:g} m do not fit the pitch "
                    f"circle d_m = {b['d_m']:g} m (Z D_w < pi d_m); fewer or smaller balls")
    for table, load, unit in (("freewheel", "torque", "N m"), ("chain", "tension", "N")):
        curve = config[table]
        x, k = np.asarray(curve[load], float), np.asarray(curve["stiffness"], float)
        if x.size != k.size or x.size < 3:
            _refuse(where, f"{table}.{load} has {x.size} points and {table}.stiffness {k.size}; give at "
                    "least 3 points, as many of each")
        if np.any(np.diff(x) <= 0):
            j = int(np.argmax(np.diff(x) <= 0))
            _refuse(where, f"{table}.{load} = {list(curve[load])} {unit} is not increasing ({x[j]:g} then "
                    f"{x[j + 1]:g}); list the curve's points by increasing {load}")
        if np.any(np.diff(k) < 0):
            j = int(np.argmax(np.diff(k) < 0))
            _refuse(where, f"{table}.stiffness falls from {k[j]:g} to {k[j + 1]:g} between {load} {x[j]:g} and "
                    f"{x[j + 1]:g} {unit}; the {table} stiffens with load: give a curve that does not fall")
    low, high = config["load"]["torque_range"]
    v_low, v_high = valid_torque_range(config)
    if not low < high:
        _refuse(where, f"load.torque_range = [{low:g}, {high:g}] N m: give [low, high] with low < high")
    if low < v_low or high > v_high:
        _refuse(where, f"load.torque_range = [{low:g}, {high:g}] N m reaches beyond [{v_low:g}, {v_high:g}] N m, "
                "the torques the freewheel curve and (through T / chainring.radius) the chain curve cover; "
                "narrow the range or extend the curves")


def valid_torque_range(config: Mapping[str, Any]) -> tuple[float, float]:
    """Output torques [N m] covered by the freewheel curve and (through T / R) the chain curve."""
    fw, ch, R = config["freewheel"]["torque"], config["chain"]["tension"], config["chainring"]["radius"]
    return float(max(fw[0], ch[0] * R)), float(min(fw[-1], ch[-1] * R))


def check_config(config: Mapping[str, Any], where: str = "") -> None:
    """Hold every value of a complete configuration to :data:`KEYS` and the relations of :func:`check_relations`.

    Parameters
    ----------
    config : mapping
        Every table and key of ``reference.toml`` (types and lengths checked already).
    where : str
        Prefix of the message, the file's name (``"my.toml: "``).
    """
    for dotted, value in leaves(config):
        check_value(dotted, value, where)
    check_relations(config, where)


# ------------------------------------------------------------------ the template
_HEADER = """\
# A drivetrain configuration for twinrig (the reduced e-bike drive unit of docs/drivetrain-model.md).
# Every key below holds the reference value; change what differs on your machine and delete the rest:
# a key the file leaves out takes the reference value, and every output says which did.
# SI units throughout (lengths in m, not mm). Each key's comment gives its meaning, unit, valid range
# and where the reference value comes from. Check the file with `twinrig config check FILE`.
# Shafts lie along x; their centres sit in the y-z plane.
"""


def _toml(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml(item) for item in value) + "]"
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, float):  # the shortest text that reads back as the same float
        text = next(t for t in (f"{value:.{p}g}" for p in range(1, 18)) if float(t) == value)
        return text if any(c in text for c in ".en") else text + ".0"
    return repr(value)


def _comment(dotted: str) -> str:
    key = key_of(dotted)
    if key is None:
        return "shaft beam theory: Timoshenko (true) or Euler-Bernoulli (false), valid true or false; model setting"
    rng = key.range
    unit = "" if rng.unit in ("", "-") else f" [{rng.unit}]"
    valid = rng.describe().removesuffix(f" {rng.unit}") if unit else rng.describe()
    return f"{rng.meaning}{unit}, valid {valid}; {key.source}"


def drivetrain_template() -> str:
    """The reference configuration as a commented TOML template: unit, valid range and source of every key.

    Read back with :meth:`~physics.drivetrain.model.DrivetrainModel.from_toml`, it gives the reference model.
    """
    lines = [_HEADER]

    def table(name: str, body: Mapping[str, Any]) -> None:
        values = [(key, value) for key, value in body.items() if not isinstance(value, Mapping)]
        if values:
            note = f"  # {_TABLE_NOTES[name]}" if name in _TABLE_NOTES else ""
            lines.append(f"[{name}]{note}")
            for key, value in values:
                lines.append(f"# {_comment(f'{name}.{key}')}")
                lines.append(f"{key} = {_toml(value)}")
            lines.append("")
        for key, value in body.items():
            if isinstance(value, Mapping):
                table(f"{name}.{key}", value)

    for name, body in REFERENCE.items():
        table(name, body)
    return "\n".join(lines).rstrip() + "\n"


__all__ = ["CURVES", "KEYS", "REFERENCE", "REFERENCE_TOML", "Key", "check_config", "check_relations", "check_value",
           "drivetrain_template", "key_of", "leaves", "range_of", "valid_torque_range"]
