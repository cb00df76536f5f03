"""What every surrogate shares: column checks, input scaling, output transforms, save and load.

A surrogate learns ``y = f(x)`` from DataFrames. Inputs are scaled to the unit cube with the
bounds of the parameter space when it has finite ones, else with the training minimum and
maximum; fixed inputs (a single value in the space, or constant in the training data) are kept
as a check, not as a feature. Each output has a transform: ``"log"`` (the default for an output
whose training values are all positive, such as K and C) or ``"none"``; the transformed output
is standardised to zero mean and unit variance before fitting.

The model predicts a Gaussian in the transformed ("latent") space, mean ``m`` and std ``s``.
In the original units a log-transformed output is therefore log-normal and :meth:`predict`
returns its exact moments, ``mean = exp(m + s^2/2)`` and ``std = mean sqrt(exp(s^2) - 1)``.
"""
from __future__ import annotations

import hashlib
import json
import shutil
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats
from sklearn.base import BaseEstimator

from physics.numerics.checks import InputError
from physics.numerics.files import (
    MARKER,
    atomic_write,
    check_output,
    mark_folder,
    replace_folder,
    rerecord,
    temporary_name,
    user_path,
)
from physics.numerics.frames import finite_values, require_columns
from surrogates.provenance import frame_hash, jsonable, library_versions

FORMAT_VERSION = 1
TRANSFORMS = ("log", "none")
METADATA = "metadata.json"
# the keys every saved metadata.json holds (a kind adds its own: Surrogate.saved_keys); a file without one of
# them was written by an older twinrig and is refused (older_save)
SAVED_KEYS = ("format_version", "kind", "params", "space", "input_names", "output_names", "features", "fixed",
              "input_low", "input_high", "transforms", "y_mean", "y_scale", "n_train", "training_hash", "validation",
              "configuration")
UNHASHED = ("integrity", "validation")  # metadata keys outside the integrity hash (validation is rewritten later)
# margin of the training box (a fraction of its width) before an input counts as outside it: none
# beyond round-off where the box is the space's bounds, 5 % where it is the training data's min and max
BOX_TOLERANCE = {"space": 1e-9, "data": 0.05}


class Surrogate(BaseEstimator):
    """Base class (scikit-learn conventions: hyper-parameters in ``__init__``, learned ``*_``)."""

    kind = "base"
    saved_keys: tuple[str, ...] = ()  # the keys of metadata.json a kind adds (_extra_metadata)

    # -- fitting ---------------------------------------------------------------------------
    def _prepare(self, X: pd.DataFrame, y: pd.DataFrame, space, transforms) -> tuple[np.ndarray, np.ndarray]:
        """Validate training data, learn scalings and transforms; return (features, latent targets)."""
        X = _numeric_frame("X", X)
        y = _numeric_frame("y", y.to_frame() if isinstance(y, pd.Series) else y)
        if len(X) != len(y):
            raise InputError(f"X has {len(X)} rows but y has {len(y)}")
        if len(X) < 3:
            raise InputError(f"need at least 3 training points, got {len(X)}")
        if space is not None:
            if sorted(space.names) != sorted(X.columns):
                raise InputError(f"X columns {list(X.columns)} do not match the space's {space.names}")
            X = X[space.names]
            space_dict = jsonable(space.to_dict())
        else:
            space_dict = None
        values = X.to_numpy(dtype=float)
        low, high = values.min(axis=0), values.max(axis=0)
        if space is not None:
            for j, name in enumerate(X.columns):
                bounds = space[name].bounds
                if np.all(np.isfinite(bounds)):
                    low[j], high[j] = bounds
        self.input_names_ = list(map(str, X.columns))
        self.output_names_ = list(map(str, y.columns))
        self.space_ = space_dict
        self.fixed_ = {n: float(low[j]) for j, n in enumerate(self.input_names_) if high[j] == low[j]}
        self.features_ = [n for n in self.input_names_ if n not in self.fixed_]
        if not self.features_:
            raise InputError("every input is constant: nothing to learn from")
        keep = [j for j, n in enumerate(self.input_names_) if n not in self.fixed_]
        self.input_low_, self.input_high_ = low[keep], high[keep]
        self.transforms_ = _resolve_transforms(transforms, y)
        latent = np.column_stack([_forward(self.transforms_[c], y[c].to_numpy(dtype=float)) for c in y.columns])
        self.y_mean_, self.y_scale_ = latent.mean(axis=0), latent.std(axis=0)
        self.y_scale_[self.y_scale_ == 0] = 1.0
        self.n_train_ = len(X)
        self.training_hash_ = frame_hash(X, y)
        self.validation_ = None
        return self._scale(values[:, keep]), (latent - self.y_mean_) / self.y_scale_

    def _scale(self, values: np.ndarray) -> np.ndarray:
        return (values - self.input_low_) / (self.input_high_ - self.input_low_)

    def _features_of(self, X: pd.DataFrame) -> np.ndarray:
        """Check prediction inputs (exactly the training columns, finite, fixed ones at their value)."""
        if not hasattr(self, "input_names_"):
            raise InputError(f"this {type(self).__name__} is not fitted; call fit() or surrogates.load() first")
        X = _numeric_frame("X", require_columns("X", X, self.input_names_, "the surrogate's inputs"))
        for name, value in self.fixed_.items():
            off = ~np.isclose(X[name].to_numpy(dtype=float), value, rtol=1e-12, atol=0.0)
            if off.any():
                row = int(np.argmax(off))
                raise InputError(
                    f"input {name!r} = {X[name].iloc[row]!r} at row {X.index[row]!r}, but the surrogate was "
                    f"trained with it fixed at {value!r}"
                )
        Z = self._scale(X[self.features_].to_numpy(dtype=float))
        self._warn_outside(Z, X.index)
        return Z

    def _warn_outside(self, Z: np.ndarray, index) -> None:
        """Warn (UserWarning) when points lie outside the training box: the surrogate then extrapolates."""
        bounded = (self.space_ or {}).get("parameters", {})
        margin = np.array([BOX_TOLERANCE["space" if {"low", "high"} <= set(bounded.get(n, {})) else "data"]
                           for n in self.features_])
        outside = (-margin > Z) | (1.0 + margin < Z)
        if not outside.any():
            return
        row, col = np.argwhere(outside)[0]
        value = self.input_low_[col] + Z[row, col] * (self.input_high_[col] - self.input_low_[col])
        warnings.warn(
            f"{int(outside.any(axis=1).sum())} of {len(Z)} points lie outside the training box, e.g. "
            f"{self.features_[col]} = {value:.6g} at row {index[row]!r} (trained on [{self.input_low_[col]:.6g}, "
            f"{self.input_high_[col]:.6g}]); the surrogate extrapolates there and its predictions are not reliable",
            UserWarning, stacklevel=4,
        )

    # -- prediction ------------------------------------------------------------------------
    def _predict_standardised(self, Z: np.ndarray, return_std: bool):
        raise NotImplementedError

    def predict_latent(self, X: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame]:
        """Gaussian predictive mean and std in the transformed space (e.g. of ln K), DataFrames."""
        mean, std = self._predict_standardised(self._features_of(X), return_std=True)
        index = X.index
        mean = pd.DataFrame(mean * self.y_scale_ + self.y_mean_, columns=self.output_names_, index=index)
        std = pd.DataFrame(std * self.y_scale_, columns=self.output_names_, index=index)
        return mean, std

    def interval_multipliers(self, level: float) -> np.ndarray:
        """Half-widths (k,) of the central ``level`` predictive interval, in latent stds per output.

        The Gaussian's ``z_{(1 + level) / 2}`` (1.0 at 68.27 %, 1.96 at 95 %) here; a kind whose
        intervals are calibrated on its own data (:class:`surrogates.gp.GPSurrogate`) overrides it.
        The interval is ``m +- multiplier * s`` in the latent space (``exp`` of it for a log output)."""
        if not 0.0 < float(level) < 1.0:
            raise InputError(f"level = {level!r}: give the interval's probability in (0, 1), e.g. 0.95")
        return np.full(len(self.output_names_), stats.norm.ppf(0.5 + 0.5 * float(level)))

    def predict(self, X: pd.DataFrame, return_std: bool = False):
        """Predict the outputs at ``X`` (DataFrame with the training input columns).

        Returns
        -------
        mean : DataFrame (n, k), the output names, original units
        std : DataFrame (n, k), only with ``return_std``; log-normal moments for log outputs
        """
        m, s = self.predict_latent(X)
        mean, std = m.copy(), s.copy()
        for name in self.output_names_:
            if self.transforms_[name] == "log":
                mean[name] = np.exp(m[name] + 0.5 * s[name] ** 2)
                std[name] = mean[name] * np.sqrt(np.expm1(s[name] ** 2))
        return (mean, std) if return_std else mean

    def sample_predictions(self, X: pd.DataFrame, n_draws: int, seed=None) -> np.ndarray:
        """Draws of the surrogate's predictive distribution as whole functions over ``X``.

        Returns an array (n_draws, n, k) in the original units: each draw is one function the
        surrogate finds plausible (a GP posterior path, an ensemble member), so statistics of
        the outputs over ``X`` (Sobol indices, say) can be recomputed per draw. ``seed`` (int,
        Generator or None) makes the draws reproducible.
        """
        if n_draws < 1:
            raise InputError(f"n_draws = {n_draws}: ask for at least one draw")
        latent = self._sample_standardised(self._features_of(X), int(n_draws), np.random.default_rng(seed))
        latent = latent * self.y_scale_ + self.y_mean_
        for j, name in enumerate(self.output_names_):
            if self.transforms_[name] == "log":
                latent[..., j] = np.exp(latent[..., j])
        return latent

    def _sample_standardised(self, Z: np.ndarray, n_draws: int, rng: np.random.Generator) -> np.ndarray:
        raise NotImplementedError

    def evaluate(self, points: pd.DataFrame) -> pd.DataFrame:
        """The predictive mean, so that a surrogate stands wherever a model does (DataFrame in and out)."""
        return self.predict(points)

    # -- persistence -----------------------------------------------------------------------
    def metadata(self) -> dict:
        """The contents of ``metadata.json``."""
        return jsonable(
            {
                "format_version": FORMAT_VERSION,
                "kind": self.kind,
                "params": self.get_params(),
                "space": self.space_,
                "input_names": self.input_names_,
                "output_names": self.output_names_,
                "features": self.features_,
                "fixed": self.fixed_,
                "input_low": self.input_low_,
                "input_high": self.input_high_,
                "transforms": self.transforms_,
                "y_mean": self.y_mean_,
                "y_scale": self.y_scale_,
                "n_train": self.n_train_,
                "training_hash": self.training_hash_,
                "validation": self.validation_,
                "libraries": library_versions(),
                # the machine the training data came from (text, sha256, keys from the reference), if recorded
                "configuration": getattr(self, "configuration_", None),
                **self._extra_metadata(),
            }
        )

    def _extra_metadata(self) -> dict:
        return {}

    def save(self, path: str | Path, overwrite: bool = False) -> Path:
        """Write the surrogate to the folder ``path``.

        ``path`` must be new or empty; with ``overwrite`` it may also be a surrogate folder
        twinrig saved (its marker file lists what it wrote) that holds nothing else. Any other
        folder, or a file, is refused (:class:`physics.numerics.files.OutputError`): twinrig
        never deletes what it did not write. The folder is built whole under a hidden
        temporary name beside ``path`` and renamed into place, so ``path`` is never a
        half-written folder. ``metadata.json`` carries a SHA-256 over the weights and the
        metadata, checked by :func:`surrogates.load`.
        """
        if not hasattr(self, "input_names_"):
            raise InputError("fit the surrogate before saving it")
        path = check_output(path, "folder", overwrite)
        tmp = temporary_name(path)
        if tmp.exists():
            raise InputError(f"{tmp} is in the way (left by an interrupted save?); remove it and try again")
        try:
            with user_path(path, "cannot write it"):  # disk full, permissions: the user's to fix
                tmp.mkdir(parents=True)
                self.save_weights(tmp)
                meta = self.metadata()
                weights = sorted(p.name for p in tmp.iterdir())
                meta["integrity"] = {"sha256": integrity_hash(meta, tmp, weights), "files": weights}
                atomic_write(tmp / METADATA, json.dumps(meta, indent=1))
                mark_folder(tmp, f"surrogate ({self.kind})", [*weights, METADATA])
                replace_folder(tmp, path, overwrite)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
        return path

    def set_validation(self, metrics: dict, path: str | Path | None = None) -> None:
        """Record validation metrics (stored in metadata.json; rewritten in ``path`` if given)."""
        self.validation_ = jsonable(metrics)
        if path is not None:
            meta = json.loads((Path(path) / METADATA).read_text())
            meta["validation"] = self.validation_  # outside the integrity hash (UNHASHED)
            atomic_write(Path(path) / METADATA, json.dumps(meta, indent=1))
            rerecord(path, METADATA)  # the folder stays twinrig's: its marker records the new content

    @classmethod
    def from_saved(cls, meta: dict, folder: Path) -> Surrogate:
        """A surrogate of this class rebuilt from its ``metadata.json`` contents and ``folder``.

        The hyper-parameters come from ``meta["params"]``, the learned scalings from the rest
        of ``meta``, the weights from the files :meth:`save` wrote in ``folder``. Use
        :func:`surrogates.load`, which checks the format and finds the class from ``kind``.
        Metadata in a layout this version does not write (a key missing, a hyper-parameter the
        class no longer takes) is refused with :func:`older_save`.
        """
        require_saved(meta, folder, (*SAVED_KEYS, *cls.saved_keys))
        params = meta["params"]
        unknown = sorted(set(params) - set(cls._get_param_names())) if isinstance(params, dict) else params
        if unknown:
            raise older_save(folder, f"its hyper-parameters {unknown} are not those of {cls.__name__}")
        surrogate = cls(**params)
        surrogate.space_ = meta["space"]
        surrogate.input_names_, surrogate.output_names_ = meta["input_names"], meta["output_names"]
        surrogate.features_, surrogate.fixed_ = meta["features"], meta["fixed"]
        surrogate.input_low_, surrogate.input_high_ = np.array(meta["input_low"]), np.array(meta["input_high"])
        surrogate.transforms_ = meta["transforms"]
        surrogate.y_mean_, surrogate.y_scale_ = np.array(meta["y_mean"]), np.array(meta["y_scale"])
        surrogate.n_train_, surrogate.training_hash_ = meta["n_train"], meta["training_hash"]
        surrogate.validation_ = meta["validation"]
        surrogate.configuration_ = meta["configuration"]
        surrogate.load_weights(Path(folder), meta)
        return surrogate

    @classmethod
    def kinds(cls) -> dict[str, type[Surrogate]]:
        """``kind -> class`` of every imported subclass that declares its own ``kind``.

        Found from the class tree (``__subclasses__``, recursively), so that a new kind needs
        no registry: defining the class is enough. A subclass that inherits its parent's
        ``kind`` (a tweaked GP, say) is saved and loaded as the parent.
        """
        found: dict[str, type[Surrogate]] = {}
        stack = list(cls.__subclasses__())
        while stack:
            sub = stack.pop()
            stack.extend(sub.__subclasses__())
            kind = sub.__dict__.get("kind")
            if kind is not None:
                if kind in found and found[kind] is not sub:
                    raise ValueError(f"two surrogate classes declare kind {kind!r}: "
                                     f"{found[kind].__qualname__} and {sub.__qualname__}")
                found[kind] = sub
        return found

    def save_weights(self, folder: Path) -> None:
        """Write the learned weights into ``folder`` (each kind implements it; see :meth:`save`)."""
        raise NotImplementedError

    def load_weights(self, folder: Path, meta: dict) -> None:
        """Read the learned weights :meth:`save` wrote in ``folder`` (each kind implements it)."""
        raise NotImplementedError


def integrity_hash(meta: dict, folder: Path, weights: list[str]) -> str:
    """SHA-256 over the metadata (less :data:`UNHASHED`) and the bytes of the weight files ``weights``."""
    digest = hashlib.sha256()
    body = {k: v for k, v in meta.items() if k not in UNHASHED}
    digest.update(json.dumps(body, sort_keys=True).encode())
    for name in sorted(weights):
        digest.update(name.encode() + b"\0")
        digest.update((Path(folder) / name).read_bytes())
    return digest.hexdigest()


def older_save(folder: str | Path, detail: str) -> InputError:
    """The refusal of a surrogate folder in a layout this version no longer reads: ``detail`` says what
    differs; the user re-trains it."""
    return InputError(f"{folder}: {detail}: it was written by an older version of twinrig, which this version "
                      "no longer reads; train it again (twinrig surrogate train) to save it in the current layout")


def require_saved(meta: dict, folder: str | Path, keys) -> None:
    """Refuse (:func:`older_save`) saved metadata that lacks one of ``keys``."""
    missing = [key for key in keys if key not in meta]
    if missing:
        raise older_save(folder, f"{METADATA} lacks the key(s) {missing}")


def check_integrity(meta: dict, folder: Path) -> None:
    """Raise :class:`InputError` unless the folder's weights and metadata hash to the stored ``integrity``."""
    stored = meta.get("integrity")
    if not isinstance(stored, dict) or not isinstance(stored.get("files"), list):
        raise older_save(folder, f"{METADATA} has no integrity record")
    files = [str(f) for f in stored["files"]]
    bad = [f for f in files if Path(f).name != f or f in (METADATA, MARKER) or not (folder / f).is_file()]
    if bad:
        raise InputError(f"{folder}: weight file(s) {bad} named in {METADATA} are missing or not plain names")
    now = integrity_hash(meta, folder, files)
    if now != stored.get("sha256"):
        raise InputError(
            f"{folder}: integrity check failed: {METADATA} or the weights {files} changed after saving "
            f"(stored sha256 {str(stored.get('sha256'))[:12]}..., now {now[:12]}...); restore the folder or retrain"
        )


def _numeric_frame(name: str, frame) -> pd.DataFrame:
    if not isinstance(frame, pd.DataFrame):
        raise InputError(f"{name} must be a DataFrame with named columns, got {type(frame).__name__}")
    if frame.shape[1] == 0 or len(frame) == 0:
        raise InputError(f"{name} is empty (shape {frame.shape})")
    if frame.columns.duplicated().any():
        twice = sorted({str(c) for c in frame.columns[frame.columns.duplicated()]})
        raise InputError(f"{name} has the column(s) {twice} more than once; give each column once")
    for column in frame.columns:
        if not pd.api.types.is_numeric_dtype(frame[column]) or pd.api.types.is_bool_dtype(frame[column]):
            raise InputError(f"{name} column {column!r} is not numeric (dtype {frame[column].dtype})")
    finite_values(frame, f"{name} ", "remove or repair those rows")
    return frame


def _resolve_transforms(transforms, y: pd.DataFrame) -> dict[str, str]:
    positive = {c: bool((y[c] > 0).all()) for c in y.columns}
    if transforms == "auto" or transforms is None:
        return {c: "log" if positive[c] else "none" for c in y.columns}
    if not isinstance(transforms, dict):
        raise InputError(f"transforms must be 'auto' or a dict output -> {TRANSFORMS}, got {transforms!r}")
    unknown = sorted(set(transforms) - set(y.columns))
    if unknown:
        raise InputError(f"transforms name unknown outputs {unknown}; outputs: {list(y.columns)}")
    out = {c: transforms.get(c, "log" if positive[c] else "none") for c in y.columns}
    for c, t in out.items():
        if t not in TRANSFORMS:
            raise InputError(f"transform {t!r} of {c!r} is unknown; choose one of {TRANSFORMS}")
        if t == "log" and not positive[c]:
            raise InputError(f"output {c!r} has values <= 0 (min {y[c].min()!r}); it cannot take a log transform")
    return out


def _forward(transform: str, values: np.ndarray) -> np.ndarray:
    return np.log(values) if transform == "log" else values
