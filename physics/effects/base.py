"""Physical effects that the baseline support model leaves out, acting inside its components.

An *effect* is a small object with a ``name``, a tuple of :class:`Parameter` (each with a
neutral value that gives back the baseline exactly, bounds, a prior and a unit) and one or more
*component hooks*. The network solve of :class:`physics.support.model.SupportModel` (and, later, the
virtual rig) calls the hooks of every active effect where it computes that component quantity:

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

Hooks receive the effect's parameter values as a dict of arrays that broadcast against the
batch (one value per operating point), so one call evaluates many points *and* many parameter
values: a calibration tiles its points and repeats each parameter set (see ``uq.diagnosis.calibration``).
Hooks a subclass does not override are the identity, and :class:`SupportModel` skips the whole
machinery when no effect is active, so the baseline is bit-for-bit unchanged.

The hooks are component-level so that the virtual rig (time domain, ``Rig(effects=...)``) takes
the same effects and parameter values (:mod:`physics.rig.effects`): the clearance at its
instantaneous film temperature, the cage spring, the parallel spring-damper between journal
and housing, the added mass on the journal, and three time-domain hooks with identity
defaults: ``film_force`` (the instantaneous film force; end seals and full film define it so
that on a centred circular orbit it reduces exactly to their ``film`` hook), ``film_damping``
(its velocity Jacobian, for the rig's exponential integrator) and ``series_compliance`` (the
compliance in series with the balls that ``bearing_stiffness`` describes). The rig's harmonic
balance calls the network hooks themselves.

Adding an effect (about twenty lines; the diagnosis then treats it like the built-in ones)::

    from dataclasses import dataclass
    from physics.effects.base import BaseEffect, Parameter, register

    @register
    @dataclass(frozen=True)
    class SoftHousing(BaseEffect):
        '''The housing adds a compliance h = h0 (1 + T_s/100) in series with the bearing.'''

        name: str = "soft_housing"
        parameters: tuple = (
            Parameter("h0", neutral=0.0, bounds=(0.0, 2e-8), prior_sd=1e-8, unit="m/N"),
        )

        def bearing_stiffness(self, p, K_b, T_s):
            return K_b / (1.0 + K_b * p["h0"] * (1.0 + T_s / 100.0))

    # SupportModel.reference().with_(effects=((get("soft_housing"), {"h0": 5e-9}),))
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

T_ASSEMBLY_C = 20.0  # reference (assembly) temperature of the temperature-dependent effects [degC]


@dataclass(frozen=True)
class Parameter:
    """One parameter of an effect.

    Attributes
    ----------
    name : str
    neutral : float
        The value that gives back the baseline exactly.
    bounds : (float, float)
        Physically plausible range (the calibration's box).
    prior_sd : float
        Standard deviation of a weak normal prior centred on ``neutral`` (MAP regulariser).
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
    """What an effect offers: a name, its parameters and the component hooks (identity if unused)."""

    name: str
    parameters: tuple[Parameter, ...]

    def clearance(self, p: dict, c: np.ndarray, T_f: np.ndarray) -> np.ndarray: ...
    def cage_stiffness(self, p: dict, K_sc: np.ndarray, T_s: np.ndarray) -> np.ndarray: ...
    def film(self, p: dict, K: np.ndarray, C: np.ndarray, film: FilmState) -> tuple[np.ndarray, np.ndarray]: ...
    def parallel(self, p: dict, T_s: np.ndarray, omega: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...
    def bearing_stiffness(self, p: dict, K_b: np.ndarray, T_s: np.ndarray) -> np.ndarray: ...
    def added_mass(self, p: dict, film: FilmState) -> np.ndarray: ...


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

    # -- time-domain hooks of the virtual rig (physics.rig.effects), optional for protocol-only effects --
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


# -- the support catalogue (reference/measurements.md) ------------------------------------------
@dataclass(frozen=True)
class EndSeals(BaseEffect):
    """End seals restrict side leakage: coefficients between the short and the long bearing.

    K = (1 - s) K_short + s K_long, C likewise, with the pi-film long-bearing (sealed) forms of a
    centred circular orbit K_long = 24 mu R^3 L w eps / (c^3 (2 + eps^2)(1 - eps^2)) and
    C_long = 12 pi mu R^3 L / (c^3 (2 + eps^2) (1 - eps^2)^0.5); ``s`` is the sealed fraction
    (0 open ends, 1 perfectly sealed). For this damper C_long/C_short is about 290 at eps = 0.3,
    so a few thousandths of sealing already raise the damping by tens of percent.
    """

    name: str = "end_seals"
    parameters: tuple = (Parameter("seal_fraction", 0.0, (0.0, 0.05), 0.01, "-", scale=2e-3),)

    def film(self, p, K, C, film):
        s = p["seal_fraction"]
        e2 = film.eps * film.eps
        base = film.mu * film.R**3 * film.L / film.c**3 / (2.0 + e2)
        K_long = 24.0 * base * film.omega * film.eps / (1.0 - e2)
        C_long = 12.0 * np.pi * base / np.sqrt(1.0 - e2)
        return K + s * (K_long - K), C + s * (C_long - C)

    def film_force(self, p, F, motion):
        """(1 - s) F_short + s F_long, F_long the long-bearing force of the local circular orbit.

        F_long = -K_long(eps, |phi'|) e r^ - C_long(eps) (v . t^) t^ with the journal's
        instantaneous eccentricity, whirl rate phi' = (v . t^) / e and unit vectors r^ (radial),
        t^ (tangential): on a centred circular orbit this is exactly the network hook above; a
        radial squeeze adds no long-bearing term (the seals act on the whirling film).
        """
        s = p["seal_fraction"]
        r_hat, t_hat, eps = motion.frame()
        v_t = motion.vx * t_hat[0] + motion.vy * t_hat[1]
        base = motion.mu * motion.R**3 * motion.L / motion.c**3 / (2.0 + eps * eps)
        radial = 24.0 * base * eps * np.abs(v_t) / (1.0 - eps * eps)  # K_long e
        tangential = 12.0 * np.pi * base / np.sqrt(1.0 - eps * eps) * v_t  # C_long (v . t^)
        return tuple((1.0 - s) * F[k] - s * (radial * r_hat[k] + tangential * t_hat[k]) for k in (0, 1))

    def film_damping(self, p, D, motion):
        s = p["seal_fraction"]
        _, t_hat, eps = motion.frame()
        C_long = 12.0 * np.pi * motion.mu * motion.R**3 * motion.L / (motion.c**3 * (2.0 + eps * eps)
                                                                      * np.sqrt(1.0 - eps * eps))
        tt = np.stack([np.stack([t_hat[0] * t_hat[0], t_hat[0] * t_hat[1]], -1),
                       np.stack([t_hat[1] * t_hat[0], t_hat[1] * t_hat[1]], -1)], -2)
        return (1.0 - s)[..., None, None] * D + (s * C_long)[..., None, None] * tt


@dataclass(frozen=True)
class ORingSupport(BaseEffect):
    """O-rings in parallel with the film: K_o, C_o, both softening by 0.5 %/K above 20 degC."""

    name: str = "oring_support"
    parameters: tuple = (
        Parameter("K_o", 0.0, (0.0, 2e7), 1e7, "N/m", scale=1e6),
        Parameter("C_o", 0.0, (0.0, 2e4), 1e4, "N s/m", scale=1e3),
    )
    temperature_coefficient: float = 5e-3  # 1/K, elastomer softening (fixed, documented)

    def parallel(self, p, T_s, omega):
        soft = 1.0 - self.temperature_coefficient * (T_s - T_ASSEMBLY_C)
        return p["K_o"] * soft, p["C_o"] * soft


@dataclass(frozen=True)
class InterfaceCompliance(BaseEffect):
    """A compliant bearing-housing fit h [m/N] in series with the bearing: K_b -> K_b / (1 + K_b h)."""

    name: str = "interface_compliance"
    parameters: tuple = (Parameter("compliance", 0.0, (0.0, 5e-8), 2e-8, "m/N", scale=2e-9),)

    def bearing_stiffness(self, p, K_b, T_s):
        return K_b / (1.0 + K_b * p["compliance"])

    def series_compliance(self, p, T_s):
        return p["compliance"]


@dataclass(frozen=True)
class ThermalClearance(BaseEffect):
    """Differential expansion: c(T_f) = c0 (1 + a (T_f - 20 degC)), c0 the assembly clearance.

    A steel journal in an aluminium housing gives a of order (23 - 12) 1e-6 R / c = 7e-3 1/K.
    ``a`` is bounded below by 0 so that the clearance never shrinks under the nominal one.
    """

    name: str = "thermal_clearance"
    parameters: tuple = (Parameter("expansion", 0.0, (0.0, 1e-2), 5e-3, "1/K", scale=5e-4),)

    def clearance(self, p, c, T_f):
        return c * (1.0 + p["expansion"] * (T_f - T_ASSEMBLY_C))


@dataclass(frozen=True)
class FluidInertia(BaseEffect):
    """Added mass of the oil film, m_a = g pi rho(T_f) R L^3 / (12 c), on the film branch.

    g = 1 is the short, uncavitated film at small squeeze Reynolds number (San Andres' short-SFD
    inertia coefficient); a cavitated or aerated film has less, large Reynolds numbers more.
    In Z_p = K_par - m_a w^2 + i w C_sfd it lowers the identified stiffness as w^2.
    """

    name: str = "fluid_inertia"
    parameters: tuple = (Parameter("inertia_factor", 0.0, (0.0, 10.0), 5.0, "-", scale=1.0),)

    def added_mass(self, p, film):
        return p["inertia_factor"] * np.pi * film.rho * film.R * film.L**3 / (12.0 * film.c)


@dataclass(frozen=True)
class FullFilm(BaseEffect):
    """No cavitation: the pi film blended toward the 2pi film, K -> (1 - b) K, C -> (1 + b) C."""

    name: str = "full_film"
    parameters: tuple = (Parameter("film_blend", 0.0, (0.0, 1.0), 0.5, "-", scale=0.1),)

    def film(self, p, K, C, film):
        b = p["film_blend"]
        return (1.0 - b) * K, (1.0 + b) * C  # K_2pi = 0, C_2pi = 2 C_pi (physics.support.sfd)

    def film_force(self, p, F, motion):
        """(1 - b) F_pi + b F_2pi = F_pi(v) - b F_pi(-v): the short 2pi film is the pi film on both halves.

        On a centred circular orbit F_pi(-v) = (-K e, +C w e), so the blend is ((1 - b) K, (1 + b) C).
        """
        b = p["film_blend"]
        Fx, Fy = motion.pi_force(-motion.vx, -motion.vy)
        return F[0] - b * Fx, F[1] - b * Fy

    def film_damping(self, p, D, motion):
        return D + p["film_blend"][..., None, None] * motion.pi_damping(-motion.vx, -motion.vy)


@dataclass(frozen=True)
class CageSoftening(BaseEffect):
    """Squirrel-cage stiffness falls with temperature: K_sc(T_s) = K_sc (1 - b (T_s - 20 degC)).

    Steel loses about 2.5e-4 of its modulus per kelvin; a warm cage with a loosened fit more.
    """

    name: str = "cage_softening"
    parameters: tuple = (Parameter("softening", 0.0, (0.0, 5e-3), 2e-3, "1/K", scale=5e-4),)

    def cage_stiffness(self, p, K_sc, T_s):
        return K_sc * (1.0 - p["softening"] * (T_s - T_ASSEMBLY_C))


# -- registry --------------------------------------------------------------------------------------
REGISTRY: dict[str, BaseEffect] = {}


def register(effect_or_class):
    """Add an effect (instance, or a class with a no-argument constructor) to the registry.

    Usable as a class decorator; returns its argument. A name already taken is refused.
    """
    effect = effect_or_class() if isinstance(effect_or_class, type) else effect_or_class
    if not isinstance(effect, Effect):
        raise TypeError(f"{effect!r} does not offer the Effect protocol (name, parameters, hooks)")
    if effect.name in REGISTRY:
        raise ValueError(f"an effect named {effect.name!r} is already registered")
    for q in effect.parameters:
        lo, hi = q.bounds
        if not lo <= q.neutral <= hi:
            raise ValueError(f"{effect.name}.{q.name}: neutral {q.neutral} outside its bounds {q.bounds}")
    REGISTRY[effect.name] = effect
    return effect_or_class


def get(name: str) -> BaseEffect:
    """The registered effect called ``name`` (clear error listing the known names)."""
    try:
        return REGISTRY[name]
    except KeyError:
        raise ValueError(f"unknown effect {name!r}; registered: {sorted(REGISTRY)}") from None


SUPPORT_CATALOGUE = ("end_seals", "oring_support", "interface_compliance", "thermal_clearance",
                     "fluid_inertia", "full_film", "cage_softening")
for _cls in (EndSeals, ORingSupport, InterfaceCompliance, ThermalClearance, FluidInertia, FullFilm, CageSoftening):
    register(_cls)


def catalogue(model: str = "support") -> tuple[BaseEffect, ...]:
    """The effects the diagnosis tries for ``model``: the built-in catalogue plus user effects."""
    if model == "drivetrain":  # effects on the drivetrain's spring rates (physics.effects.drivetrain)
        from physics.effects.drivetrain import catalogue as drivetrain_catalogue

        return drivetrain_catalogue()
    if model != "support":
        raise ValueError(f"no effect catalogue for model {model!r}; available: ['support', 'drivetrain']")
    return tuple(REGISTRY.values())


# -- what the network solve uses -------------------------------------------------------------------
@dataclass(frozen=True)
class ComponentModifiers:
    """The active effects and their parameter values flattened to the batch of the solve.

    Build with :meth:`from_spec`; ``take(index)`` selects a subset of points (the iteration
    works on the unconverged points only). Each method chains the hooks of all effects.
    """

    effects: tuple = ()
    params: tuple = ()  # one dict name -> (n,) array per effect
    _active: dict = field(default_factory=dict)

    @classmethod
    def from_spec(cls, spec, shape: tuple[int, ...]) -> "ComponentModifiers":
        """``spec``: sequence of (effect or name, {parameter: value or array}) pairs.

        Values broadcast against the solve's batch ``shape``; missing parameters take their
        neutral value; unknown names and values outside the bounds are refused.
        """
        from physics.numerics.checks import require_in_range

        effects, params = [], []
        for effect, values in spec:
            effect = get(effect) if isinstance(effect, str) else effect
            known = {q.name: q for q in effect.parameters}
            unknown = set(values) - set(known)
            if unknown:
                raise ValueError(f"effect {effect.name!r} has no parameters {sorted(unknown)}; it has {sorted(known)}")
            flat = {}
            for name, q in known.items():
                v = require_in_range(f"{effect.name}.{name}", values.get(name, q.neutral), *q.bounds, unit=q.unit)
                flat[name] = np.broadcast_to(v, shape).ravel()
            effects.append(effect)
            params.append(flat)
        return cls.from_flat(effects, params)

    def without_neutral(self) -> "ComponentModifiers":
        """The same, less the effects whose parameters sit at their neutral values everywhere
        (by contract those give back the baseline, so the solve may skip them)."""
        keep = [
            (effect, p) for effect, p in zip(self.effects, self.params)
            if any(np.any(p[q.name] != q.neutral) for q in effect.parameters)
        ]
        return ComponentModifiers.from_flat([e for e, _ in keep], [p for _, p in keep])

    def reshape(self, shape) -> "ComponentModifiers":
        """The same values with each parameter array reshaped (e.g. (n, 1) against a grid)."""
        params = tuple({k: v.reshape(shape) for k, v in p.items()} for p in self.params)
        return ComponentModifiers.from_flat(self.effects, params)

    def take(self, index: np.ndarray) -> "ComponentModifiers":
        params = tuple({k: v[index] for k, v in p.items()} for p in self.params)
        return ComponentModifiers.from_flat(self.effects, params)

    @classmethod
    def from_flat(cls, effects, params) -> "ComponentModifiers":
        active = {h: [(e, p) for e, p in zip(effects, params) if h in getattr(e, "hooks", HOOKS)] for h in HOOKS}
        return cls(tuple(effects), tuple(params), active)

    def _chain(self, hook: str, value, *args):
        for effect, p in self._active[hook]:
            value = getattr(effect, hook)(p, value, *args)
        return value

    def clearance(self, c, T_f):
        return self._chain("clearance", c, T_f)

    def cage_stiffness(self, K_sc, T_s):
        return self._chain("cage_stiffness", K_sc, T_s)

    def bearing_stiffness(self, K_b, T_s):
        return self._chain("bearing_stiffness", K_b, T_s)

    def film(self, K, C, film: FilmState):
        for effect, p in self._active["film"]:
            K, C = effect.film(p, K, C, film)
        return K, C

    def parallel(self, T_s, omega):
        K, C = 0.0, 0.0
        for effect, p in self._active["parallel"]:
            k, c = effect.parallel(p, T_s, omega)
            K, C = K + k, C + c
        return K, C

    def added_mass(self, film: FilmState):
        m = 0.0
        for effect, p in self._active["added_mass"]:
            m = m + effect.added_mass(p, film)
        return m

    def uses(self, hook: str) -> bool:
        return bool(self._active[hook])

