"""One way to evaluate a model, a surrogate or a callable on a batch of points."""
from __future__ import annotations

from typing import Callable

import numpy as np
import pandas as pd

from uq.datasets import ModelCall


def as_batch_function(model, space, outputs: list[str] | None = None) -> tuple[Callable[[pd.DataFrame], np.ndarray], list[str]]:
    """Wrap ``model`` as ``f(points DataFrame) -> ndarray (n, k)`` and return it with the output names.

    A surrogate (``predict``) gives its mean; a physics model (``evaluate``) or a callable
    goes through :class:`uq.datasets.ModelCall`. ``outputs`` picks columns (default: all of
    a callable or a surrogate; the numeric ones of a model, except its iteration count).
    """
    if hasattr(model, "predict") and not hasattr(model, "evaluate"):
        names = list(outputs or model.output_names_)

        def surrogate(points: pd.DataFrame) -> np.ndarray:
            return model.predict(points[space.names])[names].to_numpy(dtype=float)

        return surrogate, names
    call = ModelCall(model)
    probe = call(space.from_unit(np.full((1, space.dim), 0.5)))
    available = [c for c in probe.columns if c != "iterations"]
    names = list(outputs or available)
    missing = [n for n in names if n not in probe.columns]
    if missing:
        raise ValueError(f"the model has no outputs {missing}; it has {available}")

    def evaluate(points: pd.DataFrame) -> np.ndarray:
        return call(points)[names].to_numpy(dtype=float)

    return evaluate, names
