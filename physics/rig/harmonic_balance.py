"""First-harmonic (describing-function) balance of the rig, its linear limit and the step estimate.

For a centred circular orbit every component force of the rig is linear in the orbit phasors
(balls: orbit-mean secant; film: the circular-orbit K and C at the journal's eccentricity; cage;
journal inertia), so the steady orbit follows from one scalar equation in the journal orbit.
That is the network model of ``physics.support.model`` at the orbit the rig actually runs: with the
shaft mass, near resonance, the orbit is amplified well beyond the force-controlled one.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from physics.effects.base import FilmState
from physics.rig.forces import Film, film_force
from physics.rig.model import Rig, RigConditions, as_batch, condition_parameters, linear_coefficients
from physics.support import sfd as sfd_module

THERMAL_TOL_K = 1e-9  # the film temperature's fixed point is iterated to this change [K]


@dataclass(frozen=True)
class LinearCoefficients:
    """First-harmonic coefficients of a circular orbit, arrays (batch,): the rig's linear description."""

    K_b: np.ndarray
    K_sfd: np.ndarray
    C_sfd: np.ndarray
    film_temperature_C: np.ndarray
    shaft_phasor: np.ndarray
    journal_phasor: np.ndarray
    converged: np.ndarray
    in_contact: np.ndarray | None = None  # False: the zero-contact state (balls open, K_b = 0)


def linear_impedance(omega, m, m_j, K_b, K_sc, K_sfd, C_sfd):
    """Dynamic stiffness F/z of the linear rig and its identified K, C.

    Returns (F/z complex, K = Re(F/z) + m omega^2, C = Im(F/z) / omega): the series network
    Z_s = K_b Z_p / (K_b + Z_p) with Z_p = K_sc + K_sfd + i omega C_sfd - m_j omega^2.
    """
    Z_p = K_sc + K_sfd + 1j * omega * C_sfd - m_j * omega**2
    Z_s = K_b * Z_p / (K_b + Z_p)
    return Z_s - m * omega**2, Z_s.real, Z_s.imag / omega


def ball_deflection(bearing, force, gap):
    """Orbit deflection [m] of the balls under ``force`` [N] (clipped into the bearing's table).

    Only the bracketing grid of :func:`harmonic_balance` reaches the clip (tiny orbits).
    """
    if bearing.gap is None:  # a table bearing (its curve continued beyond it) or no bearing
        if bearing.rigid:
            return np.zeros(np.shape(force))
        return bearing.extended_deflection(np.maximum(force, bearing.force_range[0]))
    if np.all(gap == bearing.gap):
        table = bearing.table
        f = np.clip(force, np.exp(table.v[0]) * (1 + 1e-12), np.exp(table.v[-1]) * (1 - 1e-12))
        return table.deflection(f)[0]
    table = bearing.gap_table
    f = np.clip(force, np.exp(table.v_min) * (1 + 1e-12), np.exp(table.v_max) * (1 - 1e-12))
    return table.deflection(f.ravel(), gap.ravel())[0].reshape(force.shape)


def _journal_balance(rig: Rig, p: RigConditions, omega, eps, K_b0, K_sfd0, C_sfd0, thermal_iterations: int = 30):
    """First-harmonic balance of the journal at orbit ratio ``eps`` (any shape broadcasting with the batch).

    ``eps`` is the journal orbit over the nominal clearance; effects (``p.effects``) act
    through the network hooks: clearance c(T_f) and film coefficients inside the thermal
    iteration, the cage and parallel elements and the added mass in Z_p, the series stiffness of
    the balls. Returns the shaker force amplitude this orbit needs and the coefficients,
    phasors (journal phasor real, e = eps c) and Z_p.
    """
    s, lub = rig.support, p.lub
    fx = p.effects
    mods = None if fx is None else fx.mods.reshape(np.shape(p.F))
    e = eps * p.c
    T = p.T_s * np.ones_like(e)
    wall = np.zeros(np.shape(e), dtype=bool)
    previous = None  # (T, T_new - T) of the last iterate, for the secant step
    for _ in range(thermal_iterations if rig.thermal else 1):  # contracting: C falls as T rises
        Tc = np.clip(T, lub.T_min_C, lub.T_max_C)
        rho = lub.rho_unchecked(Tc)
        mu = rho * lub.nu_unchecked(Tc)
        c_f = p.c if mods is None else mods.clearance(p.c, Tc) * np.ones_like(e)
        eps_f = e / c_f
        if mods is not None:  # an effect that narrows the clearance may put the wall inside the grid
            wall = eps_f >= sfd_module.WALL_ECCENTRICITY
            eps_f = np.minimum(eps_f, sfd_module.WALL_ECCENTRICITY)
        if rig.film_law == "linear":
            K_sfd, C_sfd = K_sfd0 * np.ones_like(e), C_sfd0 * np.ones_like(e)
        else:
            K_sfd, C_sfd = sfd_module.coefficients(mu, omega, eps_f, s.sfd.R, s.sfd.L, c_f, rig.film_law)
        if mods is not None:
            K_sfd, C_sfd = mods.film(K_sfd, C_sfd, FilmState(mu, rho, omega, eps_f, s.sfd.R, s.sfd.L, c_f))
        if rig.thermal:
            T_new = p.T_s + C_sfd * (omega * e) ** 2 / (rho * lub.c_p * p.Q)
            settled = np.all(np.abs(T_new - T) <= THERMAL_TOL_K)
            if settled:  # the coefficients above are those of T to within THERMAL_TOL_K
                T = T_new
                break
            T, previous = _secant_step(T, T_new, previous)
    m_j = rig.journal_mass
    if mods is not None and mods.uses("added_mass"):
        m_j = m_j + mods.added_mass(FilmState(mu, rho, omega, eps_f, s.sfd.R, s.sfd.L, c_f))
    Z_p = p.K_sc + p.K_x + K_sfd + 1j * omega * (C_sfd + p.C_x) - m_j * omega**2
    ball = np.abs(Z_p) * e  # the balls carry what the journal's supports carry
    if s.bearing.rigid:  # no bearing: shaft and journal move as one
        K_b = np.full(np.shape(e), np.inf)
    elif rig.bearing_law == "linear":
        K_b = K_b0 * np.ones_like(e)
    else:
        K_b = ball / ball_deflection(s.bearing, ball, p.gap * np.ones_like(e))
    if mods is not None:
        K_b = mods.bearing_stiffness(K_b, p.T_s)
    z2 = e + 0j
    z1 = z2 * (1.0 + Z_p / K_b)
    force = np.abs(Z_p * z2 - p.m * omega**2 * z1)
    force = np.where(wall, np.inf, force)
    return force, (K_b, K_sfd, C_sfd, T, z1, z2, Z_p)


def _secant_step(T, T_new, previous):
    """The next film temperature of the fixed point T = g(T): the secant root of g(T) - T through this iterate
    and the last (Steffensen's acceleration of the plain step T_new = g(T)), kept between T and T_new.

    For a falling g (the damping falls as the film heats) the fixed point lies between T and g(T), so the
    clipped step never overshoots it; where g does not fall or the last change is at rounding it is the
    plain step. Half the iterations of the plain step to a 1e-9 K change, and 5e-12 K from the fixed point
    where the plain step stopped up to 6e-8 K from it (slow contraction at the largest orbits).
    Returns (next T, (T, g(T) - T)).
    """
    h = T_new - T
    if previous is None:
        return T_new, (T, h)
    T_old, h_old = previous
    dh = h - h_old
    ok = np.abs(dh) > 1e-12 * (np.abs(T) + 1.0)
    secant = T - h * (T - T_old) / np.where(ok, dh, 1.0)
    step = np.where(ok, np.clip(secant, np.minimum(T, T_new), np.maximum(T, T_new)), T_new)
    return step, (T, h)


def _column(a):
    """(batch,) -> (batch, 1) for the grid over the orbit, None kept."""
    return None if a is None else a[:, None]


def _eps_of(logit):
    return 1.0 / (1.0 + np.exp(-logit))


def _illinois(g, lo, hi, g_lo, g_hi, max_iter: int, scale, width: float = 1e-12, rtol: float = 1e-14):
    """Shrink brackets [lo, hi] with g(lo) < 0 <= g(hi) (vectorised Illinois regula falsi) to ``width``.

    A bracket also closes where |g| <= ``rtol`` ``scale`` (the residual is at rounding).

    Where the bracket holds no sign change or a value is not finite, the step is the midpoint
    (bisection), and so is the step of a bracket that neither halved over the last two steps nor
    saw |g| fall tenfold in the last step (a bracket stuck at one end, at a kink such as the
    contact onset, still halves; one converging superlinearly is left to converge). About 8
    evaluations where 45 bisections were used.
    """
    side = np.zeros(lo.shape, dtype=np.int8)  # which end moved last: -1 lo, +1 hi
    widths = [np.full(lo.shape, np.inf)] * 2  # the bracket widths of the last two steps
    g_before = g_last = np.full(lo.shape, np.inf)  # |g| at the last two iterates
    for _ in range(max_iter):
        if np.all(hi - lo <= width):
            break
        slow = (hi - lo > 0.5 * widths[0]) & ~(g_last < 0.1 * g_before)
        widths = [widths[1], hi - lo]
        ok = np.isfinite(g_lo) & np.isfinite(g_hi) & (g_lo < 0) & (g_hi >= 0) & ~slow
        x = np.where(ok, hi - g_hi * (hi - lo) / np.where(ok, g_hi - g_lo, 1.0), 0.5 * (lo + hi))
        g_x = g(x)
        g_before, g_last = g_last, np.abs(g_x)
        up = g_x >= 0
        g_lo = np.where(up & (side == 1), 0.5 * g_lo, g_lo)  # Illinois: halve the stale end's value
        g_hi = np.where(~up & (side == -1), 0.5 * g_hi, g_hi)
        hi, g_hi = np.where(up, x, hi), np.where(up, g_x, g_hi)
        lo, g_lo = np.where(up, lo, x), np.where(up, g_lo, g_x)
        side = np.where(up, 1, -1).astype(np.int8)
        hit = np.abs(g_x) <= rtol * scale  # a root hit to rounding closes the bracket
        lo, hi = np.where(hit, x, lo), np.where(hit, x, hi)
    return lo, hi


def harmonic_balance(rig: Rig, conditions, n_grid: int = 160, bisections: int = 45) -> LinearCoefficients:
    """First-harmonic steady state of the rig for a centred circular orbit (describing function).

    For circular orbits the component forces are linear in the orbit phasors: balls
    K_b(|z1 - z2|) (the orbit-mean secant, exact but for the ball-pass ripple), film
    (K_sfd(eps) + i omega C_sfd(eps)) at the journal orbit eps = |z2| / c with the film
    temperature of the thermal balance, cage K_sc, journal inertia -m_j omega^2; the shaft
    carries m. For a journal orbit eps the balls carry |Z_p| e, which fixes their deflection
    (bearing table) and the shaft orbit, and so the shaker force needed; the orbit of the given
    force is the smallest root in eps of that force balance: a grid over eps in (0, 0.995)
    brackets it, regula falsi (Illinois) refines it to 1e-12 in logit(eps). Unlike the
    force-controlled network model this includes the dynamic amplification of the orbit by the
    shaft mass near resonance.
    ``converged`` is False where no root lies below eps = 0.995 (the journal would hit the housing).
    The zero-contact state: where the free shaft's orbit F / (m omega^2) stays inside the bearing's
    contact onset no ball touches, so the balls carry nothing and the journal rests; that state is
    returned as such (``in_contact`` False, K_b = 0, journal phasor 0, shaft phasor -F / (m omega^2),
    film coefficients of the centred journal), never a stiffness from an open contact.
    The rig's effects (``rig.effects``) act through the network hooks (:func:`_journal_balance`),
    and ``conditions`` may carry ``mass_kg``, the shaft mass per condition (default the support's).
    """
    cond = as_batch(conditions)
    p = condition_parameters(rig, cond)
    omega = 2.0 * np.pi * cond["frequency_Hz"]
    K_b0, K_sfd0, C_sfd0 = linear_coefficients(rig, cond)
    pc = p.as_column()  # effects: reshaped there
    logit = np.linspace(-9.0, np.log(0.995 / 0.005), n_grid)
    grid = 1.0 / (1.0 + np.exp(-logit))
    force, _ = _journal_balance(rig, pc, omega[:, None], grid[None, :], _column(K_b0), _column(K_sfd0), _column(C_sfd0))
    above = force >= p.F[:, None]
    converged = above.any(axis=1)
    first = np.argmax(above, axis=1)
    rows = np.arange(first.size)
    free = p.F / (p.m * omega**2)  # the free shaft's orbit radius [m]
    open_ = free < rig.support.bearing.contact_onset(p.gap)  # the zero-contact state, set below
    lo = np.where(first > 0, logit[np.maximum(first - 1, 0)], logit[0] - 10.0)
    hi = np.where(converged, logit[first], logit[-1])
    lo = np.where(open_, hi, lo)
    g_hi = force[rows, first] - p.F
    g_lo = force[rows, np.maximum(first - 1, 0)] - p.F
    if np.any(first == 0):
        g_lo = np.where(first > 0, g_lo, _journal_balance(rig, p, omega, _eps_of(lo), K_b0, K_sfd0, C_sfd0)[0] - p.F)
    lo, hi = _illinois(lambda x: _journal_balance(rig, p, omega, _eps_of(x), K_b0, K_sfd0, C_sfd0)[0] - p.F,
                       lo, hi, g_lo, g_hi, bisections, p.F)
    eps = _eps_of(0.5 * (lo + hi))
    _, (K_b, K_sfd, C_sfd, T, z1, z2, Z_p) = _journal_balance(rig, p, omega, eps, K_b0, K_sfd0, C_sfd0)
    # phase reference: the shaker force is real (F e^{i omega t})
    rot = p.F / (Z_p * z2 - p.m * omega**2 * z1)
    shaft, journal = z1 * rot, z2 * rot
    if open_.any():  # the zero-contact state: balls open, journal at rest (film at eps = 0, supply temperature)
        _, (_, K_0, C_0, _, _, _, _) = _journal_balance(rig, p, omega, np.full_like(eps, 1e-12), K_b0, K_sfd0, C_sfd0)
        K_b, K_sfd, C_sfd = np.where(open_, 0.0, K_b), np.where(open_, K_0, K_sfd), np.where(open_, C_0, C_sfd)
        T = np.where(open_, p.T_s, T)
        shaft = np.where(open_, -free + 0j, shaft)
        journal = np.where(open_, 0j, journal)
        converged = converged | open_
    return LinearCoefficients(K_b=K_b, K_sfd=K_sfd, C_sfd=C_sfd, film_temperature_C=T, shaft_phasor=shaft,
                              journal_phasor=journal, converged=converged, in_contact=~open_)


def stable_substeps(rig: Rig, lin: LinearCoefficients, K_ball_max: np.ndarray, clearance: np.ndarray,
                    omega: np.ndarray, limit: float = 2.5, per_condition: bool = False):
    """RK4 steps per output sample so that the fastest journal eigenvalue has |lambda| h <= ``limit``.

    The journal's local linearisation on its steady orbit: state (r2, r2'), stiffness
    (K_ball + K_sc) I - dF_film/dr, damping -dF_film/dv (both 2 x 2, by central differences of
    :func:`film_force` at the harmonic-balance orbit), mass m_j; the eigenvalues of that 4 x 4
    system (batch-vectorised) bound the step: RK4 is stable for |lambda| h below about 2.8 on
    both the real and the imaginary axis. Returns the worst condition's count (an int), or with
    ``per_condition`` each condition's own (ndarray of int, (batch,)).
    """
    s, lub = rig.support, rig.support.lubricant
    n = K_ball_max.size
    e = np.abs(lin.journal_phasor)
    x, y, vx, vy = e, np.zeros(n), np.zeros(n), omega * e
    T = np.clip(lin.film_temperature_C, lub.T_min_C, lub.T_max_C)
    mu = lub.rho_unchecked(T) * lub.nu_unchecked(T)
    J = np.zeros((n, 2, 4))
    base = [x, y, vx, vy]
    for k in range(4):
        step = 1e-6 * (clearance if k < 2 else omega * clearance)
        plus, minus = list(base), list(base)
        plus[k], minus[k] = base[k] + step, base[k] - step
        film = Film.of_rig(rig, lin.K_sfd, lin.C_sfd)
        fp = film_force(plus[0], plus[1], plus[2], plus[3], mu, clearance, film)
        fm = film_force(minus[0], minus[1], minus[2], minus[3], mu, clearance, film)
        J[:, :, k] = (np.stack(fp, -1) - np.stack(fm, -1)) / (2.0 * step[:, None])
    A = np.zeros((n, 4, 4))
    A[:, 0, 2] = A[:, 1, 3] = 1.0
    spring = -(K_ball_max + s.cage.K_sc)[:, None, None] * np.eye(2)
    # without a bearing the journal carries the shaft: one body of both masses
    m_j = rig.journal_mass + (s.mass if s.bearing.rigid else 0.0)
    A[:, 2:, :2] = (spring + J[:, :, :2]) / m_j
    if rig.integrator == "rk4" or rig.film_law == "2pi":
        A[:, 2:, 2:] = J[:, :, 2:] / m_j
        h = limit / np.abs(np.linalg.eigvals(A)).max(axis=1)
    else:  # ETDRK4: the damping is integrated exactly; what is left is the oscillation of the journal
        # on its springs and the change of D over a step, D turning with the orbit at omega:
        # |lambda_res| ~ omega h lambda_D, so h <= sqrt(limit / (omega lambda_D)). Checked: stable with
        # this step on the paper's test matrix and on 256 random paper-range conditions up to eps = 0.9
        # (the film's sharper change near h_min, ~3 eps / (1 - eps), did not need a shorter step).
        lam_osc = np.abs(np.linalg.eigvals(A)).max(axis=1)
        lam_D = np.linalg.eigvalsh(-J[:, :, 2:] if rig.film_law != "linear" else
                                   np.broadcast_to(np.eye(2), (n, 2, 2)) * np.asarray(lin.C_sfd)[:, None, None]
                                   ).max(axis=1) / m_j
        h = np.minimum(limit / lam_osc, np.sqrt(limit / (omega * np.maximum(lam_D, 1e-30))))
    each = np.maximum(rig.min_substeps, np.ceil(1.0 / (rig.sample_rate_Hz * h)).astype(int))
    return each if per_condition else int(each.max())
