"""Gaussian-process surrogate of the FE squirrel-cage stiffness over the cage geometry.

The FE model (:func:`physics.support.cage.fe.fe_stiffness`) costs seconds a geometry; the support
model and its studies need K_sc at many geometries. The surrogate is the project's
:class:`surrogates.GPSurrogate` (ARD squared-exponential kernel) learning log K_sc over the
logs of the five geometry inputs ``CAGE_INPUTS``: the stiffness is close to a power law of the
dimensions, smooth and nearly linear in these coordinates. This class only maps geometry to
log coordinates and keeps the design box (no silent extrapolation); it saves in the common
surrogate format (:mod:`surrogates.io`, kind ``"cage_gp"``).
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pandas as pd

from physics.numerics.checks import InputError, require_finite, require_in_range, require_positive
from surrogates.gp import GPSurrogate
from surrogates.io import load as load_surrogate
from surrogates.provenance import jsonable
from surrogates.validation import q2 as _q2

CAGE_INPUTS = ("n_bars", "bar_width", "bar_thickness", "bar_length", "ring_thickness")
CAGE_OUTPUT = "cage_stiffness_N_per_m"
LOG_INPUTS = tuple(f"log_{name}" for name in CAGE_INPUTS)


def _log_features(X: pd.DataFrame) -> pd.DataFrame:
    missing = [name for name in CAGE_INPUTS if name not in X]
    if missing:
        raise InputError(f"cage geometry: missing column(s) {missing}; need {list(CAGE_INPUTS)}")
    values = X[list(CAGE_INPUTS)].to_numpy(dtype=float)
    require_finite(geometry=values)
    for j, name in enumerate(CAGE_INPUTS):
        require_positive(name, values[:, j])
    return pd.DataFrame(np.log(values), columns=list(LOG_INPUTS), index=X.index)


class CageStiffnessGP(GPSurrogate):
    """GP of log K_sc [N/m] over log geometry, saved and loaded like every surrogate.

    A :class:`~surrogates.gp.GPSurrogate` (ARD squared-exponential kernel, log output) whose inputs
    are the logs of ``CAGE_INPUTS``: :meth:`fit` and :meth:`predict` take the geometry itself, and
    :meth:`save` writes the common surrogate folder (``metadata.json`` with ``kind = "cage_gp"``,
    the design box and the caller's metadata under ``"cage"``), which :func:`surrogates.load`
    (or :meth:`load`) reads back.

    Parameters
    ----------
    n_restarts : int
        Restarts of the marginal-likelihood optimiser.
    seed : int or None
        Seed of the restarts (None: 0).
    """

    kind = "cage_gp"

    def __init__(self, n_restarts: int = 3, seed: int | None = 0):
        super().__init__(kernel="rbf", n_restarts_optimizer=n_restarts, noise_level=1e-8,
                         transforms={CAGE_OUTPUT: "log"}, random_state=seed or 0)
        self.n_restarts = n_restarts
        self.seed = seed

    def fit(self, X: pd.DataFrame, K: np.ndarray, bounds: dict | None = None) -> CageStiffnessGP:
        """Fit on geometries ``X`` (DataFrame with ``CAGE_INPUTS``) and stiffnesses ``K`` (n,) [N/m].

        ``bounds`` ({name: (low, high)}) is the box the model may be used in (the sampled
        design box); by default the span of ``X``.
        """
        features = _log_features(X)
        K = np.asarray(K, dtype=float).ravel()
        if K.shape[0] != len(features):
            raise InputError(f"K has {K.shape[0]} values for {len(features)} geometries")
        require_positive(CAGE_OUTPUT, K, "N/m")
        super().fit(features, pd.DataFrame({CAGE_OUTPUT: K}, index=features.index))
        if bounds is None:
            bounds = dict(zip(CAGE_INPUTS, zip(X[list(CAGE_INPUTS)].min(), X[list(CAGE_INPUTS)].max())))
        self.bounds_ = {name: (float(bounds[name][0]), float(bounds[name][1])) for name in CAGE_INPUTS}
        self.metadata_ = self._cage_metadata({})
        return self

    def _checked_features(self, X: pd.DataFrame) -> pd.DataFrame:
        """The log features of geometries ``X``; a geometry outside the design box is refused."""
        features = _log_features(X)
        for j, name in enumerate(CAGE_INPUTS):
            lo, hi = self.bounds_[name]
            pad = 1e-9 * (hi - lo)
            require_in_range(name, np.exp(features.iloc[:, j].to_numpy()), lo - pad, hi + pad)
        return features

    def predict_latent(self, X: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame]:
        """Mean and std of log K_sc at geometries ``X`` (:meth:`surrogates.base.Surrogate.predict_latent`)."""
        return super().predict_latent(self._checked_features(X))

    def sample_predictions(self, X: pd.DataFrame, n_draws: int, seed=None) -> np.ndarray:
        """Draws of K_sc [N/m] at geometries ``X`` (:meth:`surrogates.base.Surrogate.sample_predictions`)."""
        return super().sample_predictions(self._checked_features(X), n_draws, seed)

    def predict(self, X: pd.DataFrame, return_std: bool = False):
        """K_sc [N/m] at geometries ``X``; with ``return_std`` also the std of log K (relative error).

        K is the median of the log-normal prediction, exp of the latent mean. Raises ValueError for
        a geometry outside the training box (no silent extrapolation).
        """
        mean, std = self.predict_latent(X)
        K = np.exp(mean[CAGE_OUTPUT].to_numpy())
        return (K, std[CAGE_OUTPUT].to_numpy()) if return_std else K

    def evaluate(self, points: pd.DataFrame) -> pd.DataFrame:
        """K_sc at the geometries ``points`` as a one-column DataFrame (``CAGE_OUTPUT``)."""
        return pd.DataFrame({CAGE_OUTPUT: self.predict(points)}, index=points.index)

    @property
    def kernel_(self) -> str:
        return self.kernels_[CAGE_OUTPUT]

    def _cage_metadata(self, extra: dict) -> dict:
        return dict(inputs=list(CAGE_INPUTS), output=CAGE_OUTPUT,
                    bounds={k: list(v) for k, v in self.bounds_.items()}, **extra)

    def metadata(self) -> dict:
        """The GP's ``metadata.json`` contents with the design box and the caller's metadata under ``"cage"``."""
        return {**super().metadata(), "cage": jsonable(self.metadata_)}

    def save(self, path: str | os.PathLike, metadata: dict | None = None, overwrite: bool = False) -> Path:
        """Write the common surrogate folder (:meth:`surrogates.base.Surrogate.save`) at ``path``.

        ``metadata`` (plain data: the study's score, mesh level, ...) is kept under ``"cage"`` in
        ``metadata.json`` beside the design box, and comes back as ``metadata_``.
        """
        if not hasattr(self, "bounds_"):
            raise ValueError("fit the cage surrogate before saving it")
        self.metadata_ = self._cage_metadata(dict(metadata or {}))
        return super().save(path, overwrite=overwrite)

    def load_weights(self, folder: Path, meta: dict) -> None:
        super().load_weights(folder, meta)
        cage = meta.get("cage") or {}
        if cage.get("inputs") != list(CAGE_INPUTS) or not isinstance(cage.get("bounds"), dict):
            raise InputError(f"{folder}: a cage surrogate over {cage.get('inputs')} (bounds "
                             f"{cage.get('bounds')!r}), not over {list(CAGE_INPUTS)} with their bounds")
        self.bounds_ = {name: tuple(cage["bounds"][name]) for name in CAGE_INPUTS}
        self.metadata_ = cage

    @classmethod
    def load(cls, path: str | os.PathLike) -> CageStiffnessGP:
        """Load a model written by :meth:`save` (:func:`surrogates.load`, checked to be a cage GP)."""
        model = load_surrogate(path)
        if not isinstance(model, cls):
            raise InputError(f"{path} holds a {model.kind!r} surrogate, not a cage GP ({cls.kind!r})")
        return model


def q2(y_true: np.ndarray, y_pred: np.ndarray) -> float:
    """Predictivity coefficient Q^2 on held-out data (one output): see :func:`surrogates.validation.q2`."""
    return float(_q2(y_true, y_pred))


def cage_stiffness(model: CageStiffnessGP, geometry: pd.DataFrame) -> np.ndarray:
    """K_sc [N/m] for each geometry row, to pass as ``cage_stiffness_N_per_m`` to
    :meth:`physics.support.model.SupportModel.evaluate`."""
    return model.predict(geometry)
