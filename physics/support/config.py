"""The support's configuration file: a partial ``reference.toml`` merged over the reference, checked.

A user describes their machine by any subset of the keys of ``physics/support/reference.toml``
(tables ``[rig]``, ``[lubricant]``, ``[sfd]``, ``[bearing]``, ``[cage]``, ``[tolerances]``,
``[ranges]``); the keys left out take the reference value and
:class:`~physics.numerics.configuration.Configuration` records which. The merge is strict
(:func:`physics.numerics.config_files.load_config`: unknown or misspelt keys, wrong types and
lengths are refused naming the file, the table, the key and the nearest valid key) and every value
is held to the support's one table of physical ranges (:mod:`physics.support.ranges`), the same
the constructors use; a refusal is a one-line :class:`~physics.numerics.config_files.ConfigError`
(a ``ValueError``) that starts with the file's name.

The bearing is chosen by ``[bearing] type``, one entry of :data:`BEARING_KINDS` each:

============== ================================================================================
``four-point`` the reference's four-point-contact ball bearing (keys Z ... hertz)
``radial``     a deep-groove ball bearing, contact angle 0 (the same keys but ``alpha0_deg``)
``table``      a measured force-deflection curve: ``deflection_m = [...]``, ``force_N = [...]``
``none``       no bearing: the damper on its centring spring alone (no further keys)
============== ================================================================================

``[lubricant] viscosity_points`` takes two [degC, cSt] pairs (ASTM D341's construction) or a
table of more (least squares). ``[ranges]`` are the sampled inputs of datasets and studies; the
clearance and cage ranges are relative to the configuration's own ``sfd.c`` and ``cage.K_sc``.
"""
from __future__ import annotations

import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

from physics.numerics.checks import InputError
from physics.numerics.config_files import ConfigError, MergedConfig, load_config, merge_over_reference
from physics.numerics.configuration import Configuration
from physics.support.bearing import FourPointContactBearing
from physics.support.bearing_kinds import Bearing, NoBearing, RadialBallBearing, TableBearing
from physics.support.cage import SquirrelCage
from physics.support.lubricant import Lubricant
from physics.support.ranges import RANGES, check_value
from physics.support.reference import REFERENCE
from physics.support.sfd import SqueezeFilmDamper
from physics.support.tolerances import NuisanceTolerances

BALL_KEYS = ("Z", "D_w", "d_m", "f_i", "f_o", "alpha0_deg", "E", "nu", "gap", "hertz")


@dataclass(frozen=True)
class BearingKind:
    """One ``[bearing] type``: the bearing's class and the ``[bearing]`` keys it takes (besides ``type``).

    ``given`` are keys without a reference value, which a file of this type must give, each with a
    placeholder of its type (a list: of any length). The class is built from the keys' values by name
    (:meth:`make`); a kind whose keys include ``gap`` has a fit clearance, the others leave the gap's range
    and tolerance unused.
    """

    bearing: type
    keys: tuple[str, ...]
    given: Mapping[str, Any] = field(default_factory=dict)
    needs: str = ""  # what the given keys are, for the refusal of a file that lacks them

    @property
    def has_gap(self) -> bool:
        return "gap" in self.keys

    def make(self, values: Mapping[str, Any]) -> Bearing:
        """The bearing of these ``[bearing]`` values: lists as tuples, integer fields as int."""
        integer = {f.name for f in fields(self.bearing) if f.type in ("int", int)}
        return self.bearing(**{k: int(v) if k in integer else tuple(v) if isinstance(v, list) else v
                               for k, v in values.items()})


BEARING_KINDS: dict[str, BearingKind] = {
    "four-point": BearingKind(FourPointContactBearing, BALL_KEYS),
    "radial": BearingKind(RadialBallBearing, tuple(k for k in BALL_KEYS if k != "alpha0_deg")),
    "table": BearingKind(TableBearing, ("deflection_m", "force_N"), given={"deflection_m": [1e-6], "force_N": [1.0]},
                         needs="the measured radial deflections [m] and forces [N], rising, of equal length"),
    "none": BearingKind(NoBearing, ()),
}
"""The bearing kinds a configuration file may choose, by ``[bearing] type``: a new kind is its class and one entry."""
BEARING_KEYS = {name: kind.keys for name, kind in BEARING_KINDS.items()}
"""The keys each bearing type takes (besides ``type``)."""
OPTIONAL = {"bearing": {k: v for kind in BEARING_KINDS.values() for k, v in kind.given.items()}}
FREE_LENGTH = frozenset({"lubricant.viscosity_points"} | {f"bearing.{k}" for k, v in OPTIONAL["bearing"].items()
                                                          if isinstance(v, list)})
RELATIVE_RANGES = {"clearance_m": ("sfd", "c"), "cage_stiffness_N_per_m": ("cage", "K_sc")}


def read_support_config(path: str | Path) -> MergedConfig:
    """The file at ``path`` merged over the reference (strict; no physical checks yet)."""
    return load_config(path, REFERENCE, optional=OPTIONAL, free_length=FREE_LENGTH)


def read_support_text(text: str, source: str) -> MergedConfig:
    """A configuration's recorded text (a dataset's or a surrogate's) merged over the reference, as from a file."""
    try:
        user = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ConfigError(f"{source}: not valid TOML ({error})") from None
    merged, taken = merge_over_reference(user, REFERENCE, source=source, optional=OPTIONAL, free_length=FREE_LENGTH)
    return MergedConfig(values=merged, configuration=Configuration.of_text(source, text, taken), user=user)


def _bearing(table: Mapping, user: Mapping, source: str) -> Bearing:
    name = table["type"]
    kind = BEARING_KINDS.get(name)
    if kind is None:
        raise ConfigError(f"{source}: [bearing] type = {name!r}: choose one of {', '.join(map(repr, BEARING_KINDS))}")
    stray = [k for k in user if k != "type" and k not in kind.keys]
    if stray:
        takes = ", ".join(kind.keys) or "no further keys"
        raise ConfigError(f"{source}: [bearing] {stray[0]} does not apply to type = {name!r} (it takes {takes}); "
                          "remove it or choose another type")
    missing = [k for k in kind.given if k not in user]
    if missing:
        raise ConfigError(f"{source}: [bearing] type = {name!r} needs {' and '.join(missing)}: {kind.needs}")
    return kind.make({k: table[k] for k in kind.keys})


def _check_scalars(values: Mapping) -> None:
    """Every number with a range in :data:`~physics.support.ranges.RANGES`, named by its dotted key."""
    for table, keys in values.items():
        if not isinstance(keys, Mapping) or table == "ranges":
            continue
        for key, value in keys.items():
            name = f"{table}.{key}"
            if name in RANGES and isinstance(value, (int, float)) and not isinstance(value, bool):
                check_value(name, value)


def _sampling_ranges(values: Mapping, source: str, lubricant: Lubricant, gapless: bool) -> tuple:
    ranges = []
    for name, (low, high) in values["ranges"].items():
        if gapless and name == "bearing_gap_m":
            continue
        if not low < high:
            raise ConfigError(f"{source}: [ranges] {name} = [{low:g}, {high:g}]: give [low, high] with low < high")
        if name in RELATIVE_RANGES:
            table, key = RELATIVE_RANGES[name]
            if not (low >= 0.1 and high <= 10.0):
                raise ConfigError(f"{source}: [ranges] {name} = [{low:g}, {high:g}] is relative to {table}.{key}: "
                                  "give factors like [0.85, 1.15], not absolute values")
            scale = float(values[table][key])
            low, high = low * scale, high * scale
        if name == "temperature_C" and (low < lubricant.T_min_C or high > lubricant.T_max_C):
            raise ConfigError(f"{source}: [ranges] temperature_C = [{low:g}, {high:g}] degC leaves the oil's range "
                              f"[{lubricant.T_min_C:g}, {lubricant.T_max_C:g}] degC (lubricant.T_min_C, T_max_C)")
        if name in ("force_N", "frequency_Hz") and low <= 0:
            raise ConfigError(f"{source}: [ranges] {name} = [{low:g}, {high:g}]: give positive values")
        rng = RANGES.get(name)  # the sampled box inside the range the models accept (physics.support.ranges)
        if rng is not None and not (rng.contains(low) and rng.contains(high)):
            raise ConfigError(f"{source}: [ranges] {name} = [{low:g}, {high:g}] {rng.unit} leaves the physical range "
                              f"{rng.describe()} of the {rng.meaning}")
        ranges.append((name, (float(low), float(high))))
    return tuple(ranges)


def support_from_config(merged: MergedConfig, model_class):
    """The support model (``model_class``, :class:`~physics.support.model.SupportModel`) of a merged configuration;
    refusals name the file and the key."""
    source = merged.configuration.source
    values = merged.values
    try:
        _check_scalars(values)
        lub = values["lubricant"]
        lubricant = Lubricant.from_points(
            [list(p) for p in lub["viscosity_points"]], rho_ref=lub["rho_ref"], T_rho_ref_C=lub["T_rho_ref_C"],
            alpha_rho=lub["alpha_rho"], c_p=lub["c_p"], T_min_C=lub["T_min_C"], T_max_C=lub["T_max_C"])
        sfd = SqueezeFilmDamper(R=values["sfd"]["R"], L=values["sfd"]["L"], c=values["sfd"]["c"],
                                flavour=values["sfd"]["flavour"])
        bearing = _bearing(values["bearing"], merged.user.get("bearing", {}), source)
        cage = SquirrelCage(K_sc=values["cage"]["K_sc"])
        tolerances = NuisanceTolerances(**values["tolerances"])
        rig = values["rig"]
        sampling = _sampling_ranges(values, source, lubricant, bearing.gap is None)
        model = model_class(lubricant=lubricant, sfd=sfd, bearing=bearing, cage=cage, mass=float(rig["mass_kg"]),
                             oil_flow=float(rig["oil_flow_L_per_min"]) * 1e-3 / 60.0, tolerances=tolerances,
                             sampling_ranges=sampling)
    except ConfigError:
        raise
    except InputError as error:
        raise ConfigError(f"{source}: {error}") from error
    return replace(model, configuration=_applicable(merged, bearing))


def not_applicable(values: Mapping) -> set[str]:
    """Dotted keys of the reference that the configuration's bearing type does not use (a four-point bearing's
    geometry under ``type = "none"``; the gap's range and tolerance for a bearing without gap)."""
    kind = BEARING_KINDS.get(values["bearing"]["type"], BEARING_KINDS["four-point"])
    unused = {f"bearing.{k}" for k in BALL_KEYS if k not in kind.keys}
    if not kind.has_gap:
        unused |= {"ranges.bearing_gap_m", "tolerances.bearing_gap_m"}
    return unused


def _applicable(merged: MergedConfig, bearing):
    """The configuration record without the reference keys the chosen bearing type does not use."""
    unused = not_applicable(merged.values)
    taken = tuple(k for k in merged.configuration.from_reference if k not in unused)
    return replace(merged.configuration, from_reference=taken)


__all__ = ["BEARING_KEYS", "BEARING_KINDS", "FREE_LENGTH", "OPTIONAL", "BearingKind", "not_applicable",
           "read_support_config", "read_support_text", "support_from_config"]
