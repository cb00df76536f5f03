"""Drivetrain effects: physics the reduced drivetrain leaves out, acting on its spring rates.

An effect changes the load-dependent rates k_s(T) of the connection springs (``spring_rates``)
before the assembly K(T) = K_shafts + G^T diag(k) G, so it acts inside the physics, not on
the modal frequencies. Each parameter has a neutral value that gives back the baseline exactly.

Catalogue (:data:`DRIVETRAIN_EFFECTS`, what :func:`physics.effects.catalogue` returns for
``"drivetrain"``):

``housing_fixation``
    A loose fixation of the housing bushing in rotation (rocking): the bushing's three
    rotational rates times ``factor`` (neutral 1). The nuisance ``housing_scale`` scales all
    six together, so this one differs from it.
``clutch_lash``
    Lash at the rider's claw clutch (:class:`ClutchLash`): the clutch's rate k_cl(T) times
    T^2 / (T^2 + T_l^2), in series with the freewheel (neutral T_l = 0). It replaces
    ``freewheel_lash``: the motor freewheel is a clamping-body type, closed under the torque bias.
``mesh_load_stiffening``
    Meshes reaching their ISO 6336 stiffness only with load (:class:`MeshLoadStiffening`):
    k_mesh (T / (T + T_k))^0.25 (neutral T_k = 0). It replaces ``mesh_softening``, which lowered
    the rate with torque, against ISO 6336-1 (tooth stiffness rises with load; steel's modulus
    hardly changes over the mesh's temperature rise).

``rotor_inertia``
    The rotor stack's rotational inertia times ``factor`` (neutral 1) through the ``bodies`` hook
    (:class:`BodyMass`). :data:`BODY_EFFECTS` adds ``chainring_mass`` and ``housing_mass`` (mass
    and inertia together); any body of ``DrivetrainModel.bodies`` takes ``BodyMass(name, body, parts)``.

Adding one: subclass :class:`DrivetrainEffect`, give ``name``, ``parameters`` (of
:class:`physics.effects.base.Parameter`) and ``rates(p, k, group, T)``, and pass an instance to
``diagnose(..., model="drivetrain", candidates=catalogue("drivetrain") + (MyEffect(),))``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from physics.effects.base import Parameter
from physics.effects.hooks import EffectContractError, EffectError
from physics.numerics.checks import InputError


class DrivetrainEffect:
    """Identity effect; subclasses override :meth:`rates` and / or :meth:`bodies`.

    ``rates(p, k, group, T)``: p maps parameter names to arrays (n,) (one value per load point),
    k the spring rates (n, S), group (S,) the spring groups of ``DrivetrainModel.springs``,
    T (n,) the output torques [N m]; returns the modified rates (n, S).

    ``bodies(p, mass_factor, inertia_factor, body, T)``: the multiplicative factors (n, B) on each
    body's mass [kg] and rotational inertia [kg m^2] (1 = nominal), body (B,) the names of
    ``DrivetrainModel.bodies``, T (n,) the output torques [N m]; returns the modified factors.
    """

    name: str = "base"
    parameters: tuple = ()
    description: str = ""

    @property
    def neutral(self) -> dict[str, float]:
        return {q.name: q.neutral for q in self.parameters}

    def rates(self, p: dict, k: np.ndarray, group: np.ndarray, T: np.ndarray) -> np.ndarray:
        return k

    def bodies(self, p: dict, mass_factor: np.ndarray, inertia_factor: np.ndarray, body: np.ndarray,
               T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return mass_factor, inertia_factor

    @classmethod
    def acts_on_bodies(cls) -> bool:
        """Whether this class overrides :meth:`bodies` (the mass matrix then varies per load point)."""
        return cls.bodies is not DrivetrainEffect.bodies


def check_drivetrain_effect(effect) -> None:
    """Refuse a drivetrain effect that breaks the contract of :class:`DrivetrainEffect` before any work.

    The diagnosis reads ``name`` (the key of its results), ``parameters`` (the calibration's box and
    priors) and calls ``rates`` and ``bodies`` thousands of times; a wrong type there would surface deep
    inside a fit, so it is named here, with the fix.
    """
    if not isinstance(effect, DrivetrainEffect):
        raise EffectContractError(f"{effect!r} is not a drivetrain effect: subclass "
                                  "physics.effects.DrivetrainEffect and override rates(p, k, group, T) and / or "
                                  "bodies(...)")
    name = getattr(effect, "name", None)
    if not isinstance(name, str) or not name.isidentifier() or name == DrivetrainEffect.name:
        raise EffectError(f"drivetrain effect {type(effect).__name__}: name = {name!r} must be a Python identifier "
                          f"of its own (not {DrivetrainEffect.name!r}): it keys the diagnosis' results")
    parameters = effect.parameters
    if not isinstance(parameters, tuple) or not all(isinstance(q, Parameter) for q in parameters):
        raise EffectError(f"drivetrain effect {name!r}: parameters must be a tuple of physics.effects.Parameter, "
                          f"got {parameters!r}")
    names = [q.name for q in parameters]
    if len(set(names)) != len(names):
        raise EffectError(f"drivetrain effect {name!r}: parameter names must be distinct, got {names}")
    if not names:
        raise EffectError(f"drivetrain effect {name!r}: it has no parameters, so the diagnosis has nothing to fit")
    for hook in ("rates", "bodies"):
        if not callable(getattr(effect, hook, None)):
            raise EffectError(f"drivetrain effect {name!r}: {hook} must be a method, got {getattr(effect, hook)!r}")


def scale_rates(k: np.ndarray, columns, factor) -> np.ndarray:
    """A copy of the rates k (n, S) with ``columns`` multiplied by ``factor`` ((n,) or (n, 1))."""
    k = k.copy()
    k[:, columns] *= factor
    return k


@dataclass(frozen=True)
class HousingFixation(DrivetrainEffect):
    name: str = "housing_fixation"
    parameters: tuple = (Parameter("factor", 1.0, (0.02, 1.0), 0.5, "-", scale=0.1),)
    description: str = "housing bushing softer in rotation (loose fixation): rotational rates times factor"

    def rates(self, p, k, group, T):
        cols = np.flatnonzero(group == "housing")[3:]  # the bushing rows: 3 translations, 3 rotations
        return scale_rates(k, cols, np.asarray(p["factor"], float)[:, None])


@dataclass(frozen=True)
class ClutchLash(DrivetrainEffect):
    """Lash at the rider's claw clutch, in series with the freewheel on the torsional path.

    The claws of a clutch with lash (pitch scatter) take up the torque in turn: below the lash torque
    T_l only part of them carry, so the clutch's tangent rate falls to k_cl(T) T^2 / (T^2 + T_l^2)
    (neutral T_l = 0; all claws carry at T >> T_l). The motor freewheel is a clamping-body type, whose
    bodies stay clamped under the torque bias, so no lash lives there. The torsional spring is the
    series 1 / (1 / k_fw + 1 / k_cl); the hook recovers k_fw with the clutch law of ``reference.toml``
    ``[clutch]`` (F = k u^b per claw, the fields below) and puts the lash on k_cl only.
    """

    name: str = "clutch_lash"
    parameters: tuple = (Parameter("lash_torque_Nm", 0.0, (0.0, 60.0), 20.0, "N m", scale=2.0),)
    description: str = "claw-clutch lash: the clutch's rate times T^2 / (T^2 + T_l^2) in series with the freewheel"
    k: float = 3.0e10  # claw contact law F = k u^b [N/m^b] (reference.toml [clutch])
    b: float = 1.5
    n_claws: int = 6
    radius: float = 0.02  # [m]

    def clutch_rate(self, T: np.ndarray) -> np.ndarray:
        """k_cl(T) [N m/rad]: n_claws r^2 times the tangent b k^(1/b) F^((b-1)/b) at the claw force F = T / (n r)."""
        F = np.asarray(T, float) / (self.n_claws * self.radius)
        return self.b * self.k ** (1.0 / self.b) * F ** ((self.b - 1.0) / self.b) * self.n_claws * self.radius**2

    def rates(self, p, k, group, T):
        col = np.flatnonzero(group == "freewheel")[0]
        T_l = np.asarray(p["lash_torque_Nm"], float)
        k_cl = self.clutch_rate(T)
        inv_fw = 1.0 / k[:, col] - 1.0 / k_cl  # the freewheel's share of the series compliance
        lashed = 1.0 / (inv_fw + (T**2 + T_l**2) / (T**2 * k_cl))
        return scale_rates(k, col, np.where(T_l > 0, lashed / k[:, col], 1.0))


@dataclass(frozen=True)
class MeshLoadStiffening(DrivetrainEffect):
    """A mesh whose stiffness reaches its ISO 6336 value only at a higher load (contact pattern).

    ISO 6336-1 (method B) lets the single-tooth stiffness rise with the load per face width as
    (F_t K_A / b / 100 N/mm)^0.25 below 100 N/mm, which the baseline holds (``components.
    mesh_stiffness_per_width``). A misaligned or crowned pair touches only part of its face at light
    load and spreads over it with load: the same quarter-power law with a knee moved up, in output
    torque: k_mesh -> k_mesh (T / (T + T_k))^0.25 (neutral T_k = 0; T = T_k gives 2^-0.25 = 0.84;
    vanishes at T >> T_k). It stiffens with load as ISO 6336 says; it replaces ``mesh_softening``,
    which lowered the rate with torque (steel teeth do not soften with load or warmth, ISO 6336-1).
    """

    name: str = "mesh_load_stiffening"
    parameters: tuple = (Parameter("knee_torque_Nm", 0.0, (0.0, 100.0), 30.0, "N m", scale=3.0),)
    description: str = "meshes reach full stiffness only with load: rates times (T / (T + T_k))^0.25 (ISO 6336 form)"

    def rates(self, p, k, group, T):
        cols = np.flatnonzero(np.char.startswith(group.astype(str), "mesh:"))
        T_k = np.asarray(p["knee_torque_Nm"], float)
        return scale_rates(k, cols, ((T / (T + T_k)) ** 0.25)[:, None])


@dataclass(frozen=True)
class BodyMass(DrivetrainEffect):
    """One body's mass and / or rotational inertia times ``factor`` (the ``bodies`` hook).

    ``body``: a name of ``DrivetrainModel.bodies``; ``parts``: which of "mass" (translational, kg)
    and "inertia" (rotational, kg m^2) the factor multiplies.
    """

    name: str = "rotor_inertia"
    body: str = "rotor_stack"
    parts: tuple = ("inertia",)
    parameters: tuple = (Parameter("factor", 1.0, (0.5, 2.0), 0.2, "-", scale=0.05),)
    description: str = "the rotor stack's rotational inertia times factor (another magnet or lamination set)"

    def bodies(self, p, mass_factor, inertia_factor, body, T):
        cols = np.flatnonzero(np.asarray(body) == self.body)
        if cols.size == 0:
            raise InputError(f"effect {self.name!r}: no body {self.body!r}; bodies: {list(body)}")
        f = np.asarray(p["factor"], float)[:, None]
        if "mass" in self.parts:
            mass_factor = scale_rates(mass_factor, cols, f)
        if "inertia" in self.parts:
            inertia_factor = scale_rates(inertia_factor, cols, f)
        return mass_factor, inertia_factor


BODY_EFFECTS = (
    BodyMass(),
    BodyMass("chainring_mass", "chainring", ("mass", "inertia"),
             description="the chainring's mass and inertia times factor (another chainring or spider)"),
    BodyMass("housing_mass", "housing", ("mass", "inertia"),
             description="the housing's mass and inertia times factor (mass of the mounting or the frame)"),
)
# the catalogue holds the rotor's inertia, the most uncertain body of the gear train (magnets, stack);
# the other body effects (and ``BodyMass`` for any body) are offered, not screened by default: each
# candidate costs the diagnosis a calibration, and a body outside the catalogue stays a test case
DRIVETRAIN_EFFECTS = (HousingFixation(), ClutchLash(), MeshLoadStiffening(), BODY_EFFECTS[0])
