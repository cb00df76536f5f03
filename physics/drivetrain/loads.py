"""Load dependence of the drivetrain: the static load distribution at an output torque T and the
rates k_s(T) of the connection springs linearised there.

Statics: the motor carries T through the reduction, T_motor = T / i_total (the output torque
is i_total times the motor torque, see docs/drivetrain-model.md on Eq. 26); the tooth normal
forces act along the lines of action, the chain pulls T / R_chainring, and each shaft's
transverse forces are shared by its two bearings (a beam on two supports). The rates follow:
ball contacts from the bearing's Hertz/Newton solution at its load, meshes from the load per
face width, freewheel and chain from their measured-style curves, clutch and slide bearing from
their contact laws, and constant rates for the axial/tilt freewheel seat and the housing bushing.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import reduce
from operator import add
from types import MappingProxyType
from typing import Any

import numpy as np

from physics.drivetrain import ranges
from physics.drivetrain.components import Bushing, StiffnessCurve, contact_tangent_stiffness, mesh_stiffness_per_width
from physics.drivetrain.geometry import SHAFTS, GearGeometry
from physics.drivetrain.topology import Springs, bearing_of
from physics.numerics.checks import InputError, require_in_range, require_positive

# parameters that scale groups of connection stiffnesses (datasets sample them)
SCALES = ("bearing_scale", "mesh_scale", "freewheel_scale", "chain_scale", "housing_scale")


@dataclass(frozen=True, eq=False)
class StaticLoads:
    """Static load distribution at n output torques.

    Attributes
    ----------
    torque_Nm : array (n,)
        Output torques T [N m].
    tooth_force_N : array (n, 2)
        Tooth normal force of stages 1 and 2 [N].
    load_per_width_N_per_m : array (n, 2)
        Tooth normal force per face width of the driving pinions [N/m].
    chain_tension_N : array (n,)
        Chain pull T / R [N].
    freewheel_torque_Nm : array (n,)
        Torque through the freewheel and clutch [N m] (= T).
    bearing_load_N : mapping shaft -> array (n, 2, 2)
        Radial load (y, z) on each of the shaft's two bearings [N].
    """

    torque_Nm: np.ndarray
    tooth_force_N: np.ndarray
    load_per_width_N_per_m: np.ndarray
    chain_tension_N: np.ndarray
    freewheel_torque_Nm: np.ndarray
    bearing_load_N: Mapping[str, np.ndarray]


def stiffness_curves(config: Mapping[str, Any]) -> tuple[StiffnessCurve, StiffnessCurve]:
    """The freewheel (torque -> torsional stiffness) and chain (tension -> axial stiffness) curves."""
    fw, ch = config["freewheel"], config["chain"]
    return (StiffnessCurve("freewheel", tuple(fw["torque"]), tuple(fw["stiffness"]), "N m"),
            StiffnessCurve("chain", tuple(ch["tension"]), tuple(ch["stiffness"]), "N"))


def valid_torque_range(config: Mapping[str, Any]) -> tuple[float, float]:
    """Output torques [N m] covered by the freewheel curve and (through T / R) the chain curve."""
    return ranges.valid_torque_range(config)


def resolve_scales(
    defaults: Mapping[str, float], given: Mapping[str, Any], shape: tuple[int, ...]
) -> dict[str, np.ndarray]:
    """Each of :data:`SCALES` as an array of ``shape``: ``given`` where named, else the model's value.

    An unknown name is an error (a misspelt scale would otherwise be ignored); so is a scale <= 0.
    """
    unknown = sorted(set(given) - set(SCALES))
    if unknown:
        raise InputError(f"unknown stiffness scale(s) {unknown}; the scales are {list(SCALES)}")
    out = {name: np.broadcast_to(np.asarray(given.get(name, defaults[name]), float), shape) for name in SCALES}
    for name, value in out.items():
        require_positive(name, value)
    return out


def static_loads(config: Mapping[str, Any], gears: GearGeometry, torque_Nm) -> StaticLoads:
    """Static load distribution at output torques T [N m] (inside :func:`valid_torque_range`)."""
    T = np.atleast_1d(np.asarray(torque_Nm, float))
    low, high = valid_torque_range(config)
    require_in_range("torque_Nm", T, low, high, unit="N m (the range of the freewheel and chain curves)")
    g = config["gears"]
    i1, _ = gears.ratios
    T_motor = T / gears.i_total
    F = np.stack([T_motor / gears.r_base[0], T_motor * i1 / gears.r_base[2]], -1)  # (n, 2)
    w = F / np.asarray(g["face_width"], float)[[0, 2]]
    tension = T / config["chainring"]["radius"]
    n1, _ = gears.line_of_action(0)
    n2, _ = gears.line_of_action(1)
    # transverse forces on each shaft: (x, force (n, 3))
    chain_dir = np.array([0.0, 0.0, -1.0])
    xs = {s: np.asarray(config["shafts"][s]["x"], float) for s in SHAFTS}
    forces = {
        "rotor": [(xs["rotor"][3], -F[:, :1] * n1)],
        "intermediate": [(xs["intermediate"][2], F[:, :1] * n1), (xs["intermediate"][1], -F[:, 1:] * n2)],
        "output": [(xs["output"][2], F[:, 1:] * n2), (xs["output"][1], tension[:, None] * chain_dir)],
    }
    bearing_load = {}
    for shaft in SHAFTS:
        a, b = (xs[shaft][k] for k in config["shafts"][shaft]["bearings"])
        load_a = reduce(add, (f * (b - x) / (b - a) for x, f in forces[shaft]))
        load_b = reduce(add, (f * (x - a) / (b - a) for x, f in forces[shaft]))
        bearing_load[shaft] = np.stack([load_a[:, 1:], load_b[:, 1:]], 1)  # (n, 2 bearings, yz)
    return StaticLoads(T, F, w, tension, T, MappingProxyType(bearing_load))


def spring_rates(config: Mapping[str, Any], gears: GearGeometry, springs: Springs, torque_Nm,
                 scales: Mapping[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Rates k_s (n, S) of all springs at the output torques and their damping factors beta_s (S,).

    ``scales``: every name of :data:`SCALES` as an array (n,) (:func:`resolve_scales`).
    """
    T = np.atleast_1d(np.asarray(torque_Nm, float))
    sc = scales
    loads = static_loads(config, gears, T)
    k = np.zeros((T.size, springs.count))
    for shaft in SHAFTS:
        bearing = bearing_of(config, shaft)
        for j, node in enumerate(config["shafts"][shaft]["bearings"]):
            load = loads.bearing_load_N[shaft][:, j]
            _, kb = bearing.solve(load[:, 0], load[:, 1])
            k[:, springs.columns(f"bearing:{shaft}:{node}")] = kb * sc["bearing_scale"][:, None]
    g = config["gears"]
    for stage in range(2):
        c = mesh_stiffness_per_width(loads.load_per_width_N_per_m[:, stage], g["mesh_c_max"], g["mesh_w_ref"])
        k[:, springs.columns(f"mesh:{stage}")[0]] = c * g["face_width"][2 * stage] * sc["mesh_scale"]
    cl = config["clutch"]
    claw = T / (cl["n_claws"] * cl["radius"])
    k_clutch = contact_tangent_stiffness(claw, cl["k"], cl["b"]) * cl["n_claws"] * cl["radius"] ** 2
    freewheel, chain = stiffness_curves(config)
    k[:, springs.columns("freewheel")[0]] = sc["freewheel_scale"] / (1 / freewheel(T) + 1 / k_clutch)
    fw = config["freewheel"]
    k[:, springs.columns("freewheel_axial")[0]] = fw["k_axial"] * sc["freewheel_scale"]
    k[:, springs.columns("freewheel_tilt")] = fw["k_tilt"] * sc["freewheel_scale"][:, None]
    sb = config["slide_bearing"]
    k[:, springs.columns("slide_bearing")] = contact_tangent_stiffness(loads.chain_tension_N, sb["k"], sb["b"])[:, None]
    k[:, springs.columns("chain")[0]] = chain(loads.chain_tension_N) * sc["chain_scale"]
    h = config["housing"]
    bushing = Bushing(tuple(h["k_translation"]), tuple(h["k_rotation"]))
    k[:, springs.columns("housing")] = np.diag(bushing.matrix()) * sc["housing_scale"][:, None]
    damp = config["damping"]
    beta = np.array([damp[name.split(":")[0].replace("_axial", "").replace("_tilt", "")] for name in springs.group])
    return k, beta
