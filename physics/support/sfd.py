"""Short, open-ended squeeze film damper (SFD): film forces, linear coefficients, heating.

Short-bearing Reynolds equation with squeeze only (no journal rotation, [Flexible supports, Eq. 1]):

    p(theta, z) = 6 mu / h^3 * (z^2 - L^2/4) * dh/dt,   h = c - x cos(theta) - y sin(theta)

for the journal centre at (x, y) inside the clearance c. The pi film (Guembel) keeps the
positive pressures only; the 2pi film keeps all. For a centred circular orbit of radius
e = eps * c at whirl speed omega the forces reduce to the closed forms (``docs/support-model.md``)

    pi film:  K = 2 mu R L^3 omega eps / (c^3 (1 - eps^2)^2),   C = pi mu R L^3 / (2 c^3 (1 - eps^2)^1.5)
    2pi film: K = 0,                                            C = pi mu R L^3 / (c^3 (1 - eps^2)^1.5)

The ``paper`` flavour is [Flexible supports, Eq. 3], the small-motion damping about a static eccentricity,
C = pi mu R L^3 (1 + 2 eps^2) / (2 c^3 (1 - eps^2)^2.5), with the pi-film stiffness above
([Flexible supports, Eq. 2] drops the omega, which leaves it without the units of a stiffness).

The pi film's coefficients against its closed form, and the 2pi film's damping, twice the pi film's:

>>> import numpy as np
>>> mu, omega, eps, R, L, c = 0.02, 2 * np.pi * 50, 0.3, 0.05, 0.02, 1e-4
>>> K, C = coefficients(mu, omega, eps, R, L, c)
>>> f"K = {K:.4g} N/m, C = {C:.4g} N s/m"
'K = 1.821e+06 N/m, C = 1.448e+04 N s/m'
>>> bool(np.isclose(C, np.pi * mu * R * L**3 / (2 * c**3 * (1 - eps**2) ** 1.5), rtol=1e-12))
True
>>> bool(np.isclose(K, 2 * mu * R * L**3 * omega * eps / (c**3 * (1 - eps**2) ** 2), rtol=1e-12))
True
>>> float(coefficients(mu, omega, eps, R, L, c, flavour="2pi")[1] / C)
2.0
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from physics.numerics.checks import InputError, OutsideValidity, require_in_range
from physics.support.ranges import check_sfd
from physics.support.reference import SFD

Numbers = np.ndarray | float
"""An argument that broadcasts: an array or one value."""
Flavour = Literal["pi", "2pi", "paper"]
FLAVOURS: tuple[str, ...] = ("pi", "2pi", "paper")
ECCENTRICITY_LIMIT = 0.95
WALL_ECCENTRICITY = 0.999  # the solvers' iterates stop here, short of the housing (eps = 1)


@dataclass(frozen=True)
class SqueezeFilmDamper:
    """Geometry of a short open-ended SFD (defaults: the reference of ``reference.toml``).

    Attributes
    ----------
    R : float
        Journal radius [m].
    L : float
        Land length [m].
    c : float
        Radial clearance [m].
    flavour : {"pi", "2pi", "paper"}
        Film model for the linear coefficients (see module docstring).
    """

    R: float = SFD["R"]
    L: float = SFD["L"]
    c: float = SFD["c"]
    flavour: Flavour = SFD["flavour"]

    def __post_init__(self) -> None:
        if self.flavour not in FLAVOURS:
            raise InputError(f"flavour = {self.flavour!r}; choose one of {FLAVOURS}")
        check_sfd(self.R, self.L, self.c)


def check_eccentricity(eps: np.ndarray, limit: float = ECCENTRICITY_LIMIT) -> np.ndarray:
    """Refuse eccentricity ratios at or above ``limit`` (the short-bearing forms diverge)."""
    return require_in_range("eccentricity_ratio", eps, 0.0, limit, high_open=True, error=OutsideValidity)


def coefficients(
    mu: np.ndarray,
    omega: np.ndarray,
    eps: np.ndarray,
    R: Numbers,
    L: Numbers,
    c: np.ndarray,
    flavour: Flavour = "pi",
) -> tuple[np.ndarray, np.ndarray]:
    """Linear stiffness and damping of the film for a centred circular orbit.

    Parameters
    ----------
    mu : array_like
        Dynamic viscosity [Pa s].
    omega : array_like
        Whirl (excitation) angular frequency [rad/s].
    eps : array_like
        Orbit eccentricity ratio e/c [-], in [0, 1). Not checked here (hot path); callers
        validate the converged state with :func:`check_eccentricity`.
    R, L, c : array_like
        Journal radius, land length, radial clearance [m].
    flavour : {"pi", "2pi", "paper"}

    Returns
    -------
    K, C : ndarray
        Stiffness [N/m] and damping [N s/m], broadcast shape of the inputs.
    """
    base = mu * R * L**3 / (c * c * c)
    one_minus = 1.0 - eps * eps
    if flavour == "pi":
        K = 2.0 * base * omega * eps / (one_minus * one_minus)
        C = 0.5 * np.pi * base / (one_minus * np.sqrt(one_minus))
    elif flavour == "2pi":
        K = np.zeros(np.broadcast(base, omega, eps).shape)
        C = np.pi * base / (one_minus * np.sqrt(one_minus))
    elif flavour == "paper":
        K = 2.0 * base * omega * eps / (one_minus * one_minus)
        C = 0.5 * np.pi * base * (1.0 + 2.0 * eps * eps) / (one_minus**2 * np.sqrt(one_minus))
    else:
        raise InputError(f"flavour = {flavour!r}; choose one of {FLAVOURS}")
    return K, C


def eccentricity_slopes(eps: np.ndarray, flavour: Flavour = "pi") -> tuple[np.ndarray, np.ndarray]:
    """d ln K / d ln eps and d ln C / d ln eps of :func:`coefficients` (closed forms, for the solvers).

    pi: K ~ eps / (1 - eps^2)^2, C ~ (1 - eps^2)^-1.5, so 1 + 4 eps^2 / (1 - eps^2) and 3 eps^2 / (1 - eps^2);
    2pi: K = 0 (slope 0), C as pi; paper: K as pi, C ~ (1 + 2 eps^2) / (1 - eps^2)^2.5, so
    4 eps^2 / (1 + 2 eps^2) + 5 eps^2 / (1 - eps^2).
    """
    e2 = eps * eps
    r = e2 / (1.0 - e2)
    if flavour == "pi":
        return 1.0 + 4.0 * r, 3.0 * r
    if flavour == "2pi":
        return np.zeros_like(r), 3.0 * r
    if flavour == "paper":
        return 1.0 + 4.0 * r, 4.0 * e2 / (1.0 + 2.0 * e2) + 5.0 * r
    raise InputError(f"flavour = {flavour!r}; choose one of {FLAVOURS}")


def pressure(
    theta: Numbers,
    z: Numbers,
    x: Numbers,
    y: Numbers,
    vx: Numbers,
    vy: Numbers,
    mu: Numbers,
    L: Numbers,
    c: Numbers,
    film: Literal["pi", "2pi"] = "pi",
) -> np.ndarray:
    """Film pressure [Pa] of [Flexible supports, Eq. 1] for journal position (x, y) [m] and velocity (vx, vy) [m/s].

    ``theta`` [rad] is measured from the x axis, ``z`` [m] in [-L/2, L/2]; all arguments broadcast.
    The pi film sets the negative gauge pressures to zero (cavitated half).
    """
    h = c - x * np.cos(theta) - y * np.sin(theta)
    if np.any(h <= 0):
        raise OutsideValidity("the journal touches the housing: film thickness h <= 0")
    dh_dt = -vx * np.cos(theta) - vy * np.sin(theta)
    p = 6.0 * mu / h**3 * (z * z - 0.25 * L * L) * dh_dt
    return np.maximum(p, 0.0) if film == "pi" else p


def film_forces(
    x: Numbers,
    y: Numbers,
    vx: Numbers,
    vy: Numbers,
    mu: Numbers,
    R: Numbers,
    L: Numbers,
    c: Numbers,
    film: Literal["pi", "2pi"] = "pi",
    n_theta: int = 48,
) -> tuple[np.ndarray, np.ndarray]:
    """Film force on the journal [N] for arbitrary position and velocity, batch-vectorised.

    The axial integral of the pressure is exact (-L^3/6 times the z-independent factor), the
    circumferential one is Gauss-Legendre over the pressurised half facing the velocity (pi film,
    where the integrand is smooth) or the trapezoidal rule over the full circle (2pi film, periodic).

    Parameters
    ----------
    x, y, vx, vy : array_like, same shape (batch)
        Journal centre position [m] and velocity [m/s] relative to the housing.
    mu : array_like
        Dynamic viscosity [Pa s], broadcast against the batch.
    R, L, c : float
        Journal radius, land length, radial clearance [m].
    n_theta : int
        Quadrature nodes in the circumferential direction.

    Returns
    -------
    Fx, Fy : ndarray, batch shape
    """
    x, y, vx, vy, mu = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (x, y, vx, vy, mu)))
    if film == "pi":
        # dh/dt = -|v| cos(theta - theta_v): pressure is positive on theta_v +- pi/2
        nodes, weights = np.polynomial.legendre.leggauss(n_theta)
        theta_v = np.arctan2(vy, vx)[..., None]
        theta = theta_v + 0.5 * np.pi * nodes
        w = 0.5 * np.pi * weights
    elif film == "2pi":
        theta = np.linspace(0.0, 2.0 * np.pi, n_theta, endpoint=False)
        w = np.full(n_theta, 2.0 * np.pi / n_theta)
    else:
        raise InputError(f"film = {film!r}; choose 'pi' or '2pi'")
    cos_t, sin_t = np.cos(theta), np.sin(theta)
    h = c - x[..., None] * cos_t - y[..., None] * sin_t
    dh_dt = -vx[..., None] * cos_t - vy[..., None] * sin_t
    # integral over z of p: 6 mu dh/dt / h^3 * (-L^3 / 6)
    p_bar = -mu[..., None] * L**3 * dh_dt / h**3
    if film == "pi":
        p_bar = np.maximum(p_bar, 0.0)
    Fx = -R * np.sum(w * p_bar * cos_t, axis=-1)
    Fy = -R * np.sum(w * p_bar * sin_t, axis=-1)
    return Fx, Fy


def orbit_coefficients_from_pressure(
    mu: float, omega: float, eps: float, R: float, L: float, c: float, film: Literal["pi", "2pi"] = "pi"
) -> tuple[float, float]:
    """K and C of a centred circular orbit from the adaptive integral of the pressure field.

    A check of the closed forms: the journal at (e, 0) moving with (0, omega e); the film
    pushes back with -K e along x and -C omega e along y. Uses ``scipy.integrate.dblquad``
    over theta and z with the cavitation boundary as an integration limit.
    """
    from scipy.integrate import dblquad

    e = eps * c
    lo, hi = (0.0, np.pi) if film == "pi" else (0.0, 2.0 * np.pi)

    def p(z: float, theta: float) -> float:
        return float(pressure(theta, z, e, 0.0, 0.0, omega * e, mu, L, c, film))

    # the 2pi film's radial force is zero: ask for an absolute tolerance relative to the scale
    scale = mu * R * L**3 * omega / c**2
    opts = dict(epsabs=1e-10 * scale * e, epsrel=1e-12)
    Fx = -R * dblquad(lambda z, t: p(z, t) * np.cos(t), lo, hi, -L / 2, L / 2, **opts)[0]
    Fy = -R * dblquad(lambda z, t: p(z, t) * np.sin(t), lo, hi, -L / 2, L / 2, **opts)[0]
    return -Fx / e, -Fy / (omega * e)


def dissipated_power(C: np.ndarray, omega: np.ndarray, e: np.ndarray) -> np.ndarray:
    """Power [W] dissipated by a damper C [N s/m] on a circular orbit e [m] at omega [rad/s]."""
    return C * (omega * e) ** 2


def film_temperature_rise(power: np.ndarray, rho: np.ndarray, c_p: float, Q: np.ndarray) -> np.ndarray:
    """Temperature rise [K] of the oil flow Q [m^3/s] carrying away ``power`` [W]."""
    return power / (rho * c_p * Q)
