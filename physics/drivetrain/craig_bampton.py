"""Craig-Bampton component mode synthesis (Craig & Bampton, AIAA J. 6, 1968).

The DOFs of a component split into interface (boundary) DOFs b, kept physically, and
interior DOFs i. The Ritz basis is

    u = T q,  T = [[I,            0   ],        q = [u_b, eta]
                   [-K_ii^-1 K_ib, Phi_i]]

with the constraint (static) modes Psi = -K_ii^-1 K_ib and ``n_modes`` fixed-interface
normal modes Phi_i of (K_ii, M_ii), mass normalised. ``n_modes = 0`` is Guyan's static
condensation. The reduced matrices are T^T K T and T^T M T; the constraint modes span the
rigid-body motions, so they are kept exactly, static loads on the interface are reproduced
exactly, and by Rayleigh-Ritz the eigenvalues converge from above as modes are added.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
import scipy.linalg as sla

from physics.numerics.checks import InputError


@dataclass(frozen=True)
class CraigBamptonReduction:
    """A component reduced by Craig-Bampton.

    Attributes
    ----------
    K, M : arrays (n_b + n_modes, n_b + n_modes)
        Reduced stiffness and mass; coordinates q = [u_b (physical), eta (modal)].
    T : array (n, n_b + n_modes)
        Basis mapping q to the full DOFs in their original order.
    boundary : array (n_b,)
        Full-model indices of the interface DOFs (order of q's first block).
    fixed_interface_omega : array (n_modes,)
        Circular frequencies of the fixed-interface modes [rad/s].
    """

    K: np.ndarray
    M: np.ndarray
    T: np.ndarray
    boundary: np.ndarray
    fixed_interface_omega: np.ndarray

    @property
    def n_boundary(self) -> int:
        return int(self.boundary.size)

    @property
    def n_modes(self) -> int:
        return int(self.fixed_interface_omega.size)

    def expand(self, q: np.ndarray) -> np.ndarray:
        """Full-model displacements from reduced coordinates, (..., n_b + n_modes) -> (..., n)."""
        return np.asarray(q) @ self.T.T

    def to_frame(self) -> pd.DataFrame:
        """Fixed-interface modes: index and frequency [Hz]."""
        return pd.DataFrame(
            {"mode": np.arange(self.n_modes), "fixed_interface_frequency_Hz": self.fixed_interface_omega / (2 * np.pi)}
        )


def craig_bampton(K: np.ndarray, M: np.ndarray, boundary: np.ndarray, n_modes: int) -> CraigBamptonReduction:
    """Reduce (K, M) to the interface DOFs ``boundary`` plus ``n_modes`` fixed-interface modes.

    Parameters
    ----------
    K, M : arrays (n, n)
        Symmetric stiffness (positive semi-definite) and mass (positive definite).
    boundary : array of int (n_b,)
        Interface DOF indices; with them held the interior must be fixed (K_ii non-singular).
    n_modes : int
        Fixed-interface modes to keep, 0 <= n_modes <= n - n_b (0: Guyan).

    Raises
    ------
    ValueError
        On shape mismatch, repeated or out-of-range boundary DOFs, a mode count outside
        the valid range, or a singular interior stiffness.
    """
    K = np.asarray(K, dtype=float)
    M = np.asarray(M, dtype=float)
    n = K.shape[0]
    if K.shape != (n, n) or M.shape != (n, n):
        raise InputError(f"K {K.shape} and M {M.shape} must be square matrices of one size")
    b = np.asarray(boundary, dtype=int).ravel()
    if b.size == 0 or np.unique(b).size != b.size or b.min() < 0 or b.max() >= n:
        raise InputError(f"boundary must list distinct DOF indices in [0, {n - 1}], got {b.tolist()}")
    interior = np.setdiff1d(np.arange(n), b)
    if not 0 <= int(n_modes) <= interior.size:
        raise InputError(f"n_modes = {n_modes} is outside the valid range [0, {interior.size}]")
    Kii = K[np.ix_(interior, interior)]
    Kib = K[np.ix_(interior, b)]
    try:
        factor = sla.cho_factor(Kii)
    except np.linalg.LinAlgError as error:
        raise InputError(
            "the interior stiffness K_ii is singular: the interface DOFs do not fix the component "
            "(add the DOFs of a rigid-body motion to the boundary)"
        ) from error
    psi = -sla.cho_solve(factor, Kib)
    if n_modes:
        w2, phi = sla.eigh(Kii, M[np.ix_(interior, interior)], subset_by_index=[0, int(n_modes) - 1])
    else:
        w2, phi = np.zeros(0), np.zeros((interior.size, 0))
    T = np.zeros((n, b.size + int(n_modes)))
    T[b, np.arange(b.size)] = 1.0
    T[np.ix_(interior, np.arange(b.size))] = psi
    T[np.ix_(interior, b.size + np.arange(int(n_modes)))] = phi
    Kr = T.T @ K @ T
    Mr = T.T @ M @ T
    return CraigBamptonReduction(
        K=0.5 * (Kr + Kr.T), M=0.5 * (Mr + Mr.T), T=T, boundary=b, fixed_interface_omega=np.sqrt(np.maximum(w2, 0.0))
    )


def node_dofs(nodes: np.ndarray) -> np.ndarray:
    """The six DOF indices of each node, flattened: nodes (k,) -> (6 k,)."""
    return (6 * np.asarray(nodes, dtype=int)[:, None] + np.arange(6)[None, :]).ravel()
