"""The orbit-mean force-deflection curve of a four-point-contact bearing, tabulated and inverted.

A circular orbit of the inner ring sweeps the load direction, so the bearing's force-deflection
curve is the mean over it (:meth:`physics.support.bearing.FourPointContactBearing.orbit_force`).
That curve depends on the geometry alone: :class:`ForceDeflectionTable` tabulates it once and
inverts it by cubic Hermite interpolation in log coordinates; :class:`GapForceDeflectionTable`
does it over a grid of gaps, for batches whose gap varies per point. ``bearing`` arguments are
:class:`~physics.support.bearing.FourPointContactBearing` objects.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from scipy.interpolate import CubicHermiteSpline, RectBivariateSpline

from physics.numerics.checks import OutsideValidity, require_in_range


class _Onset(Protocol):
    """What a table asks of its bearing: the contact onset at a gap."""

    def contact_onset(self, gap: np.ndarray | float | None = None) -> np.ndarray: ...

# local cubic powers at s = 0, 1/3, 2/3, 1: the inverse Vandermonde turns 4 x 4 samples of a cell into
# its bicubic coefficients a_mn of sum a_mn s^m t^n
_VANDERMONDE_INV = np.linalg.inv(np.vander(np.linspace(0.0, 1.0, 4), 4, increasing=True))


def _cell_polynomials(spline: RectBivariateSpline, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Bicubic coefficients (n_x - 1, n_y - 1, 4, 4) of an interpolating spline on the uniform data grid (x, y).

    An interpolating bicubic spline (knots at the data points) is one bicubic polynomial per data
    cell: sampled at 4 x 4 points of each cell and inverted exactly (to rounding).
    """
    fine_x = np.linspace(x[0], x[-1], 3 * (x.size - 1) + 1)
    fine_y = np.linspace(y[0], y[-1], 3 * (y.size - 1) + 1)
    values = spline(fine_x, fine_y)
    cells = np.lib.stride_tricks.sliding_window_view(values, (4, 4))[::3, ::3]
    # contiguous, so the per-call gather in _evaluate_cells does not copy the whole table first
    return np.ascontiguousarray(np.einsum("mp,ijpq,nq->ijmn", _VANDERMONDE_INV, cells, _VANDERMONDE_INV))


def _evaluate_cells(cells: np.ndarray, x0: float, dx: float, y0: float, dy: float, x, y) -> np.ndarray:
    """The piecewise bicubic of :func:`_cell_polynomials` at (x, y) (1-D arrays): one gather of 16 per point."""
    nx, ny = cells.shape[:2]
    sx, sy = (x - x0) / dx, (y - y0) / dy
    i = np.clip(sx.astype(np.intp), 0, nx - 1)
    j = np.clip(sy.astype(np.intp), 0, ny - 1)
    s, t = sx - i, sy - j
    a = cells.reshape(nx * ny, 4, 4)[i * ny + j]  # (n, 4, 4)
    inner = ((a[:, :, 3] * t[:, None] + a[:, :, 2]) * t[:, None] + a[:, :, 1]) * t[:, None] + a[:, :, 0]
    return ((inner[:, 3] * s + inner[:, 2]) * s + inner[:, 1]) * s + inner[:, 0]


def _log_grid(n: int) -> np.ndarray:
    """Relative displacement offsets (delta - onset) / D_w: 1e-9 ... 5e-3, log-spaced."""
    return np.logspace(-9.0, np.log10(5e-3), n)


@dataclass(frozen=True)
class ForceDeflectionTable:
    """Orbit-mean force-deflection curve of one geometry, inverted in log coordinates.

    Stores u = log(delta - onset) against v = log F with the exact slope du/dv, so the cubic
    Hermite interpolant is accurate to about 1e-9 relative on the default grid.
    """

    onset: float
    v: np.ndarray
    u: np.ndarray
    log_tangent: np.ndarray
    u_of_v: CubicHermiteSpline = field(repr=False)
    t_of_v: CubicHermiteSpline = field(repr=False)

    @classmethod
    def build(cls, bearing, n: int = 1500, gap: float | None = None) -> ForceDeflectionTable:
        gap = bearing.gap if gap is None else gap
        onset = float(bearing.contact_onset(gap))
        offset = _log_grid(n) * bearing.D_w
        force, tangent = bearing.orbit_force(onset + offset, gap)
        keep = force > 0
        offset, force, tangent = offset[keep], force[keep], tangent[keep]
        v, u = np.log(force), np.log(offset)
        du_dv = force / (offset * tangent)
        log_t = np.log(tangent)
        t_slope = np.gradient(log_t, v)
        return cls(
            onset=onset,
            v=v,
            u=u,
            log_tangent=log_t,
            u_of_v=CubicHermiteSpline(v, u, du_dv),
            t_of_v=CubicHermiteSpline(v, log_t, t_slope),
        )

    def deflection(self, force: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """delta_b [m] and tangent [N/m] at force F [N] (positive, inside the table)."""
        v = np.log(force)
        if np.any(v > self.v[-1]) or np.any(v < self.v[0]):
            raise OutsideValidity(
                f"force_N outside the tabulated range [{np.exp(self.v[0]):.3g}, {np.exp(self.v[-1]):.3g}] N"
            )
        return self.onset + np.exp(self.u_of_v(v)), np.exp(self.t_of_v(v))


@dataclass(frozen=True)
class GapForceDeflectionTable:
    """The orbit-mean curve over a grid of gaps [0, gap_max]: bicubic in (gap, log F).

    The interpolating bicubic spline is stored as one polynomial per grid cell, so a point costs
    one gather and two Horner sums (FITPACK's per-point evaluation took 3x longer on 1e5 points).
    """

    gap_min: float
    gap_max: float
    v_min: float
    v_max: float
    _u: np.ndarray = field(repr=False)  # bicubic cell polynomials of u(gap, v), (n_gap - 1, n_v - 1, 4, 4)
    _t: np.ndarray = field(repr=False)  # and of log tangent
    _onset_of: _Onset = field(repr=False)  # the bearing, for its contact onset at a gap
    n_gap: int = 61
    n_v: int = 400

    @classmethod
    def build(
        cls, bearing, gap_max: float = 30e-6, n_gap: int = 61, n_v: int = 400
    ) -> GapForceDeflectionTable:
        gaps = np.linspace(0.0, gap_max, n_gap)
        tables = [ForceDeflectionTable.build(bearing, gap=float(g)) for g in gaps]
        v_min = max(t.v[0] for t in tables)
        v_max = min(t.v[-1] for t in tables)
        v = np.linspace(v_min, v_max, n_v)
        u = np.array([t.u_of_v(v) for t in tables])
        log_t = np.array([t.t_of_v(v) for t in tables])
        return cls(
            gap_min=0.0,
            gap_max=gap_max,
            v_min=float(v_min),
            v_max=float(v_max),
            _u=_cell_polynomials(RectBivariateSpline(gaps, v, u, kx=3, ky=3), gaps, v),
            _t=_cell_polynomials(RectBivariateSpline(gaps, v, log_t, kx=3, ky=3), gaps, v),
            _onset_of=bearing,
            n_gap=n_gap,
            n_v=n_v,
        )

    def deflection(self, force: np.ndarray, gap: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        # the table's span is the model's validity: a gap or a force beyond it is a point outside the model
        require_in_range("bearing_gap_m", gap, self.gap_min, self.gap_max, unit="m", error=OutsideValidity)
        force, gap = np.broadcast_arrays(np.asarray(force, dtype=float), gap)
        v = np.log(force)
        if np.any(v > self.v_max) or np.any(v < self.v_min):
            raise OutsideValidity(
                f"force_N outside the tabulated range [{np.exp(self.v_min):.3g}, {np.exp(self.v_max):.3g}] N"
            )
        grid = (self.gap_min, (self.gap_max - self.gap_min) / (self.n_gap - 1),
                self.v_min, (self.v_max - self.v_min) / (self.n_v - 1))
        g, w = gap.ravel(), v.ravel()
        u = _evaluate_cells(self._u, *grid, g, w).reshape(force.shape)
        t = _evaluate_cells(self._t, *grid, g, w).reshape(force.shape)
        return self._onset_of.contact_onset(gap) + np.exp(u), np.exp(t)


__all__ = ["ForceDeflectionTable", "GapForceDeflectionTable"]
