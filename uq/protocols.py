"""What a model and a surrogate must offer, and one way to evaluate either on a batch of points.

The interfaces are declared (small ``typing.Protocol`` classes, as emukit declares its model
interface) rather than sniffed attribute by attribute:

- :class:`Model`: ``evaluate(points DataFrame) -> outputs DataFrame`` (a physics model; a
  fitted surrogate is one too, its ``evaluate`` is the predictive mean);
- :class:`Surrogate`: ``fit(X, y) -> self`` and ``predict(X, return_std) -> mean[, std]``;
- :class:`SamplingSurrogate`: a fitted surrogate that also draws whole functions from its
  predictive distribution (``sample_predictions``).

A plain callable ``f(X (n, d)) -> (n,) or (n, k)`` is accepted wherever a model is, as SALib does.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
import pandas as pd

from physics.numerics.checks import InputError
from surrogates.provenance import jsonable


@runtime_checkable
class Model(Protocol):
    """A deterministic model over named inputs (``physics.support.SupportModel``, a fitted surrogate)."""

    def evaluate(self, points: pd.DataFrame) -> pd.DataFrame:
        """Outputs (one row per point, named columns) at ``points`` (one column per input)."""


@runtime_checkable
class Surrogate(Protocol):
    """A learned model, scikit-learn style (``surrogates.GPSurrogate``, ``surrogates.EnsembleSurrogate``)."""

    def fit(self, X: pd.DataFrame, y: pd.DataFrame, space=None) -> Surrogate:
        """Learn ``y = f(X)`` from DataFrames; return ``self``."""

    def predict(self, X: pd.DataFrame, return_std: bool = False):
        """Predictive mean (DataFrame), and with ``return_std`` also its std (DataFrame)."""


@runtime_checkable
class SamplingSurrogate(Surrogate, Protocol):
    """A fitted surrogate that draws whole functions from its predictive distribution."""

    output_names_: list[str]

    def sample_predictions(self, X: pd.DataFrame, n_draws: int, seed=None) -> np.ndarray:
        """Draws (n_draws, n, k) over the rows of ``X``, outputs in the order of ``output_names_``."""


@dataclass(frozen=True)
class ModelCall:
    """A model as a function DataFrame -> DataFrame (picklable, so Dask workers can run it).

    ``model`` is a :class:`Model` (``evaluate(DataFrame) -> DataFrame``), or a callable
    ``f(X (n, d)) -> (n,) or (n, k)`` that receives the columns in the space's order.
    """

    model: object
    output_names: tuple[str, ...] | None = None

    def __call__(self, frame: pd.DataFrame) -> pd.DataFrame:
        if isinstance(self.model, Model):
            out = self.model.evaluate(frame)
            if not isinstance(out, pd.DataFrame):
                raise InputError(f"model.evaluate returned {type(out).__name__}; it must return a DataFrame")
            out = out.reset_index(drop=True)
        else:
            values = np.asarray(self.model(frame.to_numpy(dtype=float)), dtype=float)
            if values.ndim == 1:
                values = values[:, None]
            if values.ndim != 2:
                raise InputError(f"model returned an array of shape {values.shape}; expected (n,) or (n, k)")
            names = self.output_names or (
                ("y",) if values.shape[1] == 1 else tuple(f"y{j}" for j in range(values.shape[1])))
            if len(names) != values.shape[1]:
                raise InputError(f"model returned {values.shape[1]} outputs but output_names has {len(names)}")
            out = pd.DataFrame(values, columns=list(names))
        if len(out) != len(frame):
            raise InputError(f"model returned {len(out)} rows for {len(frame)} input points")
        _require_finite_outputs(out, frame)
        return out

    def describe(self) -> dict:
        """Name, class and configuration of the model (for the metadata)."""
        model = self.model
        name = getattr(model, "name", None) or getattr(model, "__name__", None) or type(model).__name__
        kind = type(model)
        described = {"name": str(name), "class": f"{kind.__module__}.{kind.__qualname__}"}
        if callable(getattr(model, "config", None)):
            described["config"] = jsonable(model.config())
        return described


def require_model(model) -> None:
    """Raise unless ``model`` is a :class:`Model` or a callable."""
    if not (isinstance(model, Model) or callable(model)):
        raise InputError(f"model {model!r} has no evaluate() and is not callable")


def _require_finite_outputs(out: pd.DataFrame, inputs: pd.DataFrame) -> None:
    for column in out.columns:
        if not pd.api.types.is_numeric_dtype(out[column]):
            raise InputError(f"model output {column!r} is not numeric (dtype {out[column].dtype})")
        values = out[column].to_numpy(dtype=float)
        bad = ~np.isfinite(values)
        if bad.any():
            row = int(np.argmax(bad))
            point = inputs.iloc[row].to_dict()
            raise InputError(
                f"model output {column!r} is {values[row]} at {int(bad.sum())} points, first at {point}; "
                "a dataset holds finite values only"
            )


def as_batch_function(model, space, outputs: list[str] | None = None
                      ) -> tuple[Callable[[pd.DataFrame], np.ndarray], list[str]]:
    """Wrap ``model`` as ``f(points DataFrame) -> ndarray (n, k)`` and return it with the output names.

    ``model`` is a :class:`Model` (a physics model, or a fitted surrogate: its predictive
    mean) or a callable, evaluated through :class:`ModelCall`. ``outputs`` picks columns
    (default: all of a callable or a surrogate; the numeric ones of a model, except its
    iteration count).
    """
    require_model(model)
    call = ModelCall(model)
    probe = call(space.from_unit(np.full((1, space.dim), 0.5)))
    available = [c for c in probe.columns if c != "iterations"]
    names = list(outputs or available)
    missing = [n for n in names if n not in probe.columns]
    if missing:
        raise InputError(f"the model has no outputs {missing}; it has {available}")

    def evaluate(points: pd.DataFrame) -> np.ndarray:
        return call(points)[names].to_numpy(dtype=float)

    return evaluate, names
