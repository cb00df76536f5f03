"""Lubricant properties: Walther / ASTM D341 viscosity, linear density.

    log10(log10(nu + 0.7)) = A - B * log10(T),   nu in cSt, T in K

A and B are fitted from two kinematic-viscosity points (ASTM D341's two-point
construction), or by least squares in the Walther coordinates through a table of more points
(:meth:`Lubricant.from_points`). ASTM D341 states the equation above 2 cSt: a lighter oil (ISO VG 2
at 100 degC, about 1 cSt) is fitted all the same, with a :class:`ViscosityRangeWarning`.
The defaults are the reference oil of ``reference.toml``, ISO VG32 (32.0 cSt
at 40 degC, 5.4 cSt at 100 degC), the test oil of [Flexible supports] as fixed in
``docs/support-model.md``.

The reference oil gives back its two defining points (cSt) and its dynamic viscosity at 40 degC:

>>> oil = Lubricant()
>>> [round(float(nu) * 1e6, 3) for nu in oil.kinematic_viscosity([40.0, 100.0])]
[32.0, 5.4]
>>> f"{float(oil.dynamic_viscosity(40.0)):.4g} Pa s"
'0.02739 Pa s'
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from physics.numerics.checks import InputError, require_finite, require_in_range
from physics.support.ranges import ASTM_D341_MIN_CST, check_value
from physics.support.reference import LUBRICANT

KELVIN = 273.15
WALTHER_OFFSET_CST = 0.7


class ViscosityRangeWarning(UserWarning):
    """A viscosity point lies below ASTM D341's 2 cSt: the Walther fit is used outside its stated range."""


def walther_constants(T1_C: float, nu1_cSt: float, T2_C: float, nu2_cSt: float) -> tuple[float, float]:
    """Walther constants (A, B) through two (temperature [degC], kinematic viscosity [cSt]) points.

    The temperatures must differ and the oil thin as it warms; a viscosity at or below 2 cSt (ASTM
    D341's stated range) gives a :class:`ViscosityRangeWarning`, not a refusal.
    """
    return walther_fit(((T1_C, nu1_cSt), (T2_C, nu2_cSt)))


def walther_fit(points) -> tuple[float, float]:
    """Walther constants (A, B) through (temperature [degC], viscosity [cSt]) points: exact through two,
    least squares in (log10 T_K, log10 log10(nu + 0.7)) through more; the viscosity must fall as T rises."""
    rows = [list(p) if isinstance(p, (list, tuple, np.ndarray)) else [p] for p in points]
    odd = [k for k, row in enumerate(rows) if len(row) != 2]
    if odd:
        raise InputError(f"lubricant.viscosity_points[{odd[0]}] = {rows[odd[0]]}: each point is one "
                         "[temperature_C, viscosity_cSt] pair")
    table = np.asarray(rows, dtype=float)
    if table.ndim != 2 or table.shape[0] < 2:
        raise InputError("lubricant.viscosity_points: give at least two [temperature_C, viscosity_cSt] pairs")
    require_finite(viscosity_points=table)
    T, nu = table[:, 0], table[:, 1]
    check_value("lubricant.viscosity_T_C", T, where="lubricant.viscosity_points: ")
    check_value("lubricant.viscosity_cSt", nu, where="lubricant.viscosity_points: ")
    if np.unique(T).size != T.size:
        raise InputError(f"the temperatures of the viscosity points must differ, got {T.tolist()} degC")
    order = np.argsort(T)
    if np.any(np.diff(nu[order]) >= 0):
        raise InputError(f"lubricant.viscosity_points: the viscosity must fall as the temperature rises, got "
                         f"{table[order].tolist()} ([degC, cSt]); are the pairs written [temperature, viscosity]?")
    if np.any(nu <= ASTM_D341_MIN_CST):
        warnings.warn(f"lubricant.viscosity_points: {nu.min():g} cSt is below ASTM D341's stated range "
                      f"(> {ASTM_D341_MIN_CST:g} cSt); the Walther fit is used beyond it", ViscosityRangeWarning,
                      stacklevel=3)
    x = np.log10(T + KELVIN)
    y = np.log10(np.log10(nu + WALTHER_OFFSET_CST))
    if T.size == 2:  # ASTM D341's two-point construction
        B = (y[0] - y[1]) / (x[1] - x[0])
        return float(y[0] + B * x[0]), float(B)
    slope, intercept = np.polyfit(x, y, 1)
    return float(intercept), float(-slope)


_REFERENCE_A, _REFERENCE_B = walther_constants(*LUBRICANT["viscosity_points"][0], *LUBRICANT["viscosity_points"][1])


@dataclass(frozen=True)
class Lubricant:
    """A mineral oil described by the Walther equation and a linear density law.

    Attributes
    ----------
    A, B : float
        Walther constants (nu in cSt, T in K).
    rho_ref : float
        Density at ``T_rho_ref_C`` [kg/m^3].
    T_rho_ref_C : float
        Reference temperature of the density law [degC].
    alpha_rho : float
        Relative density change per kelvin [1/K]: rho = rho_ref (1 - alpha_rho (T - T_ref)).
    c_p : float
        Specific heat [J/(kg K)].
    T_min_C, T_max_C : float
        Validity range of the fit [degC]; outside it every function raises.
        ASTM D341 holds for viscosities above about 2 cSt; the defaults stay well inside.
    """

    A: float = _REFERENCE_A
    B: float = _REFERENCE_B
    rho_ref: float = LUBRICANT["rho_ref"]
    T_rho_ref_C: float = LUBRICANT["T_rho_ref_C"]
    alpha_rho: float = LUBRICANT["alpha_rho"]
    c_p: float = LUBRICANT["c_p"]
    T_min_C: float = LUBRICANT["T_min_C"]
    T_max_C: float = LUBRICANT["T_max_C"]

    @classmethod
    def from_two_points(
        cls,
        T1_C: float,
        nu1_cSt: float,
        T2_C: float,
        nu2_cSt: float,
        *,
        rho_ref: float = LUBRICANT["rho_ref"],
        T_rho_ref_C: float = LUBRICANT["T_rho_ref_C"],
        alpha_rho: float = LUBRICANT["alpha_rho"],
        c_p: float = LUBRICANT["c_p"],
        T_min_C: float = LUBRICANT["T_min_C"],
        T_max_C: float = LUBRICANT["T_max_C"],
    ) -> Lubricant:
        """Fit the Walther constants through two (temperature, kinematic viscosity) points.

        Parameters
        ----------
        T1_C, T2_C : float
            Temperatures [degC], distinct.
        nu1_cSt, nu2_cSt : float
            Kinematic viscosities [cSt], each above 2 cSt (ASTM D341's range).
        rho_ref, T_rho_ref_C, alpha_rho, c_p, T_min_C, T_max_C : float
            The other fields of :class:`Lubricant` (density law, c_p, validity range);
            default the reference oil's.
        """
        A, B = walther_constants(T1_C, nu1_cSt, T2_C, nu2_cSt)
        return cls(A=A, B=B, rho_ref=rho_ref, T_rho_ref_C=T_rho_ref_C, alpha_rho=alpha_rho, c_p=c_p,
                   T_min_C=T_min_C, T_max_C=T_max_C)

    @classmethod
    def from_points(cls, points, max_misfit: float = 0.1, **density_and_range) -> Lubricant:
        """Fit the Walther constants through a table of (temperature [degC], viscosity [cSt]) points.

        Two points fit exactly (:meth:`from_two_points`); more by least squares (:func:`walther_fit`), and a
        table the Walther form misses by more than ``max_misfit`` (relative, at some point) is refused.
        ``density_and_range`` are the other fields (rho_ref, T_rho_ref_C, alpha_rho, c_p, T_min_C, T_max_C).
        """
        A, B = walther_fit(points)
        oil = cls(A=A, B=B, **density_and_range)
        table = np.asarray(points, dtype=float)
        fitted = oil.nu_unchecked(table[:, 0]) * 1e6
        misfit = np.abs(fitted / table[:, 1] - 1.0)
        if misfit.max() > max_misfit:
            k = int(np.argmax(misfit))
            raise InputError(f"lubricant.viscosity_points: the Walther fit misses {table[k, 1]:g} cSt at "
                             f"{table[k, 0]:g} degC by {100 * misfit[k]:.0f} %; check the table (is it one oil?)")
        return oil

    @classmethod
    def iso_vg32(cls) -> Lubricant:
        """ISO VG32 as in the reference: 32.0 cSt at 40 degC, 5.4 cSt at 100 degC (the defaults)."""
        (T1, nu1), (T2, nu2) = LUBRICANT["viscosity_points"]
        return cls.from_two_points(T1, nu1, T2, nu2)

    def __post_init__(self) -> None:
        require_finite(A=self.A, B=self.B)
        for name in ("rho_ref", "T_rho_ref_C", "alpha_rho", "c_p", "T_min_C", "T_max_C"):
            check_value(f"lubricant.{name}", getattr(self, name))
        if self.T_min_C >= self.T_max_C:
            raise InputError(f"lubricant.T_min_C = {self.T_min_C:g} degC must be below T_max_C = {self.T_max_C:g} degC")
        if self.B <= 0:
            raise InputError(f"Walther B = {self.B:g}: the viscosity must fall as the temperature rises")

    def _check(self, T_C: np.ndarray) -> np.ndarray:
        T_C = np.asarray(T_C, dtype=float)
        require_in_range("temperature_C", T_C, self.T_min_C, self.T_max_C)
        return T_C

    def kinematic_viscosity(self, T_C: np.ndarray) -> np.ndarray:
        """Kinematic viscosity nu [m^2/s] at temperature ``T_C`` [degC], any shape."""
        T_C = self._check(T_C)
        return self.nu_unchecked(T_C)

    def nu_unchecked(self, T_C: np.ndarray) -> np.ndarray:
        log_log = self.A - self.B * np.log10(T_C + KELVIN)
        nu_cSt = 10.0 ** (10.0**log_log) - WALTHER_OFFSET_CST
        return nu_cSt * 1e-6

    def log_slopes(self, T_C: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """d ln(nu)/dT and d ln(rho)/dT [1/K] at ``T_C`` [degC]; no range check (for solvers).

        Walther: with w = 10^(A - B log10 T_K), nu + 0.7 = 10^w (cSt), so
        d(nu)/dT = -(nu + 0.7) ln(10) w B / T_K.
        """
        T_K = np.asarray(T_C, dtype=float) + KELVIN
        w = 10.0 ** (self.A - self.B * np.log10(T_K))
        nu_plus = 10.0**w
        d_ln_nu = -nu_plus * np.log(10.0) * w * self.B / (T_K * (nu_plus - WALTHER_OFFSET_CST))
        d_ln_rho = -self.alpha_rho / (1.0 - self.alpha_rho * (T_K - KELVIN - self.T_rho_ref_C))
        return d_ln_nu, d_ln_rho

    def density(self, T_C: np.ndarray) -> np.ndarray:
        """Density rho [kg/m^3] at ``T_C`` [degC]."""
        T_C = self._check(T_C)
        return self.rho_unchecked(T_C)

    def rho_unchecked(self, T_C: np.ndarray) -> np.ndarray:
        return self.rho_ref * (1.0 - self.alpha_rho * (T_C - self.T_rho_ref_C))

    def dynamic_viscosity(self, T_C: np.ndarray) -> np.ndarray:
        """Dynamic viscosity mu = rho * nu [Pa s] at ``T_C`` [degC]."""
        T_C = self._check(T_C)
        return self.rho_unchecked(T_C) * self.nu_unchecked(T_C)
