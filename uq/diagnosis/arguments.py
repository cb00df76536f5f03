"""The arguments of :func:`uq.diagnosis.diagnose`, checked before any work: a clear
:class:`physics.numerics.checks.InputError` naming the argument and what it takes."""
from __future__ import annotations

from collections.abc import Iterable, Sized
from os import PathLike

import numpy as np
import pandas as pd

from physics.numerics.checks import InputError

MIN_BOOT = 20  # the null threshold is the bootstrap's 95 % quantile: fewer replicates cannot give one
# its 95 % quantile is settled to a fraction of a percent long before this; more only costs memory (8 floats each)
MAX_BOOT = 100_000


def _count(name: str, value, low: int, high: int | None = None) -> None:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or value < low:
        raise InputError(f"{name} = {value!r}: give a whole number >= {low}")
    if high is not None and value > high:
        raise InputError(f"{name} = {value!r}: give a whole number from {low} to {high} (more replicates do not "
                         "change the threshold, they only fill the memory)")


def check_arguments(measurements, candidates, max_effects, n_boot, seed, discrepancy) -> None:
    """Refuse arguments of ``diagnose`` that would fail later or give nonsense."""
    from uq.diagnosis.measurements.modal import ModalMeasurements
    from uq.diagnosis.measurements.support import Measurements

    if measurements is None or not isinstance(measurements, (pd.DataFrame, Measurements, ModalMeasurements, str,
                                                              PathLike)):
        raise InputError(f"measurements = {type(measurements).__name__}: give a DataFrame, Measurements or the "
                         "path of a CSV file (docs/measurements.md)")
    if isinstance(measurements, pd.DataFrame) and measurements.empty:
        raise InputError("measurements: the DataFrame holds no rows")
    if isinstance(measurements, pd.DataFrame) and isinstance(measurements.columns, pd.MultiIndex):
        raise InputError(f"measurements: the DataFrame's columns have {measurements.columns.nlevels} levels (a "
                         "MultiIndex); give one level of column names (docs/measurements.md), e.g. "
                         "frame.columns = frame.columns.get_level_values(0)")
    if candidates is not None:
        if isinstance(candidates, (str, bytes)):
            raise InputError(f"candidates = {candidates!r}: give a sequence of effects or names, e.g. "
                             f"[{candidates!r}] (a bare string would be read letter by letter)")
        if not isinstance(candidates, Iterable):
            raise InputError(f"candidates = {candidates!r}: give a sequence of effects or names")
        if isinstance(candidates, Sized) and len(candidates) == 0:
            raise InputError("candidates = []: no effect to try; give at least one, or None for the catalogue")
        classes = [c for c in candidates if isinstance(c, type)] if isinstance(candidates, (list, tuple)) else []
        if classes:
            raise InputError(f"candidates holds the class {classes[0].__name__}, not an effect: give an instance, "
                             f"{classes[0].__name__}()")
    if max_effects is not None:
        _count("max_effects", max_effects, 1)
    _count("n_boot", n_boot, MIN_BOOT, MAX_BOOT)
    if not (seed is None or isinstance(seed, np.random.Generator) or (
            isinstance(seed, (int, np.integer)) and not isinstance(seed, bool) and seed >= 0)):
        raise InputError(f"seed = {seed!r}: give a non-negative integer, a numpy Generator or None")
    if not isinstance(discrepancy, (bool, np.bool_)):
        raise InputError(f"discrepancy = {discrepancy!r}: give True or False")
