"""Modal damping of the drivetrain: exact state-space eigenvalues, fast where it is exact enough.

The damping C = beta_shaft K_shaft + G^T diag(beta k) G is stiffness proportional per element
but not for the assembly: in the mass-normalised undamped modes phi the modal damping matrix
C_m = phi^T C phi is far from diagonal (off-diagonal terms up to 0.8 sqrt(c_ii c_jj) in the
reference), so the modal projection zeta_i = c_ii / (2 w_i) misses the state-space damping by up
to 0.065 absolute. The eigenvalues s of the quadratic problem (s^2 I + s C_m + diag(w^2)) x = 0
are those of the state matrix [[0, I], [-diag(w^2), -C_m]] (2 m x 2 m):

* ``"state-space"``: all m modes in one state matrix (exact; ~25 ms a load point here);
* ``"fast"`` (default): the state matrix of the lowest b modes only, b set at the widest spectral
  gap (smallest ratio f_(b+1) / f_b over the load points being the largest) among the modes
  from :data:`EXACT_BAND_HZ`; each eigenvalue is corrected to first order for the modes left out,
  ds = s^2 sum_q (c_q^T x)^2 / (s^2 + s c_qq + w_q^2) / (x^T (2 s I + C_bb) x) (the Schur complement
  of the left-out block with its diagonal, x normalised by the transposed product since C_m is
  symmetric). The modes above b (beyond twice the seed's 10 kHz band) keep the projection;
* ``"projection"``: zeta_i = c_ii / (2 w_i) for every mode (light, proportional damping only).

Each complex eigenvalue belongs to the undamped mode that holds most of its eigenvector x
(a Hungarian assignment where two modes share one), so zeta stays with its mode's shape.
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

from physics.numerics.checks import InputError

EXACT_BAND_HZ = (15.0e3, 30.0e3)  # the exact block ends at the widest gap in here: 1.5-3x the seed's 10 kHz band
METHODS = ("fast", "state-space", "projection")


def exact_block_size(frequency_Hz: np.ndarray, band_Hz=EXACT_BAND_HZ) -> int:
    """Number b of lowest modes solved exactly: the widest spectral gap f_b / f_(b-1) with f_b in the band.

    ``frequency_Hz`` (n, m) sorted; the gap is the smallest over the load points (one b for all).
    """
    f = np.asarray(frequency_Hz, float)
    ratio = (f[:, 1:] / f[:, :-1]).min(axis=0)  # gap above mode j (index j + 1 is the first left out)
    lo, hi = band_Hz
    inside = np.flatnonzero((f[:, 1:].min(axis=0) >= lo) & (f[:, :-1].max(axis=0) <= hi))
    if inside.size == 0:
        return int(f.shape[1])  # no mode in the band: a small model, solve it all
    return int(inside[np.argmax(ratio[inside])] + 1)


def _assign(weight: np.ndarray) -> np.ndarray:
    """Eigenvalue column (n, b) of each mode: the eigenvector's dominant mode, Hungarian where it is shared.

    ``weight`` (n, b, k): share of mode i in eigenvector j (the k >= b eigenvalues with Im s > 0 and -1 others).
    """
    col = np.argmax(weight, axis=2)  # (n, b): each mode's strongest eigenvector
    ordered = np.sort(col, axis=1)
    clash = np.flatnonzero((ordered[:, 1:] == ordered[:, :-1]).any(axis=1))
    for t in clash:  # only the load points where two modes claim one eigenvalue
        rows, cols = linear_sum_assignment(-weight[t])
        col[t, rows] = cols
    return col


def block_eigenvalues(lam: np.ndarray, Cm: np.ndarray, b: int, correct: bool = True) -> np.ndarray:
    """Complex eigenvalues s (n, b) of the lowest b modes, each on its undamped mode.

    ``lam`` (n, m) undamped w^2 [rad^2/s^2], ``Cm`` (n, m, m) modal damping [1/s]. With ``correct``
    the first-order Schur correction for the m - b modes left out is added.
    """
    n, m = lam.shape
    A = np.zeros((n, 2 * b, 2 * b))
    A[:, :b, b:] = np.eye(b)
    A[:, b:, :b] = -lam[:, None, :b] * np.eye(b)
    A[:, b:, b:] = -Cm[:, :b, :b]
    s, V = np.linalg.eig(A)
    upper = s.imag > 0
    if np.any(upper.sum(axis=1) < b):
        raise InputError(
            "a mode is overdamped (real state-space eigenvalue); damping ratios above 1 are outside this model"
        )
    X = V[:, :b, :]  # displacement part of the state eigenvectors (n, b, 2b)
    weight = np.abs(X) ** 2
    weight = np.where(upper[:, None, :], weight / weight.sum(axis=1, keepdims=True), -1.0)
    col = _assign(weight)
    s = np.take_along_axis(s, col, axis=1)
    if correct and b < m:
        X = np.take_along_axis(X, col[:, None, :], axis=2)  # (n, b, b): eigenvector of mode i in column i
        cx = np.einsum("npq,npi->nqi", Cm[:, :b, b:], X)  # c_q^T x (n, m - b, b)
        c_qq = np.einsum("nqq->nq", Cm[:, b:, b:])
        D = s[:, None, :] ** 2 + s[:, None, :] * c_qq[:, :, None] + lam[:, b:, None]
        den = np.einsum("npi,npi->ni", X, 2 * s[:, None, :] * X + Cm[:, :b, :b] @ X)
        s = s + s**2 * np.sum(cx**2 / D, axis=1) / den
    return s


def damping_ratios(lam: np.ndarray, phi: np.ndarray, C: np.ndarray, method: str = "fast") -> np.ndarray:
    """Damping ratios (n, m) of the undamped modes (w^2 ``lam`` (n, m), mass-normalised ``phi`` (n, dof, m))
    under the damping C (n, dof, dof), by ``method`` (module docstring)."""
    if method not in METHODS:
        raise InputError(f"damping method {method!r}; give one of {list(METHODS)}")
    w = np.sqrt(lam)
    Cm = np.swapaxes(phi, 1, 2) @ (C @ phi)
    zeta = np.einsum("nii->ni", Cm) / (2 * w)
    if method == "projection":
        return zeta
    m = lam.shape[1]
    b = m if method == "state-space" else exact_block_size(w / (2 * np.pi))
    s = block_eigenvalues(lam, 0.5 * (Cm + np.swapaxes(Cm, 1, 2)), b)
    zeta = zeta.copy()
    zeta[:, :b] = -s.real / np.abs(s)
    return zeta
