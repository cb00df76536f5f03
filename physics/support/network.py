"""The branch solver of the coupled support: the force-controlled network at a batch of points.

Force-controlled network of [Flexible supports, Sec. 2.4] as fixed in ``docs/support-model.md``:

- the bearing carries F: delta_b solves F_b(delta_b) = F (tabulated orbit-mean curve);
- the parallel branch carries F: e = F / K_par(e, T_f), K_par = K_sc + K_sfd, solved by Newton
  on (e, T_f) or by the relaxed fixed point of [Flexible supports, Eq. 17] on K_sfd and the film
  temperature T_f (thermal balance T_f = T_s + C_sfd (omega e)^2 / (rho(T_f) c_p Q)), to a
  relative change of ``tol``;
- the assembly's dynamic stiffness Z_s = K_b Z_p / (K_b + Z_p), Z_p = K_par + i omega C_sfd,
  gives K = Re Z_s and C = Im Z_s / omega, what the rig's impedance identification sees.

:func:`solve` takes arrays (broadcast against each other) and returns a :class:`SupportState`;
users evaluate a DataFrame of points with :meth:`physics.support.model.SupportModel.evaluate`,
which calls it. The configuration (components, rig mass, oil flow, solver settings, effects) is
the ``model`` argument, a :class:`~physics.support.model.SupportModel`.
"""
from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
import pandas as pd

from physics.effects.base import FilmState
from physics.effects.modifiers import ComponentModifiers
from physics.numerics.checks import require_in_range
from physics.support import sfd as sfd_module
from physics.support.lubricant import KELVIN
from physics.support.ranges import require_point

RIGID_N_PER_M = 1e30  # the stiffness a rigid series element (no bearing) hands to the effects' bearing hook


class ConvergenceError(RuntimeError):
    """The network iteration did not converge at some operating points."""


@dataclass(frozen=True)
class SupportState:
    """Converged state of the network at a batch of operating points (all arrays, batch shape).

    Units: stiffness N/m, damping N s/m, lengths m, temperatures degC, frequency Hz.
    """

    temperature_C: np.ndarray
    force_N: np.ndarray
    frequency_Hz: np.ndarray
    stiffness_N_per_m: np.ndarray
    damping_Ns_per_m: np.ndarray
    bearing_secant_N_per_m: np.ndarray
    bearing_tangent_N_per_m: np.ndarray
    bearing_deflection_m: np.ndarray
    sfd_stiffness_N_per_m: np.ndarray
    sfd_damping_Ns_per_m: np.ndarray
    sfd_orbit_m: np.ndarray
    eccentricity_ratio: np.ndarray
    film_temperature_C: np.ndarray
    parallel_stiffness_N_per_m: np.ndarray
    series_stiffness_N_per_m: np.ndarray
    bearing_share: np.ndarray
    natural_frequency_Hz: np.ndarray
    iterations: np.ndarray

    def to_frame(self) -> pd.DataFrame:
        """One row per point, one column per field (``support-reference.csv`` names first)."""
        return pd.DataFrame({f.name: np.ravel(getattr(self, f.name)) for f in fields(self)})


def solve(
    model,
    temperature_C: np.ndarray | float,
    force_N: np.ndarray | float,
    frequency_Hz: np.ndarray | float,
    clearance_m: np.ndarray | float | None = None,
    cage_stiffness_N_per_m: np.ndarray | float | None = None,
    bearing_gap_m: np.ndarray | float | None = None,
    mass_kg: np.ndarray | float | None = None,
    oil_flow_m3_per_s: np.ndarray | float | None = None,
) -> SupportState:
    """Solve the network of ``model`` at broadcast operating points; see the module docstring.

    Parameters
    ----------
    model : SupportModel
        The configuration: components, rig mass, oil flow, solver settings and effects.
    temperature_C, force_N, frequency_Hz : array_like
        Oil supply temperature [degC], force amplitude [N] > 0, excitation frequency [Hz] > 0.
    clearance_m, cage_stiffness_N_per_m, bearing_gap_m, mass_kg, oil_flow_m3_per_s : array_like, optional
        Per-point values of the model's SFD clearance [m], cage stiffness [N/m], bearing gap [m],
        rig mass [kg] and oil flow [m^3/s]; None takes the model's.

    Returns
    -------
    SupportState
        Arrays of the broadcast shape of the inputs.

    Raises
    ------
    ValueError
        Non-finite input, non-positive force or frequency, a temperature outside the
        lubricant's range, or a converged eccentricity ratio of 0.95 or more.
    ConvergenceError
        Some point did not converge within ``model.max_iter`` iterations.
    """
    lub = model.lubricant
    # every input against the support's one table of ranges (physics.support.ranges)
    T_s = require_point("temperature_C", temperature_C, lub)
    F = require_point("force_N", force_N)
    f = require_point("frequency_Hz", frequency_Hz)
    c = require_point("clearance_m", model.sfd.c if clearance_m is None else clearance_m)
    K_sc = require_point("cage_stiffness_N_per_m", model.cage.K_sc if cage_stiffness_N_per_m is None
                         else cage_stiffness_N_per_m)
    m = require_point("mass_kg", model.mass if mass_kg is None else mass_kg)
    Q = require_point("oil_flow_m3_per_s", model.oil_flow if oil_flow_m3_per_s is None else oil_flow_m3_per_s)
    shape = np.broadcast_shapes(T_s.shape, F.shape, f.shape, c.shape, K_sc.shape, m.shape, Q.shape,
                                np.shape(bearing_gap_m) if bearing_gap_m is not None else ())
    T_s, F, f, c, K_sc, m, Q = (np.broadcast_to(a, shape).ravel() for a in (T_s, F, f, c, K_sc, m, Q))
    omega = 2.0 * np.pi * f
    mods = ComponentModifiers.from_spec(model.effects, shape).without_neutral() if model.effects else None
    if mods is not None and not mods.effects:
        mods = None  # only neutral effects: the baseline, on the baseline's path
    if mods is not None:  # cage and parallel elements act before the parallel solve
        K_x, C_x = mods.parallel(T_s, omega)
        K_sc = mods.cage_stiffness(K_sc, T_s) + K_x

    rigid = model.bearing.rigid  # no bearing: the series element is rigid
    if bearing_gap_m is None:
        delta_b, tangent = model.bearing.deflection(F)
    else:
        gap = np.broadcast_to(require_point("bearing_gap_m", bearing_gap_m), shape).ravel()
        delta_b, tangent = model.bearing.deflection(F, gap)
    K_b = np.full_like(F, RIGID_N_PER_M) if rigid else F / delta_b
    if mods is not None:
        K_b = mods.bearing_stiffness(K_b, T_s)
    # an effect may put a compliance in series with the rigid element (K_b / (1 + K_b h) -> 1 / h)
    rigid = rigid and bool(np.all(K_b >= (1.0 - 1e-12) * RIGID_N_PER_M))

    K_sfd, C_sfd, T_f, iterations = _solve_parallel(model, NetworkInputs(T_s, F, omega, c, K_sc, Q, mods))
    K_par = K_sc + K_sfd
    e = F / K_par
    if mods is None:
        eps = e / c
        Z_p = K_par + 1j * omega * C_sfd
    else:
        c_f = mods.clearance(c, T_f)
        eps = e / c_f
        rho = lub.rho_unchecked(T_f)
        film = FilmState(rho * lub.nu_unchecked(T_f), rho, omega, eps, model.sfd.R, model.sfd.L, c_f)
        Z_p = K_par - mods.added_mass(film) * omega**2 + 1j * omega * (C_sfd + C_x)
    sfd_module.check_eccentricity(eps.reshape(shape))
    Z_s = Z_p if rigid else K_b * Z_p / (K_b + Z_p)
    K = Z_s.real
    C = Z_s.imag / omega
    values = dict(
        temperature_C=T_s,
        force_N=F,
        frequency_Hz=f,
        stiffness_N_per_m=K,
        damping_Ns_per_m=C,
        bearing_secant_N_per_m=K_b,
        bearing_tangent_N_per_m=tangent,
        bearing_deflection_m=delta_b,
        sfd_stiffness_N_per_m=K_sfd,
        sfd_damping_Ns_per_m=C_sfd,
        sfd_orbit_m=e,
        eccentricity_ratio=eps,
        film_temperature_C=T_f,
        parallel_stiffness_N_per_m=K_par,
        series_stiffness_N_per_m=K_par if rigid else 1.0 / (1.0 / K_par + 1.0 / K_b),
        bearing_share=delta_b / (delta_b + e),
        natural_frequency_Hz=np.sqrt(K / m) / (2.0 * np.pi),
        iterations=iterations,
    )
    return SupportState(**{k: v.reshape(shape) for k, v in values.items()})


@dataclass(frozen=True)
class NetworkInputs:
    """The per-point inputs of the parallel branch, arrays (n,), and the effects acting on them.

    Attributes
    ----------
    T_s : supply temperature [degC]
    F : force amplitude [N]
    omega : excitation angular frequency [rad/s]
    c : radial clearance [m]
    K_sc : cage stiffness (with the parallel element's) [N/m]
    Q : oil flow [m^3/s]
    mods : ComponentModifiers or None
        The effects, per point; None for the baseline.
    """

    T_s: np.ndarray
    F: np.ndarray
    omega: np.ndarray
    c: np.ndarray
    K_sc: np.ndarray
    Q: np.ndarray
    mods: ComponentModifiers | None = None

    def take(self, index: np.ndarray) -> NetworkInputs:
        """The inputs at the points ``index`` (integer array): the working set of the solver."""
        return NetworkInputs(self.T_s[index], self.F[index], self.omega[index], self.c[index], self.K_sc[index],
                             self.Q[index], None if self.mods is None else self.mods.take(index))


def _parallel_residuals(model, e, T, inputs: NetworkInputs):
    """Residuals of the parallel branch at orbit e [m] and film temperature T [degC].

    Returns (R_force [N], R_temperature [K], K_sfd, C_sfd):
    R_force = e (K_sc + K_sfd) - F and R_temperature = T - T_s - C_sfd (omega e)^2 / (rho c_p Q).
    """
    lub, geo = model.lubricant, model.sfd
    T_s, F, omega, c, K_sc, Q, mods = (inputs.T_s, inputs.F, inputs.omega, inputs.c, inputs.K_sc, inputs.Q,
                                       inputs.mods)
    # iterates may overshoot; only the converged state is checked (by the caller)
    T_eval = np.clip(T, lub.T_min_C, lub.T_max_C)
    rho = lub.rho_unchecked(T_eval)
    mu = rho * lub.nu_unchecked(T_eval)
    if mods is not None:  # effects on the clearance and the film coefficients
        c = mods.clearance(c, T_eval)
    K_sfd, C_sfd = sfd_module.coefficients(mu, omega, e / c, geo.R, geo.L, c, geo.flavour)
    if mods is not None:
        K_sfd, C_sfd = mods.film(K_sfd, C_sfd, FilmState(mu, rho, omega, e / c, geo.R, geo.L, c))
    rise = sfd_module.film_temperature_rise(sfd_module.dissipated_power(C_sfd, omega, e), rho, lub.c_p, Q)
    return e * (K_sc + K_sfd) - F, T - T_s - rise, K_sfd, C_sfd


def _solve_parallel(model, inputs: NetworkInputs) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Solve the parallel branch for (e, T_f); only unconverged points are iterated.

    ``solver="relaxation"``: [Flexible supports, Eq. 17], x <- (1 - r) x + r G(x) on x = (K_sfd, T_f)
    with the fixed factor ``relaxation``. ``solver="newton"`` (default): Newton on the residuals of
    :func:`_parallel_residuals` with the Jacobian in closed form (forward differences with
    effects), the orbit kept inside (0, 0.999 c) and the step halved while the scaled residual
    grows. Both stop when the relative change of the parallel stiffness and of the absolute film
    temperature is below ``tol``; they agree to that tolerance. The fixed factor 0.5 stops contracting where
    K_sfd(e) is steep (eccentricity above about 0.8), which Newton does not mind.
    """
    step = _relaxation_step if model.solver == "relaxation" else _newton_step
    tol = model.tol
    T_s, F, omega = inputs.T_s, inputs.F, inputs.omega
    n = T_s.size
    e = np.minimum(F / inputs.K_sc, 0.5 * inputs.c)
    T = T_s.copy()
    K_sfd = np.zeros(n)
    C_sfd = np.zeros(n)
    iterations = np.zeros(n, dtype=np.int64)
    # the working set holds the unconverged points only: compacted when some converge, so an
    # iteration gathers nothing from the full arrays (the converged points are written out once)
    active = np.arange(n)
    working = inputs
    e_w, T_w, K_w = e, T, K_sfd
    known = None  # residuals at the current iterate, from a Newton step's line search
    for it in range(1, model.max_iter + 1):
        e_new, T_new, K_new, C_new, R_new = step(model, e_w, T_w, K_w, known, working)
        done = (np.abs(K_new - K_w) <= tol * (working.K_sc + K_new)) & (np.abs(e_new - e_w) <= tol * e_new) & (
            np.abs(T_new - T_w) <= tol * (T_new + KELVIN)
        )
        if done.all():
            e[active], T[active], K_sfd[active], C_sfd[active] = e_new, T_new, K_new, C_new
            iterations[active] = it
            active = active[:0]
            break
        if done.any():
            idx = active[done]
            e[idx], T[idx], K_sfd[idx], C_sfd[idx] = e_new[done], T_new[done], K_new[done], C_new[done]
            iterations[idx] = it
            keep = ~done
            active = active[keep]
            working = working.take(np.flatnonzero(keep))
            e_new, T_new, K_new = e_new[keep], T_new[keep], K_new[keep]
            R_new = None if R_new is None else R_new[:, keep]
        e_w, T_w, K_w, known = e_new, T_new, K_new, R_new
    else:
        e[active], T[active], K_sfd[active] = e_w, T_w, K_w
    if active.size:
        first = int(active[0])
        raise ConvergenceError(
            f"the support network did not converge to {tol:g} in {model.max_iter} iterations "
            f"(solver {model.solver!r}) at {active.size} points, first at point {first} "
            f"(temperature_C={T_s[first]:g}, force_N={F[first]:g}, frequency_Hz={omega[first] / (2 * np.pi):g})"
        )
    lub = model.lubricant
    require_in_range("film_temperature_C", T, lub.T_min_C, lub.T_max_C, unit="degC")
    if model.solver == "relaxation":  # the relaxed K_sfd lags the state: make it consistent
        _, _, K_sfd, C_sfd = _parallel_residuals(model, e, T, inputs)
    return K_sfd, C_sfd, T, iterations


def _relaxation_step(model, e, T, K_sfd, known, inputs: NetworkInputs):
    """One step of [Flexible supports, Eq. 17] on (K_sfd, T_f); the orbit follows as e = F / K_par."""
    r = model.relaxation
    F, K_sc = inputs.F, inputs.K_sc
    e_k = F / (K_sc + K_sfd)
    e_eval = np.minimum(e_k, sfd_module.WALL_ECCENTRICITY * inputs.c)
    _, R_T, K_new, C_new = _parallel_residuals(model, e_eval, T, inputs)
    K_next = K_sfd + r * (K_new - K_sfd)
    T_next = T - r * R_T
    return F / (K_sc + K_next), T_next, K_next, C_new, None


def _newton_step(model, e, T, K_sfd, known, inputs: NetworkInputs):
    """One damped Newton step on (e, T_f); the Jacobian in closed form (baseline) or by forward differences (effects).

    ``known`` holds the residuals at (e, T) from the previous step's line search (or None).
    Returns the new state, its K_sfd and C_sfd and its residuals. The step is halved, point
    by point, while the scaled residual grows; only those points are evaluated again.
    """
    T_s, F, c, K_sc = inputs.T_s, inputs.F, inputs.c, inputs.K_sc
    if known is None or np.isnan(known).any():
        R1, R2, K_sfd, _ = _parallel_residuals(model, e, T, inputs)
    else:
        R1, R2 = known  # and K_sfd is the previous step's, at (e, T)
    if inputs.mods is None:
        # the Jacobian in closed form from the state at (e, T), no further evaluation: the film
        # coefficients are mu(T) times a function of eps = e / c (sfd.eccentricity_slopes), the
        # heating rise = C (omega e)^2 / (rho c_p Q) = T - T_s - R2, and mu, nu follow Walther
        lub = model.lubricant
        s_K, s_C = sfd_module.eccentricity_slopes(e / c, model.sfd.flavour)
        rise = T - T_s - R2
        a = K_sc + K_sfd * (1.0 + s_K)  # d(e (K_sc + K_sfd)) / de
        d = -rise * (2.0 + s_C) / e
        d_ln_nu, d_ln_rho = lub.log_slopes(np.clip(T, lub.T_min_C, lub.T_max_C))
        b = e * K_sfd * (d_ln_nu + d_ln_rho)
        g = 1.0 - rise * d_ln_nu
    else:  # effects may bring other dependences: difference quotients
        he = 1e-7 * e
        R1e, R2e, _, _ = _parallel_residuals(model, e + he, T, inputs)
        a, d = (R1e - R1) / he, (R2e - R2) / he
        hT = 1e-7 * (T + KELVIN)
        R1T, R2T, _, _ = _parallel_residuals(model, e, T + hT, inputs)
        b, g = (R1T - R1) / hT, (R2T - R2) / hT
    det = a * g - b * d
    de = -(g * R1 - b * R2) / det
    dT = -(a * R2 - d * R1) / det
    # keep the orbit inside the clearance: at most halfway to either wall per step
    lo, hi = -0.5 * e, 0.5 * (sfd_module.WALL_ECCENTRICITY * c - e)
    scale = np.ones_like(e)
    np.divide(lo, de, out=scale, where=de < lo)
    np.divide(hi, de, out=scale, where=de > hi)
    size0 = np.abs(R1) / F + np.abs(R2) / (T + KELVIN)
    e1, T1 = e + scale * de, T + scale * dT
    R1n, R2n, K1, C1 = _parallel_residuals(model, e1, T1, inputs)
    worse = np.flatnonzero(np.abs(R1n) / F + np.abs(R2n) / (T1 + KELVIN) > size0)
    for _ in range(8):
        if worse.size == 0:
            break
        scale[worse] *= 0.5
        e1[worse] = e[worse] + scale[worse] * de[worse]
        T1[worse] = T[worse] + scale[worse] * dT[worse]
        sub = inputs.take(worse)
        r1, r2, k1, c1 = _parallel_residuals(model, e1[worse], T1[worse], sub)
        R1n[worse], R2n[worse], K1[worse], C1[worse] = r1, r2, k1, c1
        worse = worse[np.abs(r1) / sub.F + np.abs(r2) / (T1[worse] + KELVIN) > size0[worse]]
    return e1, T1, K1, C1, np.array([R1n, R2n])


__all__ = ["ConvergenceError", "NetworkInputs", "SupportState", "solve"]
