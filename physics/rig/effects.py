"""The effects of :mod:`physics.effects` inside the virtual rig's time-domain physics.

The rig (:mod:`physics.rig.simulation`) takes the same Effect objects and parameter values as the network
model, ``Rig(effects=(EffectValues(effect, {parameter: value}), ...))``, and each acts on the
component it changes, so that the rig's first harmonic on a centred circular orbit (and
:func:`physics.rig.simulation.harmonic_balance`, which uses the network hooks themselves) reduces to the
network's hook:

=====================  =========================================================================
network hook           in the time domain
=====================  =========================================================================
``clearance``          film clearance c(T_f) at the rig's instantaneous film temperature
``cage_stiffness``     the cage spring K_sc(T_s)
``film``               ``film_force``: a modification of the instantaneous film force (and its
                       velocity Jacobian ``film_damping`` for the exponential integrator);
                       end seals: (1 - s) F_short + s F_long of the local circular orbit; full
                       film: F_pi(v) - b F_pi(-v) = (1 - b) F_pi + b F_2pi (see the effects)
``parallel``           a spring-damper K_x, C_x between journal and housing, beside the cage
``bearing_stiffness``  ``series_compliance`` h: a quasi-static compliance in series with the
                       balls, F_b = f_balls(d - h F_b), solved by Newton per evaluation (exact
                       for a massless interface; K_b -> K_b / (1 + K_b h) on a circular orbit)
``added_mass``         an added mass m_a on the journal (Z_p -= m_a w^2, as in the network)
=====================  =========================================================================

An effect that overrides ``film`` but not ``film_force`` is refused by the rig (its
time-domain form is not defined); one that overrides ``bearing_stiffness`` without
``series_compliance`` gets h = 1/K_b' - 1/K_b at the start orbit's ball secant K_b.
With no effect the rig runs its baseline code path unchanged.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from physics.effects.base import FilmState
from physics.effects.hooks import call_hook, call_hook_checked_once
from physics.effects.modifiers import ComponentModifiers
from physics.numerics.checks import InputError
from physics.rig.forces import ball_force, film_damping_matrix, film_force, pi_film


@dataclass(frozen=True)
class FilmMotion:
    """The journal's state handed to the ``film_force`` / ``film_damping`` hooks (arrays (batch,), SI)."""

    x: np.ndarray
    y: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    mu: np.ndarray
    rho: np.ndarray
    R: float
    L: float
    c: np.ndarray
    n_theta: int

    def frame(self):
        """Radial and tangential unit vectors ((2,) tuples of (batch,)) and the eccentricity ratio."""
        e = np.hypot(self.x, self.y)
        safe = np.where(e > 0.0, e, 1.0)
        r_hat = (self.x / safe, self.y / safe)
        return r_hat, (-r_hat[1], r_hat[0]), e / self.c

    def pi_force(self, vx, vy):
        """The pi film's force at this position for the velocity (vx, vy) [N]."""
        return film_force(self.x, self.y, vx, vy, self.mu, self.c, pi_film(self.R, self.L, self.n_theta))

    def pi_damping(self, vx, vy):
        """The pi film's velocity Jacobian D (batch, 2, 2) at this position for (vx, vy) [N s/m]."""
        return film_damping_matrix(self.x, self.y, vx, vy, self.mu, self.c, pi_film(self.R, self.L, self.n_theta))


def _overrides(effect, hook: str) -> bool:
    return hook in getattr(effect, "hooks", ())


class RigEffects:
    """Active effects of a rig batch: the network modifiers plus the time-domain hooks.

    Parameters
    ----------
    spec : sequence of :class:`physics.effects.EffectValues` (values float or (batch,) arrays)
    n_batch : int
    """

    def __init__(self, spec, n_batch: int):
        # the hooks of the time steps (film, clearance, added mass) check a catalogue effect at its first
        # call of this batch only, a user's at every step (physics.effects.hooks.call_hook_checked_once)
        self._checked: set[tuple[int, str]] = set()
        self.mods = ComponentModifiers.from_spec(spec, (n_batch,)).checking_once(self._checked)
        for effect in self.mods.effects:
            if _overrides(effect, "film") and not _overrides(effect, "film_force"):
                raise InputError(f"effect {effect.name!r} changes the film coefficients but defines no time-domain "
                                 "film_force hook: the virtual rig cannot take it")
        pairs = list(zip(self.mods.effects, self.mods.params))
        self._film = [(e, p) for e, p in pairs if _overrides(e, "film_force")]
        self._series = [(e, p) for e, p in pairs if _overrides(e, "series_compliance")]
        self._stiffness_only = [(e, p) for e, p in pairs
                                if _overrides(e, "bearing_stiffness") and not _overrides(e, "series_compliance")]

    @property
    def film_active(self) -> bool:
        return bool(self._film)

    def film_force(self, F, motion: FilmMotion):
        for effect, p in self._film:
            F = call_hook_checked_once(self._checked, effect, "film_force", p, F, motion)
        return F

    def film_damping(self, D, motion: FilmMotion):
        for effect, p in self._film:
            D = call_hook_checked_once(self._checked, effect, "film_damping", p, D, motion)
        return D

    def series_compliance(self, T_s, K_b_start) -> np.ndarray:
        """Total series compliance h [m/N] (batch,); K_b_start: the balls' secant at the start orbit."""
        h = np.zeros_like(np.asarray(T_s, dtype=float))
        for effect, p in self._series:
            h = h + call_hook(effect, "series_compliance", p, T_s)
        for effect, p in self._stiffness_only:
            h = h + 1.0 / call_hook(effect, "bearing_stiffness", p, K_b_start, T_s) - 1.0 / K_b_start
        return h

    def added_mass(self, mu, rho, omega, eps, R, L, c):
        if not self.mods.uses("added_mass"):
            return 0.0
        return self.mods.added_mass(FilmState(mu, rho, omega, eps, R, L, c))


def ball_tangent(dx, dy, bearing, gap):
    """Tangent stiffness matrix dF/d(dx, dy) (batch, 2, 2) [N/m] of :func:`physics.rig.forces.ball_force` (hertz)."""
    return bearing.tangent_2d(dx, dy, gap)


def series_ball_force(dx, dy, h, bearing, gap, u0=None, iterations: int = 4):
    """Ball force through a compliance h [m/N] in series: F = f_balls(u), u + h F = (dx, dy).

    Newton on u (the balls' own deflection), I + h K_t(u) being positive definite; ``u0`` a warm
    start (batch, 2). Returns (Fx, Fy, u).
    """
    d = np.stack([dx, dy], axis=-1)
    u = d / (1.0 + h[..., None] * 1e9) if u0 is None else u0
    for _ in range(iterations if u0 is not None else 4 * iterations):
        F = np.stack(ball_force(u[..., 0], u[..., 1], bearing, gap), -1)
        J = np.eye(2) + h[..., None, None] * ball_tangent(u[..., 0], u[..., 1], bearing, gap)
        u = u - np.linalg.solve(J, (u + h[..., None] * F - d)[..., None])[..., 0]
    F = np.stack(ball_force(u[..., 0], u[..., 1], bearing, gap), -1)
    return F[..., 0], F[..., 1], u


__all__ = ["FilmMotion", "RigEffects", "ball_tangent", "series_ball_force"]
