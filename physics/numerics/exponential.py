"""Exponential time differencing RK4 (Cox & Matthews 2002) helpers for 2 x 2 symmetric linear parts.

For y' = L y + N(t, y) with L = -S, S symmetric positive semi-definite (batch, 2, 2):

    a = e^{Lh/2} y + (h/2) phi1(Lh/2) N(y),        b = e^{Lh/2} y + (h/2) phi1(Lh/2) N(a)
    c = e^{Lh/2} a + (h/2) phi1(Lh/2) (2 N(b) - N(y))
    y+ = e^{Lh} y + h [f1(Lh) N(y) + 2 f2(Lh) (N(a) + N(b)) + f3(Lh) N(c)]

with phi1(z) = (e^z - 1)/z and f1..f3 of Cox & Matthews; at z = 0 this is classical RK4. The matrix
functions are taken on the eigenvalues of S in closed form; Taylor series replace the direct forms
for |z| < 0.1, where those cancel.
"""
from __future__ import annotations

import numpy as np


def eigen_2x2(S: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Eigenvalues (lam1 >= lam2) and the rotation (cos, sin) of symmetric 2 x 2 matrices (batch, 2, 2)."""
    a, b, c = S[..., 0, 0], S[..., 0, 1], S[..., 1, 1]
    mean, half = 0.5 * (a + c), np.hypot(0.5 * (a - c), b)
    theta = 0.5 * np.arctan2(2.0 * b, a - c)
    return mean + half, mean - half, np.cos(theta), np.sin(theta)


_SERIES = {  # Taylor coefficients about z = 0 (cancellation-free for |z| < 0.1)
    "phi1": (1.0, 1 / 2, 1 / 6, 1 / 24, 1 / 120, 1 / 720),
    "f1": (1 / 6, 1 / 6, 3 / 40, 1 / 45, 5 / 1008, 1 / 1120),
    "f2": (1 / 6, 1 / 12, 1 / 40, 1 / 180, 1 / 1008, 1 / 6720),
    "f3": (1 / 6, 0.0, -1 / 120, -1 / 360, -1 / 1680, -1 / 10080),
}


LIMITS_AT_ZERO = {"E": 1.0, "E_half": 1.0, "phi1_half": 1.0, "f1": 1 / 6, "f2": 1 / 6, "f3": 1 / 6}


def etd_functions(z: np.ndarray) -> dict:
    """exp(z), exp(z/2), phi1(z/2) and the ETDRK4 weights f1, f2, f3 of Cox & Matthews (2002), z <= 0."""
    small = np.abs(z) < 0.1
    zs = np.where(small, 1.0, z)  # direct forms only where they do not cancel
    ez, ez2 = np.exp(z), np.exp(0.5 * z)

    def series(name: str, x: np.ndarray) -> np.ndarray:
        return np.polyval(_SERIES[name][::-1], x)

    direct = {
        "phi1_half": (np.exp(0.5 * zs) - 1.0) / (0.5 * zs),
        "f1": (-4.0 - zs + np.exp(zs) * (4.0 - 3.0 * zs + zs * zs)) / zs**3,
        "f2": (2.0 + zs + np.exp(zs) * (zs - 2.0)) / zs**3,
        "f3": (-4.0 - 3.0 * zs - zs * zs + np.exp(zs) * (4.0 - zs)) / zs**3,
    }
    out = {"E": ez, "E_half": ez2}
    out["phi1_half"] = np.where(small, series("phi1", 0.5 * z), direct["phi1_half"])
    for name in ("f1", "f2", "f3"):
        out[name] = np.where(small, series(name, z), direct[name])
    return out
