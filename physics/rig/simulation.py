"""The virtual bidirectional-excitation test rig of [Flexible supports, Sec. 3.1], in the time domain.

Two planar degrees of freedom per body, two bodies per rig:

- the non-rotating shaft with the bearing's inner ring, mass ``m`` (the support model's rig
  mass, 311.6 kg in the reference), driven by the two shakers F (cos phi(t), sin phi(t)) and held by the balls;
- the bearing's outer ring with the damper journal, a small mass ``m_j`` of its own
  (default 2.0 kg: a steel ring of 200/170 mm diameter and 30 mm width), held by the
  squirrel cage and the squeeze film.

    m   r1'' = F_shaker(t) - F_ball(r1 - r2)
    m_j r2'' = F_ball(r1 - r2) + F_cage(r2) + F_film(r2, r2', mu(T_f))
    T_f'     = (T_s + P_film(t) / (rho c_p Q) - T_f) / tau_T

The force law is composed of named component functions with explicit parameters
(:func:`ball_force`, :func:`cage_force`, :func:`film_force`), so other physics (the
effects of :mod:`physics.rig.effects`) can be added by changing one function or one parameter. The oil-film temperature
follows the thermal balance of the dissipated film power through a first-order lag ``tau_T``
(much shorter than the real rig's, so that it settles inside the simulated start-up).

Integration: fixed steps, vectorised over the batch of conditions (arrays of shape (batch,)),
``substeps`` steps per output sample, or with ``substeps=None`` each condition's own count
(:func:`step_counts`; a condition's signals then do not depend on its batch-mates). The journal is
the stiff part: the balls (tangent up to ~1e9 N/m) and the film (radial squeeze damping up to ~1e6 N
s/m at eps ~ 0.9) act on m_j. The default integrator is exponential time differencing RK4
(:mod:`physics.numerics.exponential`) with the film's velocity Jacobian D
(:func:`film_damping_matrix`, frozen over a step) as the linear part, so the damping is integrated
exactly and only the journal's oscillation on its springs and the change of D bound the step
(:func:`stable_substeps`); classical RK4 needs about eight times as many steps there. A smaller m_j
would be closer to the massless journal of the network model but stiffer still; at 2 kg the journal
inertia changes K at 40 Hz by about 0.4 %, and the linear reference (:func:`linear_impedance`)
includes it exactly.

Modules: :mod:`physics.rig.forces` (component laws), :mod:`physics.rig.model` (parameters,
excitations, records), :mod:`physics.rig.harmonic_balance` (first-harmonic balance, linear limit, step
estimate), this module (the time integration); all public names are re-exported here.

The start-up transient is kept small by starting on the first-harmonic (describing-function)
steady state of :func:`harmonic_balance` and then discarded (``settle_s``).
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from tqdm import tqdm

from physics.numerics.checks import InputError, require_in_range, require_positive
from physics.numerics.exponential import LIMITS_AT_ZERO, eigen_2x2, etd_functions
from physics.rig.forces import Film, ball_force, cage_force, film_damping_matrix, film_force
from physics.rig.harmonic_balance import harmonic_balance, stable_substeps
from physics.rig.model import (
    Rig,
    RigConditions,
    RigRecord,
    Sine,
    as_batch,
    condition_parameters,
    gap_or_none,
    linear_coefficients,
)

if TYPE_CHECKING:  # the effects are imported where a rig has them
    from physics.rig.effects import RigEffects

__all__ = ["simulate"]


def simulate(rig: Rig, conditions, duration_s: float, excitation=None, progress: bool = False) -> RigRecord:
    """Integrate a batch of rigs and return ``duration_s`` of signals after the start-up.

    Parameters
    ----------
    rig : Rig
    conditions : mapping or DataFrame
        Columns ``temperature_C``, ``force_N``, ``frequency_Hz`` (batch,), optional
        ``clearance_m``, ``cage_stiffness_N_per_m``, ``bearing_gap_m``.
    duration_s : float
        Length of the output record [s] (the discarded start-up ``rig.settle_s`` comes before it).
    excitation : Sine or LinearSweep, optional
        Phase law of the shakers; default ``Sine(frequency_Hz)``. A sweep starts at t = 0 of the
        output (the start-up runs at its start frequency).
    progress : bool
        Show a progress bar (tqdm) over the output samples.

    Raises
    ------
    ValueError
        Bad conditions, or a journal orbit that closes the film (the condition is named).

    Notes
    -----
    Where the bearing orbit is smaller than the balls' contact onset (7.3 um with the 6 um gap;
    far above resonance, about 110 Hz and up at 1200 N), the shaft floats in the bearing
    clearance, touching a few balls at a time: a rattling with its own low-frequency motion that
    a first-harmonic description (and the identification) does not capture. The rig has no
    gravity or preload to centre it.
    """
    require_positive("duration_s", duration_s, "s")
    run = _Run(rig, conditions, excitation)
    out = run.integrate(int(round(duration_s * rig.sample_rate_Hz)), progress)
    return run.record(out)


class _Run:
    """One batch of rig runs: the conditions' constants, the equations of motion, the integrator and its loop.

    The state y (9, batch) is shaft x1, y1, journal x2, y2, their velocities u1, v1, u2, v2 and the film
    temperature T. :func:`simulate` makes one and calls :meth:`integrate`, then :meth:`record`.
    """

    def __init__(self, rig: Rig, conditions, excitation):
        cond, p, excitation, omega0, start, lin = _starting_orbit(rig, conditions, excitation)
        self.rig, self.cond, self.p, self.excitation, self.omega0, self.lin = rig, cond, p, excitation, omega0, lin
        s = rig.support
        self.bearing, self.lub = s.bearing, p.lub
        self.n_batch = p.F.size
        K_b_lin, K_sfd_lin, C_sfd_lin = linear_coefficients(rig, cond)
        self.K_b_lin = K_b_lin
        n_each = _step_counts(rig, cond, p, excitation, start, lin, K_b_lin) if rig.substeps is None \
            else np.full(self.n_batch, rig.substeps)
        # one loop of n_sub sub-steps per sample for the batch; condition k takes its first n_each[k] of
        # them (step h[k]) and holds its state through the rest, so that its signals do not depend on the
        # batch it runs in (the batch's worst condition used to set the step of all: 2e-3 of the spread
        # of K over the rig box, benchmarks/bench_adaptive_floor.py)
        self.n_each, self.n_sub = n_each, int(n_each.max())
        self.h = 1.0 / (rig.sample_rate_Hz * n_each)
        self.mixed = bool((n_each != self.n_sub).any())
        self.m, self.m_j, self.K_sc, self.c = p.m, rig.journal_mass, p.K_sc, p.c
        self.film = Film.of_rig(rig, K_sfd_lin, C_sfd_lin)  # the film's constants, once per run
        self.heat = self.lub.c_p * p.Q
        self.gap = s.bearing.gap if gap_or_none(rig, p) is None else p.gap  # a scalar broadcasts faster
        self.rigid = s.bearing.rigid  # no bearing: shaft and journal are one body
        self.m_body = self.m_j + self.m if self.rigid else self.m_j  # the mass the journal's forces move
        # None: the baseline rig, its code path unchanged
        self.journal = _JournalEffects(rig, p, p.effects, lin, omega0) if p.effects is not None else None
        self.t0 = -rig.settle_s
        self.step = self.etdrk4 if rig.integrator == "etdrk4" and rig.film_law != "2pi" else self.rk4

    def phase(self, t: np.ndarray) -> np.ndarray:
        """The shakers' phase at ``t`` (batch,), the conditions' sub-step times; the start-up at omega0."""
        if np.all(t < 0.0):
            return self.omega0 * t
        return np.where(t < 0.0, self.omega0 * t, self.excitation.phase(np.maximum(t, 0.0)))

    def viscosity(self, T):
        """Density and dynamic viscosity at the film temperature T."""
        lub = self.lub
        Tc = np.clip(T, lub.T_min_C, lub.T_max_C)  # only the checked final state is reported
        rho = lub.rho_unchecked(Tc)
        return rho, rho * lub.nu_unchecked(Tc)

    def rhs(self, t, y, rho, mu):
        """dy/dt of the two bodies and the film temperature."""
        rig, p, journal, c, m, m_j = self.rig, self.p, self.journal, self.c, self.m, self.m_j
        x1, y1, x2, y2, u1, v1, u2, v2, T = y
        ph = self.phase(t)
        fsx, fsy = p.F * np.cos(ph), p.F * np.sin(ph)
        if self.rigid:
            bx = by = 0.0
            c_t = c if journal is None else journal.clearance(T)
            m_t = m_j if journal is None else journal.mass(x2, y2, T, rho, mu)
        elif journal is None:
            bx, by = ball_force(x1 - x2, y1 - y2, self.bearing, self.gap, rig.bearing_law, self.K_b_lin)
            c_t, m_t = c, m_j
        else:
            bx, by = journal.balls(x1 - x2, y1 - y2, self.gap)
            c_t, m_t = journal.clearance(T), journal.mass(x2, y2, T, rho, mu)
        cx, cy = cage_force(x2, y2, self.K_sc)
        fx, fy = film_force(x2, y2, u2, v2, mu, c_t, self.film)
        if journal is not None:
            fx, fy = journal.film(fx, fy, x2, y2, u2, v2, rho, mu, c_t)
        if rig.thermal:
            dT = (p.T_s - (fx * u2 + fy * v2) / (rho * self.heat) - T) / rig.thermal_tau_s
        else:
            dT = np.zeros_like(T)
        if journal is not None:  # the parallel spring-damper beside the cage (no film power)
            fx, fy = fx - p.K_x * x2 - p.C_x * u2, fy - p.K_x * y2 - p.C_x * v2
        if self.rigid:  # one body: the shaker's force and the journal's supports move shaft and journal together
            ax, ay = (fsx + cx + fx) / (m + m_t), (fsy + cy + fy) / (m + m_t)
            return np.stack([u1, v1, u2, v2, ax, ay, ax, ay, dT])
        return np.stack([u1, v1, u2, v2, (fsx - bx) / m, (fsy - by) / m,
                         (bx + cx + fx) / m_t, (by + cy + fy) / m_t, dT])

    def initial_state(self) -> np.ndarray:
        """The first-harmonic steady orbit at t = -settle_s."""
        lin, omega0 = self.lin, self.omega0
        rot = np.exp(1j * omega0 * self.t0)
        z1, z2 = lin.shaft_phasor * rot, lin.journal_phasor * rot
        w1, w2 = 1j * omega0 * z1, 1j * omega0 * z2
        T0 = lin.film_temperature_C if self.rig.thermal else self.p.T_s
        return np.stack([z1.real, z1.imag, z2.real, z2.imag, w1.real, w1.imag, w2.real, w2.imag, T0])

    def rk4(self, t, y, rho, mu):
        """One classical Runge-Kutta step h."""
        h, rhs = self.h, self.rhs
        k1 = rhs(t, y, rho, mu)
        k2 = rhs(t + 0.5 * h, y + 0.5 * h * k1, rho, mu)
        k3 = rhs(t + 0.5 * h, y + 0.5 * h * k2, rho, mu)
        k4 = rhs(t + h, y + h * k3, rho, mu)
        return y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)

    def etdrk4(self, t, y, rho, mu):
        """One exponential time differencing RK4 step h (Cox & Matthews 2002).

        y' = L y + N(t, y) with L = -D/m_j on the journal velocity (rows 6, 7), D = -dF_film/dv frozen at
        the step start: exact for the linear stiff part and for a slowly varying forcing, classical RK4 on
        the other rows.
        """
        h, journal = self.h, self.journal
        if journal is None:
            D = film_damping_matrix(y[2], y[3], y[6], y[7], mu, self.c, self.film)
            D = D / (np.asarray(self.m_body)[:, None, None] if np.ndim(self.m_body) else self.m_body)
        else:
            D = journal.damping(y, rho, mu, extra_mass=self.m if self.rigid else 0.0)
        lam1, lam2, co, si = eigen_2x2(D)
        g1, g2 = etd_functions(-h * lam1), etd_functions(-h * lam2)

        def op(name, z, scale=1.0):  # the matrix function on rows 6, 7, its z = 0 value elsewhere
            out = (scale * LIMITS_AT_ZERO[name]) * z
            p1 = co * z[6] + si * z[7]
            p2 = -si * z[6] + co * z[7]
            q1, q2 = scale * g1[name] * p1, scale * g2[name] * p2
            out[6] = co * q1 - si * q2
            out[7] = si * q1 + co * q2
            return out

        def N(tt, z):
            f = self.rhs(tt, z, rho, mu)
            f[6] += D[:, 0, 0] * z[6] + D[:, 0, 1] * z[7]
            f[7] += D[:, 1, 0] * z[6] + D[:, 1, 1] * z[7]
            return f

        Eh = op("E_half", y)
        Nu = N(t, y)
        a = Eh + op("phi1_half", Nu, 0.5 * h)
        Na = N(t + 0.5 * h, a)
        b = Eh + op("phi1_half", Na, 0.5 * h)
        Nb = N(t + 0.5 * h, b)
        cc = op("E_half", a) + op("phi1_half", 2.0 * Nb - Nu, 0.5 * h)
        Nc = N(t + h, cc)
        return op("E", y) + h * (op("f1", Nu) + 2.0 * op("f2", Na + Nb) + op("f3", Nc))

    def integrate(self, n_out: int, progress: bool) -> np.ndarray:
        """The states (n_out, 9, batch) at the output samples, after the start-up of settle_s."""
        rig, n_each, h = self.rig, self.n_each, self.h
        n_settle = int(round(rig.settle_s * rig.sample_rate_Hz))
        out = np.empty((n_out, 9, self.n_batch))
        y = self.initial_state()
        bar = tqdm(total=n_out, desc="rig", unit="sample", disable=not progress)
        try:
            for i in range(n_settle + n_out):  # a loop over time; every step is vectorised over the batch
                if i >= n_settle:  # the state at t = (i - n_settle) / fs
                    out[i - n_settle] = y
                    bar.update(1)
                for j in range(self.n_sub):
                    t = self.t0 + (i * n_each + j) * h
                    rho, mu = self.viscosity(y[8])  # the film temperature moves on tau_T >> h: frozen over a step
                    y = np.where(j < n_each, self.step(t, y, rho, mu), y) if self.mixed else self.step(t, y, rho, mu)
                    if self.rigid:  # the journal's rows (integrated with its exponential part) carry the body
                        y[0:2], y[4:6] = y[2:4], y[6:8]
                self.check_orbit(y, t)
        finally:
            bar.close()
        return out

    def check_orbit(self, y: np.ndarray, t: np.ndarray) -> None:
        """Refuse a journal orbit that touches the housing (or is not finite), naming the condition."""
        r2 = np.hypot(y[2], y[3])
        c_now = self.c if self.journal is None else self.journal.clearance(y[8])
        bad = ~np.isfinite(r2) | ((r2 >= c_now) & (self.rig.film_law != "linear"))  # a linear film has no wall
        if bad.any():
            k = int(np.argmax(bad))
            p = self.p
            raise InputError(
                f"the damper journal touches the housing at condition {k} (temperature_C={p.T_s[k]:g}, "
                f"force_N={p.F[k]:g}, frequency_Hz={self.cond['frequency_Hz'][k]:g}) at t = "
                f"{t[k] + self.h[k]:.4f} s: the orbit exceeds the clearance {self.c[k]:g} m"
            )

    def record(self, out: np.ndarray) -> RigRecord:
        """The output states as the rig's record; the film temperature checked against the oil's range."""
        rig, p, m, lub = self.rig, self.p, self.m, self.lub
        n_out = out.shape[0]
        out = np.moveaxis(out, 2, 0)  # (batch, n, 9)
        time = np.arange(n_out) / rig.sample_rate_Hz
        ph = np.stack([self.excitation.phase(tk) for tk in time], axis=1) if n_out else np.zeros((self.n_batch, 0))
        force = np.stack([p.F[:, None] * np.cos(ph), p.F[:, None] * np.sin(ph)], axis=-1)
        T_mean = out[:, :, 8].mean(axis=1)
        require_in_range("film_temperature_C", T_mean, lub.T_min_C, lub.T_max_C, unit="degC")
        return RigRecord(
            time_s=time,
            force_N=force,
            disp_m=out[:, :, 0:2],
            velocity_m_per_s=out[:, :, 4:6],
            journal_disp_m=out[:, :, 2:4],
            film_temperature_C=T_mean,
            max_eccentricity_ratio=np.hypot(out[:, :, 2], out[:, :, 3]).max(axis=1) / self.c,
            sample_rate_Hz=rig.sample_rate_Hz,
            mass_kg=float(m[0]) if np.all(m == m[0]) else m,
            substeps=self.n_sub,
            condition_substeps=self.n_each,
        )


def step_counts(rig: Rig, conditions, excitation=None) -> np.ndarray:
    """The integrator steps per output sample :func:`simulate` gives each condition (ndarray of int,
    (batch,)) when ``rig.substeps`` is None: its own stability bound (:func:`stable_substeps`) over
    the frequencies the run passes through, times three where a film effect is active. A study that
    fits a surrogate to rig runs fixes the largest count over its box (``Rig(substeps=...)``):
    the count is an integer, so where it steps K and C jump (by ~2e-3 of their spread over the
    multi-fidelity box, ``benchmarks/bench_adaptive_floor.py``)."""
    cond, p, excitation, _, start, lin = _starting_orbit(rig, conditions, excitation)
    return _step_counts(rig, cond, p, excitation, start, lin, linear_coefficients(rig, cond)[0])


def _starting_orbit(rig: Rig, conditions, excitation):
    """(conditions as arrays, their parameters, the excitation (default a sine at each condition's
    frequency), the start angular frequency omega0 (batch,), the start conditions, and the
    harmonic balance there): what :func:`simulate` and :func:`step_counts` start from."""
    cond = as_batch(conditions)
    p = condition_parameters(rig, cond)
    if excitation is None:
        excitation = Sine(cond["frequency_Hz"])
    omega0 = 2.0 * np.pi * excitation.start_frequency() * np.ones(p.F.size)
    start = dict(cond, frequency_Hz=omega0 / (2.0 * np.pi))
    return cond, p, excitation, omega0, start, harmonic_balance(rig, start)


def with_one_step_count(rig: Rig, conditions) -> Rig:
    """``rig`` with its steps per sample fixed at the largest :func:`step_counts` of ``conditions``
    (unchanged where it fixes them already): the rig for runs a surrogate will be fitted to, whose
    K and C must not jump where a condition's own count steps."""
    if rig.substeps is not None:
        return rig
    return rig.with_(substeps=int(step_counts(rig, conditions).max()))


def _step_counts(rig: Rig, cond: dict, p: RigConditions, excitation, start: dict, lin, K_b_lin) -> np.ndarray:
    """Each condition's stiffest journal state over the run decides its own step (see step_counts);
    ``lin`` is the harmonic balance at the ``start`` conditions."""
    n_batch = p.F.size
    n_each = np.ones(n_batch, dtype=int)
    for f in excitation.frequencies():
        f = np.broadcast_to(f, (n_batch,))
        at = lin if np.all(f == start["frequency_Hz"]) else harmonic_balance(rig, dict(cond, frequency_Hz=f))
        delta_max = 1.5 * np.abs(at.shaft_phasor - at.journal_phasor)
        K_ball = K_b_lin if rig.bearing_law == "linear" else rig.support.bearing.orbit_force(delta_max, p.gap)[1]
        n_each = np.maximum(n_each, stable_substeps(rig, at, K_ball, p.c, 2.0 * np.pi * f, per_condition=True))
    if p.effects is not None and p.effects.film_active:
        # the modified film changes faster over the orbit than the plain pi film: the full-film
        # blend at 80 degC, 2200 N, 30 Hz identifies C 2.0e-3 / 7.9e-4 / 3.8e-4 off its harmonic
        # balance at 4 / 6 / 8 steps (2 for the plain film); three times the plain count keeps
        # it under 1e-3 (twice sufficed only where a stiffer batch-mate raised the count of all)
        n_each *= 3
    return n_each


class _JournalEffects:
    """The journal's component laws with effects (:mod:`physics.rig.effects`), for :func:`simulate`."""

    def __init__(self, rig: Rig, p: RigConditions, fx: RigEffects, lin, omega):
        from physics.rig.harmonic_balance import ball_deflection

        self.rig, self.p, self.omega = rig, p, omega
        self.fx = fx
        s = rig.support
        if s.bearing.rigid:  # no bearing: nothing in series to soften
            self.h, self.series = np.zeros_like(p.F), False
        else:
            ball = np.abs(lin.K_b * (lin.shaft_phasor - lin.journal_phasor))  # what the balls carry at the start
            K_raw = ball / ball_deflection(s.bearing, ball, p.gap)
            self.h = self.fx.series_compliance(p.T_s, K_raw) * np.ones_like(p.F)
            self.series = bool(np.any(self.h != 0.0))
        self.u = None  # Newton warm start of the series compliance (the balls' own deflection)
        self.film_constants = Film.of_rig(rig)  # the film without its effects
        self.uses_clearance = self.fx.mods.uses("clearance")

    def clearance(self, T):
        if not self.uses_clearance:
            return self.p.c
        lub = self.rig.support.lubricant
        return self.fx.mods.clearance(self.p.c, np.clip(T, lub.T_min_C, lub.T_max_C))

    def balls(self, dx, dy, gap):
        if not self.series:
            return ball_force(dx, dy, self.rig.support.bearing, gap)
        from physics.rig.effects import series_ball_force

        bx, by, self.u = series_ball_force(dx, dy, self.h, self.rig.support.bearing, gap, self.u)
        return bx, by

    def mass(self, x2, y2, T, rho, mu):
        s = self.rig.support
        c = self.clearance(T)
        return self.rig.journal_mass + self.fx.added_mass(mu, rho, self.omega, np.hypot(x2, y2) / c,
                                                          s.sfd.R, s.sfd.L, c)

    def motion(self, x2, y2, u2, v2, rho, mu, c):
        from physics.rig.effects import FilmMotion

        s = self.rig.support
        return FilmMotion(x2, y2, u2, v2, mu, rho, s.sfd.R, s.sfd.L, c, self.rig.n_theta)

    def film(self, fx, fy, x2, y2, u2, v2, rho, mu, c):
        if not self.fx.film_active:
            return fx, fy
        return self.fx.film_force((fx, fy), self.motion(x2, y2, u2, v2, rho, mu, c))

    def damping(self, y, rho, mu, extra_mass=0.0):
        """D / m_j of the exponential integrator at the step start: film (with its effects) and parallel damper
        (``extra_mass``: the shaft's, where it moves with the journal)."""
        c = self.clearance(y[8])
        D = film_damping_matrix(y[2], y[3], y[6], y[7], mu, c, self.film_constants)
        if self.fx.film_active:
            D = self.fx.film_damping(D, self.motion(y[2], y[3], y[6], y[7], rho, mu, c))
        D = D + self.p.C_x[:, None, None] * np.eye(2)
        m_t = self.mass(y[2], y[3], y[8], rho, mu) + extra_mass
        return D / np.asarray(m_t)[..., None, None] if np.ndim(m_t) else D / m_t
