"""Gaussian-process surrogate: exact GPs of all outputs in one torch batch (float64).

Kernel (on inputs scaled to the unit cube, outputs transformed and standardised, see
:mod:`surrogates.base`)::

    k(x, x') = s^2 * Matern_nu(x, x'; ell_1..ell_d)  (nu = 7/2 by default, or RBF)  +  white noise sigma_n^2

with one length scale per input (ARD), one set of hyper-parameters per output. The
hyper-parameters maximise the exact log marginal likelihood, all outputs and all restarts in one
L-BFGS-B run (:mod:`surrogates.exact_gp`); the predictive std includes the fitted white-noise
term. This is the scikit-learn model ``ConstantKernel * Matern + WhiteKernel`` (``alpha = 1e-10``)
computed in batched torch: :meth:`GPSurrogate.sklearn_reference` builds that scikit-learn model
with the same hyper-parameters, and the tests check both predict the same to 1e-8.

Why plain torch rather than GPyTorch: for these sizes (n <= a few thousand, exact Cholesky) a GP
is a Cholesky factor and a few matrix products; plain torch fits faster than GPyTorch's ExactGP on
the support model and adds no dependency (timings in ``docs/surrogate-costs.md``).

A GP of a sine on twelve points predicts between them to three digits, with a small std:

>>> import numpy as np
>>> X = pd.DataFrame({"x": np.linspace(0.0, 1.0, 12)})
>>> gp = GPSurrogate().fit(X, pd.DataFrame({"y": np.sin(2 * np.pi * X["x"])}))
>>> mean, std = gp.predict(pd.DataFrame({"x": [0.25, 0.6]}), return_std=True)
>>> np.round(mean["y"].to_numpy(), 3).tolist()  # sin(pi / 2), sin(1.2 pi)
[1.0, -0.588]
>>> bool((std["y"] < 0.01).all())
True
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from physics.numerics.checks import InputError
from surrogates import exact_gp
from surrogates.base import Surrogate, older_save
from surrogates.training_checks import check_training_data

EXACT_DRAW_POINTS = 4096
WEIGHTS = "gp.npz"
WEIGHT_ARRAYS = ("features", "targets", "theta", "nll", "L", "alpha", "loo_abs_z")  # what gp.npz holds
CALIBRATION_MIN_POINTS = 50  # fewer: the Gaussian intervals (a 95 % quantile of < 50 residuals rests on < 3 of them)


def leave_one_out_z(posterior: exact_gp.Posterior) -> np.ndarray:
    """Standardised leave-one-out residuals (n, k) of each output's GP, in closed form
    (:func:`surrogates.exact_gp.leave_one_out`): each residual over its predictive std
    ``sqrt(1 / [K^-1]_ii - JITTER)``, less the jitter that K carries but a prediction's variance does
    not (it matters where the fitted noise sits at its 1e-10 bound)."""
    residual, diagonal = exact_gp.leave_one_out(posterior.L, posterior.alpha)
    return residual / np.sqrt(1.0 / diagonal - exact_gp.JITTER)


def sorted_abs_residuals(posterior: exact_gp.Posterior) -> np.ndarray:
    """|z| of :func:`leave_one_out_z`, sorted per output (n, k): the calibration's order statistics."""
    return np.sort(np.abs(leave_one_out_z(posterior)), axis=0)


class GPSurrogate(Surrogate):
    """ARD Gaussian process per output, fitted and predicted as one batch.

    Parameters
    ----------
    kernel : {"matern", "rbf"}
    nu : float
        Smoothness of the Matérn kernel (0.5, 1.5, 2.5 or 3.5; inf means the RBF). The default 7/2:
        on the support model's six inputs Matern 5/2 over-covers the 68 % interval (heavy-tailed
        standardised errors), 7/2 does not; below ~250 points 7/2 is over-confident and 5/2 safer
        (coverage in ``docs/surrogate-costs.md``).
    n_restarts_optimizer : int
        Extra random starts of the marginal-likelihood optimiser, run in the same batch (on the
        128-point warm subset above 256 points, so they cost little). Default 2: with one start a
        Matern 7/2 on 24 points of sin(4 x) z found a local optimum of held-out Q2 0.67 (0.999
        with two restarts; tests/surrogates/test_validation.py).
    optimizer_subset : int or None
        Fit the hyper-parameters on a random subset of at most this many points, then condition
        the GP on all points with them (the O(n^3) optimisation dominates above ~1000 points).
        None: optimise on all points.
    noise_level : float
        Initial white-noise variance (of the standardised output); bounded in [1e-10, 1e-1].
    transforms : "auto" or dict output -> {"log", "none"}
        ``"auto"``: log for outputs with all training values > 0.
    random_state : int
        Seed of the subset and of the restarts.
    n_threads : int or None
        torch threads while fitting and predicting (restored afterwards); None leaves the
        library default. One thread is fastest on a shared machine (oversubscribed threads
        slowed a 500-point fit tenfold on the two-core CI machine under load).
    calibrate_intervals : bool
        State predictive intervals with multipliers calibrated on the closed-form leave-one-out
        residuals (:meth:`interval_multipliers`) instead of the Gaussian's 1.0 / 1.96 (from
        ``CALIBRATION_MIN_POINTS`` training points on). The std, the mean and the posterior draws
        are the GP's either way. Why: on the support model the standardised errors are
        heavy-tailed (the model is rougher at low frequency than at high, which one stationary
        kernel averages), so the Gaussian 68 % interval over-covers while the 95 % one
        under-covers, and no single scale of the std fixes both (``docs/surrogate-costs.md``).
    """

    kind = "gp"
    saved_keys = ("kernels", "hyperparameters", "negative_log_likelihood")

    def __init__(
        self,
        kernel: str = "matern",
        nu: float = 3.5,
        n_restarts_optimizer: int = 2,
        optimizer_subset: int | None = 1000,
        noise_level: float = 1e-6,
        transforms="auto",
        random_state: int = 0,
        n_threads: int | None = 1,
        calibrate_intervals: bool = True,
    ):
        self.kernel = kernel
        self.nu = nu
        self.n_restarts_optimizer = n_restarts_optimizer
        self.optimizer_subset = optimizer_subset
        self.noise_level = noise_level
        self.transforms = transforms
        self.random_state = random_state
        self.n_threads = n_threads
        self.calibrate_intervals = calibrate_intervals

    def fit(self, X: pd.DataFrame, y: pd.DataFrame, space=None) -> GPSurrogate:
        """Fit on inputs ``X`` (n, d) and outputs ``y`` (n, k) DataFrames.

        ``space`` (a ``uq.space.ParameterSpace``) gives the scaling bounds and is recorded so
        that :func:`surrogates.load` can refuse a surrogate trained on another space.
        """
        check_training_data(X, y, self.transforms)
        nu = exact_gp.check_kernel(self.kernel, self.nu)
        if not exact_gp.NOISE_BOUNDS[0] <= float(self.noise_level) <= exact_gp.NOISE_BOUNDS[1]:
            raise InputError(f"noise_level = {self.noise_level!r} must be in {list(exact_gp.NOISE_BOUNDS)}")
        if int(self.n_restarts_optimizer) < 0:
            raise InputError(f"n_restarts_optimizer = {self.n_restarts_optimizer!r} must be >= 0")
        Z, T = self._prepare(X, y, space, self.transforms)
        rng = np.random.default_rng(self.random_state)
        fit_rows = np.arange(len(Z))
        if self.optimizer_subset is not None and len(Z) > self.optimizer_subset:
            fit_rows = np.sort(rng.choice(len(Z), size=int(self.optimizer_subset), replace=False))
        with exact_gp.torch_threads(self.n_threads):
            self.theta_, self.nll_ = exact_gp.fit_hyperparameters(
                Z[fit_rows], T[fit_rows], nu, int(self.n_restarts_optimizer), float(self.noise_level),
                seed=int(rng.integers(2**31 - 1)))
            self.posterior_ = exact_gp.Posterior(Z, T, self.theta_, nu)
            self.loo_abs_z_ = sorted_abs_residuals(self.posterior_)
        self.train_features_, self.train_targets_ = Z, T
        return self

    def interval_multipliers(self, level: float) -> np.ndarray:
        """Half-widths (k,) of the central ``level`` interval in latent stds: split-conformal
        quantiles of the leave-one-out residuals (Vovk et al. 2005; the jackknife form of Barber et
        al. 2021 with residuals normalised by the predictive std), or the Gaussian's.

        With ``calibrate_intervals`` and at least ``CALIBRATION_MIN_POINTS`` training points, the
        multiplier of output j is the ``ceil((n + 1) level)``-th smallest of the n values
        ``|y_i - m_-i(x_i)| / s_-i(x_i)`` (the GP conditioned on all points but i, same
        hyper-parameters, closed form: :func:`leave_one_out_z`), the largest one where that rank
        passes n. Held-out coverage on the support model: ``docs/surrogate-costs.md``."""
        gaussian = super().interval_multipliers(level)
        z = getattr(self, "loo_abs_z_", None)
        if not self.calibrate_intervals or z is None or len(z) < CALIBRATION_MIN_POINTS:
            return gaussian
        rank = min(int(np.ceil((len(z) + 1) * float(level))), len(z))
        return z[rank - 1].copy()

    def _predict_standardised(self, Z: np.ndarray, return_std: bool):
        with exact_gp.torch_threads(self.n_threads):
            return self.posterior_.predict(Z, return_std)

    def _sample_standardised(self, Z: np.ndarray, n_draws: int, rng: np.random.Generator) -> np.ndarray:
        """Joint posterior draws over the rows of ``Z``.

        Up to ``EXACT_DRAW_POINTS`` rows: exact, from the Cholesky factor of the posterior
        covariance. Beyond: pathwise conditioning (Wilson et al. 2020, "Efficiently sampling
        functions from Gaussian process posteriors"), a prior path from random Fourier features of
        the fitted kernel corrected by the kernel's update at the training points,
        f(x) = f_prior(x) + k(x, X) K^-1 (y - f_prior(X) - noise); its finite feature count
        overstates the posterior spread where the data are dense (variance starvation), so keep
        the exact path where you can."""
        k = len(self.output_names_)
        with exact_gp.torch_threads(self.n_threads):
            if len(Z) <= EXACT_DRAW_POINTS:
                mean, cov = self.posterior_.joint(Z)
                out = np.empty((n_draws, len(Z), k))
                for j in range(k):
                    jitter = 1e-10 * max(float(np.mean(np.diag(cov[j]))), 1e-300)
                    L = np.linalg.cholesky(cov[j] + jitter * np.eye(len(Z)))
                    out[:, :, j] = mean[j] + rng.standard_normal((n_draws, len(Z))) @ L.T
                return out
            return self._pathwise_draws(Z, n_draws, rng)

    def _pathwise_draws(self, Z: np.ndarray, n_draws: int, rng: np.random.Generator, n_features: int = 2000):
        post, nu = self.posterior_, exact_gp.check_kernel(self.kernel, self.nu)
        amplitude, ell, noise = (t.numpy() for t in (post.amplitude, post.ell, post.noise))
        X_train, k = self.train_features_, len(self.output_names_)
        K_cross = post.cross_numpy(Z)  # (k, m, n)
        out = np.empty((n_draws, len(Z), k))
        for i in range(n_draws):
            omega = rng.standard_normal((k, n_features, Z.shape[1]))
            if np.isfinite(nu):  # Matern: a multivariate t of 2 nu degrees of freedom
                omega *= np.sqrt(2 * nu / rng.chisquare(2 * nu, size=(k, n_features, 1)))
            omega /= ell[:, None, :]
            phase = rng.uniform(0, 2 * np.pi, (k, 1, n_features))
            weights = rng.standard_normal((k, n_features)) * np.sqrt(2 * amplitude[:, None] / n_features)

            def prior_at(P: np.ndarray, omega=omega, phase=phase, weights=weights) -> np.ndarray:  # (k, rows)
                return np.einsum("krf,kf->kr", np.cos(np.einsum("rd,kfd->krf", P, omega) + phase), weights)

            residual = (self.train_targets_.T - prior_at(X_train)
                        - np.sqrt(noise)[:, None] * rng.standard_normal((k, len(X_train))))
            out[i] = (prior_at(Z) + np.einsum("kmn,kn->km", K_cross, post.solve(residual))).T
        return out

    # -- the fitted model in words and as scikit-learn -------------------------------------
    @property
    def hyperparameters_(self) -> dict[str, dict]:
        """Per output: ``amplitude`` s^2, ``length_scales`` (one per feature, unit cube) and
        ``noise`` sigma_n^2, all of the standardised latent output."""
        values = np.exp(self.theta_)
        return {name: {"amplitude": float(v[0]), "length_scales": v[1:-1].tolist(), "noise": float(v[-1])}
                for name, v in zip(self.output_names_, values)}

    @property
    def kernels_(self) -> dict[str, str]:
        """The fitted kernel of each output, as text (scikit-learn's notation)."""
        return {name: str(self.sklearn_kernel(name)) for name in self.output_names_}

    def sklearn_kernel(self, output: str):
        """The scikit-learn kernel with this GP's fitted hyper-parameters for ``output``."""
        from sklearn.gaussian_process.kernels import RBF, ConstantKernel, Matern, WhiteKernel

        h = self.hyperparameters_[output]
        nu = exact_gp.check_kernel(self.kernel, self.nu)
        ell = np.array(h["length_scales"])
        shape = RBF(ell, "fixed") if np.isinf(nu) else Matern(ell, "fixed", nu=nu)
        return ConstantKernel(h["amplitude"], "fixed") * shape + WhiteKernel(h["noise"], "fixed")

    def sklearn_reference(self, output: str):
        """A scikit-learn GaussianProcessRegressor with the same kernel and hyper-parameters,
        conditioned on the same standardised training data (the reference of the tests)."""
        from sklearn.gaussian_process import GaussianProcessRegressor

        j = self.output_names_.index(output)
        gp = GaussianProcessRegressor(self.sklearn_kernel(output), alpha=exact_gp.JITTER, optimizer=None)
        return gp.fit(self.train_features_, self.train_targets_[:, j])

    # -- persistence -------------------------------------------------------------------------
    def _extra_metadata(self) -> dict:
        return {"kernels": self.kernels_, "hyperparameters": self.hyperparameters_,
                "negative_log_likelihood": self.nll_}

    def save_weights(self, folder: Path) -> None:
        post = self.posterior_
        np.savez(folder / WEIGHTS, features=self.train_features_, targets=self.train_targets_, theta=self.theta_,
                 nll=self.nll_, L=post.L.numpy(), alpha=post.alpha.numpy(), loo_abs_z=self.loo_abs_z_)

    def load_weights(self, folder: Path, meta: dict) -> None:
        if not (folder / WEIGHTS).exists():
            if (folder / "gps.joblib").exists():
                raise older_save(folder, f"it holds gps.joblib (scikit-learn GPs), not {WEIGHTS}")
            raise InputError(f"{folder} has no {WEIGHTS}")
        with np.load(folder / WEIGHTS) as w:
            missing = [key for key in WEIGHT_ARRAYS if key not in w.files]
            if missing:
                raise older_save(folder, f"{WEIGHTS} lacks the array(s) {missing}")
            self.train_features_, self.train_targets_ = w["features"], w["targets"]
            self.theta_, self.nll_ = w["theta"], w["nll"]
            factor = (w["L"], w["alpha"])
            self.loo_abs_z_ = w["loo_abs_z"]
        nu = exact_gp.check_kernel(self.kernel, self.nu)
        self.posterior_ = exact_gp.Posterior(self.train_features_, self.train_targets_, self.theta_, nu, factor)
