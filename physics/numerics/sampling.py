"""Seeded space-filling designs on the unit cube (scipy.stats.qmc) and their map to a space.

Samplers: ``"sobol"`` (scrambled Sobol'), ``"lhs"`` (Latin hypercube optimised for the centred
discrepancy, ``optimization="random-cd"``, up to
:data:`LHS_OPTIMISED_MAX` points; a plain one, with a warning, above), ``"random"`` (independent uniform draws).

A seeded design stays in the unit cube, and a Latin hypercube puts one point in each of the
``n`` slices of every input:

>>> U = unit_sample(64, 3, seed=0)
>>> U.shape, bool((U >= 0).all() and (U < 1).all())
((64, 3), True)
>>> H = unit_sample(16, 2, sampler="lhs", seed=0)
>>> sorted((H[:, 0] * 16).astype(int).tolist()) == list(range(16))
True
"""
from __future__ import annotations

import inspect
import warnings
from typing import Protocol

import numpy as np
import pandas as pd
from scipy.stats import qmc

from physics.numerics.checks import InputError

Seed = int | np.random.Generator | None
"""A seed: an int, a Generator, or None for fresh entropy."""


class Space(Protocol):
    """What sampling asks of a parameter space (:class:`physics.numerics.space.ParameterSpace`)."""

    @property
    def dim(self) -> int: ...

    def from_unit(self, u: np.ndarray) -> pd.DataFrame: ...

SAMPLERS = ("sobol", "lhs", "random")
# above this many points the centred-discrepancy optimisation of a Latin hypercube costs more than it
# gives (its time grows about as n^2: ~5 s at 2000 points in 6-D on one core); a plain LHS is drawn then
LHS_OPTIMISED_MAX = 2000
# scipy >= 1.15 names the seed argument ``rng``; older releases call it ``seed``
_SEED_KW = "rng" if "rng" in inspect.signature(qmc.Sobol).parameters else "seed"


def unit_sample(n: int, d: int, sampler: str = "sobol", seed: Seed = None) -> np.ndarray:
    """``n`` points in the unit cube ``[0, 1)^d``.

    Parameters
    ----------
    n, d : int
        Number of points (>= 1) and dimension (>= 1).
    sampler : {"sobol", "lhs", "random"}
    seed : int, numpy Generator or None
        The same seed gives the same points.

    Returns
    -------
    ndarray (n, d)

    Notes
    -----
    Sobol' sequences are balanced for ``n`` a power of two; other ``n`` take the first ``n``
    points of the scrambled sequence (scipy's balance warning is silenced, not the design changed).
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise InputError(f"n = {n!r} must be a positive integer")
    if isinstance(d, bool) or not isinstance(d, (int, np.integer)) or d < 1:
        raise InputError(f"d = {d!r} must be a positive integer")
    generator = np.random.default_rng(seed)
    if sampler == "sobol":
        engine = qmc.Sobol(d, scramble=True, **{_SEED_KW: generator})
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=".*balance properties.*")
            return engine.random(int(n))
    if sampler == "lhs":
        optimise = int(n) <= LHS_OPTIMISED_MAX
        if not optimise:
            warnings.warn(f"n = {int(n)} points: a plain Latin hypercube is drawn (the centred-discrepancy "
                          f"optimisation is used up to {LHS_OPTIMISED_MAX} points; its cost grows as n^2)",
                          stacklevel=2)
        engine = qmc.LatinHypercube(d, optimization="random-cd" if optimise else None, **{_SEED_KW: generator})
        return engine.random(int(n))
    if sampler == "random":
        return generator.random((int(n), d))
    raise InputError(f"sampler = {sampler!r} is unknown; choose one of {list(SAMPLERS)}")


def sample(space: Space, n: int, sampler: str = "sobol", seed: Seed = None) -> pd.DataFrame:
    """``n`` points of a :class:`uq.space.ParameterSpace` (DataFrame, the space's columns).

    The unit-cube design of :func:`unit_sample` is mapped through each parameter's ``ppf``.
    """
    return space.from_unit(unit_sample(n, space.dim, sampler=sampler, seed=seed))
