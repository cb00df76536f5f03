"""Training data a Gaussian process cannot learn from honestly, found before the fit.

- fewer than :data:`MIN_ROWS` rows: refused; fewer than :data:`FEW_ROWS`: a warning (on 3 rows of
  the support model the 95 % interval covered 31.5 % of held-out points);
- an output that is constant (or nearly: a spread under :data:`CONSTANT_SPREAD` of its size): refused,
  since its fitted std collapses (6.6e-12 measured) and no interval covers anything;
- an output the automatic transform would take to logs but for a few values <= 0: a warning that
  says it is trained without the log (the transform chosen is recorded in the metadata).
"""
from __future__ import annotations

import warnings

import numpy as np
import pandas as pd

from physics.numerics.checks import InputError

MIN_ROWS = 3
FEW_ROWS = 10
CONSTANT_SPREAD = 1e-9  # range / max|y| under this: the output carries nothing to learn


def check_training_data(X, y, transforms) -> None:
    """Refuse or warn about training data a GP cannot learn from (module docstring)."""
    if not isinstance(X, pd.DataFrame) or not isinstance(y, pd.DataFrame):
        return  # the column checks of the fit say what is expected
    n = len(X)
    if n < MIN_ROWS:
        raise InputError(f"{n} training rows: a GP needs at least {MIN_ROWS} (and about 10 per input for "
                         "trustworthy intervals)")
    if n < FEW_ROWS:
        warnings.warn(f"only {n} training rows: the GP's intervals will not hold their level (at 3 rows its 95 % "
                      f"interval covered 31.5 % of held-out points); train on {FEW_ROWS} or more", stacklevel=3)
    for column in y.columns:
        values = pd.to_numeric(y[column], errors="coerce").to_numpy(dtype=float)
        finite = values[np.isfinite(values)]
        if finite.size == 0:
            continue
        scale = float(np.max(np.abs(finite)))
        spread = float(np.ptp(finite))
        if spread <= CONSTANT_SPREAD * max(scale, np.finfo(float).tiny):
            raise InputError(f"output {column!r} is constant ({finite[0]:.6g} on all {n} rows): there is nothing "
                             "to learn and its fitted std would collapse; leave that output out")
        auto = transforms in (None, "auto") or (isinstance(transforms, dict) and column not in transforms)
        low = finite <= 0
        if auto and 0 < low.sum() <= 0.05 * finite.size:
            warnings.warn(f"output {column!r}: {int(low.sum())} of {finite.size} values are <= 0 (min "
                          f"{finite.min():.4g}), so it is trained without the log transform the other values would "
                          "take (transform 'none', recorded in the metadata); remove or correct those rows, or "
                          "give transforms={...: 'none'} to say so", stacklevel=3)
