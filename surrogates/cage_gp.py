"""Gaussian-process surrogate of the FE squirrel-cage stiffness over the cage geometry.

The FE model (:func:`physics.support.cage_fe.fe_stiffness`) costs seconds a geometry; the support
model and its studies need K_sc at many geometries. The surrogate is the project's
:class:`surrogates.GPSurrogate` (ARD squared-exponential kernel) learning log K_sc over the
logs of the five geometry inputs ``CAGE_INPUTS``: the stiffness is close to a power law of the
dimensions, smooth and nearly linear in these coordinates. This class only maps geometry to
log coordinates, keeps the design box (no silent extrapolation) and saves both with the GP.
"""
from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pandas as pd

from physics.numerics.checks import InputError, require_finite, require_in_range, require_positive
from physics.numerics.files import atomic_write
from surrogates.gp import GPSurrogate
from surrogates.io import load as load_surrogate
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


class CageStiffnessGP:
    """GP of log K_sc [N/m] over log geometry.

    Parameters
    ----------
    n_restarts : int
        Restarts of the marginal-likelihood optimiser.
    seed : int or None
        Seed of the restarts (None: 0).
    """

    def __init__(self, n_restarts: int = 3, seed: int | None = 0):
        self.n_restarts = n_restarts
        self.seed = seed

    def fit(self, X: pd.DataFrame, K: np.ndarray, bounds: dict | None = None) -> "CageStiffnessGP":
        """Fit on geometries ``X`` (DataFrame with ``CAGE_INPUTS``) and stiffnesses ``K`` (n,) [N/m].

        ``bounds`` ({name: (low, high)}) is the box the model may be used in (the sampled
        design box); by default the span of ``X``.
        """
        features = _log_features(X)
        K = np.asarray(K, dtype=float).ravel()
        if K.shape[0] != len(features):
            raise InputError(f"K has {K.shape[0]} values for {len(features)} geometries")
        require_positive(CAGE_OUTPUT, K, "N/m")
        self.gp_ = GPSurrogate(kernel="rbf", n_restarts_optimizer=self.n_restarts, noise_level=1e-8,
                               transforms={CAGE_OUTPUT: "log"}, random_state=self.seed or 0)
        self.gp_.fit(features, pd.DataFrame({CAGE_OUTPUT: K}, index=features.index))
        if bounds is None:
            bounds = dict(zip(CAGE_INPUTS, zip(X[list(CAGE_INPUTS)].min(), X[list(CAGE_INPUTS)].max())))
        self.bounds_ = {name: (float(bounds[name][0]), float(bounds[name][1])) for name in CAGE_INPUTS}
        self.n_train_ = len(features)
        return self

    def predict(self, X: pd.DataFrame, return_std: bool = False):
        """K_sc [N/m] at geometries ``X``; with ``return_std`` also the std of log K (relative error).

        Raises ValueError for a geometry outside the training box (no silent extrapolation).
        """
        features = _log_features(X)
        for j, name in enumerate(CAGE_INPUTS):
            lo, hi = self.bounds_[name]
            pad = 1e-9 * (hi - lo)
            require_in_range(name, np.exp(features.iloc[:, j].to_numpy()), lo - pad, hi + pad)
        mean, std = self.gp_.predict_latent(features)
        K = np.exp(mean[CAGE_OUTPUT].to_numpy())  # the median of the log-normal prediction
        return (K, std[CAGE_OUTPUT].to_numpy()) if return_std else K

    @property
    def kernel_(self) -> str:
        return self.gp_.kernels_[CAGE_OUTPUT]

    def save(self, directory: str | os.PathLike, metadata: dict | None = None) -> Path:
        """Write the GP folder and ``cage.json`` (design box and the caller's ``metadata``) in ``directory``."""
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        self.gp_.save(directory / "gp", overwrite=True)  # replaces only its own GP folder
        meta = dict(kind="CageStiffnessGP", inputs=list(CAGE_INPUTS), output=CAGE_OUTPUT, bounds=self.bounds_,
                    n_train=self.n_train_, kernel=self.kernel_, **(metadata or {}))
        atomic_write(directory / "cage.json", json.dumps(meta, indent=2))  # last: it marks the folder complete
        return directory

    @staticmethod
    def load(directory: str | os.PathLike) -> "CageStiffnessGP":
        """Load a model written by :meth:`save`."""
        directory = Path(directory)
        meta_file = directory / "cage.json"
        if not meta_file.exists():
            raise InputError(f"{directory} holds no cage surrogate (no cage.json)")
        try:
            meta = json.loads(meta_file.read_text(encoding="utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError) as error:
            raise InputError(f"{meta_file}: not valid JSON ({error})") from error
        if not isinstance(meta, dict) or not isinstance(meta.get("bounds"), dict) or "n_train" not in meta:
            raise InputError(f"{meta_file}: not the metadata of a cage surrogate (kind, inputs, bounds, n_train)")
        if meta.get("kind") != "CageStiffnessGP" or meta.get("inputs") != list(CAGE_INPUTS):
            raise InputError(f"{directory} holds a {meta.get('kind')!r} over {meta.get('inputs')}, not this cage GP")
        model = CageStiffnessGP()
        model.gp_ = load_surrogate(directory / "gp")
        model.bounds_ = {name: tuple(meta["bounds"][name]) for name in CAGE_INPUTS}
        model.n_train_ = meta["n_train"]
        model.metadata_ = meta
        return model


def q2(y_true: np.ndarray, y_pred: np.ndarray) -> float:
    """Predictivity coefficient Q^2 on held-out data (one output): see :func:`surrogates.validation.q2`."""
    return float(_q2(y_true, y_pred))


def cage_stiffness(model: CageStiffnessGP, geometry: pd.DataFrame) -> np.ndarray:
    """K_sc [N/m] for each geometry row, to pass as ``cage_stiffness_N_per_m`` to
    :meth:`physics.support.model.SupportModel.evaluate`."""
    return model.predict(geometry)
