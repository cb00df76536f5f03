"""Component force laws of the virtual rig (``physics.rig.simulation``), batch-vectorised, parameters explicit.

Each law takes its physical parameters as arguments (clearance, gap, stiffness, viscosity, film
type), so an effect (:mod:`physics.rig.effects`) changes one argument or wraps one function:

- :func:`ball_force`: the four-point-contact bearing's 2-D Hertz ball forces (or a linear spring);
- :func:`cage_force`: the squirrel-cage spring;
- :func:`film_force`: the short-bearing squeeze film for arbitrary journal motion (pi film from the
  pressure field, 2pi film, or linear coefficients), and :func:`film_damping_matrix`, its velocity
  Jacobian, which the rig's exponential integrator treats as the stiff linear part. Both take the
  journal's state (position, velocity, viscosity, clearance: what changes from step to step) and a
  :class:`Film`, the film's constants (geometry, law, quadrature, linear coefficients), built once
  per run.

Forces are those ON the body named first, in N; arrays of shape (batch,).
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from functools import lru_cache
from typing import Any, Literal

import numpy as np

from physics.numerics.checks import InputError
from physics.support import sfd as sfd_module

BearingLaw = Literal["hertz", "linear"]
FilmLaw = Literal["pi", "2pi", "linear"]


def ball_force(dx, dy, bearing, gap, law: BearingLaw = "hertz", K_lin=None):
    """Restoring force of the balls along the inner-ring displacement (dx, dy) relative to the outer ring.

    ``law="hertz"``: the 2-D Hertz ball forces of :meth:`FourPointContactBearing.force_2d` (each
    ball's two diagonal contact pairs, :meth:`~FourPointContactBearing.pair_forces`; clearance
    ``gap`` [m], scalar or (batch,)). ``law="linear"``: K_lin (dx, dy) [N/m].
    """
    if law == "linear":
        return K_lin * dx, K_lin * dy
    return bearing.force_2d(dx, dy, gap)


def cage_force(x, y, K_sc):
    """Squirrel-cage force on the journal at (x, y) [m]: -K_sc (x, y), K_sc [N/m] (scalar or (batch,))."""
    return -K_sc * x, -K_sc * y


_GAUSS: dict = {}


def _half_film_nodes(n_theta: int):
    """Gauss-Legendre nodes on the pressurised half, as cos/sin of the offset from the velocity direction."""
    if n_theta not in _GAUSS:
        xi, w = np.polynomial.legendre.leggauss(n_theta)
        offset = 0.5 * np.pi * xi
        _GAUSS[n_theta] = (np.cos(offset), np.sin(offset), 0.5 * np.pi * w)
    return _GAUSS[n_theta]


@dataclass(frozen=True, eq=False)
class Film:
    """The squeeze film's constants in the rig: geometry, force law, quadrature, linear coefficients.

    Built once per run (:meth:`of_rig`); the journal's state (position, velocity, viscosity and
    clearance, which change from step to step) is passed to :func:`film_force` and
    :func:`film_damping_matrix` beside it.

    Attributes
    ----------
    R, L : float
        Journal radius and land length [m].
    law : {"pi", "2pi", "linear"}
        The pi or 2pi short-bearing film, or constant linear coefficients.
    n_theta : int
        Circumferential quadrature nodes.
    K_lin, C_lin : float or ndarray (batch,) or None
        The linear law's stiffness [N/m] and damping [N s/m] (only for ``law="linear"``).
    """

    R: float
    L: float
    law: FilmLaw = "pi"
    n_theta: int = 24
    K_lin: Any = None
    C_lin: Any = None

    @classmethod
    def of_rig(cls, rig, K_lin=None, C_lin=None) -> Film:
        """The film of ``rig`` (its damper's R and L, ``film_law``, ``n_theta``) with the linear coefficients."""
        return cls(rig.support.sfd.R, rig.support.sfd.L, rig.film_law, rig.n_theta, K_lin, C_lin)

    def with_(self, **changes) -> Film:
        """A copy with some fields changed."""
        return replace(self, **changes)


@lru_cache(maxsize=64)
def pi_film(R: float, L: float, n_theta: int) -> Film:
    """The pi :class:`Film` of this geometry and quadrature, one shared object per combination (the effects'
    hooks ask for it at every step)."""
    return Film(R, L, "pi", n_theta)


def film_force(x, y, vx, vy, mu, c, film: Film):
    """Squeeze-film force on the journal [N] (pi or 2pi short-bearing film, or linear coefficients).

    The journal at (x, y) [m] moving with (vx, vy) [m/s], viscosity ``mu`` [Pa s] and clearance
    ``c`` [m] (scalars or arrays (batch,)); ``film`` the film's constants. ``film.law="pi"``: the
    short-bearing pressure of :mod:`physics.support.sfd` integrated over the half facing the
    velocity (where dh/dt < 0), as :func:`physics.support.sfd.film_forces` but with cached Gauss
    nodes and the angles built from the velocity direction without trigonometric calls (the rig's
    hot path; ``tests/physics/rig/test_simulation.py`` checks the two agree). ``"2pi"`` uses
    :func:`physics.support.sfd.film_forces`. ``"linear"``: -K_lin (x, y) - C_lin (vx, vy) with
    constant coefficients [N/m], [N s/m].
    """
    law, n_theta = film.law, film.n_theta
    if law == "linear":
        K_lin, C_lin = film.K_lin, film.C_lin
        return -K_lin * x - C_lin * vx, -K_lin * y - C_lin * vy
    R, L = film.R, film.L
    c_col = np.asarray(c, dtype=float)[..., None]
    if law == "2pi":
        return sfd_module.film_forces(x, y, vx, vy, mu, R, L, c_col, law, n_theta)
    cv, sv, speed, h = _half_film_gap(x, y, vx, vy, c, n_theta)
    cos_o, sin_o, w = _half_film_nodes(n_theta)
    # integral over z of p: mu L^3 |v| cos(offset) / h^3 (positive on this half); n = R(theta_v) (cos_o, sin_o)
    m = ((w * cos_o) / (h * h * h)) @ np.stack([cos_o, sin_o], axis=-1)  # sums in the velocity frame
    scale = -R * mu * L**3 * speed
    return scale * (cv * m[..., 0] - sv * m[..., 1]), scale * (sv * m[..., 0] + cv * m[..., 1])


def _half_film_gap(x, y, vx, vy, c, n_theta):
    """Velocity direction (cv, sv), speed and the film thickness h (batch, n_theta) on the pressurised half."""
    cos_o, sin_o, _ = _half_film_nodes(n_theta)
    speed = np.hypot(vx, vy)
    safe = np.where(speed > 0.0, speed, 1.0)
    cv, sv = vx / safe, vy / safe
    # x cos(theta) + y sin(theta) with theta = theta_v + offset, as one product
    along, across = x * cv + y * sv, y * cv - x * sv
    h = np.asarray(c, dtype=float)[..., None] - np.stack([along, across], axis=-1) @ np.stack([cos_o, sin_o])
    return cv, sv, speed, h


def film_damping_matrix(x, y, vx, vy, mu, c, film: Film):
    """D = -dF_film/dv [N s/m], (batch, 2, 2) symmetric, at the journal state (x, y, vx, vy, mu, c).

    For the pi film F = -R mu L^3 sum_w (v . n) n / h^3 over the half facing v (the moving
    cavitation boundary adds nothing: the pressure vanishes there), so D = R mu L^3 sum_w n n^T / h^3.
    ``film.law="linear"``: C_lin I. The 2pi film is not supported (the rig integrates it with RK4).
    """
    law = film.law
    if law == "linear":
        C = np.broadcast_to(np.asarray(film.C_lin, dtype=float), np.shape(x))
        D = np.zeros(np.shape(x) + (2, 2))
        D[..., 0, 0] = D[..., 1, 1] = C
        return D
    if law != "pi":
        raise InputError(f"film_damping_matrix supports the 'pi' and 'linear' films, not {law!r}")
    R, L = film.R, film.L
    cv, sv, _, h = _half_film_gap(x, y, vx, vy, c, film.n_theta)
    cos_o, sin_o, w = _half_film_nodes(film.n_theta)
    # D = R mu L^3 sum w n n^T / h^3, n = R(theta_v) (cos_o, sin_o): the sums in the velocity frame, rotated
    m = (w / (h * h * h)) @ np.stack([cos_o * cos_o, cos_o * sin_o, sin_o * sin_o], axis=-1)
    scale = (R * L**3) * np.asarray(mu, dtype=float)
    a, b, d = scale * m[..., 0], scale * m[..., 1], scale * m[..., 2]
    D = np.empty(np.shape(x) + (2, 2))
    D[..., 0, 0] = cv * cv * a - 2.0 * cv * sv * b + sv * sv * d
    D[..., 1, 1] = sv * sv * a + 2.0 * cv * sv * b + cv * cv * d
    D[..., 0, 1] = D[..., 1, 0] = cv * sv * (a - d) + (cv * cv - sv * sv) * b
    return D
