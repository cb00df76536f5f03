"""The support catalogue: seven physical effects the baseline support model leaves out.

Each acts inside the components through the hooks of :class:`physics.effects.base.BaseEffect`
(docs/measurements.md lists the names and their physics); :data:`SUPPORT_EFFECTS` is the
immutable tuple that :func:`physics.effects.catalogue` returns for ``"support"``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from physics.effects.base import T_ASSEMBLY_C, BaseEffect, Parameter
from physics.numerics.checks import InputError


def long_bearing_coefficients(mu, eps, R, L, c, omega=1.0):
    """The sealed (long-bearing, pi film) coefficients of a centred circular orbit: (K_long, C_long).

    K_long = 24 mu R^3 L omega eps / (c^3 (2 + eps^2)(1 - eps^2)) and
    C_long = 12 pi mu R^3 L / (c^3 (2 + eps^2) (1 - eps^2)^0.5) (Vance, Machinery Vibration and
    Rotordynamics, 2010, Sec. 7, long-bearing pi film). ``omega`` is the whirl rate [rad/s]; with a
    tangential speed |v . t^| in its place K_long is the radial force per unit eccentricity e times
    omega e, so the rig's film force K_long e needs no division by e. Arguments broadcast (SI). It
    lives beside the end seals that use it: the effects sit below the support models
    (:mod:`physics.support.sfd`) in the layers.

    >>> K, C = long_bearing_coefficients(0.03, 0.0, 0.1, 0.02, 1.5e-4, omega=250.0)
    >>> float(K), round(float(C) / (6 * 3.141592653589793 * 0.03 * 0.1**3 * 0.02 / 1.5e-4**3), 12)
    (0.0, 1.0)
    """
    e2 = eps * eps
    base = mu * R**3 * L / c**3 / (2.0 + e2)
    return 24.0 * base * omega * eps / (1.0 - e2), 12.0 * np.pi * base / np.sqrt(1.0 - e2)


def seal_blend(s, eps, R, L):
    """Weight phi(eps) of the sealed (long-bearing) film for the centred blend ``s`` of :class:`EndSeals`.

    The end seal is a flow conductance G_s in the axial Reynolds boundary condition: the squeeze
    flow q = -h' L / 2 leaving each end raises the end pressure to p_end = q / G_s, so the seal adds
    C_seal = pi R L^2 / (4 G_s) to the short open-end film, independent of the orbit, while the
    land's own C_short grows as (1 - eps^2)^-1.5: relative to the land the seal matters less as the
    film thins, beta(eps) = C_seal / C_short = beta0 (1 - eps^2)^1.5. The axial-flow-only result
    C_short (1 + beta) is unbounded as G_s -> 0 (the circumferential flow it neglects is what the
    long-bearing form keeps), so the film is blended to the sealed limit with the saturating weight
    phi = beta / (beta + r - 1), r = C_long / C_short = 24 R^2 (1 - eps^2) / (L^2 (2 + eps^2)):
    exact to first order in the seal (C - C_short -> C_seal), exactly the long bearing as
    G_s -> 0, exactly the open ends at s = 0, and phi(0) = s, the constant blend, at the centre
    (beta0 = s (r0 - 1) / (1 - s), r0 = 12 R^2 / L^2). For a gap seal (height h_s, length l_s),
    G_s = h_s^3 / (12 mu l_s) and beta0 = 6 (l_s / L) (c / h_s)^3, independent of the viscosity.
    """
    r0 = 12.0 * R * R / (L * L)
    e2 = eps * eps
    one_minus = 1.0 - e2
    beta = s * (r0 - 1.0) / (1.0 - s) * one_minus * np.sqrt(one_minus)
    r = 24.0 * R * R * one_minus / (L * L * (2.0 + e2))
    return beta / (beta + r - 1.0)


@dataclass(frozen=True)
class EndSeals(BaseEffect):
    """End seals restrict side leakage: a seal conductance in the Reynolds boundary condition.

    K = (1 - phi) K_short + phi K_long, C likewise, with the pi-film long-bearing (sealed) forms of a
    centred circular orbit (:func:`long_bearing_coefficients`) and the eccentricity-dependent weight
    phi(eps) of :func:`seal_blend`, which follows from a seal flow conductance at the ends of the
    land. ``seal_fraction`` s is that weight at the centre, phi(0) = s (0 open ends, 1 perfectly
    sealed): a constant blend (phi = s at every eccentricity) is this model's centred limit. For this damper
    C_long/C_short is about 290 at eps = 0.3, so a few thousandths already raise the damping by
    tens of percent; the bound 0.05
    (beta0 = 17.8: a gap seal of l_s = L/2, h_s = c/1.8) covers the O-ring-sealed ends of the
    paper's rig [Flexible supports, Sec. 4.2].
    """

    name: str = "end_seals"
    parameters: tuple = (Parameter("seal_fraction", 0.0, (0.0, 0.05), 0.01, "-", scale=2e-3),)

    def film(self, p, K, C, film):
        s = seal_blend(p["seal_fraction"], film.eps, film.R, film.L)
        K_long, C_long = long_bearing_coefficients(film.mu, film.eps, film.R, film.L, film.c, film.omega)
        return K + s * (K_long - K), C + s * (C_long - C)

    def film_force(self, p, F, motion):
        """(1 - phi) F_short + phi F_long, F_long the long-bearing force of the local circular orbit.

        F_long = -K_long(eps, |phi'|) e r^ - C_long(eps) (v . t^) t^ with the journal's
        instantaneous eccentricity, whirl rate phi' = (v . t^) / e and unit vectors r^ (radial),
        t^ (tangential), phi = :func:`seal_blend` at that eccentricity: on a centred circular
        orbit this is exactly the network hook above; a radial squeeze adds no long-bearing term
        (the seals act on the whirling film).
        """
        r_hat, t_hat, eps = motion.frame()
        s = seal_blend(p["seal_fraction"], eps, motion.R, motion.L)
        v_t = motion.vx * t_hat[0] + motion.vy * t_hat[1]
        radial, C_long = long_bearing_coefficients(motion.mu, eps, motion.R, motion.L, motion.c, np.abs(v_t))
        # radial: K_long e at the whirl speed omega e = |v . t^|
        tangential = C_long * v_t  # C_long (v . t^)
        return tuple((1.0 - s) * F[k] - s * (radial * r_hat[k] + tangential * t_hat[k]) for k in (0, 1))

    def film_damping(self, p, D, motion):
        _, t_hat, eps = motion.frame()
        s = seal_blend(p["seal_fraction"], eps, motion.R, motion.L)
        _, C_long = long_bearing_coefficients(motion.mu, eps, motion.R, motion.L, motion.c)
        tt = np.stack([np.stack([t_hat[0] * t_hat[0], t_hat[0] * t_hat[1]], -1),
                       np.stack([t_hat[1] * t_hat[0], t_hat[1] * t_hat[1]], -1)], -2)
        return (1.0 - s)[..., None, None] * D + (s * C_long)[..., None, None] * tt


# O-ring elastomer (fluorocarbon, FKM) above its glass transition: the storage modulus and the loss
# factor both fall with temperature (Darlow & Zorzi, Mechanical Design Handbook for Elastomers,
# NASA CR-3423, 1981, Sec. 4.4; Smalley, Darlow & Mehta, ASME J. Mech. Des. 100 (1978) 132-138);
# the coefficients below are of the order of those data over 20-100 degC, fixed and documented.
ORING_STIFFNESS_COEFFICIENT = 5e-3  # 1/K, relative fall of the O-ring stiffness per kelvin above 20 degC
ORING_LOSS_COEFFICIENT = 3e-3  # 1/K, relative fall of the loss factor per kelvin above 20 degC


@dataclass(frozen=True)
class ORingSupport(BaseEffect):
    """O-rings in parallel with the film: an elastomer's complex stiffness K_o (1 + i eta).

    ``form="hysteretic"`` (default): the parameters are the direct stiffness K_o [N/m] and the
    quadrature stiffness K_q = eta K_o [N/m], both frequency independent, so the ring adds
    K = K_o(T_s) and C = K_q(T_s) / omega, the loss factor eta = K_q / K_o. Measured on O-ring sealed
    SFDs the O-ring coefficients are frequency independent with K_q about 0.26 K_o (San Andres et
    al., ASME GT2021, paper V09AT24A004, 10-120 Hz); elastomer loss factors lie at 0.1-0.5. The
    bounds: K_o up to 2e7 N/m (about the cage: two rings of a 200 mm damper), K_q up to 0.6 K_o at
    its largest. ``form="viscous"``: a simpler stand-in, K_o and a viscous C_o [N s/m].
    Temperature: K_o(T) = K_o (1 - a_K (T_s - 20)), eta(T) = eta (1 - a_eta (T_s - 20)) with
    a_K = :data:`ORING_STIFFNESS_COEFFICIENT` and a_eta = :data:`ORING_LOSS_COEFFICIENT` (sources there);
    the viscous form softens both K_o and C_o with a_K.
    """

    name: str = "oring_support"
    form: str = "hysteretic"
    parameters: tuple = ()
    temperature_coefficient: float = ORING_STIFFNESS_COEFFICIENT
    loss_coefficient: float = ORING_LOSS_COEFFICIENT

    def __post_init__(self):
        if self.form not in ("hysteretic", "viscous"):
            raise InputError(f"oring_support form = {self.form!r}; choose 'hysteretic' or 'viscous'")
        if not self.parameters:
            second = (Parameter("K_q", 0.0, (0.0, 1.2e7), 2.6e6, "N/m", scale=2.6e5) if self.form == "hysteretic"
                      else Parameter("C_o", 0.0, (0.0, 2e4), 1e4, "N s/m", scale=1e3))
            object.__setattr__(self, "parameters", (Parameter("K_o", 0.0, (0.0, 2e7), 1e7, "N/m", scale=1e6), second))

    def parallel(self, p, T_s, omega):
        soft = 1.0 - self.temperature_coefficient * (T_s - T_ASSEMBLY_C)
        if self.form == "viscous":
            return p["K_o"] * soft, p["C_o"] * soft
        loss = 1.0 - self.loss_coefficient * (T_s - T_ASSEMBLY_C)
        return p["K_o"] * soft, p["K_q"] * soft * loss / omega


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


# steel's Young's modulus falls by about 3.3e-4 per kelvin between 20 and 100 degC (carbon steel:
# 29.5e6 psi at 70 degF, 28.8e6 psi at 200 degF, ASME BPVC Sec. II-D, Table TM-1)
STEEL_MODULUS_COEFFICIENT = 3.3e-4  # 1/K


@dataclass(frozen=True)
class CageSoftening(BaseEffect):
    """Squirrel-cage stiffness falls with temperature: K_sc(T_s) = K_sc (1 - b (T_s - 20 degC)).

    A steel cage's bending stiffness is E I / l^3: it follows the modulus, which drops by
    :data:`STEEL_MODULUS_COEFFICIENT` per kelvin (ASME BPVC II-D, Table TM-1); thermal growth of
    the bars changes I / l^3 by a few 1e-5 per kelvin only. The bound b <= 3.5e-4 1/K is that drop
    (rounded up); a larger softening is not the cage's physics (a loosening fit is
    ``interface_compliance``).
    """

    name: str = "cage_softening"
    parameters: tuple = (Parameter("softening", 0.0, (0.0, 3.5e-4), 2.5e-4, "1/K", scale=1e-4),)

    def cage_stiffness(self, p, K_sc, T_s):
        return K_sc * (1.0 - p["softening"] * (T_s - T_ASSEMBLY_C))


SUPPORT_EFFECTS = (EndSeals(), ORingSupport(), InterfaceCompliance(), ThermalClearance(), FluidInertia(), FullFilm(),
                   CageSoftening())
