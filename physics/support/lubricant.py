"""Lubricant properties: Walther / ASTM D341 viscosity, linear density.

    log10(log10(nu + 0.7)) = A - B * log10(T),   nu in cSt, T in K

A and B are fitted from two kinematic-viscosity points (ASTM D341's two-point
construction). The defaults are the reference oil of ``reference.toml``, ISO VG32 (32.0 cSt
at 40 degC, 5.4 cSt at 100 degC), the test oil of [Flexible supports] as fixed in
``docs/support-model.md``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from physics.numerics.checks import require_finite, require_in_range
from physics.support.reference import LUBRICANT

KELVIN = 273.15
WALTHER_OFFSET_CST = 0.7


def walther_constants(T1_C: float, nu1_cSt: float, T2_C: float, nu2_cSt: float) -> tuple[float, float]:
    """Walther constants (A, B) through two (temperature [degC], kinematic viscosity [cSt]) points.

    The temperatures must differ and each viscosity lie above 2 cSt (ASTM D341's range).
    """
    require_finite(T1_C=T1_C, nu1_cSt=nu1_cSt, T2_C=T2_C, nu2_cSt=nu2_cSt)
    if T1_C == T2_C:
        raise ValueError(f"the two temperatures must differ, got T1_C = T2_C = {T1_C}")
    for name, nu in (("nu1_cSt", nu1_cSt), ("nu2_cSt", nu2_cSt)):
        if nu <= 2.0:
            raise ValueError(f"{name} = {nu} cSt is outside ASTM D341's range (> 2 cSt)")
    x1, x2 = np.log10(T1_C + KELVIN), np.log10(T2_C + KELVIN)
    y1 = np.log10(np.log10(nu1_cSt + WALTHER_OFFSET_CST))
    y2 = np.log10(np.log10(nu2_cSt + WALTHER_OFFSET_CST))
    B = (y1 - y2) / (x2 - x1)
    A = y1 + B * x1
    return float(A), float(B)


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
    ) -> "Lubricant":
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
    def iso_vg32(cls) -> "Lubricant":
        """ISO VG32 as in the reference: 32.0 cSt at 40 degC, 5.4 cSt at 100 degC (the defaults)."""
        (T1, nu1), (T2, nu2) = LUBRICANT["viscosity_points"]
        return cls.from_two_points(T1, nu1, T2, nu2)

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
