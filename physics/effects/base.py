"""The effect contract: what a physical effect the baseline leaves out offers, and how values travel with it.

An *effect* is a small object with a ``name``, a tuple of :class:`Parameter` (each with a
neutral value that gives back the baseline exactly, bounds, a prior and a unit) and one or more
*component hooks*. The network solve of :class:`physics.support.SupportModel` and the virtual
rig call the hooks of every active effect where they compute that component quantity
(:class:`physics.effects.modifiers.ComponentModifiers` chains them):

====================  ===========================================  =====================================
hook                  component quantity                            where it acts
====================  ===========================================  =====================================
``clearance``         SFD radial clearance c(T_f) [m]               inside the (e, T_f) iteration
``cage_stiffness``    squirrel-cage stiffness K_sc(T_s) [N/m]       before the parallel solve
``film``              film coefficients (K_sfd, C_sfd) [N/m, Ns/m]  inside the (e, T_f) iteration
``parallel``          extra (K, C) in parallel with the film         force balance and Z_p
``bearing_stiffness`` bearing secant stiffness K_b [N/m]            series element of the network
``added_mass``        added mass on the film branch m_a [kg]        Z_p = K_par - m_a w^2 + i w C
====================  ===========================================  =====================================

and three time-domain hooks of the virtual rig (:mod:`physics.rig.effects`), identity by default:
``film_force`` (the instantaneous film force; end seals and full film define it so that on a
centred circular orbit it reduces exactly to their ``film`` hook), ``film_damping`` (its
velocity Jacobian, for the rig's exponential integrator) and ``series_compliance`` (the
compliance in series with the balls that ``bearing_stiffness`` describes).

Hooks receive the effect's parameter values as a dict of arrays that broadcast against the
batch (one value per operating point), so one call evaluates many points *and* many parameter
values. Hooks a subclass of :class:`BaseEffect` does not override are the identity, and the
models skip the whole machinery when no effect is active, so the baseline is bit-for-bit
unchanged. An effect travels with its values as one :class:`EffectValues`.

There is no registry: the built-in effects are the immutable tuples of
:func:`physics.effects.catalogue`, and a user passes effect objects (docs/user-effects.md)::

    from dataclasses import dataclass
    from physics.effects import BaseEffect, EffectValues, Parameter

    @dataclass(frozen=True)
    class SoftHousing(BaseEffect):
        '''The housing adds a compliance h = h0 (1 + T_s/100) in series with the bearing.'''

        name: str = "soft_housing"
        parameters: tuple = (
            Parameter("h0", neutral=0.0, bounds=(0.0, 2e-8), prior_sd=1e-8, unit="m/N"),
        )

        def bearing_stiffness(self, p, K_b, T_s):
            return K_b / (1.0 + K_b * p["h0"] * (1.0 + T_s / 100.0))

    # SupportModel.reference().with_(effects=(EffectValues(SoftHousing(), {"h0": 5e-9}),))
"""
from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from physics.effects.hooks import EffectContractError
from physics.numerics.checks import InputError

T_ASSEMBLY_C = 20.0  # reference (assembly) temperature of the temperature-dependent effects [degC]


@dataclass(frozen=True)
class Parameter:
    """One parameter of an effect, or a nuisance parameter of a calibration.

    Attributes
    ----------
    name : str
    neutral : float
        The value that gives back the baseline exactly (for a nuisance: its nominal value,
        the mean of its prior).
    bounds : (float, float)
        Physically plausible range (the calibration's box); it holds ``neutral``.
    prior_sd : float
        Standard deviation of the normal prior centred on ``neutral`` (weak for an effect,
        informative for a nuisance).
    unit : str
    scale : float or None
        A typical magnitude (finite-difference step and optimiser scaling); default ``prior_sd``.
    """

    name: str
    neutral: float
    bounds: tuple[float, float]
    prior_sd: float
    unit: str = "-"
    scale: float | None = None

    def __post_init__(self):
        try:
            lo, hi = (float(b) for b in self.bounds)
        except (TypeError, ValueError):
            raise InputError(f"parameter {self.name!r}: bounds {self.bounds!r} must be two numbers (low, high)"
                             ) from None
        if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
            raise InputError(f"parameter {self.name!r}: bounds {self.bounds} must be finite with low < high "
                             "(a parameter fixed at one value is not a parameter: leave it out)")
        sd = self.prior_sd
        if isinstance(sd, bool) or not isinstance(sd, (int, float, np.number)) or not (np.isfinite(sd) and sd > 0):
            raise InputError(f"parameter {self.name!r}: prior_sd = {self.prior_sd!r} must be a positive finite number")
        if not isinstance(self.neutral, (int, float, np.number)) or not lo <= self.neutral <= hi:
            raise InputError(f"parameter {self.name!r}: neutral {self.neutral} outside its bounds {self.bounds}")
        scale = self.scale
        if scale is not None and (isinstance(scale, bool) or not isinstance(scale, (int, float, np.number))
                                  or not (np.isfinite(scale) and scale > 0)):
            raise InputError(f"parameter {self.name!r}: scale = {scale!r} must be a positive finite number (a typical "
                             "magnitude: the step of the fit), or None for prior_sd")

    @property
    def typical(self) -> float:
        return float(self.scale if self.scale is not None else self.prior_sd)


@dataclass(frozen=True)
class FilmState:
    """Film quantities handed to the ``film`` and ``added_mass`` hooks (flat batch arrays, SI)."""

    mu: np.ndarray
    rho: np.ndarray
    omega: np.ndarray
    eps: np.ndarray
    R: float
    L: float
    c: np.ndarray


@runtime_checkable
class Effect(Protocol):
    """What an effect offers: a name, its parameters and every component hook (identity if unused)."""

    name: str
    parameters: tuple[Parameter, ...]

    def clearance(self, p: dict, c: np.ndarray, T_f: np.ndarray) -> np.ndarray: ...
    def cage_stiffness(self, p: dict, K_sc: np.ndarray, T_s: np.ndarray) -> np.ndarray: ...
    def film(self, p: dict, K: np.ndarray, C: np.ndarray, film: FilmState) -> tuple[np.ndarray, np.ndarray]: ...
    def parallel(self, p: dict, T_s: np.ndarray, omega: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...
    def bearing_stiffness(self, p: dict, K_b: np.ndarray, T_s: np.ndarray) -> np.ndarray: ...
    def added_mass(self, p: dict, film: FilmState) -> np.ndarray: ...
    def film_force(self, p: dict, F: tuple, motion) -> tuple: ...
    def film_damping(self, p: dict, D: np.ndarray, motion) -> np.ndarray: ...
    def series_compliance(self, p: dict, T_s: np.ndarray) -> np.ndarray: ...


class BaseEffect:
    """Identity hooks; subclasses override the ones their physics touches."""

    name: str = "base"
    parameters: tuple = ()
    description: str = ""
    hooks: tuple = ()  # filled by __init_subclass__: the hooks this class overrides

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        cls.hooks = tuple(h for h in HOOKS + TIME_HOOKS if getattr(cls, h) is not getattr(BaseEffect, h))

    @property
    def neutral(self) -> dict[str, float]:
        return {q.name: q.neutral for q in self.parameters}

    def clearance(self, p, c, T_f):
        return c

    def cage_stiffness(self, p, K_sc, T_s):
        return K_sc

    def film(self, p, K, C, film):
        return K, C

    def parallel(self, p, T_s, omega):
        return 0.0, 0.0

    def bearing_stiffness(self, p, K_b, T_s):
        return K_b

    def added_mass(self, p, film):
        return 0.0

    # -- time-domain hooks of the virtual rig (physics.rig.effects) --
    def film_force(self, p, F, motion):
        """Instantaneous film force (Fx, Fy) on the journal [N] -> modified force; ``motion``: FilmMotion."""
        return F

    def film_damping(self, p, D, motion):
        """Velocity Jacobian D = -dF/dv (batch, 2, 2) [N s/m] of the modified film (the integrator's linear part)."""
        return D

    def series_compliance(self, p, T_s):
        """Compliance [m/N] in series with the balls (time-domain form of ``bearing_stiffness``)."""
        return 0.0


HOOKS = ("clearance", "cage_stiffness", "film", "parallel", "bearing_stiffness", "added_mass")
TIME_HOOKS = ("film_force", "film_damping", "series_compliance")


class Parameterised(Protocol):
    """What every effect offers, a support's (:class:`Effect`) or a drivetrain's, and what a parameter vector
    reads of it: its name and its parameters."""

    @property
    def name(self) -> str: ...

    @property
    def parameters(self) -> tuple[Parameter, ...]: ...


@dataclass(frozen=True)
class EffectValues:
    """An effect with values for its parameters; a missing parameter takes its neutral value.

    ``values`` maps parameter names to floats or arrays that broadcast against the batch.
    """

    effect: Parameterised
    values: Mapping = field(default_factory=dict, hash=False)


def find_effect(name: str, effects: Iterable):
    """The effect called ``name`` among ``effects`` (a clear error listing the names there)."""
    effects = tuple(effects)
    for effect in effects:
        if effect.name == name:
            return effect
    raise InputError(f"unknown effect {name!r}; known: {sorted(e.name for e in effects)}")


def effect_values(spec, known: Sequence = ()) -> tuple[EffectValues, ...]:
    """``spec`` as a tuple of :class:`EffectValues`: the one conversion at the models' boundary.

    ``spec`` holds EffectValues, ``(effect or name, {parameter: value})`` pairs or bare effects
    (neutral values), or is a mapping ``{effect or name: {parameter: value}}``; a name is looked
    up in ``known`` (:func:`find_effect`).
    """
    items = spec.items() if isinstance(spec, Mapping) else spec
    out = []
    for item in items:
        if not isinstance(item, EffectValues):
            effect, values = (item, {}) if not isinstance(item, tuple) else item
            item = EffectValues(find_effect(effect, known) if isinstance(effect, str) else effect, values)
        out.append(item)
    return tuple(out)


def check_effect(effect) -> None:
    """Refuse an object that does not offer the :class:`Effect` protocol, or whose parameters the diagnosis cannot
    fit: not a tuple of :class:`Parameter`, two of one name (fitted as one while counted as two), or none."""
    if not isinstance(effect, Effect):
        raise EffectContractError(f"{effect!r} does not offer the Effect protocol (name, parameters and the hooks of "
                                  "physics.effects.BaseEffect)")
    name, parameters = effect.name, effect.parameters
    if not isinstance(parameters, (tuple, list)) or not all(isinstance(q, Parameter) for q in parameters):
        raise EffectContractError(f"effect {name!r}: parameters must be a tuple of physics.effects.Parameter, got "
                                  f"{parameters!r}")
    names = [q.name for q in parameters]
    if len(set(names)) != len(names):
        twice = sorted({n for n in names if names.count(n) > 1})
        raise InputError(f"effect {name!r}: the parameter name(s) {twice} appear more than once; give each "
                         "parameter a name of its own")
    if not names:
        raise InputError(f"effect {name!r}: it has no parameters, so the diagnosis has nothing to fit; give it at "
                         "least one Parameter (its neutral value the baseline)")
