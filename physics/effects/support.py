"""The support catalogue: seven physical effects the baseline support model leaves out.

Each acts inside the components through the hooks of :class:`physics.effects.base.BaseEffect`
(docs/measurements.md lists the names and their physics); :data:`SUPPORT_EFFECTS` is the
immutable tuple that :func:`physics.effects.catalogue` returns for ``"support"``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from physics.effects.base import T_ASSEMBLY_C, BaseEffect, Parameter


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



SUPPORT_EFFECTS = (EndSeals(), ORingSupport(), InterfaceCompliance(), ThermalClearance(), FluidInertia(), FullFilm(),
                   CageSoftening())
