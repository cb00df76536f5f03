"""Generalised-alpha time integration (Chung & Hulbert 1993) of M q'' + C q' + K q = B u(t).

The scheme (HHT-alpha is the member with alpha_m = 0) advances q, v = q', a = q'' by

    q_{n+1} = q_n + h v_n + h^2 [(1/2 - beta) a_n + beta a_{n+1}]
    v_{n+1} = v_n + h [(1 - gamma) a_n + gamma a_{n+1}]
    M a_{n+1-am} + C v_{n+1-af} + K q_{n+1-af} = f_{n+1-af},   x_{n+1-a} = (1 - a) x_{n+1} + a x_n,

with gamma = 1/2 - alpha_m + alpha_f and beta = (1 - alpha_m + alpha_f)^2 / 4 (second order,
unconditionally stable for alpha_m <= alpha_f <= 1/2). For a spectral radius rho_inf at
omega h -> infinity, Chung-Hulbert take alpha_m = (2 rho - 1)/(rho + 1), alpha_f = rho/(rho + 1);
HHT-alpha takes alpha_m = 0, alpha_f = alpha in [0, 1/3] and so rho_inf = (1 - alpha)/(1 + alpha).

Linear, constant step: one step is x_{n+1} = A x_n + B0 f_n + B1 f_{n+1} for x = [q, v, a]; the
effective matrix S = (1 - am) M + (1 - af) gamma h C + (1 - af) beta h^2 K is LU-factorised once.
Output every ``substeps`` steps is the lifted recursion x_{k+1} = A^m x_k + sum_j G_j u_{km+j}, so
the Python loop runs at the output rate with one (3 dof)^2 product per sample, and the inputs enter
as one batched product per chunk. With a stiffness schedule (K, C changing along a run) either the
effective matrix is re-factorised at every output sample and the substeps are plain steps, or
K, C are held over segments of ``update_every`` samples, each run by the lifted recursion.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
import scipy.linalg as sla
from numpy.typing import ArrayLike
from threadpoolctl import threadpool_limits

from physics.numerics.checks import InputError, require_finite, require_in_range, require_positive

Array = np.ndarray

CHUNK = 4096  # output samples per batch of input evaluation


@dataclass(frozen=True)
class GeneralizedAlpha:
    """Parameters of the generalised-alpha scheme; build with :meth:`chung_hulbert` or :meth:`hht`.

    Attributes
    ----------
    alpha_m, alpha_f : float
        Weights of the inertia and of the elastic/damping/load terms at t_{n+1-alpha} [-].
    """

    alpha_m: float
    alpha_f: float

    def __post_init__(self) -> None:
        require_finite(alpha_m=self.alpha_m, alpha_f=self.alpha_f)
        require_in_range("alpha_f", self.alpha_f, 0.0, 0.5)
        require_in_range(
            "alpha_m", self.alpha_m, -1.0, self.alpha_f, unit="(unconditional stability: alpha_m <= alpha_f)"
        )

    @classmethod
    def chung_hulbert(cls, rho_inf: float = 0.8) -> GeneralizedAlpha:
        """The optimal high-frequency dissipation for the spectral radius rho_inf in [0, 1]."""
        require_in_range("rho_inf", rho_inf, 0.0, 1.0)
        return cls((2 * rho_inf - 1) / (rho_inf + 1), rho_inf / (rho_inf + 1))

    @classmethod
    def hht(cls, alpha: float = 0.05) -> GeneralizedAlpha:
        """Hilber-Hughes-Taylor with alpha in [0, 1/3] (the sign convention alpha_f = alpha >= 0)."""
        require_in_range("alpha", alpha, 0.0, 1.0 / 3.0)
        return cls(0.0, float(alpha))

    @property
    def gamma(self) -> float:
        return 0.5 - self.alpha_m + self.alpha_f

    @property
    def beta(self) -> float:
        return 0.25 * (1.0 - self.alpha_m + self.alpha_f) ** 2

    @property
    def rho_inf(self) -> float:
        """Spectral radius at omega h -> infinity: the largest root modulus of the amplification matrix.

        Closed forms: alpha_f / (1 - alpha_f) for the Chung-Hulbert family, (1 - alpha)/(1 + alpha) for HHT.
        """
        lam = np.linalg.eigvals(self.amplification(1e6))
        return float(np.abs(lam).max())

    def amplification(self, omega_h: float, zeta: float = 0.0) -> np.ndarray:
        """Amplification matrix (3, 3) of [q, h v, h^2 a] for the SDOF q'' + 2 zeta w q' + w^2 q = 0."""
        am, af, g, b = self.alpha_m, self.alpha_f, self.gamma, self.beta
        W, Z = float(omega_h), float(zeta)
        # unknowns at n+1 in scaled form (q, h v, h^2 a): the update rules and the balance
        lhs = np.array([[1.0, 0.0, -b], [0.0, 1.0, -g], [(1 - af) * W**2, (1 - af) * 2 * Z * W, 1 - am]])
        rhs = np.array([[1.0, 1.0, 0.5 - b], [0.0, 1.0, 1 - g], [-af * W**2, -af * 2 * Z * W, -am]])
        return np.linalg.solve(lhs, rhs)

    def algorithmic_properties(self, omega_h: np.ndarray) -> pd.DataFrame:
        """Spectral radius, algorithmic damping ratio and relative period error of the undamped SDOF.

        The principal roots lambda = exp(W (-xi +- i)) of the amplification matrix give
        xi = -ln|lambda| / arg(lambda) and the period error T_bar / T - 1 = omega h / arg(lambda) - 1.
        """
        W = np.atleast_1d(np.asarray(omega_h, float))
        require_positive("omega_h", W)
        lam = np.linalg.eigvals(np.stack([self.amplification(w) for w in W]))
        principal = np.take_along_axis(lam, np.argmax(np.abs(lam.imag), axis=1)[:, None], 1)[:, 0]
        theta = np.abs(np.angle(principal))
        return pd.DataFrame(
            {
                "omega_h": W,
                "spectral_radius": np.abs(lam).max(axis=1),
                "damping_ratio": -np.log(np.abs(principal)) / theta,
                "period_error": W / theta - 1.0,
            }
        )


@dataclass(frozen=True)
class TimeResponse:
    """Observed response at the output times.

    Attributes
    ----------
    t : array (n_t,)
        Output times [s].
    q, v, a : arrays (n_t, p)
        Observed displacement P q, velocity P v and acceleration P a (P the observation matrix).
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray

    def to_frame(self, names: list[str] | None = None) -> pd.DataFrame:
        p = self.q.shape[1]
        names = names or [str(i) for i in range(p)]
        data = {"t_s": self.t}
        for key in ("q", "v", "a"):
            data.update({f"{key}:{name}": getattr(self, key)[:, i] for i, name in enumerate(names)})
        return pd.DataFrame(data)


@dataclass(frozen=True, kw_only=True, eq=False)
class IntegratorSettings:
    """How :func:`integrate` steps and what it keeps.

    Attributes
    ----------
    substeps : int
        Integration steps per output sample (>= 1); the step is h = dt / substeps.
    scheme : GeneralizedAlpha, optional
        The scheme; default ``GeneralizedAlpha.chung_hulbert(0.8)``.
    observe : array (p, dof), optional
        Observation matrix P of the outputs (default identity: every degree of freedom).
    update_every : int, optional
        With a schedule: hold K, C for this many output samples (>= 1) and use the lifted
        recursion on each such segment (one factorisation per segment). Default: plain steps
        with K, C re-factorised at every output sample.
    progress : bool
        Show a tqdm progress bar.
    """

    substeps: int = 1
    scheme: GeneralizedAlpha | None = None
    observe: np.ndarray | None = None
    update_every: int | None = None
    progress: bool = False

    def __post_init__(self) -> None:
        if not _whole(self.substeps):
            raise InputError(f"substeps must be a positive integer; got {self.substeps}")
        if self.scheme is not None and not isinstance(self.scheme, GeneralizedAlpha):
            raise InputError(f"scheme must be a GeneralizedAlpha (or None); got {type(self.scheme).__name__}")
        if self.observe is not None:
            P = np.asarray(self.observe, float)
            if P.ndim != 2:
                raise InputError(f"observe must be a (p, dof) matrix; got shape {P.shape}")
            require_finite(observe=P)
        if self.update_every is not None and not _whole(self.update_every):
            raise InputError(f"update_every must be a positive integer; got {self.update_every}")


def _whole(value: object) -> bool:
    """A positive whole number (an int, or a float such as 4.0)."""
    return bool(not isinstance(value, bool) and isinstance(value, (int, float, np.integer, np.floating))
                and np.isfinite(value) and int(value) == value and value >= 1)


@dataclass(frozen=True, kw_only=True, eq=False)
class InitialState:
    """Displacement ``q0`` [units of q] and velocity ``v0`` [units of q / s] at t = 0, arrays (dof,);
    either left out is zero."""

    q0: np.ndarray | None = None
    v0: np.ndarray | None = None

    def __post_init__(self) -> None:
        for name in ("q0", "v0"):
            value = getattr(self, name)
            if value is not None:
                if np.ndim(value) != 1:
                    raise InputError(f"{name} must be a vector (dof,); got shape {np.shape(value)}")
                require_finite(**{name: np.asarray(value, float)})


def _step_matrices(M: Array, C: Array, K: Array, h: float, scheme: GeneralizedAlpha) -> tuple[tuple, Array]:
    """LU of S and the matrices of a_{n+1} = S^-1 [(1-af) f_{n+1} + af f_n - R x_n]."""
    am, af, g, b = scheme.alpha_m, scheme.alpha_f, scheme.gamma, scheme.beta
    S = (1 - am) * M + (1 - af) * g * h * C + (1 - af) * b * h**2 * K
    R = np.hstack([K, C + (1 - af) * h * K, am * M + (1 - af) * h * (1 - g) * C + (1 - af) * h**2 * (0.5 - b) * K])
    return sla.lu_factor(S), R


def _check(M: ArrayLike, C: ArrayLike, K: ArrayLike, B: ArrayLike, dt: float, substeps: int, q0: ArrayLike | None,
           v0: ArrayLike | None) -> tuple[Array, Array, Array, Array, Array, Array]:
    M, C, K, B = (np.asarray(x, float) for x in (M, C, K, B))
    n = M.shape[0]
    for name, X in (("M", M), ("C", C), ("K", K)):
        if X.shape != (n, n):
            raise ValueError(f"{name} must be ({n}, {n}) like M; got {X.shape}")
    if B.ndim != 2 or B.shape[0] != n:
        raise ValueError(f"input matrix B must be ({n}, n_inputs); got {B.shape}")
    require_finite(M=M, C=C, K=K, B=B)
    require_positive("dt", dt, "s")
    if int(substeps) != substeps or substeps < 1:
        raise InputError(f"substeps must be a positive integer; got {substeps}")
    q0 = np.zeros(n) if q0 is None else np.asarray(q0, float)
    v0 = np.zeros(n) if v0 is None else np.asarray(v0, float)
    require_finite(q0=q0, v0=v0)
    return M, C, K, B, q0, v0


def integrate(
    M: np.ndarray,
    C: np.ndarray,
    K: np.ndarray,
    B: np.ndarray,
    inputs: Callable[[np.ndarray], np.ndarray],
    dt: float,
    n_out: int,
    *,
    settings: IntegratorSettings = IntegratorSettings(),
    initial: InitialState | None = None,
    schedule: Callable[[float], tuple[np.ndarray, np.ndarray]] | None = None,
) -> TimeResponse:
    """Integrate M q'' + C q' + K q = B u(t) from t = 0 and observe it every ``dt``.

    Parameters
    ----------
    M, C, K : arrays (dof, dof)
        Mass, damping and stiffness (K, C at t = 0 when a ``schedule`` is given).
    B : array (dof, n_in)
        Input matrix: the load is f(t) = B u(t).
    inputs : callable
        ``inputs(t)`` with t (n,) [s] returns u (n, n_in); called on batches of step times.
    dt : float
        Output interval [s]; the integration step is h = dt / substeps.
    n_out : int
        Number of output samples (t = 0, dt, ..., (n_out - 1) dt).
    settings : IntegratorSettings
        Substeps, scheme, observation matrix, schedule segments and progress bar (default: one
        step per output sample, ``GeneralizedAlpha.chung_hulbert(0.8)``, every degree of freedom).
    initial : InitialState, optional
        Initial displacement and velocity (default at rest); a0 follows from the equation of motion.
    schedule : callable, optional
        ``schedule(t) -> (K, C)``: stiffness and damping along the run (``settings.update_every``
        says how long each is held).

    Returns
    -------
    TimeResponse
        P q, P v, P a at the n_out output times.
    """
    substeps, scheme, observe = settings.substeps, settings.scheme, settings.observe
    update_every, progress = settings.update_every, settings.progress
    q0, v0 = (None, None) if initial is None else (initial.q0, initial.v0)
    with threadpool_limits(limits=1, user_api="blas"):  # small products: threads cost more than they give
        return _integrate(
            M, C, K, B, inputs, dt, n_out, substeps, scheme, observe, q0, v0, schedule, update_every, progress
        )


def _integrate(M: ArrayLike, C: ArrayLike, K: ArrayLike, B: ArrayLike, inputs: Callable, dt: float, n_out: int,
               substeps: int, scheme: GeneralizedAlpha | None, observe: ArrayLike | None, q0: ArrayLike | None,
               v0: ArrayLike | None, schedule: Callable | None, update_every: int | None, progress: bool) -> Any:
    M, C, K, B, q0, v0 = _check(M, C, K, B, dt, substeps, q0, v0)
    if int(n_out) != n_out or n_out < 2:
        raise InputError(f"n_out must be an integer >= 2; got {n_out}")
    scheme = scheme or GeneralizedAlpha.chung_hulbert(0.8)
    n, m, h = M.shape[0], int(substeps), dt / substeps
    P = np.eye(n) if observe is None else np.asarray(observe, float)
    if P.ndim != 2 or P.shape[1] != n:
        raise ValueError(f"observe must be (p, {n}); got {P.shape}")

    def u_at(t: Array) -> Array:
        u = np.asarray(inputs(t), float)
        if u.shape != (t.size, B.shape[1]):
            raise ValueError(f"inputs(t) must return ({t.size}, {B.shape[1]}); got {u.shape}")
        require_finite(inputs=u)
        return u

    a0 = np.linalg.solve(M, B @ u_at(np.zeros(1))[0] - C @ v0 - K @ q0)
    x = np.concatenate([q0, v0, a0])
    Pfull = sla.block_diag(P, P, P)  # (3p, 3n): observe q, v, a; only these are kept
    Y = np.empty((int(n_out), Pfull.shape[0]))
    Y[0] = Pfull @ x
    from tqdm import tqdm

    bar = tqdm(total=int(n_out) - 1, disable=not progress, desc="time steps", unit="sample", mininterval=1.0)
    if schedule is None or update_every is not None:
        every = int(n_out) if schedule is None or update_every is None else int(update_every)
        if every < 1:
            raise InputError(f"update_every must be a positive integer; got {update_every}")
        for seg in range(1, int(n_out), every):
            if schedule is None:
                Phi, G = _lifted(M, C, K, B, h, m, scheme)
            else:
                Ks, Cs = schedule((seg - 1) * dt)
                Phi, G = _lifted(M, np.asarray(Cs, float), np.asarray(Ks, float), B, h, m, scheme)
            end = min(seg + every, int(n_out))
            for start in range(seg, end, CHUNK):
                stop = min(start + CHUNK, end)
                # u at the substep times of output intervals start-1 .. stop-1: (blocks, m + 1, n_in)
                t = ((start - 1) * m + np.arange((stop - start) * m + 1)) * h
                u = u_at(t)
                idx = np.arange(stop - start)[:, None] * m + np.arange(m + 1)
                W = u[idx].reshape(stop - start, -1) @ G
                for k in range(stop - start):
                    x = Phi @ x + W[k]
                    W[k] = x  # the chunk's states overwrite its inputs
                Y[start:stop] = W @ Pfull.T
                bar.update(stop - start)
    else:
        _stepped(M, B, scheme, h, m, u_at, schedule, x, Y, Pfull, bar)
    bar.close()
    p = P.shape[0]
    return TimeResponse(t=np.arange(int(n_out)) * dt, q=Y[:, :p], v=Y[:, p : 2 * p], a=Y[:, 2 * p :])


def _one_step(lu: tuple, R: Array, M: Array, h: float, scheme: GeneralizedAlpha) -> tuple[Array, Array, Array]:
    """Dense step matrices A (3n, 3n), B0, B1 (3n, n): x_{n+1} = A x_n + B0 f_n + B1 f_{n+1}."""
    n = M.shape[0]
    af, g, b = scheme.alpha_f, scheme.gamma, scheme.beta
    Sa = -sla.lu_solve(lu, R)  # d a_{n+1} / d x_n, (n, 3n)
    Sf = sla.lu_solve(lu, np.eye(n))
    eye, Z = np.eye(n), np.zeros((n, n))
    base = np.block([[eye, h * eye, h**2 * (0.5 - b) * eye], [Z, eye, h * (1 - g) * eye], [Z, Z, Z]])
    into = np.vstack([h**2 * b * eye, h * g * eye, eye])  # how a_{n+1} enters q, v, a
    A = base + into @ Sa
    return A, into @ (af * Sf), into @ ((1 - af) * Sf)


def _lifted(M: Array, C: Array, K: Array, B: Array, h: float, m: int, scheme: GeneralizedAlpha) -> tuple[Array, Array]:
    """Phi = A^m (3n, 3n) and the input weights G ((m + 1) n_in, 3n) of one output interval.

    x_{k+1} = Phi x_k + sum_j G_j u_{km+j}, with G stacked as rows j n_in + s = (G_j)[:, s]^T.
    """
    lu, R = _step_matrices(M, C, K, h, scheme)
    A, B0, B1 = _one_step(lu, R, M, h, scheme)
    P, Q = B0 @ B, B1 @ B  # A^p B0 B and A^p B1 B for p = 0, 1, ... (thin products)
    G = np.zeros((m + 1, A.shape[0], B.shape[1]))
    for p in range(m):  # step j = m-1-p takes u_j (weight B0) and u_{j+1} (weight B1), then p more steps
        G[m - 1 - p] += P
        G[m - p] += Q
        P, Q = A @ P, A @ Q
    Phi = np.linalg.matrix_power(A, m)
    return Phi, np.ascontiguousarray(G.transpose(0, 2, 1).reshape(-1, A.shape[0]))


def _stepped(M: Array, B: Array, scheme: GeneralizedAlpha, h: float, m: int, u_at: Callable, schedule: Callable,
             x: Array, Y: Array, Pfull: Array, bar: Any) -> None:
    """Plain generalised-alpha steps, K and C from ``schedule`` at every output time; fills Y = Pfull x."""
    n = M.shape[0]
    af, g, b = scheme.alpha_f, scheme.gamma, scheme.beta
    n_out = Y.shape[0]
    for start in range(1, n_out, CHUNK):
        stop = min(start + CHUNK, n_out)
        t = ((start - 1) * m + np.arange((stop - start) * m + 1)) * h
        f = u_at(t) @ B.T
        states = np.empty((stop - start, 3 * n))
        for k in range(stop - start):
            K, C = schedule(t[k * m])
            lu, R = _step_matrices(M, np.asarray(C, float), np.asarray(K, float), h, scheme)
            for j in range(m):
                i = k * m + j
                q, v, a = x[:n], x[n : 2 * n], x[2 * n :]
                a1 = sla.lu_solve(lu, (1 - af) * f[i + 1] + af * f[i] - R @ x)
                q1 = q + h * v + h**2 * ((0.5 - b) * a + b * a1)
                v1 = v + h * ((1 - g) * a + g * a1)
                x = np.concatenate([q1, v1, a1])
            states[k] = x
        Y[start:stop] = states @ Pfull.T
        bar.update(stop - start)
