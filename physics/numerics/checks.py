"""Input checks shared by the physics modules: a clear message naming the input,
the first offending point and the valid range. Never a silent clip."""
from __future__ import annotations

import numpy as np


class InputError(ValueError):
    """A user's input (a value, a file, a configuration key) is invalid: the message says which and why.

    A subclass of ``ValueError`` so that callers catching ``ValueError`` keep working; the command line
    turns this one into a one-line error and exit code 2; any other exception escaping a command is a
    bug in twinrig and is shown with its traceback.
    """


class InputTypeError(InputError, TypeError):
    """A user's input of a type that cannot be meant (text or booleans for a number): an :class:`InputError`
    (one line on the command line, a clean refusal of the Python API) that is also the ``TypeError`` Python
    code expects."""


class PathError(InputError):
    """A user's path cannot be read or written (missing, permission denied, a folder where a file is
    expected, disk full): a problem of the user's environment, not of twinrig. ``path`` names it; the
    ``OSError`` behind it is chained as the cause."""

    def __init__(self, path: object, message: str):
        super().__init__(f"{path}: {message}")
        self.path = path


class OutsideValidity(Exception):
    """A point lies outside the model's validity: an eccentricity ratio of 0.95 or more, a journal that
    touches the housing, a film temperature beyond the lubricant's data, an orbit with no steady first
    harmonic. The model has no answer there; the point is not a bad value in itself.

    Deliberately not a ``ValueError``: a fit that reads "no answer at this trial point" as NaN catches this
    error alone, so a shape bug or a bad input still raises. The command line reports it as it reports an
    :class:`InputError` (one line, exit code 2).
    """


def os_problem(error: OSError) -> str:
    """The plain words of an ``OSError`` (``No such file or directory``), without its errno and path."""
    return error.strerror or str(error) or type(error).__name__


def _first_bad(mask: np.ndarray) -> tuple[int, ...] | int:
    index = np.unravel_index(int(np.argmax(mask)), mask.shape) if mask.ndim else ()
    if len(index) == 1:
        return int(index[0])
    return tuple(int(i) for i in index)


def _describe(name: str, values: np.ndarray, mask: np.ndarray) -> str:
    count = int(np.count_nonzero(mask))
    if values.ndim == 0:
        return f"{name} = {values.item()!r}"
    where = _first_bad(mask)
    return f"{name} = {values[where].item()!r} at point {where} ({count} of {values.size} points)"


def require_finite(**arrays: np.ndarray | float) -> None:
    """Raise :class:`InputError` if any of the named arrays holds NaN or an infinite value."""
    for name, values in arrays.items():
        values = np.asarray(values, dtype=float)
        bad = ~np.isfinite(values)
        if bad.any():
            raise InputError(f"{_describe(name, values, bad)} is not finite; give a finite number")


def require_in_range(
    name: str,
    values: np.ndarray | float,
    low: float = -np.inf,
    high: float = np.inf,
    *,
    low_open: bool = False,
    high_open: bool = False,
    unit: str = "",
    error: type[Exception] = InputError,
) -> np.ndarray:
    """Check ``low <= values <= high`` (strict where ``*_open``); return the values as floats.

    ``error``: the exception raised on a value outside the range (:class:`OutsideValidity` where the range is the
    model's validity rather than the input's)."""
    values = np.asarray(values, dtype=float)
    if error is InputError:
        require_finite(**{name: values})
    elif not np.isfinite(values).all():  # no finite answer at a point is a point outside the model too
        raise error(f"{_describe(name, values, ~np.isfinite(values))} is not finite")
    below = values <= low if low_open else values < low
    above = values >= high if high_open else values > high
    bad = below | above
    if bad.any():
        left = "(" if low_open else "["
        right = ")" if high_open else "]"
        raise error(
            f"{_describe(name, values, bad)} is outside the valid range "
            f"{left}{low:g}, {high:g}{right}{(' ' + unit) if unit else ''}"
        )
    return values


def require_positive(name: str, values: np.ndarray | float, unit: str = "") -> np.ndarray:
    """Check ``values > 0`` and finite."""
    return require_in_range(name, values, 0.0, np.inf, low_open=True, unit=unit)
