"""Hertz point contact and the four-point-contact ball bearing.

Hertz point contact: Q = K delta^1.5 for a curvature sum with principal radii R_x < R_y,
from Brewe & Hamrock's curve fits (default) or the exact elliptic-integral solution.

Four-point-contact bearing (``docs/support-model.md``): Z balls, two diagonal contact
pairs each; the inner ring displaced radially by delta along psi gives ball j (at phi_j)
u_r = delta cos(phi_j - psi) and, per pair,

    L_j = sqrt((A sin a0)^2 + (A cos a0 + u_r)^2),  delta_j = max(L_j - A - g, 0),
    Q_j = K_n delta_j^1.5,  cos a_j = (A cos a0 + u_r) / L_j,
    F_b(delta, psi) = sum_j 2 Q_j cos a_j cos(phi_j - psi).

A circular orbit sweeps psi, so the force-deflection curve is the mean over psi. That curve
depends on the geometry alone: :class:`~physics.support.bearing_table.ForceDeflectionTable`
tabulates it once and inverts it by cubic Hermite interpolation in log coordinates, so a batch of
any size costs no loop.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property, lru_cache
from typing import ClassVar, Literal

import numpy as np
from scipy.optimize import brentq
from scipy.special import ellipe, ellipk

from physics.numerics.checks import InputError, require_in_range, require_positive
from physics.support.bearing_table import ForceDeflectionTable, GapForceDeflectionTable
from physics.support.ranges import check_ball_geometry, check_value
from physics.support.reference import BEARING

HertzMethod = Literal["brewe-hamrock", "exact"]


@dataclass(frozen=True)
class HertzContact:
    """Point contact of an elliptical Hertz footprint (identical materials).

    Attributes
    ----------
    k : float
        Ellipticity a/b [-].
    E_int : float
        Complete elliptic integral of the second kind (script E) [-].
    F_int : float
        Complete elliptic integral of the first kind (script F) [-].
    R_eff : float
        Effective radius R' = 1/(1/R_x + 1/R_y) [m].
    E_eff : float
        Effective modulus E' = E/(1 - nu^2) [Pa].
    """

    k: float
    E_int: float
    F_int: float
    R_eff: float
    E_eff: float

    @property
    def load_constant(self) -> float:
        """K in Q = K delta^1.5 [N/m^1.5]."""
        return np.pi * self.k * self.E_eff * np.sqrt(2.0 * self.E_int * self.R_eff / 9.0) / self.F_int**1.5

    def deflection(self, load: np.ndarray) -> np.ndarray:
        """Mutual approach delta [m] under the normal load Q [N]."""
        return (np.asarray(load, dtype=float) / self.load_constant) ** (2.0 / 3.0)

    def semi_axes(self, load: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Semi-major (transverse, along y) and semi-minor axes [m] of the contact ellipse."""
        load = np.asarray(load, dtype=float)
        a = (6.0 * self.k**2 * self.E_int * load * self.R_eff / (np.pi * self.E_eff)) ** (1.0 / 3.0)
        b = (6.0 * self.E_int * load * self.R_eff / (np.pi * self.k * self.E_eff)) ** (1.0 / 3.0)
        return a, b


def hertz_contact(R_x: float, R_y: float, E: float, nu: float, method: HertzMethod = "brewe-hamrock") -> HertzContact:
    """Hertz point contact of two bodies of one material (modulus E [Pa], Poisson ratio nu).

    ``R_x``, ``R_y`` [m] are the principal radii of the curvature sum, with R_y >= R_x
    (the footprint's major axis lies along y). ``method="exact"`` solves for the ellipticity
    from R_y/R_x = (k^2 E(m) - K(m)) / (K(m) - E(m)), m = 1 - 1/k^2, with scipy's elliptic
    integrals; Brewe-Hamrock's fits agree with it to about 3 % in k and 1 % in the load constant.
    """
    require_positive("R_x", R_x, "m")
    require_positive("R_y", R_y, "m")
    if R_y < R_x:
        raise InputError(f"R_y = {R_y} m must be at least R_x = {R_x} m (swap them)")
    ratio = R_y / R_x
    R_eff = 1.0 / (1.0 / R_x + 1.0 / R_y)
    E_eff = E / (1.0 - nu**2)
    if method == "brewe-hamrock":
        k = 1.0339 * ratio**0.636
        E_int = 1.0003 + 0.5968 / ratio
        F_int = 1.5277 + 0.6023 * np.log(ratio)
    elif method == "exact":
        if ratio == 1.0:
            k, m = 1.0, 0.0
        else:
            def mismatch(kk: float) -> float:
                m = 1.0 - 1.0 / kk**2
                return (kk**2 * ellipe(m) - ellipk(m)) / (ellipk(m) - ellipe(m)) - ratio

            k = brentq(mismatch, 1.0 + 1e-9, 1e3, xtol=1e-14, rtol=1e-14)
            m = 1.0 - 1.0 / k**2
        E_int, F_int = float(ellipe(m)), float(ellipk(m))
    else:
        raise InputError(f"method = {method!r}; choose 'brewe-hamrock' or 'exact'")
    return HertzContact(k=float(k), E_int=float(E_int), F_int=float(F_int), R_eff=R_eff, E_eff=E_eff)


def combined_load_constant(K_inner: float, K_outer: float) -> float:
    """Ball load-deflection constant of the inner and outer contacts in series [N/m^1.5]."""
    return ((1.0 / K_inner) ** (2.0 / 3.0) + (1.0 / K_outer) ** (2.0 / 3.0)) ** -1.5


@dataclass(frozen=True)
class FourPointContactBearing:
    """Four-point-contact ball bearing (defaults: the reference geometry of ``reference.toml``).

    Attributes
    ----------
    Z : int
        Number of balls.
    D_w : float
        Ball diameter [m].
    d_m : float
        Pitch diameter [m].
    f_i, f_o : float
        Groove curvature ratios r/D_w of the inner and outer races [-].
    alpha0_deg : float
        Design contact angle [deg].
    E, nu : float
        Young's modulus [Pa] and Poisson ratio [-] of the steel.
    gap : float
        Clearance along each contact normal [m]; negative for a preload (interference).
    hertz : {"brewe-hamrock", "exact"}
        Hertz solution for the ball constant.
    n_psi : int
        Samples of the load direction psi in one ball pitch for the orbit mean.
    axial_preload : float
        Static axial preload F_a [N] >= 0 ([Flexible supports, Sec. 2.3] assumes one): it shifts the
        inner ring axially by :attr:`axial_offset` a (solved once), which closes one diagonal
        contact pair of every ball and opens the other; the radial model then runs at that fixed
        axial position. 0 (default): the reference bearing, both pairs alike.
    """

    Z: int = BEARING["Z"]
    D_w: float = BEARING["D_w"]
    d_m: float = BEARING["d_m"]
    f_i: float = BEARING["f_i"]
    f_o: float = BEARING["f_o"]
    alpha0_deg: float = BEARING["alpha0_deg"]
    E: float = BEARING["E"]
    nu: float = BEARING["nu"]
    gap: float = BEARING["gap"]
    hertz: HertzMethod = BEARING["hertz"]
    n_psi: int = 16
    axial_preload: float = 0.0

    contacts_per_ball: ClassVar[float] = 2.0  # two diagonal contact pairs act on each ball's radial line
    rigid: ClassVar[bool] = False  # an elastic series element

    def __post_init__(self) -> None:
        require_in_range("axial_preload", self.axial_preload, 0.0, 1e6, unit="N")
        if min(self.f_i, self.f_o) <= 0.5:
            raise InputError(f"groove curvature ratios must exceed 0.5, got f_i = {self.f_i}, f_o = {self.f_o}")
        check_ball_geometry(self.Z, self.D_w, self.d_m)
        for name in ("f_i", "f_o", "alpha0_deg", "E", "nu", "gap"):
            check_value(f"bearing.{name}", getattr(self, name))
        if self.hertz not in ("brewe-hamrock", "exact"):
            raise InputError(f"bearing.hertz = {self.hertz!r}; choose 'brewe-hamrock' or 'exact'")
        require_in_range("gap", self.gap, -0.5 * self.A, 0.5 * self.A, unit="m")

    @property
    def A(self) -> float:
        """Curvature-centre distance (f_i + f_o - 1) D_w [m]."""
        return (self.f_i + self.f_o - 1.0) * self.D_w

    @property
    def alpha0(self) -> float:
        return np.deg2rad(self.alpha0_deg)

    @cached_property
    def contacts(self) -> tuple[HertzContact, HertzContact]:
        """Inner and outer Hertz contacts."""
        gamma = self.D_w * np.cos(self.alpha0) / self.d_m
        inner = hertz_contact(
            self.D_w * (1 - gamma) / 2, self.f_i * self.D_w / (2 * self.f_i - 1), self.E, self.nu, self.hertz
        )
        outer = hertz_contact(
            self.D_w * (1 + gamma) / 2, self.f_o * self.D_w / (2 * self.f_o - 1), self.E, self.nu, self.hertz
        )
        return inner, outer

    @cached_property
    def K_n(self) -> float:
        """Ball load-deflection constant [N/m^1.5]."""
        inner, outer = self.contacts
        return combined_load_constant(inner.load_constant, outer.load_constant)

    @property
    def ball_angles(self) -> np.ndarray:
        """Angles phi_j = 2 pi j / Z of the balls [rad], (Z,)."""
        return 2.0 * np.pi * np.arange(self.Z) / self.Z

    @cached_property
    def ball_directions(self) -> np.ndarray:
        """cos and sin of the ball angles, (2, Z): u_r = (x, y) @ ball_directions."""
        phi = self.ball_angles
        return np.stack([np.cos(phi), np.sin(phi)])

    def contact_onset(self, gap: np.ndarray | float | None = None) -> np.ndarray:
        """Radial displacement [m] at which the first ball pair closes its gap (0 under preload).

        Below it no ball touches: the bearing carries no force and has no stiffness (see :meth:`secant`).
        """
        g = np.asarray(self.gap if gap is None else gap, dtype=float)
        A, a0 = self.A, self.alpha0
        onset = np.sqrt(np.maximum((A + g) ** 2 - (A * np.sin(a0)) ** 2, 0.0)) - A * np.cos(a0)
        return np.where((g > 0) & (self.axial_preload == 0.0), onset, 0.0)

    def axial_force(self, a: np.ndarray | float) -> np.ndarray | float:
        """Axial force [N] of all balls for an axial shift a [m] of the inner ring, no radial displacement.

        Pair +: L = sqrt((A sin a0 + a)^2 + (A cos a0)^2), Q = K_n max(L - A - gap, 0)^1.5 along its
        normal, axial share sin = (A sin a0 + a) / L; pair - the same with -a, pushing back.
        """
        a = np.asarray(a, dtype=float)
        A, a0 = self.A, self.alpha0
        total = 0.0
        for sign in (1.0, -1.0):
            axial = A * np.sin(a0) + sign * a
            L = np.hypot(axial, A * np.cos(a0))
            total = total + sign * self.K_n * np.maximum(L - A - self.gap, 0.0) ** 1.5 * axial / L
        return self.Z * total

    @cached_property
    def axial_offset(self) -> float:
        """Axial shift a [m] of the inner ring under :attr:`axial_preload` (0 without), by root bracketing."""
        if self.axial_preload == 0.0:
            return 0.0
        A, a0 = self.A, self.alpha0
        # pair + closes at a_c = sqrt((A + g)^2 - (A cos a0)^2) - A sin a0; bracket beyond it
        start = max(float(np.sqrt(max((A + self.gap) ** 2 - (A * np.cos(a0)) ** 2, 0.0)) - A * np.sin(a0)), 0.0)
        hi = start + 1e-6
        while float(self.axial_force(hi)) < self.axial_preload:
            hi = start + 2.0 * (hi - start)
        return brentq(lambda a: float(self.axial_force(a)) - self.axial_preload, start, hi, xtol=1e-18, rtol=1e-14)

    def secant(self, delta: np.ndarray, gap: np.ndarray | float | None = None) -> np.ndarray:
        """Orbit-mean secant stiffness F_b(delta) / delta [N/m] of an orbit of radius delta [m] > 0.

        Exactly 0 where the orbit stays inside the contact onset: an open contact carries nothing
        and has no stiffness (the zero-contact state, never a stiffness extrapolated from contact).
        """
        delta = require_positive("delta", delta, "m")
        return self.orbit_force(delta, gap)[0] / delta

    def in_contact(self, delta: np.ndarray, gap: np.ndarray | float | None = None) -> np.ndarray:
        """True where an orbit of radius delta [m] closes at least one ball pair."""
        return np.asarray(delta, dtype=float) > self.contact_onset(gap)

    def pair_forces(self, u_r: np.ndarray, gap: np.ndarray | float, tangent: bool = False):
        """The Hertz ball law: per ball, the radial force of its two diagonal contact pairs.

        For a radial displacement u_r [m] of the inner ring at the ball (any shape, the ball axis
        last) and the clearance ``gap`` [m] along each contact normal (broadcasting against u_r):
        L = sqrt((A sin a0)^2 + (A cos a0 + u_r)^2), delta = max(L - A - gap, 0), Q = K_n delta^1.5,
        cos a = (A cos a0 + u_r) / L; returns 2 Q cos a [N] and, with ``tangent``, also its
        derivative d/du_r [N/m]. Every ball force of the project (:meth:`force_2d`,
        :meth:`radial_force`, the rig's balls) is this function.
        """
        A, a0 = self.A, self.alpha0
        radial = A * np.cos(a0) + u_r
        if self.axial_offset == 0.0:  # both pairs alike: one evaluation, twice
            return self._pair(radial, A * np.sin(a0), gap, tangent, self.contacts_per_ball)
        # preloaded: the inner ring shifted axially by a closes pair + and opens pair -
        a = self.axial_offset
        plus = self._pair(radial, A * np.sin(a0) + a, gap, tangent, 1.0)
        minus = self._pair(radial, A * np.sin(a0) - a, gap, tangent, 1.0)
        if not tangent:
            return plus + minus
        return plus[0] + minus[0], plus[1] + minus[1]

    def _pair(self, radial, axial, gap, tangent, pairs):
        """Radial force (and d/du_r) of ``pairs`` contact pairs at radial and axial centre offsets [m]."""
        L = np.sqrt(axial * axial + radial * radial)
        cos_a = radial / L
        deformation = np.maximum(L - self.A - gap, 0.0)
        root = np.sqrt(deformation)
        force = pairs * self.K_n * deformation * root * cos_a
        if not tangent:
            return force
        stiffness = pairs * self.K_n * (1.5 * root * cos_a * cos_a + deformation * root * (1.0 - cos_a * cos_a) / L)
        return force, stiffness

    def _radial_displacements(self, x, y, gap):
        """u_r (..., Z) of the balls for the inner-ring displacement (x, y), and the gap broadcast against it."""
        gap = self.gap if gap is None else np.asarray(gap, dtype=float)
        gap = gap[..., None] if np.ndim(gap) else gap
        u_r = np.stack([np.asarray(x, dtype=float), np.asarray(y, dtype=float)], axis=-1) @ self.ball_directions
        return u_r, gap

    def force_2d(
        self, x: np.ndarray, y: np.ndarray, gap: np.ndarray | float | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Restoring force (Fx, Fy) [N] of the balls for an inner-ring displacement (x, y) [m].

        Positive along the displacement (the force the displaced ring feels is its negative).
        Any batch shape; ``gap`` a scalar or of the batch shape; the ball axis is internal.
        """
        u_r, gap = self._radial_displacements(x, y, gap)
        force = self.pair_forces(u_r, gap) @ self.ball_directions.T  # the sums over the balls as one product
        return force[..., 0], force[..., 1]

    def tangent_2d(self, x: np.ndarray, y: np.ndarray, gap: np.ndarray | float | None = None) -> np.ndarray:
        """Tangent stiffness matrix d(Fx, Fy)/d(x, y) [N/m] of :meth:`force_2d`, shape (batch..., 2, 2)."""
        u_r, gap = self._radial_displacements(x, y, gap)
        _, k = self.pair_forces(u_r, gap, tangent=True)
        c, s = self.ball_directions
        K = np.empty(np.shape(u_r)[:-1] + (2, 2))
        K[..., 0, 0], K[..., 1, 1] = k @ (c * c), k @ (s * s)
        K[..., 0, 1] = K[..., 1, 0] = k @ (c * s)
        return K

    def radial_force(
        self, delta: np.ndarray, psi: np.ndarray | float = 0.0, gap: np.ndarray | float | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Force along psi, F_b(delta, psi) [N], and its derivative dF_b/d delta [N/m]."""
        gap = self.gap if gap is None else np.asarray(gap, dtype=float)[..., None]
        delta = np.asarray(delta, dtype=float)[..., None]
        projection = np.cos(self.ball_angles - np.asarray(psi, dtype=float)[..., None])
        force, stiffness = self.pair_forces(delta * projection, gap, tangent=True)
        return np.sum(force * projection, axis=-1), np.sum(stiffness * projection**2, axis=-1)

    def orbit_force(self, delta: np.ndarray, gap: np.ndarray | float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Orbit-mean force F_b(delta) [N] and tangent dF_b/d delta [N/m] (mean over ``n_psi`` psi)."""
        delta = np.asarray(delta, dtype=float)
        psi = 2.0 * np.pi / self.Z * np.arange(self.n_psi) / self.n_psi
        gap_b = None if gap is None else np.asarray(gap, dtype=float)[..., None]
        force, tangent = self.radial_force(delta[..., None], psi, gap_b)
        return force.mean(axis=-1), tangent.mean(axis=-1)

    @property
    def table(self) -> ForceDeflectionTable:
        """The orbit-mean force-deflection curve of this geometry, tabulated once per geometry."""
        return _table_of(self)

    @property
    def gap_table(self) -> GapForceDeflectionTable:
        """The curve over a grid of gaps, for batches whose gap varies per point (once per geometry)."""
        if self.axial_preload:
            raise InputError(f"bearing_gap_m per point with axial_preload = {self.axial_preload} N is not supported: "
                             "the preload's axial offset is solved at the bearing's own gap; "
                             "set the gap in the bearing")
        return _gap_table_of(self)

    def deflection(self, force: np.ndarray, gap: np.ndarray | float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Orbit deflection delta_b [m] carrying the force F [N] > 0, and the tangent stiffness [N/m].

        With ``gap`` None (or a scalar equal to the bearing's) the 1-D table is used; an array of
        gaps uses the 2-D table over (gap, log F).
        """
        force = require_positive("force_N", force, "N")
        if gap is None or (np.ndim(gap) == 0 and float(gap) == self.gap):
            return self.table.deflection(force)
        return self.gap_table.deflection(force, np.asarray(gap, dtype=float))

    def solve_deflection(self, force: float, gap: float | None = None) -> float:
        """Reference inversion of the orbit-mean curve by root bracketing (scalar, for checks)."""
        gap = self.gap if gap is None else gap
        onset = float(self.contact_onset(gap))
        hi = onset + 1e-6
        while float(self.orbit_force(np.asarray(hi), gap)[0]) < force:
            hi = onset + 2.0 * (hi - onset)
        return brentq(lambda d: float(self.orbit_force(np.asarray(d), gap)[0]) - force, onset, hi, xtol=1e-18,
                      rtol=1e-14)


@lru_cache(maxsize=32)
def _table_of(bearing: FourPointContactBearing) -> ForceDeflectionTable:
    # keyed by the frozen geometry: equal bearings share one table across model instances
    return ForceDeflectionTable.build(bearing)


@lru_cache(maxsize=8)
def _gap_table_of(bearing: FourPointContactBearing) -> GapForceDeflectionTable:
    return GapForceDeflectionTable.build(bearing)
