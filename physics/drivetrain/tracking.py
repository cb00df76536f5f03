"""Mode tracking and veering of the drivetrain: the mass-weighted MAC, tracking across load steps
and the two-mode veering model.

* MAC_ij = |phi_i^H M phi_j|^2 / ((phi_i^H M phi_i)(phi_j^H M phi_j)): the coordinates mix metres,
  radians and Craig-Bampton modal amplitudes, so only the mass (kinetic-energy) inner product
  compares shapes physically; without M every coordinate weighs the same whatever its unit;
* tracking across load steps by the Hungarian method on 1 - MAC;
* a veering: the gap of two frequency-sorted neighbours has a local minimum above zero while
  their identities exchange; a crossing: identities carry straight through. Near a veering
  lambda+- = (a + b)/2 +- sqrt(((a - b)/2)^2 + c^2) with a, b smooth: fitted locally, gap 2|c|.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares, linear_sum_assignment

from physics.drivetrain.threads import one_blas_thread
from physics.numerics.checks import InputError


def mac(phi_a: np.ndarray, phi_b: np.ndarray, M: np.ndarray | None = None) -> np.ndarray:
    """Modal assurance criterion |a_i^H M b_j|^2 / ((a_i^H M a_i)(b_j^H M b_j)), mass weighted with M.

    Shapes (..., dof, m) and (..., dof, k) give (..., m, k); M (dof, dof) the mass matrix (None:
    the identity, the plain MAC of coordinates of one unit).
    """
    with one_blas_thread():
        Mb = phi_b if M is None else np.asarray(M) @ phi_b
        Ma = phi_a if M is None else np.asarray(M) @ phi_a
        cross = np.abs(np.swapaxes(np.conj(phi_a), -1, -2) @ Mb) ** 2  # one BLAS product a step, not einsum's loop
    na = np.einsum("...im,...im->...m", np.conj(phi_a), Ma).real
    nb = np.einsum("...ik,...ik->...k", np.conj(phi_b), Mb).real
    return cross / (na[..., :, None] * nb[..., None, :])


def track_modes(shapes: np.ndarray, M: np.ndarray | None = None) -> np.ndarray:
    """Follow modes through load steps by MAC (Hungarian assignment on 1 - MAC between neighbours).

    Parameters
    ----------
    shapes : array (n_steps, dof, m)
        Mode shapes sorted by frequency at each step.
    M : array (dof, dof), optional
        Mass matrix of the mass-weighted MAC (:func:`mac`); give it for mixed coordinates.

    Returns
    -------
    order : array of int (n_steps, m)
        ``order[t, j]``: the sorted index at step t of the mode that was sorted index j at step 0.
    """
    n, _, m = shapes.shape
    between = mac(shapes[:-1], shapes[1:], M)  # (n - 1, m, m), all neighbour pairs at once
    order = np.zeros((n, m), dtype=int)
    order[0] = np.arange(m)
    for t in range(n - 1):  # sequential by nature: each step continues the previous assignment
        rows, cols = linear_sum_assignment(1.0 - between[t])
        step = np.empty(m, dtype=int)
        step[rows] = cols
        order[t + 1] = step[order[t]]
    return order


@dataclass(frozen=True)
class VeeringFit:
    """Local two-mode model lambda+- = (a + b)/2 +- sqrt(((a - b)/2)^2 + c^2), a, b linear in p.

    Attributes
    ----------
    a0, a1, b0, b1 : float
        a(p) = a0 + a1 (p - p_ref), b(p) = b0 + b1 (p - p_ref) [lambda units, per p unit].
    c : float
        Coupling [lambda units] (>= 0).
    p_ref : float
        Reference parameter of the fit window.
    """

    a0: float
    a1: float
    b0: float
    b1: float
    c: float
    p_ref: float

    @property
    def parameter(self) -> float:
        """Where a = b: the veering (or crossing) parameter."""
        return self.p_ref + (self.b0 - self.a0) / (self.a1 - self.b1)

    @property
    def gap(self) -> float:
        """Minimum eigenvalue gap 2 |c|."""
        return 2.0 * abs(self.c)

    def branches(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return veering_branches(p, self.a0 + self.a1 * (p - self.p_ref), self.b0 + self.b1 * (p - self.p_ref), self.c)


def veering_branches(p, a, b, c) -> tuple[np.ndarray, np.ndarray]:
    """lambda- and lambda+ of the two-mode model for arrays a, b, c (broadcast)."""
    mean = 0.5 * (np.asarray(a) + np.asarray(b))
    root = np.sqrt((0.5 * (np.asarray(a) - np.asarray(b))) ** 2 + np.asarray(c) ** 2)
    return mean - root, mean + root


def fit_veering(p: np.ndarray, lam_lo: np.ndarray, lam_hi: np.ndarray) -> VeeringFit:
    """Least-squares fit of the two-mode model to the sorted pair (lam_lo < lam_hi) over parameters p."""
    p = np.asarray(p, float)
    lo, hi = np.asarray(lam_lo, float), np.asarray(lam_hi, float)
    if p.size < 5 or lo.shape != p.shape or hi.shape != p.shape:
        raise InputError("fit_veering needs at least 5 points of p, lam_lo and lam_hi of one shape")
    p_ref = float(p[np.argmin(hi - lo)])
    span = p[-1] - p[0]
    scale = float(np.mean(hi))
    # a follows the lower branch before the gap minimum and the upper one after it; b the reverse
    a1 = (hi[-1] - lo[0]) / span
    b1 = (lo[-1] - hi[0]) / span
    mid = 0.5 * (lo + hi)[np.argmin(hi - lo)]
    x0 = np.array([mid, a1, mid, b1, 0.5 * float(np.min(hi - lo))]) / scale

    def residual(x):
        lm, lp = veering_branches(p, x[0] + x[1] * (p - p_ref), x[2] + x[3] * (p - p_ref), x[4])
        return np.r_[lm - lo / scale, lp - hi / scale]

    sol = least_squares(residual, x0, x_scale="jac", xtol=1e-14, ftol=1e-14, gtol=1e-14)
    a0, a1, b0, b1, c = sol.x * scale
    return VeeringFit(float(a0), float(a1), float(b0), float(b1), float(abs(c)), p_ref)


@dataclass(frozen=True)
class PairEvent:
    """A close approach of sorted modes k and k + 1 at the grid point ``index``.

    ``kind``: "veering" (identities exchange, gap resolved by the grid), "crossing" (identities
    carry straight through) or "unresolved" (an exchange whose fitted gap is below what the grid
    can tell from a crossing: 2|c| <= |a1 - b1| h / 2, the largest gap that a true crossing sampled
    with the local step h shows at its nearest grid point).
    ``gap`` in lambda units [rad^2/s^2], ``gap_Hz`` = f+ - f- and ``frequency_Hz`` the pair's mean
    at the event.
    """

    kind: str
    lower: int
    index: int
    parameter: float
    gap: float
    fit: VeeringFit | None
    gap_Hz: float = float("nan")
    frequency_Hz: float = float("nan")

    @property
    def mode(self) -> int:
        """The 1-based sorted mode number of the lower mode (the figure's and the tables' numbering)."""
        return self.lower + 1


def _extent(gap: np.ndarray, t: int, window: int) -> tuple[int, int]:
    """Grid range about the gap minimum t: until the gap is 3x the minimum, stops rising, or ``window``."""
    lo = t
    while lo > 0 and t - lo < window and gap[lo] < 3 * gap[t] and gap[lo - 1] > gap[lo]:
        lo -= 1
    hi = t
    while hi < gap.size - 1 and hi - t < window and gap[hi] < 3 * gap[t] and gap[hi + 1] > gap[hi]:
        hi += 1
    return min(lo, t - 1), max(hi, t + 1)


def _hz(lam) -> float:
    return float(np.sqrt(max(float(lam), 0.0)) / (2 * np.pi))


def detect_events(p: np.ndarray, lam: np.ndarray, shapes: np.ndarray, window: int = 4, pairs=None,
                  M: np.ndarray | None = None, band_Hz: tuple[float, float] | None = None) -> list[PairEvent]:
    """Veerings and crossings of frequency-sorted neighbours over the parameter grid p.

    Parameters
    ----------
    p : array (n,)
        Increasing parameter grid (e.g. torque).
    lam : array (n, m)
        Sorted eigenvalues at each point.
    shapes : array (n, dof, m)
        Mode shapes matching ``lam``.
    window : int
        At most this many grid points either side of the gap minimum for the identity test and
        the fit; fewer where the gap reaches 3x its minimum (|a - b| ~ 2.8 c: the shapes have
        exchanged to MAC ~ 0.9) or turns down again.
    pairs : iterable of int, optional
        Lower sorted indices k to examine (default: all neighbours).
    M : array (dof, dof), optional
        Mass matrix of the mass-weighted MAC (give it for mixed coordinates).
    band_Hz : (low, high), optional
        Keep only events whose two modes lie in this band at the gap minimum (the model's valid band).

    A local interior minimum of the gap lam[k + 1] - lam[k] is a *crossing* when MAC tracking
    carries the mode straight through (sorted k becomes k + 1 across the minimum), and a
    *veering* when tracking stays on the sorted branches while the shapes exchange: the larger
    cross MAC (phi_k before with phi_{k+1} after, or phi_{k+1} before with phi_k after) exceeds
    the larger straight one, the fitted a = b lies inside the grid, and the fitted gap exceeds the
    grid's resolution (else *unresolved*, see :class:`PairEvent`).
    """
    p = np.asarray(p, float)
    n, m = lam.shape
    events: list[PairEvent] = []
    for k in range(m - 1) if pairs is None else pairs:
        gap = lam[:, k + 1] - lam[:, k]
        minima = np.flatnonzero((gap[1:-1] < gap[:-2]) & (gap[1:-1] <= gap[2:])) + 1
        for t in map(int, minima):
            f_lo, f_hi = _hz(lam[t, k]), _hz(lam[t, k + 1])
            if band_Hz is not None and not (band_Hz[0] <= f_lo and f_hi <= band_Hz[1]):
                continue
            lo, hi = _extent(gap, t, window)
            sub = shapes[lo : hi + 1][:, :, [k, k + 1]]
            order = track_modes(sub, M)
            ends = mac(sub[0], sub[-1], M)
            # a cascade (one mode veering through several in turn) keeps only one exchanged pair
            exchange = max(ends[0, 1], ends[1, 0]) > max(ends[0, 0], ends[1, 1])
            if order[-1, 0] == 1:
                events.append(PairEvent("crossing", k, int(t), float(p[t]), float(gap[t]), None, f_hi - f_lo,
                                        0.5 * (f_lo + f_hi)))
            elif exchange:
                a, b = max(min(lo, t - 2), 0), min(max(hi, t + 2), n - 1)  # at least 5 points to fit
                fit = fit_veering(p[a : b + 1], lam[a : b + 1, k], lam[a : b + 1, k + 1])
                if not p[a] <= fit.parameter <= p[b]:
                    continue  # a = b outside the fitted window: no approach here
                step = float(np.max(np.diff(p[max(t - 1, 0) : t + 2])))
                resolved = fit.gap > 0.5 * abs(fit.a1 - fit.b1) * step  # the widest gap a sampled crossing shows
                mean = fit.a0 + fit.a1 * (fit.parameter - fit.p_ref)  # a = b there
                lo_hz, hi_hz = _hz(mean - fit.c), _hz(mean + fit.c)
                events.append(PairEvent("veering" if resolved else "unresolved", k, int(t), fit.parameter, fit.gap,
                                        fit, hi_hz - lo_hz, 0.5 * (lo_hz + hi_hz)))
    return events
