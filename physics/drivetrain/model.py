"""The reduced e-bike drivetrain [E-bike drive units, Sec. 2]: three Craig-Bampton shafts, gears,
bearings, freewheel, clutch, slide bearing, chain and a housing on a bushing.

Coordinates (:class:`~physics.drivetrain.topology.Layout`): the reduced DOFs of the rotor,
intermediate and output shafts (6 per interface node plus the fixed-interface modal
coordinates), then the chainring body (6) and the housing (6). Every connection is a sum of
rank-one springs k_s g_s g_s^T with a constant direction g_s over the global DOFs
(:class:`~physics.drivetrain.topology.Springs`) and a load-dependent rate k_s(T)
(:mod:`physics.drivetrain.loads`), so for a batch of n load points

    K(T) = K_shafts + G^T diag(k(T)) G,   C(T) = beta_shaft K_shafts + G^T diag(beta k(T)) G,

assembled for all n at once (arrays (n, dof, dof)). The reference geometry is ``reference.toml``
next to this module; docs/drivetrain-model.md has the topology and the targets it meets.
"""
from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from functools import cached_property, lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from physics.drivetrain import loads, ranges, torsion
from physics.drivetrain.components import BallBearing
from physics.drivetrain.geometry import SHAFTS, GearGeometry
from physics.drivetrain.loads import SCALES, StaticLoads
from physics.drivetrain.modal import ModalResult, modal_analysis
from physics.drivetrain.topology import MASS_BODIES, Layout, Springs, bearing_of, build_layout, build_springs
from physics.drivetrain.torsion import TorsionalRelations
from physics.numerics.checks import InputError, require_positive
from physics.numerics.config_files import load_config, merge_over_reference
from physics.numerics.configuration import Configuration, text_hash
from physics.numerics.files import frozen, thawed

REFERENCE_TOML = ranges.REFERENCE_TOML
__all__ = ["REFERENCE_TOML", "SCALES", "SHAFTS", "Assembly", "DrivetrainModel"]


@dataclass(frozen=True, eq=False)
class Assembly:
    """Matrices of a batch of load points.

    Attributes
    ----------
    K, C : arrays (n, dof, dof)
        Linearised stiffness [N/m ...] and damping [N s/m ...].
    M : array (dof, dof)
        Mass (load independent).
    K_shaft : array (dof, dof)
        The Craig-Bampton shaft stiffness alone (for the energy split into flexible / rigid).
    torque_Nm : array (n,)
        Output torque of each load point [N m].
    """

    K: np.ndarray
    C: np.ndarray
    M: np.ndarray
    K_shaft: np.ndarray
    torque_Nm: np.ndarray


@dataclass(frozen=True, eq=False)
class DrivetrainModel:
    """Reduced drivetrain at a load point; ``DrivetrainModel.reference()`` is the recorded configuration.

    A model is built from a complete configuration (every table and key of ``reference.toml``) held to
    the table of physical ranges of :mod:`physics.drivetrain.ranges`; :meth:`from_toml` takes a partial
    file and merges it over the reference. Two models are equal when their configurations hold the same
    values and their scales are equal; they hash by that content (:attr:`config_sha256`), so a model is
    a cache key.

    Attributes
    ----------
    config : mapping
        The geometry and curves (``reference.toml`` layout), read only (tables as mapping proxies, arrays
        as tuples; a plain dict given here is copied into that form).
    bearing_scale, mesh_scale, freewheel_scale, chain_scale, housing_scale : float
        Multipliers of the ball contact, tooth mesh, freewheel (with clutch), chain and bushing
        stiffnesses [-] (1 = reference); arrays of these enter through ``assemble``.
    shaft_E_scale : float
        Multiplier of the shafts' Young's modulus (large values make the shafts rigid).
    configuration : Configuration or None
        Where the configuration came from (file, text, hash, keys taken from the reference): set by
        :meth:`from_toml` and by :meth:`reference` (source ``"reference"``, every key from the reference);
        None for a model built in Python from a mapping. Not part of equality.
    """

    config: Mapping[str, Any] = field(repr=False)
    bearing_scale: float = 1.0
    mesh_scale: float = 1.0
    freewheel_scale: float = 1.0
    chain_scale: float = 1.0
    housing_scale: float = 1.0
    shaft_E_scale: float = 1.0
    configuration: Configuration | None = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "config", complete_config(self.config))
        for name in SCALES + ("shaft_E_scale",):
            require_positive(name, getattr(self, name))

    # ---------------------------------------------------------------- identity
    @cached_property
    def config_sha256(self) -> str:
        """SHA-256 of the configuration's values (not of a file's text: comments and key order do not count)."""
        return content_hash(self.config)

    def identity(self) -> tuple:
        """What equality and the hash compare: the configuration's value hash and the scales."""
        return (self.config_sha256,) + tuple(float(getattr(self, name)) for name in SCALES + ("shaft_E_scale",))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, DrivetrainModel):
            return NotImplemented
        return self.identity() == other.identity()

    def __hash__(self) -> int:
        return hash(self.identity())

    def __reduce__(self):
        """Pickle the values (plain data) and rebuild, so that a model travels to worker processes; the cached
        layout and springs are rebuilt there."""
        fields = {name: getattr(self, name) for name in SCALES + ("shaft_E_scale", "configuration")}
        return (_rebuild, (thawed(self.config), fields))

    # ---------------------------------------------------------------- construction
    @classmethod
    def from_toml(cls, path: str | Path) -> DrivetrainModel:
        """The model of a configuration file: any subset of the tables and keys of ``reference.toml``.

        Keys the file leaves out take the reference value (listed in ``configuration.from_reference``).
        A key or table the reference does not have, a wrong type or length, a value outside its physical
        range (:mod:`physics.drivetrain.ranges`) or a curve that is not increasing is refused with a
        :class:`~physics.numerics.checks.InputError` (a ``ValueError``) naming the file, the key and the fix.
        """
        merged = load_config(path, ranges.REFERENCE, free_length=frozenset(ranges.CURVES))
        ranges.check_config(merged.values, where=f"{path}: ")
        return cls(config=merged.values, configuration=merged.configuration)

    @classmethod
    def reference(cls) -> DrivetrainModel:
        """The configuration of ``reference.toml`` (meets the targets of docs/drivetrain-model.md)."""
        return cls(config=ranges.REFERENCE, configuration=_reference_configuration())

    def configuration_label(self) -> str:
        """One line naming the configuration, for reports and consoles: the reference, or the file with its
        text hash and how many keys it gave and took from the reference, or a model built in Python."""
        conf = self.configuration
        if conf is None:
            return f"built in Python (values sha256 {self.config_sha256[:12]})"
        if conf.is_reference:
            return "the reference drive unit (physics/drivetrain/reference.toml)"
        given = len(ranges.leaves(self.config)) - len(conf.from_reference)
        return (f"{conf.source} (sha256 {conf.sha256[:12]}; {given} keys from the file, "
                f"{len(conf.from_reference)} from the reference)")

    def with_(self, **changes: Any) -> DrivetrainModel:
        """A copy with some fields replaced; a new ``config`` drops the file's provenance (``configuration``)."""
        if "config" in changes and "configuration" not in changes:
            changes["configuration"] = None
        return replace(self, **changes)

    # ---------------------------------------------------------------- geometry and topology
    @cached_property
    def gear_geometry(self) -> GearGeometry:
        return GearGeometry.from_config(self.config["gears"])

    @property
    def ratios(self) -> tuple[float, float]:
        """Stage ratios i1 = z2 / z1 and i2 = z4 / z3 [E-bike drive units, Eq. 18]."""
        return self.gear_geometry.ratios

    @property
    def i_total(self) -> float:
        return self.gear_geometry.i_total

    @property
    def torque_range(self) -> tuple[float, float]:
        """The output torques the model is meant for [N m] (``[load] torque_range``)."""
        low, high = self.config["load"]["torque_range"]
        return float(low), float(high)

    @property
    def tolerances(self) -> Mapping[str, float]:
        """One standard deviation [-] of the diagnosis' nuisance prior on each of :data:`SCALES` (``[tolerances]``),
        relative to the scale (whose nominal value is the model's field, 1 by default)."""
        return self.config["tolerances"]

    @property
    def valid_torque_range(self) -> tuple[float, float]:
        """Output torques [N m] covered by the freewheel curve and (through T / R) the chain curve."""
        return loads.valid_torque_range(self.config)

    @cached_property
    def layout(self) -> Layout:
        """Shaft reductions, DOF offsets, node positions, K_shaft and M (load independent)."""
        return build_layout(self.config, self.gear_geometry, self.shaft_E_scale)

    @cached_property
    def springs(self) -> Springs:
        """Constant spring directions G (S, dof) and the group of each spring."""
        return build_springs(self.config, self.layout, self.gear_geometry)

    @property
    def n_dof(self) -> int:
        return self.layout.n_dof

    @property
    def bodies(self) -> np.ndarray:
        """Names (B,) of the bodies that carry mass, in the order of ``layout.mass_parts``: the rotor,
        intermediate and output shafts' beams, the rotor stack, the gears z1-z4, the chainring, the housing."""
        names = np.array(MASS_BODIES)
        names.setflags(write=False)
        return names

    def bearing(self, shaft: str) -> BallBearing:
        """The ball bearing type of a shaft (both its bearings)."""
        return bearing_of(self.config, shaft)

    def dof_labels(self) -> list[tuple[str, str]]:
        """(body, motion) of every DOF: motion in axial / lateral / torsion / tilt / modal."""
        return self.layout.dof_labels()

    def flexible_dofs(self) -> np.ndarray:
        """Indices of the Craig-Bampton modal (flexible) coordinates q_f; the rest are q_r."""
        return np.array([j for j, (_, motion) in enumerate(self.dof_labels()) if motion == "modal"], dtype=int)

    # ---------------------------------------------------------------- load dependence
    def static_loads(self, torque_Nm) -> StaticLoads:
        """Static load distribution at output torques T [N m] (:class:`~physics.drivetrain.loads.StaticLoads`)."""
        return loads.static_loads(self.config, self.gear_geometry, torque_Nm)

    def spring_rates(self, torque_Nm, **scales) -> tuple[np.ndarray, np.ndarray]:
        """Rates k_s (n, S) of all springs at the load points and their damping factors beta_s (S,).

        ``scales``: any of :data:`SCALES` as floats or arrays (n,), overriding the model's.
        """
        T = np.atleast_1d(np.asarray(torque_Nm, float))
        sc = loads.resolve_scales({name: getattr(self, name) for name in SCALES}, scales, T.shape)
        return loads.spring_rates(self.config, self.gear_geometry, self.springs, T, sc)

    def assemble(self, torque_Nm, **scales) -> Assembly:
        """Stacked K, C (n, dof, dof) and M at the output torques; ``scales`` as in :meth:`spring_rates`."""
        T = np.atleast_1d(np.asarray(torque_Nm, float))
        k, beta = self.spring_rates(T, **scales)
        K0 = self.layout.K_shaft
        beta_shaft = self.config["damping"]["shaft"]
        return Assembly(K=K0 + self.springs.stiffness(k), C=beta_shaft * K0 + self.springs.stiffness(k * beta),
                        M=self.layout.M, K_shaft=K0, torque_Nm=T)

    # ---------------------------------------------------------------- torsion
    def polar_inertias(self) -> np.ndarray:
        """J_1, J_2, J_3 [kg m^2] of the shafts with their gears (:func:`physics.drivetrain.torsion.polar_inertias`)."""
        return torsion.polar_inertias(self.layout)

    @property
    def total_inertia(self) -> float:
        """J_total at the rotor [kg m^2], [E-bike drive units, Eq. 20].

        See :func:`physics.drivetrain.torsion.total_inertia` for the bodies it holds.
        """
        return torsion.total_inertia(self.layout, self.ratios)

    def output_torsional_stiffness(self, torque_Nm, **scales) -> np.ndarray:
        """k_out [N m/rad]: freewheel and clutch in series with the chain (k_chain R^2) at the output."""
        k, _ = self.spring_rates(torque_Nm, **scales)
        return torsion.output_torsional_stiffness(k, self.springs, self.config["chainring"]["radius"])

    def torsional_relations(self, torque_Nm, **scales) -> TorsionalRelations:
        """[E-bike drive units, Eqs. 18-24] at the output torques: i_total, J_total, J_out, k_out, k_in
        and the one-mass frequency sqrt(k_in / J_total) / 2 pi."""
        return torsion.torsional_relations(
            self.layout, self.ratios, self.output_torsional_stiffness(torque_Nm, **scales)
        )

    # ---------------------------------------------------------------- modes
    def modal(self, torque_Nm=None, *, damped: bool | str = True, **scales) -> ModalResult:
        """Modes at the output torque(s) T [N m]: a :class:`physics.drivetrain.modal.ModalResult`.

        A scalar torque gives one load point (1-D arrays); a 1-D array a batch (leading axis n).
        ``damped``: True the exact state-space damping by the fast block, "state-space" the full
        state matrix, False the modal projection (:func:`physics.drivetrain.modal.modal_analysis`).
        """
        if torque_Nm is None:
            raise InputError("give torque_Nm, the output torque [N m] of the load point")
        return modal_analysis(self, torque_Nm, damped=damped, **scales)


@lru_cache(maxsize=1)
def _reference_configuration() -> Configuration:
    text = REFERENCE_TOML.read_text(encoding="utf-8")
    return Configuration.of_text("reference", text, [dotted for dotted, _ in ranges.leaves(ranges.REFERENCE)])


def complete_config(config: Mapping[str, Any]) -> Mapping[str, Any]:
    """``config`` checked and read only: every table and key of ``reference.toml`` (no more, no fewer), of the
    reference's types and lengths, each value inside its range (:func:`physics.drivetrain.ranges.check_config`).

    A partial configuration is refused here; :meth:`DrivetrainModel.from_toml` merges a partial file over the
    reference.
    """
    if not isinstance(config, Mapping):
        raise InputError(f"DrivetrainModel(config={type(config).__name__}): give a mapping of the tables of "
                         "reference.toml, or build the model with DrivetrainModel.from_toml(path)")
    merged, missing = merge_over_reference(config, ranges.REFERENCE, source="DrivetrainModel(config)",
                                           free_length=frozenset(ranges.CURVES))
    if missing:
        more = f" and {len(missing) - 3} more" if len(missing) > 3 else ""
        raise InputError(f"DrivetrainModel(config): {', '.join(missing[:3])}{more} missing; give every key of "
                         "reference.toml, or write the changed keys to a file and use DrivetrainModel.from_toml(path), "
                         "which takes the others from the reference")
    ranges.check_config(merged, where="DrivetrainModel(config): ")
    return frozen(merged)


def _rebuild(config: dict, fields: dict) -> DrivetrainModel:
    return DrivetrainModel(config=config, **fields)


def content_hash(config: Mapping[str, Any]) -> str:
    """SHA-256 of a configuration's values as canonical JSON (sorted keys, numbers as floats)."""
    def plain(value: Any) -> Any:
        if isinstance(value, Mapping):
            return {key: plain(item) for key, item in value.items()}
        if isinstance(value, (list, tuple)):
            return [plain(item) for item in value]
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value)
        return value

    return text_hash(json.dumps(plain(config), sort_keys=True, separators=(",", ":")))
