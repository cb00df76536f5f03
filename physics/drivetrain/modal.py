"""Modal analysis of the drivetrain, mode tracking and veering.

* undamped modes of (K, M) for a stack of load points: M is load independent, so one
  Cholesky factor M = L L^T turns every K into L^-1 K L^-T and a single batched
  ``numpy.linalg.eigh`` solves all load steps;
* damped modes from the state-space eigenproblem of [[0, I], [-M^-1 K, -M^-1 C]]:
  s = -zeta w_n +- i w_n sqrt(1 - zeta^2), so w_n = |s|, zeta = -Re(s) / |s|, f_d = Im(s) / 2 pi;
* labels from the modal strain-energy split: the share of phi^T K phi stored in the shaft
  (Craig-Bampton) stiffness is the flexible fraction; rigid < 0.2 <= combined <= 0.8 < flexible,
  and a damping ratio above 28 % overrides with "damped" (the seed's Table 2 calls modes of
  9.5-15.3 % rigid or combined and "damped" only from 41.3 %);
* the mass-weighted MAC, tracking across load steps, veering / crossing detection and the local
  two-mode fit live in :mod:`physics.drivetrain.tracking` (re-exported here, where callers import them).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
import scipy.linalg as sla

from physics.drivetrain.damping import damping_ratios
from physics.drivetrain.threads import one_blas_thread
from physics.drivetrain.tracking import (  # noqa: F401  (the names callers import from here)
    PairEvent,
    VeeringFit,
    detect_events,
    fit_veering,
    mac,
    track_modes,
    veering_branches,
)
from physics.numerics.checks import InputError, InputTypeError

# the classes of [E-bike drive units, Table 2]; thresholds and reasons in docs/drivetrain-model.md ("Mode labels")
RIGID_BELOW = 0.2  # share of the strain energy in the shafts' elastic deformation
FLEXIBLE_ABOVE = 0.8
DAMPED_ABOVE = 0.28  # between the seed's most damped non-"damped" mode (15.3 %) and its least damped "damped" (41.3 %)
SINGULAR_BELOW_RAD2 = (2 * np.pi * 0.1) ** 2  # a mode below 0.1 Hz: a free rigid-body motion


@dataclass(frozen=True)
class ModalResult:
    """Modes of a batch of load points (sorted by undamped frequency at each point).

    For an array of torques every array has the load-point axis first; for a scalar torque it has
    none (``modal(torque_Nm=2.0).frequency_Hz`` is (m,)); :meth:`batch` gives either with the axis.

    Attributes
    ----------
    torque_Nm : array (n,)
        Output torque of each load point [N m].
    frequency_Hz : array (n, m)
        Undamped natural frequencies [Hz].
    damped_frequency_Hz : array (n, m)
        Damped frequencies f_u sqrt(1 - zeta^2) [Hz].
    damping_ratio : array (n, m)
        Modal damping ratios [-].
    flexible_fraction : array (n, m)
        Share of the modal strain energy in the shafts' elastic deformation [-].
    label : array of str (n, m)
        rigid / flexible / combined / damped.
    dominant_body, dominant_motion : arrays of str (n, m)
        Body and motion (axial, lateral, torsion, tilt, modal) holding most kinetic energy.
    shapes : array (n, dof, m)
        Mass-normalised mode shapes.
    """

    torque_Nm: np.ndarray
    frequency_Hz: np.ndarray
    damped_frequency_Hz: np.ndarray
    damping_ratio: np.ndarray
    flexible_fraction: np.ndarray
    label: np.ndarray
    dominant_body: np.ndarray
    dominant_motion: np.ndarray
    shapes: np.ndarray

    def at(self, i: int) -> ModalResult:
        """The load point i as a batch of one (arrays keep the load-point axis, length 1)."""
        return ModalResult(**{k: self.batch(k)[i : i + 1] for k in self.__dataclass_fields__})

    def point(self, i: int) -> ModalResult:
        """The load point i alone (arrays without the load-point axis, as for a scalar torque)."""
        return ModalResult(**{k: self.batch(k)[i] for k in self.__dataclass_fields__})

    def batch(self, name: str) -> np.ndarray:
        """The field ``name`` with the load-point axis, whether or not the result is of one scalar point."""
        value = np.asarray(getattr(self, name))
        return value[None] if np.ndim(self.torque_Nm) == 0 else value

    def to_frame(self) -> pd.DataFrame:
        """One row per load point and mode."""
        n, m = self.batch("frequency_Hz").shape
        return pd.DataFrame(
            {
                "torque_Nm": np.repeat(self.batch("torque_Nm"), m),
                "mode": np.tile(np.arange(m), n),
                "frequency_Hz": self.batch("frequency_Hz").ravel(),
                "damped_frequency_Hz": self.batch("damped_frequency_Hz").ravel(),
                "damping_ratio": self.batch("damping_ratio").ravel(),
                "flexible_fraction": self.batch("flexible_fraction").ravel(),
                "label": self.batch("label").ravel(),
                "dominant_body": self.batch("dominant_body").ravel(),
                "dominant_motion": self.batch("dominant_motion").ravel(),
            }
        )


def inverse_mass_factor(M: np.ndarray) -> np.ndarray:
    """L^-1 of the Cholesky factor M = L L^T, of one mass (dof, dof) or a stack (n, dof, dof)."""
    L = np.linalg.cholesky(M)
    if M.ndim == 2:
        return sla.solve_triangular(L, np.eye(M.shape[0]), lower=True)
    return np.linalg.solve(L, np.broadcast_to(np.eye(M.shape[-1]), M.shape))


def undamped_modes(K: np.ndarray, M: np.ndarray, Linv: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues w^2 (n, m) and mass-normalised shapes (n, dof, m) of stacked K (n, dof, dof) and
    M (dof, dof) (one mass for all) or (n, dof, dof) (one per load point).

    ``Linv``: :func:`inverse_mass_factor` of M where the caller keeps it (the model's mass does not
    change with the load). Raises ``ValueError`` for a singular assembly: a mode below 0.1 Hz or at
    round-off level.
    """
    Linv = inverse_mass_factor(M) if Linv is None else Linv
    LinvT = np.swapaxes(Linv, -1, -2)
    Kt = Linv @ K @ LinvT
    lam, psi = np.linalg.eigh(0.5 * (Kt + np.swapaxes(Kt, -1, -2)))
    scale = np.abs(lam).max(axis=-1, keepdims=True)
    bad = lam[..., 0] <= np.maximum(SINGULAR_BELOW_RAD2, 1e-15 * scale[..., 0])
    if np.any(bad):
        i = int(np.argmax(bad))
        raise InputError(
            f"singular assembly at load point {i}: the stiffness is not positive definite "
            f"(lowest eigenvalue {lam[i, 0]:.3g} of {scale[i, 0]:.3g}); a rigid-body motion is unconstrained "
            "(check the chain, bushing and bearing stiffnesses)"
        )
    return lam, LinvT @ psi


def state_space_modes(K: np.ndarray, C: np.ndarray, M: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Natural frequencies w_n = |s| [rad/s] and damping ratios (n, m) from the first-order eigenproblem.

    The eigenvalues with Im s > 0, sorted by |s|; overdamped pairs (real s) are not expected here
    and raise ``ValueError``.
    """
    n_dof = M.shape[0]
    Minv = np.linalg.inv(M)
    A = np.zeros(K.shape[:-2] + (2 * n_dof, 2 * n_dof))
    A[..., :n_dof, n_dof:] = np.eye(n_dof)
    A[..., n_dof:, :n_dof] = -Minv @ K
    A[..., n_dof:, n_dof:] = -Minv @ C
    s: np.ndarray = np.linalg.eigvals(A)
    s = np.sort_complex(np.where(s.imag > 0, s, np.nan + 0j))
    order = np.argsort(np.abs(s), axis=-1)
    s = np.take_along_axis(s, order, -1)[..., :n_dof]
    if np.any(~np.isfinite(s)):
        raise InputError(
            "a mode is overdamped (real state-space eigenvalue); damping ratios above 1 are outside this model"
        )
    w = np.abs(s)
    return w, -s.real / w


MAX_RESULT_BYTES = 2 * 2**30  # the mode shapes of one call (n dof^2 floats) may hold at most 2 GiB
CHUNK = 256  # load points assembled and solved at once (bounds the working memory)


def check_torques(torque_Nm) -> tuple[np.ndarray, bool]:
    """The torques as a 1-D float array and whether a scalar was given; clear errors otherwise."""
    if isinstance(torque_Nm, (str, bytes)) or (isinstance(torque_Nm, np.ndarray) and torque_Nm.dtype.kind in "USO"):
        raise InputTypeError(f"torque_Nm = {torque_Nm!r}: give the output torque [N m] as a number or an array of "
                        "numbers, not text")
    T = np.asarray(torque_Nm)
    listed = list(torque_Nm) if isinstance(torque_Nm, (list, tuple)) else []
    if T.dtype.kind == "b" or isinstance(torque_Nm, (bool, np.bool_)) or any(
            isinstance(t, (bool, np.bool_)) for t in listed):
        raise InputTypeError(f"torque_Nm = {torque_Nm!r} holds booleans; give the output torque as numbers [N m]")
    if T.dtype.kind not in "iuf":
        raise InputTypeError(f"torque_Nm has dtype {T.dtype}; give numbers [N m]")
    if T.size == 0:
        raise InputError("torque_Nm is empty; give at least one output torque [N m]")
    if T.ndim > 1:
        raise InputError(f"torque_Nm has shape {T.shape}; give a scalar or a 1-D array of output torques [N m] "
                         "(flatten a grid with .ravel() and reshape the results)")
    return np.atleast_1d(T.astype(float)), T.ndim == 0


def _chunks(model, torque_Nm, scales: dict):
    """(torques, scales) of the chunks of at most :data:`CHUNK` load points; the size check first."""
    T = torque_Nm
    size = T.size * model.n_dof**2 * 8
    if size > MAX_RESULT_BYTES:
        raise InputError(
            f"modal of {T.size} load points would hold {size / 2**30:.1f} GiB of mode shapes (limit "
            f"{MAX_RESULT_BYTES / 2**30:.0f} GiB, {MAX_RESULT_BYTES // (model.n_dof**2 * 8)} load points at "
            f"~5 ms each); split torque_Nm into batches"
        )
    for start in range(0, T.size, CHUNK):
        sl = slice(start, start + CHUNK)
        yield T[sl], {k: (v[sl] if np.ndim(v) == 1 and np.size(v) == T.size else v) for k, v in scales.items()}


def modal_analysis(model, torque_Nm, *, damped: bool | str = True, **scales) -> ModalResult:
    """Modes of ``model`` (a DrivetrainModel) at the output torque(s) [N m].

    A scalar torque gives arrays without the load-point axis (frequency_Hz (m,), shapes (dof, m));
    a 1-D array gives the batch (leading axis n). ``damped``: True (default) the state-space
    damping ratios by the fast exact block (:mod:`physics.drivetrain.damping`, ``"fast"``),
    ``"state-space"`` all modes in one state matrix, False the modal projection
    zeta = phi^T C phi / (2 w). Load points are solved in chunks of :data:`CHUNK`; a call whose
    mode shapes would exceed :data:`MAX_RESULT_BYTES` is refused (split the torques).
    BLAS runs single-threaded here (:mod:`physics.drivetrain.threads`): for a stack of ~100 x 100
    problems threads only contend (5x slower on a shared 2-core machine).
    """
    T, scalar = check_torques(torque_Nm)
    method = ("fast" if damped else "projection") if isinstance(damped, bool) else damped
    with one_blas_thread():
        parts = [_modal_analysis(model, t, method, chunk) for t, chunk in _chunks(model, T, scales)]
    res = parts[0] if len(parts) == 1 else ModalResult(
        **{k: np.concatenate([getattr(r, k) for r in parts]) for k in ModalResult.__dataclass_fields__})
    return res.point(0) if scalar else res


def undamped_frequencies(model, torque_Nm, **scales) -> tuple[np.ndarray, np.ndarray]:
    """Undamped frequencies [Hz] (n, m) and mass-normalised shapes (n, dof, m) at the torques (1-D):
    the ``frequency_Hz`` and ``shapes`` of :func:`modal_analysis`, bit for bit, without the damping,
    the labels and the energy split that a sweep over loads and stiffnesses does not use (they cost
    as much as the eigen-solve)."""
    T, _ = check_torques(np.atleast_1d(torque_Nm))
    frequency, shapes = [], []
    with one_blas_thread():
        for t, chunk in _chunks(model, T, scales):
            lam, phi = undamped_modes(model.stiffness(t, **chunk), model.layout.M, model.inverse_mass_factor)
            frequency.append(np.sqrt(lam) / (2 * np.pi))
            shapes.append(phi)
    return np.concatenate(frequency), np.concatenate(shapes)


def _modal_analysis(model, torque_Nm, method: str, scales: dict) -> ModalResult:
    asm = model.assemble(torque_Nm, **scales)
    lam, phi = undamped_modes(asm.K, asm.M, model.inverse_mass_factor)
    w = np.sqrt(lam)
    zeta = damping_ratios(lam, phi, asm.C, method)
    strain = np.sum(phi * (asm.K_shaft @ phi), axis=1)
    flexible = np.clip(strain / lam, 0.0, 1.0)
    label = np.where(flexible < RIGID_BELOW, "rigid", np.where(flexible > FLEXIBLE_ABOVE, "flexible", "combined"))
    label = np.where(zeta > DAMPED_ABOVE, "damped", label).astype(object)
    kinetic = phi * (asm.M @ phi)  # (n, dof, m), sums to 1 over dof
    body, motion = body_motion_energy(model, kinetic)
    return ModalResult(
        torque_Nm=asm.torque_Nm,
        frequency_Hz=w / (2 * np.pi),
        damped_frequency_Hz=w / (2 * np.pi) * np.sqrt(np.clip(1 - zeta**2, 0.0, 1.0)),
        damping_ratio=zeta,
        flexible_fraction=flexible,
        label=label,
        dominant_body=body,
        dominant_motion=motion,
        shapes=phi,
    )


def energy_groups(labels) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The (body, motion) groups of the DOF ``labels``, sorted: indicator P (G, dof), bodies (G,), motions (G,)."""
    groups = sorted(set(labels))
    P = np.zeros((len(groups), len(labels)))
    for j, lab in enumerate(labels):
        P[groups.index(lab), j] = 1.0
    return P, np.array([g[0] for g in groups], dtype=object), np.array([g[1] for g in groups], dtype=object)


def body_motion_energy(model, kinetic: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The (body, motion) group with the largest kinetic-energy share of each mode (the groups are
    the model's, kept: they do not change with the load)."""
    P, bodies, motions = model.energy_groups
    share = P @ kinetic
    best = np.argmax(share, axis=1)
    return bodies[best], motions[best]


def effective_stiffness(K: np.ndarray, M: np.ndarray, flexible: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """Schur complement of the dynamic stiffness onto the non-flexible coordinates [E-bike drive units, Eq. 14].

    K_eff(w) = D_rr - D_rf D_ff^-1 D_fr with D = K - w^2 M; its limits are Eq. 15
    (w -> 0: K_rr - K_rf K_ff^-1 K_fr) and Eq. 16 (w -> inf: -w^2 (M_rr - M_rf M_ff^-1 M_fr)).

    Parameters
    ----------
    K, M : arrays (dof, dof)
    flexible : array of int
        Indices of the flexible (modal) coordinates f; the rest are r.
    omega : array (k,)
        Circular frequencies [rad/s].

    Returns
    -------
    array (k, n_r, n_r)
    """
    f = np.asarray(flexible, dtype=int)
    r = np.setdiff1d(np.arange(K.shape[0]), f)
    w2 = np.asarray(omega, float).reshape(-1, 1, 1) ** 2
    D = K[None] - w2 * M[None]
    Drr, Drf, Dff = D[:, r][:, :, r], D[:, r][:, :, f], D[:, f][:, :, f]
    return Drr - Drf @ np.linalg.solve(Dff, np.swapaxes(Drf, 1, 2))


