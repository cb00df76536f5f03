"""Drivetrain effects: physics the reduced drivetrain leaves out, acting on its spring rates.

An effect changes the load-dependent rates k_s(T) of the connection springs (``spring_rates``)
before the assembly K(T) = K_shafts + G^T diag(k) G, so it acts inside the physics, not on
the modal frequencies. Each parameter has a neutral value that gives back the baseline exactly.

Catalogue (:data:`DRIVETRAIN_CATALOGUE`):

``housing_fixation``
    A loose fixation of the housing bushing in rotation (rocking): the bushing's three
    rotational rates times ``factor`` (neutral 1). The nuisance ``housing_scale`` scales all
    six together, so this one differs from it.
``freewheel_lash``
    Lash in the freewheel pawls: below the lash torque T_l the pawls are only partly engaged,
    k_fw(T) -> k_fw(T) T^2 / (T^2 + T_l^2) (neutral T_l = 0; vanishes at T >> T_l).
``mesh_softening``
    Tooth meshes softening as they warm with the transmitted torque (temperature rise ~ power):
    k_mesh -> k_mesh (1 - drop min(T / 100 N m, 1)) (neutral 0); ``mesh_scale`` is constant in T.

Adding one: subclass :class:`DrivetrainEffect`, give ``name``, ``parameters`` (of
:class:`physics.effects.base.Parameter`) and ``rates(p, k, group, T)``, and :func:`register` it.
"""
from __future__ import annotations

import numpy as np

from physics.effects.base import Parameter


class DrivetrainEffect:
    """Identity effect; subclasses override :meth:`rates`.

    ``rates(p, k, group, T)``: p maps parameter names to arrays (n,) (one value per load point),
    k the spring rates (n, S), group (S,) the spring groups of ``DrivetrainModel.springs``,
    T (n,) the output torques [N m]; returns the modified rates (n, S).
    """

    name: str = "base"
    parameters: tuple = ()
    description: str = ""

    @property
    def neutral(self) -> dict[str, float]:
        return {q.name: q.neutral for q in self.parameters}

    def rates(self, p: dict, k: np.ndarray, group: np.ndarray, T: np.ndarray) -> np.ndarray:
        return k


class HousingFixation(DrivetrainEffect):
    name = "housing_fixation"
    parameters = (Parameter("factor", 1.0, (0.02, 1.0), 0.5, "-", scale=0.1),)
    description = "housing bushing softer in rotation (loose fixation): rotational rates times factor"

    def rates(self, p, k, group, T):
        cols = np.flatnonzero(group == "housing")[3:]  # the bushing rows: 3 translations, 3 rotations
        k = k.copy()
        k[:, cols] *= np.asarray(p["factor"], float)[:, None]
        return k


class FreewheelLash(DrivetrainEffect):
    name = "freewheel_lash"
    parameters = (Parameter("lash_torque_Nm", 0.0, (0.0, 50.0), 20.0, "N m", scale=2.0),)
    description = "freewheel lash: torsional rate times T^2 / (T^2 + T_l^2), soft at low torque"

    def rates(self, p, k, group, T):
        col = np.flatnonzero(group == "freewheel")[0]
        T_l = np.asarray(p["lash_torque_Nm"], float)
        k = k.copy()
        k[:, col] *= T**2 / (T**2 + T_l**2)
        return k


class MeshSoftening(DrivetrainEffect):
    name = "mesh_softening"
    parameters = (Parameter("drop", 0.0, (0.0, 0.8), 0.3, "-", scale=0.05),)
    description = "meshes softened as they warm with the transmitted torque: rates times (1 - drop T / T_ref)"
    T_ref = 100.0  # torque of the full drop [N m] (the mesh temperature rise grows with the power)

    def rates(self, p, k, group, T):
        cols = np.flatnonzero(np.char.startswith(group.astype(str), "mesh:"))
        k = k.copy()
        k[:, cols] *= (1.0 - np.asarray(p["drop"], float) * np.minimum(T / self.T_ref, 1.0))[:, None]
        return k


DRIVETRAIN_REGISTRY: dict[str, DrivetrainEffect] = {}


def register(effect_or_class):
    """Add a drivetrain effect (instance or class) to :data:`DRIVETRAIN_REGISTRY`; returns its argument."""
    effect = effect_or_class() if isinstance(effect_or_class, type) else effect_or_class
    if effect.name in DRIVETRAIN_REGISTRY:
        raise ValueError(f"a drivetrain effect named {effect.name!r} is already registered")
    for q in effect.parameters:
        if not q.bounds[0] <= q.neutral <= q.bounds[1]:
            raise ValueError(f"{effect.name}.{q.name}: neutral {q.neutral} outside its bounds {q.bounds}")
    DRIVETRAIN_REGISTRY[effect.name] = effect
    return effect_or_class


DRIVETRAIN_CATALOGUE = ("housing_fixation", "freewheel_lash", "mesh_softening")
for _cls in (HousingFixation, FreewheelLash, MeshSoftening):
    register(_cls)


def get(name: str) -> DrivetrainEffect:
    try:
        return DRIVETRAIN_REGISTRY[name]
    except KeyError:
        raise ValueError(f"unknown drivetrain effect {name!r}; registered: {sorted(DRIVETRAIN_REGISTRY)}") from None


def catalogue() -> tuple[DrivetrainEffect, ...]:
    return tuple(DRIVETRAIN_REGISTRY.values())
