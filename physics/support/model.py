"""The coupled flexible support: SFD and squirrel cage in parallel, in series with the bearing.

Force-controlled network of seed Sec. 2.4 as fixed in ``reference/support-model.md``:

- the bearing carries F: delta_b solves F_b(delta_b) = F (tabulated orbit-mean curve);
- the parallel branch carries F: e = F / K_par(e, T_f), K_par = K_sc + K_sfd, solved by the
  relaxed fixed point of seed Eq. 17 on K_sfd and the film temperature T_f (thermal balance
  T_f = T_s + C_sfd (omega e)^2 / (rho(T_f) c_p Q)), to a relative change of ``tol``;
- the assembly's dynamic stiffness Z_s = K_b Z_p / (K_b + Z_p), Z_p = K_par + i omega C_sfd,
  gives K = Re Z_s and C = Im Z_s / omega, what the rig's impedance identification sees.

Every input broadcasts against the batch of operating points: a study can sample the clearance,
the cage stiffness, the bearing gap, the rig mass or the oil flow per point.
"""
from __future__ import annotations

from dataclasses import dataclass, field, fields, replace

import numpy as np
import pandas as pd

from physics.support import sfd as sfd_module
from physics.support.bearing import FourPointContactBearing
from physics.support.cage import SquirrelCage
from physics.effects.base import FilmState
from physics.effects.modifiers import ComponentModifiers
from physics.support.lubricant import KELVIN, Lubricant
from physics.support.sfd import SqueezeFilmDamper
from physics.numerics.space import ParameterSpace
from physics.numerics.checks import require_finite, require_in_range, require_positive

# points columns: name -> (SupportModel attribute it overrides, unit)
POINT_COLUMNS = ("temperature_C", "force_N", "frequency_Hz")
PARAMETER_COLUMNS = {
    "clearance_m": "m",
    "cage_stiffness_N_per_m": "N/m",
    "bearing_gap_m": "m",
    "mass_kg": "kg",
    "oil_flow_m3_per_s": "m^3/s",
}
# the six sampled inputs and their reference ranges (issue 4, DESIGN.md)
DEFAULT_RANGES = {
    "temperature_C": (30.0, 100.0),
    "force_N": (500.0, 3200.0),
    "frequency_Hz": (20.0, 320.0),
    "clearance_m": (0.85 * 0.15e-3, 1.15 * 0.15e-3),
    "cage_stiffness_N_per_m": (0.8 * 2.27e7, 1.2 * 2.27e7),
    "bearing_gap_m": (0.0, 12e-6),
}
# validity of the inputs: the bearing table reaches far beyond 1e5 N; above a few kHz the
# squeeze-film Reynolds number of this damper exceeds 10 and the inertia-free film is wrong
MAX_FORCE_N = 1e5
MAX_FREQUENCY_HZ = 5000.0
UNITS = {"temperature_C": "degC", "force_N": "N", "frequency_Hz": "Hz", **PARAMETER_COLUMNS}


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


@dataclass(frozen=True)
class SupportModel:
    """The coupled support and its rig, with the reference configuration as defaults.

    Attributes
    ----------
    lubricant, sfd, bearing, cage
        Component parameters (see their modules).
    mass : float
        Effective moving mass of the rig [kg], for the natural frequency and the rig's K.
    oil_flow : float
        Oil flow through the damper [m^3/s] (0.5 L/min).
    relaxation : float
        Relaxation factor of seed Eq. 17, in (0, 1].
    tol : float
        Relative convergence tolerance on the parallel stiffness and the film temperature (K).
    max_iter : int
        Iterations before :class:`ConvergenceError` is raised.
    solver : {"newton", "relaxation"}
        Newton on (e, T_f) (default), or the seed's relaxed fixed point (Eq. 17) with the
        factor ``relaxation``; see :meth:`_solve_parallel`.
    effects : tuple of (effect, {parameter: value or array}) pairs
        Effects the baseline leaves out (:mod:`physics.effects.base`), acting inside the components;
        parameter values broadcast against the points. Empty (default): the baseline, unchanged.
    """

    lubricant: Lubricant = field(default_factory=Lubricant.iso_vg32)
    sfd: SqueezeFilmDamper = field(default_factory=SqueezeFilmDamper)
    bearing: FourPointContactBearing = field(default_factory=FourPointContactBearing)
    cage: SquirrelCage = field(default_factory=SquirrelCage)
    mass: float = 311.6
    oil_flow: float = 0.5e-3 / 60.0
    relaxation: float = 0.5
    tol: float = 1e-9
    max_iter: int = 500
    solver: str = "newton"
    effects: tuple = ()

    name = "support"
    input_names = POINT_COLUMNS
    output_names = (
        "stiffness_N_per_m",
        "damping_Ns_per_m",
        "bearing_secant_N_per_m",
        "bearing_tangent_N_per_m",
        "bearing_deflection_m",
        "sfd_stiffness_N_per_m",
        "sfd_damping_Ns_per_m",
        "sfd_orbit_m",
        "eccentricity_ratio",
        "film_temperature_C",
        "parallel_stiffness_N_per_m",
        "series_stiffness_N_per_m",
        "bearing_share",
        "natural_frequency_Hz",
        "iterations",
    )

    def __post_init__(self) -> None:
        require_in_range("relaxation", self.relaxation, 0.0, 1.0, low_open=True)
        require_positive("tol", self.tol)
        require_positive("mass", self.mass, "kg")
        require_positive("oil_flow", self.oil_flow, "m^3/s")
        if self.solver not in ("newton", "relaxation"):
            raise ValueError(f"solver = {self.solver!r}; choose 'newton' or 'relaxation'")

    @classmethod
    def reference(cls) -> "SupportModel":
        """The configuration of ``reference/support-model.md``."""
        return cls()

    def with_(self, **changes) -> "SupportModel":
        """A copy with some fields replaced (dataclasses.replace)."""
        return replace(self, **changes)

    def config(self) -> dict:
        """Plain-data description of the configuration (for dataset and surrogate metadata)."""
        from dataclasses import asdict

        return {"model": self.name, **asdict(self)}

    def default_space(self):
        """The :class:`~uq.space.ParameterSpace` of the six sampled inputs over their reference ranges."""
        return ParameterSpace.uniform(DEFAULT_RANGES, units={k: UNITS[k] for k in DEFAULT_RANGES})

    # -- evaluation -------------------------------------------------------------------------
    def evaluate(self, points: pd.DataFrame | np.ndarray) -> pd.DataFrame:
        """Evaluate a batch of operating points.

        Parameters
        ----------
        points : DataFrame or ndarray (n, 3)
            Columns ``temperature_C``, ``force_N``, ``frequency_Hz`` and optionally any of
            ``clearance_m``, ``cage_stiffness_N_per_m``, ``bearing_gap_m``, ``mass_kg``,
            ``oil_flow_m3_per_s``; an array holds the first three (or the six of
            :data:`DEFAULT_RANGES`) in that order. Other columns are refused.

        Returns
        -------
        DataFrame
            One row per point, the columns of ``support-reference.csv`` and the extra
            outputs of :class:`SupportState`; the index of ``points`` is kept.
        """
        frame = _as_frame(points)
        kwargs = {name: frame[name].to_numpy(dtype=float) for name in frame.columns}
        state = self.solve(**kwargs)
        out = state.to_frame()[list(self.output_names)]
        out.index = frame.index
        return out

    def __call__(self, X: np.ndarray) -> np.ndarray:
        """SALib-style callable: X (n, 3 or 6) -> (stiffness, damping) of shape (n, 2)."""
        out = self.evaluate(np.asarray(X, dtype=float))
        return out[["stiffness_N_per_m", "damping_Ns_per_m"]].to_numpy()

    def solve(
        self,
        temperature_C: np.ndarray | float,
        force_N: np.ndarray | float,
        frequency_Hz: np.ndarray | float,
        clearance_m: np.ndarray | float | None = None,
        cage_stiffness_N_per_m: np.ndarray | float | None = None,
        bearing_gap_m: np.ndarray | float | None = None,
        mass_kg: np.ndarray | float | None = None,
        oil_flow_m3_per_s: np.ndarray | float | None = None,
    ) -> SupportState:
        """Solve the network at broadcast operating points; see the module docstring.

        Raises
        ------
        ValueError
            Non-finite input, non-positive force or frequency, a temperature outside the
            lubricant's range, or a converged eccentricity ratio of 0.95 or more.
        ConvergenceError
            Some point did not converge within ``max_iter`` iterations.
        """
        lub = self.lubricant
        T_s = require_in_range("temperature_C", temperature_C, lub.T_min_C, lub.T_max_C, unit="degC")
        F = require_in_range("force_N", force_N, 0.0, MAX_FORCE_N, low_open=True, unit="N")
        f = require_in_range("frequency_Hz", frequency_Hz, 0.0, MAX_FREQUENCY_HZ, low_open=True, unit="Hz")
        c = require_positive("clearance_m", self.sfd.c if clearance_m is None else clearance_m, "m")
        K_sc = require_positive(
            "cage_stiffness_N_per_m", self.cage.K_sc if cage_stiffness_N_per_m is None else cage_stiffness_N_per_m
        )
        m = require_positive("mass_kg", self.mass if mass_kg is None else mass_kg, "kg")
        Q = require_positive("oil_flow_m3_per_s", self.oil_flow if oil_flow_m3_per_s is None else oil_flow_m3_per_s)
        shape = np.broadcast_shapes(T_s.shape, F.shape, f.shape, c.shape, K_sc.shape, m.shape, Q.shape,
                                    np.shape(bearing_gap_m) if bearing_gap_m is not None else ())
        T_s, F, f, c, K_sc, m, Q = (np.broadcast_to(a, shape).ravel() for a in (T_s, F, f, c, K_sc, m, Q))
        omega = 2.0 * np.pi * f
        mods = ComponentModifiers.from_spec(self.effects, shape).without_neutral() if self.effects else None
        if mods is not None and not mods.effects:
            mods = None  # only neutral effects: the baseline, on the baseline's path
        if mods is not None:  # cage and parallel elements act before the parallel solve
            K_x, C_x = mods.parallel(T_s, omega)
            K_sc = mods.cage_stiffness(K_sc, T_s) + K_x

        if bearing_gap_m is None:
            delta_b, tangent = self.bearing.deflection(F)
        else:
            gap = np.broadcast_to(np.asarray(bearing_gap_m, dtype=float), shape).ravel()
            require_finite(bearing_gap_m=gap)
            delta_b, tangent = self.bearing.deflection(F, gap)
        K_b = F / delta_b
        if mods is not None:
            K_b = mods.bearing_stiffness(K_b, T_s)

        K_sfd, C_sfd, T_f, iterations = self._solve_parallel(T_s, F, omega, c, K_sc, Q, mods)
        K_par = K_sc + K_sfd
        e = F / K_par
        if mods is None:
            eps = e / c
            Z_p = K_par + 1j * omega * C_sfd
        else:
            c_f = mods.clearance(c, T_f)
            eps = e / c_f
            rho = self.lubricant.rho_unchecked(T_f)
            film = FilmState(rho * self.lubricant.nu_unchecked(T_f), rho, omega, eps, self.sfd.R, self.sfd.L, c_f)
            Z_p = K_par - mods.added_mass(film) * omega**2 + 1j * omega * (C_sfd + C_x)
        sfd_module.check_eccentricity(eps.reshape(shape))
        Z_s = K_b * Z_p / (K_b + Z_p)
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
            series_stiffness_N_per_m=1.0 / (1.0 / K_par + 1.0 / K_b),
            bearing_share=delta_b / (delta_b + e),
            natural_frequency_Hz=np.sqrt(K / m) / (2.0 * np.pi),
            iterations=iterations,
        )
        return SupportState(**{k: v.reshape(shape) for k, v in values.items()})

    def _parallel_residuals(self, e, T, T_s, F, omega, c, K_sc, Q, mods=None):
        """Residuals of the parallel branch at orbit e [m] and film temperature T [degC].

        Returns (R_force [N], R_temperature [K], K_sfd, C_sfd):
        R_force = e (K_sc + K_sfd) - F and R_temperature = T - T_s - C_sfd (omega e)^2 / (rho c_p Q).
        """
        lub, geo = self.lubricant, self.sfd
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

    def _solve_parallel(
        self, T_s: np.ndarray, F: np.ndarray, omega: np.ndarray, c: np.ndarray, K_sc: np.ndarray, Q: np.ndarray,
        mods: ComponentModifiers | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Solve the parallel branch for (e, T_f); only unconverged points are iterated.

        ``solver="relaxation"``: seed Eq. 17, x <- (1 - r) x + r G(x) on x = (K_sfd, T_f) with the
        fixed factor ``relaxation``. ``solver="newton"`` (default): Newton on the residuals of
        :meth:`_parallel_residuals` with a forward-difference Jacobian, the orbit kept inside
        (0, 0.999 c) and the step halved while the scaled residual grows. Both stop when the
        relative change of the parallel stiffness and of the absolute film temperature is below
        ``tol``; they agree to that tolerance. The fixed factor 0.5 stops contracting where
        K_sfd(e) is steep (eccentricity above about 0.8), which Newton does not mind.
        """
        step = self._relaxation_step if self.solver == "relaxation" else self._newton_step
        tol = self.tol
        n = T_s.size
        e = np.minimum(F / K_sc, 0.5 * c)
        T = T_s.copy()
        K_sfd = np.zeros(n)
        C_sfd = np.zeros(n)
        iterations = np.zeros(n, dtype=np.int64)
        # residuals at the current iterate, known after a Newton step's line search (NaN: not yet)
        residuals = np.full((2, n), np.nan)
        active = np.arange(n)
        for it in range(1, self.max_iter + 1):
            args = tuple(a[active] for a in (T_s, F, omega, c, K_sc, Q))
            args += (None if mods is None else mods.take(active),)
            e_old, T_old, K_old = e[active], T[active], K_sfd[active]
            known = None if it == 1 else residuals[:, active]
            e_new, T_new, K_new, C_new, R_new = step(e_old, T_old, K_old, known, *args)
            if R_new is not None:
                residuals[:, active] = R_new
            Kc = args[4]
            done = (np.abs(K_new - K_old) <= tol * (Kc + K_new)) & (np.abs(e_new - e_old) <= tol * e_new) & (
                np.abs(T_new - T_old) <= tol * (T_new + KELVIN)
            )
            e[active], T[active], K_sfd[active], C_sfd[active] = e_new, T_new, K_new, C_new
            iterations[active[done]] = it
            active = active[~done]
            if active.size == 0:
                break
        if active.size:
            first = int(active[0])
            raise ConvergenceError(
                f"the support network did not converge to {tol:g} in {self.max_iter} iterations "
                f"(solver {self.solver!r}) at {active.size} points, first at point {first} "
                f"(temperature_C={T_s[first]:g}, force_N={F[first]:g}, frequency_Hz={omega[first] / (2 * np.pi):g})"
            )
        lub = self.lubricant
        require_in_range("film_temperature_C", T, lub.T_min_C, lub.T_max_C, unit="degC")
        if self.solver == "relaxation":  # the relaxed K_sfd lags the state: make it consistent
            _, _, K_sfd, C_sfd = self._parallel_residuals(e, T, T_s, F, omega, c, K_sc, Q, mods)
        return K_sfd, C_sfd, T, iterations

    def _relaxation_step(self, e, T, K_sfd, known, T_s, F, omega, c, K_sc, Q, mods=None):
        """One step of seed Eq. 17 on (K_sfd, T_f); the orbit follows as e = F / K_par."""
        r = self.relaxation
        e_k = F / (K_sc + K_sfd)
        e_eval = np.minimum(e_k, 0.999 * c)
        _, R_T, K_new, C_new = self._parallel_residuals(e_eval, T, T_s, F, omega, c, K_sc, Q, mods)
        K_next = K_sfd + r * (K_new - K_sfd)
        T_next = T - r * R_T
        return F / (K_sc + K_next), T_next, K_next, C_new, None

    def _newton_step(self, e, T, K_sfd, known, T_s, F, omega, c, K_sc, Q, mods=None):
        """One damped Newton step on (e, T_f) with a forward-difference Jacobian.

        ``known`` holds the residuals at (e, T) from the previous step's line search (or None).
        Returns the new state, its K_sfd and C_sfd and its residuals. The step is halved, point
        by point, while the scaled residual grows; only those points are evaluated again.
        """
        args = (T_s, F, omega, c, K_sc, Q, mods)
        if known is None or np.isnan(known).any():
            R1, R2, K_sfd, _ = self._parallel_residuals(e, T, *args)
        else:
            R1, R2 = known  # and K_sfd is the previous step's, at (e, T)
        he = 1e-7 * e
        R1e, R2e, _, _ = self._parallel_residuals(e + he, T, *args)
        a, d = (R1e - R1) / he, (R2e - R2) / he
        if mods is None:
            # the film coefficients are proportional to mu(T), the heating to nu(T): the
            # temperature column of the Jacobian in closed form (Walther slopes)
            lub = self.lubricant
            d_ln_nu, d_ln_rho = lub.log_slopes(np.clip(T, lub.T_min_C, lub.T_max_C))
            b = e * K_sfd * (d_ln_nu + d_ln_rho)
            g = 1.0 - (T - T_s - R2) * d_ln_nu
        else:  # effects may bring other temperature dependences: a difference quotient
            hT = 1e-7 * (T + KELVIN)
            R1T, R2T, _, _ = self._parallel_residuals(e, T + hT, *args)
            b, g = (R1T - R1) / hT, (R2T - R2) / hT
        det = a * g - b * d
        de = -(g * R1 - b * R2) / det
        dT = -(a * R2 - d * R1) / det
        # keep the orbit inside the clearance: at most halfway to either wall per step
        lo, hi = -0.5 * e, 0.5 * (0.999 * c - e)
        scale = np.ones_like(e)
        np.divide(lo, de, out=scale, where=de < lo)
        np.divide(hi, de, out=scale, where=de > hi)
        size0 = np.abs(R1) / F + np.abs(R2) / (T + KELVIN)
        e1, T1 = e + scale * de, T + scale * dT
        R1n, R2n, K1, C1 = self._parallel_residuals(e1, T1, *args)
        worse = np.flatnonzero(np.abs(R1n) / F + np.abs(R2n) / (T1 + KELVIN) > size0)
        for _ in range(8):
            if worse.size == 0:
                break
            scale[worse] *= 0.5
            e1[worse] = e[worse] + scale[worse] * de[worse]
            T1[worse] = T[worse] + scale[worse] * dT[worse]
            sub = tuple(x[worse] for x in args[:6]) + (None if mods is None else mods.take(worse),)
            r1, r2, k1, c1 = self._parallel_residuals(e1[worse], T1[worse], *sub)
            R1n[worse], R2n[worse], K1[worse], C1[worse] = r1, r2, k1, c1
            worse = worse[np.abs(r1) / sub[1] + np.abs(r2) / (T1[worse] + KELVIN) > size0[worse]]
        return e1, T1, K1, C1, np.array([R1n, R2n])


def _as_frame(points: pd.DataFrame | np.ndarray) -> pd.DataFrame:
    """Validate the columns of ``points`` (DataFrame or (n, 3|6) array) and return a DataFrame."""
    if isinstance(points, pd.DataFrame):
        frame = points
    else:
        array = np.asarray(points, dtype=float)
        if array.ndim == 1:
            array = array[None, :]
        six = list(DEFAULT_RANGES)
        if array.ndim != 2 or array.shape[1] not in (3, 6):
            raise ValueError(
                f"points array must have shape (n, 3) {list(POINT_COLUMNS)} or (n, 6) {six}, got {array.shape}"
            )
        frame = pd.DataFrame(array, columns=six[: array.shape[1]])
    missing = [c for c in POINT_COLUMNS if c not in frame.columns]
    if missing:
        raise ValueError(f"points lack the required columns {missing}; they have {list(frame.columns)}")
    unknown = [c for c in frame.columns if c not in POINT_COLUMNS and c not in PARAMETER_COLUMNS]
    if unknown:
        raise ValueError(
            f"points have unknown columns {unknown}; allowed: {list(POINT_COLUMNS) + list(PARAMETER_COLUMNS)}"
        )
    if len(frame) == 0:
        raise ValueError("points is empty: give at least one operating point")
    for column in frame.columns:
        if not pd.api.types.is_numeric_dtype(frame[column]):
            raise ValueError(f"column {column!r} is not numeric (dtype {frame[column].dtype})")
    return frame
