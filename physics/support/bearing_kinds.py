"""The bearings a support may have besides the four-point-contact one.

- :class:`RadialBallBearing`: a deep-groove (radial) ball bearing under radial load: one Hertz
  contact per ball on its radial line, contact angle 0, radial clearance ``gap`` per ball (half the
  diametral clearance P_d). Ball j at phi_j closes at u_r = delta cos(phi_j - psi) > gap:

      Q_j = K_n max(u_r - gap, 0)^1.5,   F_b = sum_j Q_j cos(phi_j - psi).

  It is :class:`~physics.support.bearing.FourPointContactBearing` at contact angle 0 with one
  contact per ball instead of two diagonal pairs, so every ball force of the project (network,
  rig, effects) is the same Hertz law. With zero clearance and many balls the orbit-mean force is
  F = Z K_n delta^1.5 J_r(0.5), J_r(0.5) = 0.2288 (Harris, Rolling Bearing Analysis, Table 7.1;
  Stribeck's Q_max = 4.37 F / Z).
- :class:`TableBearing`: a bearing given as a measured radial force-deflection curve, strictly
  rising, through the origin (monotone cubic, PCHIP); isotropic in the plane. It has no fit gap.
- :class:`NoBearing`: no bearing at all, a damper test article on its centring spring alone: the
  series bearing is rigid (deflection 0), the support is the parallel branch. It has no fit gap.

Every kind is a :class:`Bearing`: what the network and the rig call (``deflection(F, gap=None)``, the
orbit deflection and tangent stiffness at a force; ``orbit_force(delta, gap=None)``; ``contact_onset``,
``in_contact``, ``solve_deflection``), whether it is ``rigid`` and its fit clearance ``gap`` (None for a
bearing without one). A bearing that is not rigid is also an :class:`ElasticBearing`: its force and
tangent in the plane (``force_2d``, ``tangent_2d``) drive the rig's time domain. A configuration file
picks a kind by ``[bearing] type`` from :data:`physics.support.config.BEARING_KINDS`: a new kind is its
class and one entry there.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import ClassVar, Protocol, runtime_checkable

import numpy as np
from scipy.interpolate import PchipInterpolator

from physics.numerics.checks import InputError, require_positive
from physics.support.bearing import FourPointContactBearing
from physics.support.ranges import check_curve

J_R_ZERO_CLEARANCE = 0.2288
"""Harris' radial integral J_r(0.5) of a radial ball bearing with zero clearance."""

Gap = np.ndarray | float | None
"""A bearing gap argument: per point, one value, or None for the bearing's own."""


@runtime_checkable
class Bearing(Protocol):
    """The bearing in series with the damper, as the network model and the rig call it.

    ``gap`` is the fit clearance [m] (None: the kind has none, and a ``gap`` argument other than 0 is refused);
    ``rigid`` marks a series element of infinite stiffness (no bearing).
    """

    @property
    def gap(self) -> float | None: ...

    @property
    def rigid(self) -> bool: ...

    def deflection(self, force: np.ndarray, gap: Gap = None) -> tuple[np.ndarray, np.ndarray]:
        """Orbit deflection [m] carrying the force [N] and the tangent stiffness [N/m] there."""
        ...

    def orbit_force(self, delta: np.ndarray, gap: Gap = None) -> tuple[np.ndarray, np.ndarray]:
        """Orbit-mean force [N] and its tangent [N/m] at the orbit radius delta [m]."""
        ...

    def contact_onset(self, gap: Gap = None) -> np.ndarray:
        """Radial displacement [m] at which the first contact closes."""
        ...

    def in_contact(self, delta: np.ndarray, gap: Gap = None) -> np.ndarray:
        """True where the orbit radius delta [m] closes a contact."""
        ...

    def solve_deflection(self, force: float, gap: float | None = None) -> float:
        """The deflection [m] of one force [N] (a scalar)."""
        ...


@runtime_checkable
class ElasticBearing(Bearing, Protocol):
    """A bearing that is not rigid: its restoring force and tangent in the plane, for the rig's time domain."""

    def secant(self, delta: np.ndarray, gap: Gap = None) -> np.ndarray:
        """Orbit secant stiffness F(delta) / delta [N/m]."""
        ...

    def force_2d(self, x: np.ndarray, y: np.ndarray, gap: Gap = None) -> tuple[np.ndarray, np.ndarray]:
        """Restoring force (Fx, Fy) [N] at the inner ring's displacement (x, y) [m]."""
        ...

    def tangent_2d(self, x: np.ndarray, y: np.ndarray, gap: Gap = None) -> np.ndarray:
        """d(Fx, Fy)/d(x, y) [N/m], shape (..., 2, 2)."""
        ...


@dataclass(frozen=True)
class RadialBallBearing(FourPointContactBearing):
    """Deep-groove ball bearing under radial load (module docstring); fields as the four-point bearing's.

    ``gap`` is the radial clearance per ball [m] (half the diametral clearance); ``alpha0_deg``
    must be 0 and ``axial_preload`` 0 (a radial bearing under radial load).
    """

    alpha0_deg: float = 0.0
    contacts_per_ball: ClassVar[float] = 1.0

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.alpha0_deg != 0.0:
            raise InputError(f"bearing.alpha0_deg = {self.alpha0_deg:g}: a radial (deep-groove) bearing under radial "
                             "load has contact angle 0; for an angular contact choose the four-point bearing")
        if self.axial_preload != 0.0:
            raise InputError("a radial bearing takes no axial_preload here; choose the four-point bearing")


class _Gapless:
    """What a bearing without a fit clearance answers to the gap-taking calls."""

    gap: ClassVar[None] = None  # no fit clearance

    def deflection(self, force, gap=None) -> tuple[np.ndarray, np.ndarray]:
        raise NotImplementedError  # each kind's own: the table's curve, or none

    def contact_onset(self, gap=None) -> np.ndarray:
        return np.zeros(np.shape(gap) if gap is not None else ())

    def in_contact(self, delta, gap=None) -> np.ndarray:
        return np.asarray(delta, dtype=float) > 0.0

    def solve_deflection(self, force: float, gap=None) -> float:
        return float(self.deflection(np.asarray([force]))[0][0])


@dataclass(frozen=True)
class TableBearing(_Gapless):
    """A bearing given by its measured radial force-deflection curve.

    Attributes
    ----------
    deflection_m : tuple of float
        Radial deflections [m], strictly rising, all positive.
    force_N : tuple of float
        The radial forces [N] at them, strictly rising, all positive.

    The curve runs through the origin and the points as a monotone cubic (PCHIP) F(delta); beyond
    the last point it continues with the last tangent for the rig's transients, and the network
    refuses a force beyond the table (``deflection``).
    """

    deflection_m: tuple = ()
    force_N: tuple = ()
    rigid: ClassVar[bool] = False

    def __post_init__(self) -> None:
        x, y = check_curve("bearing.deflection_m", self.deflection_m, "bearing.force_N", self.force_N)
        object.__setattr__(self, "deflection_m", tuple(float(v) for v in x))
        object.__setattr__(self, "force_N", tuple(float(v) for v in y))

    @cached_property
    def _curve(self) -> PchipInterpolator:
        return PchipInterpolator(np.r_[0.0, self.deflection_m], np.r_[0.0, self.force_N], extrapolate=False)

    @property
    def force_range(self) -> tuple[float, float]:
        """(smallest, largest) force [N] the network takes: above 0, up to the table's last force."""
        return 1e-12 * self.force_N[-1], self.force_N[-1]

    def _force(self, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """F(r) [N] and dF/dr [N/m] for r >= 0 [m], continued linearly beyond the table."""
        r = np.abs(np.asarray(r, dtype=float))
        last_r, last_F = self.deflection_m[-1], self.force_N[-1]
        last_k = float(self._curve(last_r, 1))
        inside = r <= last_r
        rr = np.where(inside, r, last_r)
        F = np.where(inside, self._curve(rr), last_F + last_k * (r - last_r))
        k = np.where(inside, self._curve(rr, 1), last_k)
        return F, k

    def orbit_force(self, delta, gap=None) -> tuple[np.ndarray, np.ndarray]:
        """The curve at the orbit radius delta [m]: force [N] and tangent [N/m] (isotropic: no orbit mean)."""
        return self._force(delta)

    def secant(self, delta, gap=None) -> np.ndarray:
        delta = require_positive("delta", delta, "m")
        return self._force(delta)[0] / delta

    def deflection(self, force, gap=None) -> tuple[np.ndarray, np.ndarray]:
        """Deflection [m] carrying the force F [N] (0 < F <= the table's last force) and the tangent [N/m].

        The monotone cubic is inverted on its own segment by bisection (60 halvings: to rounding).
        """
        if gap is not None and np.any(np.asarray(gap, dtype=float) != 0.0):
            raise InputError("bearing_gap_m: a bearing given as a force-deflection table has no fit gap; "
                             "drop the bearing_gap_m column")
        force = require_positive("force_N", force, "N")
        top = self.force_N[-1]
        if np.any(force > top):
            bad = float(np.max(force))
            raise InputError(f"force_N = {bad:g} N is beyond the bearing's force-deflection table (up to {top:g} N); "
                             "measure the curve further or lower the force")
        knots_F = np.r_[0.0, self.force_N]
        knots_d = np.r_[0.0, self.deflection_m]
        k = np.clip(np.searchsorted(knots_F, force, side="left"), 1, knots_F.size - 1)
        lo, hi = knots_d[k - 1].copy(), knots_d[k].copy()
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            below = self._curve(mid) < force
            lo = np.where(below, mid, lo)
            hi = np.where(below, hi, mid)
        delta = 0.5 * (lo + hi)
        return delta, self._curve(delta, 1)

    def extended_deflection(self, force) -> np.ndarray:
        """Deflection [m] at the force [N] > 0 on the curve continued beyond the table with its last tangent
        (the rig's transients; :meth:`deflection` refuses forces beyond the table)."""
        force = np.asarray(force, dtype=float)
        top = self.force_N[-1]
        inside = np.minimum(force, top)
        delta = self.deflection(inside)[0]
        last_k = float(self._curve(self.deflection_m[-1], 1))
        return np.where(force > top, self.deflection_m[-1] + (force - top) / last_k, delta)

    def force_2d(self, x, y, gap=None) -> tuple[np.ndarray, np.ndarray]:
        """Restoring force (Fx, Fy) [N] along the displacement (x, y) [m]: F(r) r_hat."""
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        r = np.hypot(x, y)
        F, _ = self._force(r)
        scale = np.divide(F, r, out=np.zeros_like(r), where=r > 0)
        return scale * x, scale * y

    def tangent_2d(self, x, y, gap=None) -> np.ndarray:
        """d(Fx, Fy)/d(x, y) [N/m]: F'(r) along r_hat, F(r)/r across it."""
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        r = np.hypot(x, y)
        F, k = self._force(r)
        k0 = float(self._curve(0.0, 1))
        secant = np.divide(F, r, out=np.full_like(r, k0), where=r > 0)
        safe = np.where(r > 0, r, 1.0)
        cx, cy = np.where(r > 0, x / safe, 1.0), np.where(r > 0, y / safe, 0.0)
        K = np.empty(np.shape(r) + (2, 2))
        K[..., 0, 0] = k * cx * cx + secant * cy * cy
        K[..., 1, 1] = k * cy * cy + secant * cx * cx
        K[..., 0, 1] = K[..., 1, 0] = (k - secant) * cx * cy
        return K


@dataclass(frozen=True)
class NoBearing(_Gapless):
    """No bearing: the damper journal is the loaded part, the series element rigid (deflection 0).

    The network's support is then its parallel branch, Z_s = Z_p; the rig moves shaft and journal
    as one body. Forces and deflections of this element are 0, its stiffness infinite.
    """

    rigid: ClassVar[bool] = True
    force_range: ClassVar[tuple] = (0.0, np.inf)

    def deflection(self, force, gap=None) -> tuple[np.ndarray, np.ndarray]:
        if gap is not None and np.any(np.asarray(gap, dtype=float) != 0.0):
            raise InputError("bearing_gap_m: the support has no bearing, so no bearing gap; drop the bearing_gap_m "
                             "column")
        force = require_positive("force_N", force, "N")
        return np.zeros_like(force), np.full_like(force, np.inf)

    def orbit_force(self, delta, gap=None) -> tuple[np.ndarray, np.ndarray]:
        delta = np.asarray(delta, dtype=float)
        return np.zeros_like(delta), np.zeros_like(delta)


def is_rigid(bearing: Bearing) -> bool:
    """True where the series bearing is rigid (:class:`NoBearing`)."""
    return bool(bearing.rigid)


def bearing_gap(bearing: Bearing) -> float | None:
    """The bearing's fit clearance [m], or None where it has none (a table bearing, no bearing)."""
    return bearing.gap


__all__ = [
    "J_R_ZERO_CLEARANCE",
    "Bearing",
    "ElasticBearing",
    "Gap",
    "NoBearing",
    "RadialBallBearing",
    "TableBearing",
    "bearing_gap",
    "is_rigid",
]
