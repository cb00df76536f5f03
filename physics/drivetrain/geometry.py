"""Geometry of the reduced drivetrain: the two spur-gear stages, their ratios and where the
interface nodes sit.

Shafts lie along x; the rotor shaft's centre is the origin of the y-z plane, the intermediate
shaft sits at the sum of the stage-1 pitch radii along +y, and the output shaft at the sum of
the stage-2 pitch radii in the direction ``stage2_angle_deg`` from the intermediate shaft.
The stage ratios are [E-bike drive units, Eq. 18]: i1 = z2 / z1, i2 = z4 / z3.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np

SHAFTS = ("rotor", "intermediate", "output")
# (shaft, interface node) of each gear z1, z2, z3, z4
GEAR_SEATS = (("rotor", 3), ("intermediate", 2), ("intermediate", 1), ("output", 2))
# the meshes: (driving shaft, node, gear), (driven shaft, node, gear) of stages 1 and 2
STAGES = ((("rotor", 3, 0), ("intermediate", 2, 1)), (("intermediate", 1, 2), ("output", 2, 3)))


def read_only(array: Any) -> np.ndarray:
    """A float array that cannot be written (the geometry and layout are shared by every load point)."""
    out = np.array(array, dtype=float)
    out.setflags(write=False)
    return out


@dataclass(frozen=True, eq=False)
class GearGeometry:
    """The two gear stages.

    Attributes
    ----------
    z : array (4,)
        Tooth numbers z1 (rotor pinion), z2, z3 (intermediate gear and pinion), z4 (output gear).
    r, r_base : arrays (4,)
        Pitch and base-circle radii [m].
    alpha : float
        Pressure angle [rad].
    centres : array (3, 2)
        Shaft centres (y, z) of the rotor, intermediate and output shafts [m].
    """

    z: np.ndarray
    r: np.ndarray
    r_base: np.ndarray
    alpha: float
    centres: np.ndarray

    @classmethod
    def from_config(cls, gears: Mapping[str, Any]) -> GearGeometry:
        """From the ``[gears]`` table of ``reference.toml``."""
        z = np.asarray(gears["z"], float)
        r = np.asarray(gears["module"], float) * z / 2
        alpha = float(np.deg2rad(gears["pressure_angle_deg"]))
        c_rotor = np.zeros(2)
        c_inter = c_rotor + np.array([r[0] + r[1], 0.0])
        angle = np.deg2rad(gears["stage2_angle_deg"])
        c_out = c_inter + (r[2] + r[3]) * np.array([np.cos(angle), np.sin(angle)])
        return cls(
            read_only(z), read_only(r), read_only(r * np.cos(alpha)), alpha, read_only([c_rotor, c_inter, c_out])
        )

    @property
    def ratios(self) -> tuple[float, float]:
        """Stage ratios i1 = z2 / z1 and i2 = z4 / z3 [E-bike drive units, Eq. 18]."""
        return float(self.z[1] / self.z[0]), float(self.z[3] / self.z[2])

    @property
    def i_total(self) -> float:
        """Total reduction i1 i2 from the rotor to the output."""
        i1, i2 = self.ratios
        return i1 * i2

    @property
    def mesh_orders(self) -> Mapping[str, float]:
        """Tooth-mesh frequency of each stage in rotor orders: z1 and z3 / i1 = z1 z3 / z2."""
        z = self.z
        return MappingProxyType({"mesh:0": float(z[0]), "mesh:1": float(z[0] * z[2] / z[1])})

    def line_of_action(self, stage: int) -> tuple[np.ndarray, np.ndarray]:
        """Unit line of action (3,) pushing the driven gear away, and the unit centre line (2,) of a stage."""
        c = self.centres
        e = (c[stage + 1] - c[stage]) / np.linalg.norm(c[stage + 1] - c[stage])
        tau = np.array([-e[1], e[0]])
        n2 = np.cos(self.alpha) * tau + np.sin(self.alpha) * e
        return np.r_[0.0, n2], e


def node_positions(shafts: Mapping[str, Any], gears: GearGeometry) -> Mapping[tuple[str, int], np.ndarray]:
    """Position (x, y, z) [m] of every interface node ``(shaft, j)`` and of the chainring body ``("chainring", 0)``.

    The chainring's reference point is the freewheel seat, the output shaft's node 1.
    """
    positions = {}
    for k, name in enumerate(SHAFTS):
        for j, x in enumerate(shafts[name]["x"]):
            positions[(name, j)] = read_only(np.r_[x, gears.centres[k]])
    positions[("chainring", 0)] = positions[("output", 1)]
    return MappingProxyType(positions)
