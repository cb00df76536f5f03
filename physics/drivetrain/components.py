"""Connection elements of the drivetrain, each linearised at its static load.

* :class:`BallBearing`: a preloaded deep-groove / angular-contact ball bearing.
  The ball constant K_n is the support bearing's (``physics.support.bearing``: the inner and outer
  Hertz contacts of one ball in series); with the contact angle held at +-alpha (rigid-angle model of
  Jones / Harris) contact j deflects by delta_j = delta_0 + g_j . u for an inner-ring
  displacement u = (ux, uy, uz), carries Q_j = K_n max(delta_j, 0)^1.5, and the static load
  F = sum_j Q_j g_j is solved for u by Newton's method (vectorised over any batch). The tangent
  stiffness is the sum of the
  ball springs 1.5 K_n delta_j^0.5 along g_j, extended by the tilt arms (5 DOF, no torsion).
* :func:`mesh_stiffness_per_width`: the tooth-pair stiffness per face width along the line of
  action, stiffening with the tooth load per face width and saturating: ISO 6336-1's low-load
  factor (w / 100 N/mm)^0.25, made smooth as c_max (w / (w + w_ref))^0.25.
* :class:`StiffnessCurve`: a measured-style curve (load -> stiffness) through an Akima spline
  (``scipy.interpolate.Akima1DInterpolator``), as [E-bike drive units, Sec. 2.2] does for the freewheel and the chain;
  a load outside the measured range is an error, not an extrapolation.
* :func:`contact_tangent_stiffness`: the contact law F = k u^b, tangent dF/du at a load F.
* :class:`Bushing`: a diagonal 6-DOF stiffness (housing to ground).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.interpolate import Akima1DInterpolator

from physics.numerics.checks import InputError, require_finite, require_in_range, require_positive
from physics.support.bearing import FourPointContactBearing


@dataclass(frozen=True)
class BallBearing:
    """Preloaded ball bearing: two rows of contacts at +-alpha (a deep-groove bearing held
    axially against a preload, or an angular-contact pair), 5 DOF (no torsion).

    The preload closes every contact by delta_0, from preload_N = Z K_n delta_0^1.5 sin(alpha),
    so a ball of row +-1 deflects by delta_j = delta_0 + g_j . u with
    g_j = (+-sin a, cos a cos phi_j, cos a sin phi_j).

    Attributes
    ----------
    Z, D_w, d_m, f_i, f_o, E, nu
        Balls, ball and pitch diameters [m], groove curvature ratios r / D_w (> 0.5), steel modulus
        [Pa] and Poisson ratio, as in :class:`physics.support.bearing.FourPointContactBearing`.
    alpha_deg : float
        Contact angle under the preload [deg].
    preload_N : float
        Axial preload [N], > 0.
    """

    Z: int = 8
    D_w: float = 4.763e-3
    d_m: float = 24.0e-3
    f_i: float = 0.52
    f_o: float = 0.53
    alpha_deg: float = 15.0
    preload_N: float = 50.0
    E: float = 2.08e11
    nu: float = 0.3

    def __post_init__(self) -> None:
        if int(self.Z) < 3:
            raise InputError(f"Z = {self.Z} balls; a bearing needs at least 3")
        for name in ("D_w", "d_m", "E", "preload_N"):
            require_positive(name, getattr(self, name))
        if min(self.f_i, self.f_o) <= 0.5:
            raise InputError(f"groove curvature ratios must exceed 0.5, got f_i = {self.f_i}, f_o = {self.f_o}")
        require_in_range("alpha_deg", self.alpha_deg, 0.0, 90.0, low_open=True, high_open=True, unit="deg")

    @property
    def alpha(self) -> float:
        return np.deg2rad(self.alpha_deg)

    @cached_property
    def K_n(self) -> float:
        """Ball load-deflection constant, inner and outer Hertz contacts in series [N/m^1.5].

        The support bearing's ball constant for the same ball, grooves, pitch and contact angle
        (it depends on nothing else; its clearance is irrelevant here and set to 0).
        """
        ball = FourPointContactBearing(Z=int(self.Z), D_w=self.D_w, d_m=self.d_m, f_i=self.f_i, f_o=self.f_o,
                                       alpha0_deg=self.alpha_deg, E=self.E, nu=self.nu, gap=0.0)
        return ball.K_n

    @cached_property
    def delta_0(self) -> float:
        """Preload deflection of every contact [m]."""
        return float((self.preload_N / (int(self.Z) * self.K_n * np.sin(self.alpha))) ** (2 / 3))

    def directions(self) -> np.ndarray:
        """Contact directions in the relative motion (ux, uy, uz, rx, ry, rz), array (2 Z, 6), read only.

        The axial approach at a ball includes the ring tilt: ux + R (ry sin phi - rz cos phi).
        """
        return self._directions

    @cached_property
    def _directions(self) -> np.ndarray:  # the geometry's, built once (every load solve uses them)
        phi = np.tile(2 * np.pi * np.arange(int(self.Z)) / int(self.Z), 2)
        side = np.repeat([1.0, -1.0], int(self.Z))
        s, c, R = side * np.sin(self.alpha), np.cos(self.alpha), self.d_m / 2
        zero = np.zeros_like(phi)
        g = np.stack([s, c * np.cos(phi), c * np.sin(phi), zero, R * s * np.sin(phi), -R * s * np.cos(phi)], -1)
        g.setflags(write=False)
        return g

    def solve(self, radial_y, radial_z, axial=0.0, tol: float = 1e-10, max_iter: int = 60):
        """Static ring displacement and contact spring rates under a load (Newton, vectorised).

        Parameters
        ----------
        radial_y, radial_z, axial : arrays, broadcastable (...)
            Load components on the inner ring [N].

        Returns
        -------
        u : array (..., 3)
            Inner-ring displacement (ux, uy, uz) [m].
        k_ball : array (..., 2 Z)
            Tangent spring rate of each contact along its direction [N/m].
        """
        Fx, Fy, Fz = np.broadcast_arrays(*(np.asarray(v, float) for v in (axial, radial_y, radial_z)))
        require_finite(axial_load=Fx, radial_load_y=Fy, radial_load_z=Fz)
        F = np.stack([Fx, Fy, Fz], -1)
        g = self.directions()[:, :3]
        Kn, d0 = self.K_n, self.delta_0
        scale = np.maximum(np.abs(F).max(axis=-1, keepdims=True), self.preload_N)

        def residual(u, F=F):
            delta = np.maximum(d0 + u @ g.T, 0.0)
            return np.einsum("...j,jk->...k", Kn * delta**1.5, g) - F, delta

        fractions = 0.5 ** np.arange(8)
        u = np.zeros(F.shape)
        r, delta = residual(u)
        for _ in range(max_iter):
            if np.all(np.abs(r) <= tol * scale):
                break
            J = np.einsum("...j,jk,jl->...kl", 1.5 * Kn * np.sqrt(delta), g, g)
            step = np.linalg.solve(J, -r[..., None])[..., 0]
            # backtracking: the largest of 1, 1/2, ... 1/128 that lowers |r| (vectorised over the batch)
            trial = u[..., None, :] + fractions[:, None] * step[..., None, :]
            norm = np.linalg.norm(residual(trial, F[..., None, :])[0], axis=-1)
            better = norm < np.linalg.norm(r, axis=-1)[..., None]
            pick = np.where(better.any(-1), np.argmax(better, axis=-1), fractions.size - 1)
            u = np.take_along_axis(trial, pick[..., None, None], axis=-2)[..., 0, :]
            r, delta = residual(u)
        else:
            raise InputError(f"bearing load did not converge in {max_iter} Newton steps (load up to {scale.max():g} N)")
        return u, 1.5 * Kn * np.sqrt(delta)

    def stiffness(self, radial_y, radial_z, axial=0.0) -> np.ndarray:
        """Tangent stiffness in (ux, uy, uz, rx, ry, rz), array (..., 6, 6) [N/m, N, N m/rad]."""
        _, k = self.solve(radial_y, radial_z, axial)
        g = self.directions()
        return np.einsum("...j,jk,jl->...kl", k, g, g)

    def radial_axial_stiffness(self, radial_load) -> tuple[np.ndarray, np.ndarray]:
        """Radial (along the load) and axial tangent stiffness [N/m] at a radial load [N]."""
        K = self.stiffness(radial_load, np.zeros_like(np.asarray(radial_load, float)))
        return K[..., 1, 1], K[..., 0, 0]


def mesh_stiffness_per_width(load_per_width: np.ndarray, c_max: float = 1.4e10, w_ref: float = 100e3) -> np.ndarray:
    """Tooth-mesh stiffness per face width along the line of action [N/m per m].

    c(w) = c_max (w / (w + w_ref))^0.25: ISO 6336-1's (w / 100 N/mm)^0.25 at light load,
    saturating at c_max (ISO's mean mesh stiffness about 20 N/(mm um) = 2e10 N/m^2 for solid
    steel spur gears, less for thin rims).

    Parameters
    ----------
    load_per_width : array
        Tooth normal load per face width w [N/m], > 0.
    c_max : float
        Saturated stiffness per face width [N/m^2].
    w_ref : float
        Load per width where the stiffening bends over [N/m] (100 N/mm in ISO 6336).
    """
    w = require_positive("load_per_width", load_per_width, "N/m")
    require_positive("c_max", c_max, "N/m^2")
    return c_max * (w / (w + w_ref)) ** 0.25


@dataclass(frozen=True)
class StiffnessCurve:
    """A measured-style stiffness curve load -> stiffness, interpolated by an Akima spline.

    Attributes
    ----------
    name : str
        What the curve describes, for error messages.
    load : tuple of float
        Load points (torque [N m] or tension [N]), strictly increasing.
    stiffness : tuple of float
        Stiffness at the load points (torsional [N m/rad] or axial [N/m]), positive.
    load_unit : str
        Unit of the load, for messages.
    """

    name: str
    load: tuple[float, ...]
    stiffness: tuple[float, ...]
    load_unit: str = ""

    def __post_init__(self) -> None:
        x = np.asarray(self.load, float)
        y = np.asarray(self.stiffness, float)
        if x.shape != y.shape or x.size < 3:
            raise InputError(f"{self.name}: give at least 3 load and stiffness points of equal count")
        if np.any(np.diff(x) <= 0):
            raise InputError(f"{self.name}: load points must increase strictly")
        require_positive(f"{self.name} stiffness", y)

    def __call__(self, load: np.ndarray, scale: np.ndarray | float = 1.0) -> np.ndarray:
        """Stiffness at ``load`` (any shape), times ``scale``; a load outside the curve is an error."""
        load = require_in_range(
            f"{self.name} load", load, self.load[0], self.load[-1], unit=self.load_unit
        )
        return self._spline(load) * np.asarray(scale, float)

    @cached_property
    def _spline(self) -> Akima1DInterpolator:  # built once: the curve does not change with the load
        return Akima1DInterpolator(np.asarray(self.load, float), np.asarray(self.stiffness, float))


def contact_tangent_stiffness(force: np.ndarray, k: float, b: float) -> np.ndarray:
    """Tangent stiffness dF/du [N/m] of the contact law F = k u^b at a load F [N] > 0.

    u = (F / k)^(1/b), so dF/du = b k u^(b - 1) = b k^(1/b) F^((b - 1)/b).
    """
    F = require_positive("contact force", force, "N")
    require_positive("k", k)
    require_in_range("b", b, 1.0, 3.0, unit="(exponent)")
    return b * k ** (1.0 / b) * F ** ((b - 1.0) / b)


@dataclass(frozen=True)
class Bushing:
    """Housing-to-ground bushing: diagonal stiffness, translations [N/m] and rotations [N m/rad]."""

    k_translation: tuple[float, float, float] = (2.0e8, 2.0e8, 2.0e8)
    k_rotation: tuple[float, float, float] = (2.0e5, 2.0e5, 2.0e5)

    def __post_init__(self) -> None:
        require_positive("bushing k_translation", np.asarray(self.k_translation), "N/m")
        require_positive("bushing k_rotation", np.asarray(self.k_rotation), "N m/rad")

    def matrix(self) -> np.ndarray:
        return np.diag(np.r_[self.k_translation, self.k_rotation]).astype(float)
