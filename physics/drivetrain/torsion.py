"""Torsional relations of the drivetrain [E-bike drive units, Eqs. 18-24]: the gear train's
inertias referred to the rotor and to the output, and the output stiffness referred to the rotor.

The one definition of the total inertia J_total (Eq. 20) lives here; the modal model's
``torsional_relations`` and the run-up (:mod:`physics.drivetrain.runup`) both use it.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from physics.drivetrain.geometry import SHAFTS
from physics.drivetrain.topology import Layout, Springs


def gear_train_rotation(layout: Layout, ratios: tuple[float, float]) -> np.ndarray:
    """The unit rotor rotation of the rigid gear train over the global DOFs, array (n_dof,).

    Every torsion DOF rx of a shaft's interface nodes turns by that shaft's speed relative to the
    rotor (gears rolling without slip, external meshes reversing): rotor 1, intermediate -1/i1,
    output 1/(i1 i2). The Craig-Bampton modal coordinates stay zero (the constraint modes carry
    the rigid rotation exactly), and so do the chainring (behind the freewheel) and the housing.
    """
    i1, i2 = ratios
    r = np.zeros(layout.n_dof)
    for name, speed in zip(SHAFTS, (1.0, -1.0 / i1, 1.0 / (i1 * i2))):
        r[layout.torsion_dofs(name)] = speed
    return r


def polar_inertias(layout: Layout) -> np.ndarray:
    """J_1, J_2, J_3 [kg m^2]: each shaft with its gears (and the rotor's lamination stack) about its axis.

    The kinetic energy of a unit rigid rotation rx of all interface nodes of that shaft.
    """
    J = []
    for name in SHAFTS:
        r = np.zeros(layout.n_dof)
        r[layout.torsion_dofs(name)] = 1.0
        J.append(r @ layout.M @ r)
    return np.array(J)


def total_inertia(layout: Layout, ratios: tuple[float, float]) -> float:
    """J_total at the rotor [kg m^2], [E-bike drive units, Eq. 20]: J_1 + J_2 / i1^2 + J_3 / (i1 i2)^2.

    It sums the three bodies of the gear train, each with its gears: the rotor shaft with its
    lamination stack (J_1), the intermediate shaft (J_2) and the output shaft (J_3). The
    chainring is left out: it sits behind the freewheel, which with the chain is the spring k_out
    of Eq. 24 that this inertia swings against in the first torsional mode (Eq. 20 sums the
    shafts the gear stages tie together, not the bodies behind the freewheel). It equals the
    kinetic energy r^T M r of :func:`gear_train_rotation`.
    """
    i1, i2 = ratios
    J1, J2, J3 = polar_inertias(layout)
    return float(J1 + J2 / i1**2 + J3 / (i1 * i2) ** 2)


def output_torsional_stiffness(k: np.ndarray, springs: Springs, chainring_radius: float) -> np.ndarray:
    """k_out [N m/rad] from the spring rates k (n, S): freewheel and clutch in series with the chain (k_chain R^2)."""
    k_fw = k[:, springs.columns("freewheel")[0]]
    k_ch = k[:, springs.columns("chain")[0]] * chainring_radius**2
    return 1.0 / (1.0 / k_fw + 1.0 / k_ch)


@dataclass(frozen=True, eq=False)
class TorsionalRelations:
    """The torsional relations at n load points [E-bike drive units, Eqs. 18-24].

    Attributes
    ----------
    i_total : float
        i1 i2 (Eq. 18).
    J_total : float
        Gear-train inertia at the rotor (Eq. 20) [kg m^2], see :func:`total_inertia`.
    J_out : float
        The same at the output, J_3 + i2^2 J_2 + (i1 i2)^2 J_1 (Eq. 22) [kg m^2].
    k_out, k_in : arrays (n,)
        Output torsional stiffness and its value at the rotor k_out / i_total^2 (Eq. 24) [N m/rad].
    frequency_Hz : array (n,)
        The one-mass estimate sqrt(k_in / J_total) / 2 pi of the first torsional mode [Hz].
    """

    i_total: float
    J_total: float
    J_out: float
    k_out: np.ndarray
    k_in: np.ndarray
    frequency_Hz: np.ndarray


def torsional_relations(layout: Layout, ratios: tuple[float, float], k_out: np.ndarray) -> TorsionalRelations:
    """Eqs. 18-24 for the layout's inertias and the output stiffness k_out (n,) [N m/rad]."""
    i1, i2 = ratios
    J1, J2, J3 = polar_inertias(layout)
    J_total = total_inertia(layout, ratios)
    k_in = k_out / (i1 * i2) ** 2
    return TorsionalRelations(
        i_total=i1 * i2, J_total=J_total, J_out=float(J3 + i2**2 * J2 + (i1 * i2) ** 2 * J1), k_out=k_out, k_in=k_in,
        frequency_Hz=np.sqrt(k_in / J_total) / (2 * np.pi),
    )
