"""Gaussian-process surrogate: one scikit-learn GaussianProcessRegressor per output.

Kernel (on inputs scaled to the unit cube, outputs transformed and standardised, see
:mod:`surrogates.base`)::

    k(x, x') = s^2 * Matern_nu(x, x'; ell_1..ell_d)  (or RBF)  +  white noise sigma_n^2

with one length scale per input (ARD). The hyper-parameters maximise the log marginal
likelihood (L-BFGS-B, ``n_restarts_optimizer`` extra random starts). The predictive std
includes the fitted white-noise term.
"""
from __future__ import annotations

import warnings
from pathlib import Path

import joblib
import numpy as np
import pandas as pd
from scipy.linalg import cho_solve
from sklearn.exceptions import ConvergenceWarning
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, Matern, WhiteKernel
from threadpoolctl import threadpool_limits

from surrogates.base import Surrogate

EXACT_DRAW_POINTS = 4096


def _pathwise_draws(gp, Z: np.ndarray, n_draws: int, rng: np.random.Generator, n_features: int = 2000) -> np.ndarray:
    """Posterior paths of one fitted sklearn GP at ``Z`` by pathwise conditioning (see above)."""
    amplitude, shape, noise = _kernel_parts(gp.kernel_)
    X_train = gp.X_train_
    K_cross = gp.kernel_(Z, X_train)
    out = np.empty((n_draws, len(Z)))
    for i in range(n_draws):
        omega = rng.standard_normal((n_features, Z.shape[1]))
        if np.isfinite(shape.nu):  # Matern: a multivariate t of 2 nu degrees of freedom
            omega *= np.sqrt(2 * shape.nu / rng.chisquare(2 * shape.nu, size=(n_features, 1)))
        omega /= np.atleast_1d(shape.length_scale)
        phase = rng.uniform(0, 2 * np.pi, n_features)
        weights = rng.standard_normal(n_features) * np.sqrt(2 * amplitude / n_features)

        def prior_at(P: np.ndarray) -> np.ndarray:
            return np.cos(P @ omega.T + phase) @ weights

        residual = gp.y_train_ - prior_at(X_train) - np.sqrt(noise) * rng.standard_normal(len(X_train))
        out[i] = prior_at(Z) + K_cross @ cho_solve((gp.L_, True), residual)
    return out


def _kernel_parts(kernel):
    """(amplitude, Matern/RBF shape, white-noise variance) of ``C * shape + White``."""
    product, white = kernel.k1, kernel.k2
    shape = product.k2
    if not hasattr(shape, "nu"):  # RBF: the nu -> infinity limit of the Matern family
        shape = Matern(length_scale=shape.length_scale, nu=np.inf)
    return float(product.k1.constant_value), shape, float(white.noise_level)


class GPSurrogate(Surrogate):
    """ARD Gaussian process per output.

    Parameters
    ----------
    kernel : {"matern", "rbf"}
    nu : float
        Smoothness of the Matérn kernel (0.5, 1.5, 2.5 or inf).
    n_restarts_optimizer : int
        Extra random starts of the marginal-likelihood optimiser (each costs a full fit).
    optimizer_subset : int or None
        Fit the hyper-parameters on a random subset of at most this many points, then condition
        the GP on all points with them (the O(n^3) optimisation dominates above ~1000 points).
        None: optimise on all points.
    noise_level : float
        Initial white-noise variance (of the standardised output); bounded in [1e-10, 1e-1].
    transforms : "auto" or dict output -> {"log", "none"}
        ``"auto"``: log for outputs with all training values > 0.
    random_state : int
        Seed of the optimiser's restarts.
    n_threads : int or None
        BLAS threads while fitting and predicting (restored afterwards); None leaves the
        library default. One thread is fastest for the small matrices of a few thousand points
        on a shared machine (oversubscribed BLAS threads slowed the 150-point fit 40-fold).
    """

    kind = "gp"

    def __init__(
        self,
        kernel: str = "matern",
        nu: float = 2.5,
        n_restarts_optimizer: int = 0,
        optimizer_subset: int | None = 1000,
        noise_level: float = 1e-6,
        transforms="auto",
        random_state: int = 0,
        n_threads: int | None = 1,
    ):
        self.kernel = kernel
        self.nu = nu
        self.n_restarts_optimizer = n_restarts_optimizer
        self.optimizer_subset = optimizer_subset
        self.noise_level = noise_level
        self.transforms = transforms
        self.random_state = random_state
        self.n_threads = n_threads

    def _make_kernel(self, d: int):
        if self.kernel == "matern":
            shape = Matern(length_scale=np.full(d, 1.0), length_scale_bounds=(1e-2, 1e3), nu=self.nu)
        elif self.kernel == "rbf":
            shape = RBF(length_scale=np.full(d, 1.0), length_scale_bounds=(1e-2, 1e3))
        else:
            raise ValueError(f"kernel = {self.kernel!r}; choose 'matern' or 'rbf'")
        return ConstantKernel(1.0, (1e-3, 1e6)) * shape + WhiteKernel(self.noise_level, (1e-10, 1e-1))

    def fit(self, X: pd.DataFrame, y: pd.DataFrame, space=None) -> "GPSurrogate":
        """Fit on inputs ``X`` (n, d) and outputs ``y`` (n, k) DataFrames.

        ``space`` (a ``uq.space.ParameterSpace``) gives the scaling bounds and is recorded so
        that :func:`surrogates.load` can refuse a surrogate trained on another space.
        """
        Z, T = self._prepare(X, y, space, self.transforms)
        with threadpool_limits(limits=self.n_threads, user_api="blas"):
            self._fit_gps(Z, T)
        return self

    def _fit_gps(self, Z: np.ndarray, T: np.ndarray) -> None:
        rng = np.random.default_rng(self.random_state)
        subset = None
        if self.optimizer_subset is not None and len(Z) > self.optimizer_subset:
            subset = np.sort(rng.choice(len(Z), size=int(self.optimizer_subset), replace=False))
        self.gps_ = []
        for j in range(T.shape[1]):
            gp = GaussianProcessRegressor(
                kernel=self._make_kernel(Z.shape[1]),
                alpha=1e-10,
                normalize_y=False,
                n_restarts_optimizer=int(self.n_restarts_optimizer),
                random_state=int(rng.integers(2**31 - 1)),
            )
            with warnings.catch_warnings():
                # a length scale at its upper bound means "this input does not matter": fine
                warnings.simplefilter("ignore", ConvergenceWarning)
                if subset is None:
                    gp.fit(Z, T[:, j])
                else:
                    kernel = gp.fit(Z[subset], T[subset, j]).kernel_
                    gp = GaussianProcessRegressor(kernel=kernel, alpha=1e-10, optimizer=None).fit(Z, T[:, j])
            self.gps_.append(gp)

    def _predict_standardised(self, Z: np.ndarray, return_std: bool):
        with threadpool_limits(limits=self.n_threads, user_api="blas"):
            results = [gp.predict(Z, return_std=True) for gp in self.gps_]
        mean = np.column_stack([r[0] for r in results])
        std = np.column_stack([r[1] for r in results])
        return mean, std

    def _sample_standardised(self, Z: np.ndarray, n_draws: int, rng: np.random.Generator) -> np.ndarray:
        """Joint posterior draws over the rows of ``Z``.

        Up to ``EXACT_DRAW_POINTS`` rows: exact, from the Cholesky factor of the posterior
        covariance. Beyond: pathwise conditioning (Wilson et al. 2020, "Efficiently sampling
        functions from Gaussian process posteriors"), a prior path from random Fourier features of
        the fitted kernel corrected by the kernel's update at the training points,
        f(x) = f_prior(x) + k(x, X) K^-1 (y - f_prior(X) - noise); its finite feature count
        overstates the posterior spread where the data are dense (variance starvation), so keep
        the exact path where you can."""
        out = np.empty((n_draws, len(Z), len(self.gps_)))
        with threadpool_limits(limits=self.n_threads, user_api="blas"):
            for j, gp in enumerate(self.gps_):
                if len(Z) <= EXACT_DRAW_POINTS:
                    mean, cov = gp.predict(Z, return_cov=True)
                    jitter = 1e-10 * max(float(np.mean(np.diag(cov))), 1e-300)
                    L = np.linalg.cholesky(cov + jitter * np.eye(len(Z)))
                    out[:, :, j] = mean + rng.standard_normal((n_draws, len(Z))) @ L.T
                else:
                    out[:, :, j] = _pathwise_draws(gp, Z, n_draws, rng)
        return out

    @property
    def kernels_(self) -> dict[str, str]:
        """The fitted kernel of each output, as text."""
        return {name: str(gp.kernel_) for name, gp in zip(self.output_names_, self.gps_)}

    def _extra_metadata(self) -> dict:
        return {"kernels": self.kernels_}

    def save_weights(self, folder: Path) -> None:
        joblib.dump(self.gps_, folder / "gps.joblib")

    def load_weights(self, folder: Path, meta: dict) -> None:
        self.gps_ = joblib.load(folder / "gps.joblib")
