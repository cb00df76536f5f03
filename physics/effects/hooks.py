"""Every hook of an effect is called through :func:`call_hook`, which checks what it gives back.

A user's effect is code twinrig did not write: a hook may raise, return NaN, an array of the
wrong shape, a complex number, a negative stiffness, or take minutes. Each of these stops the
run with an :class:`EffectError` naming the effect, the hook and what is wrong (for an
exception, the file and line it came from), instead of a ranking built on nonsense:

- the result must be real and finite, and broadcast to the batch the hook was handed;
- where physics fixes a sign it must hold it (clearance, cage and bearing stiffness, body
  factors > 0, spring rates and series compliance >= 0; see :data:`SIGNS`; film and parallel
  terms may be corrections of either sign);
- one call may take at most :data:`HOOK_SECONDS` (a hook is called many times per diagnosis).

:func:`call_hook_checked_once` is the time-stepping loop's variant: the catalogue's own effects
(classes defined in :data:`CATALOGUE_MODULES`) are checked at their first call of a run and then
called directly, a user's effect at every call.
"""
from __future__ import annotations

import time
import traceback
from pathlib import Path

import numpy as np

from physics.numerics.checks import InputError

HOOK_SECONDS = 5.0  # one call of a hook (the catalogue's take microseconds; a diagnosis calls them thousands of times)
_PACKAGE = str(Path(__file__).resolve().parents[2])
# hook -> the sign each returned value must have: "+" positive, "0+" non-negative, None any finite value
SIGNS = {
    "clearance": ("+",), "cage_stiffness": ("+",), "bearing_stiffness": ("+",), "film": (None, None),
    "parallel": (None, None), "added_mass": (None,), "film_force": (None, None), "film_damping": (None,),
    "series_compliance": ("0+",), "rates": ("0+",), "bodies": ("+", "+"),
}


class EffectError(InputError):
    """A user's effect misbehaved: the message names the effect, the hook and the problem."""


class EffectContractError(EffectError, TypeError):
    """An object handed as an effect does not offer the effect protocol (a wrong type: also a TypeError)."""


def _origin(error: BaseException) -> str:
    frames = traceback.extract_tb(error.__traceback__)
    outside = [f for f in frames if not f.filename.startswith(_PACKAGE) and "site-packages" not in f.filename]
    chosen = outside or frames
    frame = chosen[-1] if chosen else None
    return f" at {frame.filename}, line {frame.lineno}" if frame is not None else ""


def _batch_shape(args) -> tuple | None:
    """The broadcast shape of the numeric arrays among ``args`` (None where they do not broadcast)."""
    shapes = []
    for a in args:
        if isinstance(a, dict):
            shapes += [np.shape(v) for v in a.values() if isinstance(v, np.ndarray)]
        elif isinstance(a, np.ndarray):
            shapes.append(a.shape)
        elif hasattr(a, "__dataclass_fields__"):  # FilmState, FilmMotion: their array fields
            shapes += [np.shape(v) for v in vars(a).values() if isinstance(v, np.ndarray)]
    try:
        return np.broadcast_shapes(*shapes) if shapes else ()
    except ValueError:
        return None


def _check(name: str, hook: str, value, sign: str | None, shape: tuple | None, which: str) -> None:
    label = f"effect {name!r}: its hook {hook}{which}"
    if isinstance(value, (bool, np.bool_)) or (np.ndim(value) == 0 and not isinstance(value, (int, float, np.number))
                                               and not isinstance(value, np.ndarray)):
        raise EffectError(f"{label} returned {type(value).__name__}, not numbers")
    array = np.asarray(value)
    if array.dtype.kind not in "iuf":
        raise EffectError(f"{label} returned values of type {array.dtype} (complex or not numbers); return real floats")
    try:
        ok = shape is None or np.broadcast_shapes(array.shape, shape) == shape
    except ValueError:
        ok = False
    if not ok:
        raise EffectError(f"{label} returned an array of shape {array.shape}; the batch it was handed has "
                          f"shape {shape}")
    bad = ~np.isfinite(array)
    if np.any(bad):
        raise EffectError(f"{label} returned {int(np.count_nonzero(bad))} non-finite values (NaN or inf) of "
                          f"{array.size}, e.g. {array[bad].ravel()[0]}")
    if sign == "+" and np.any(array <= 0):
        raise EffectError(f"{label} returned {array[array <= 0].ravel()[0]:.4g}; it must be positive")
    if sign == "0+" and np.any(array < 0):
        raise EffectError(f"{label} returned {array[array < 0].ravel()[0]:.4g}; it must not be negative")


def call_hook(effect, hook: str, *args, shape: tuple | None = None):
    """``effect.<hook>(*args)``, checked (see the module docstring); returns what the hook returned.

    ``shape``: the batch shape the result must broadcast to (default: that of the array arguments).
    """
    name = getattr(effect, "name", type(effect).__name__)
    start = time.perf_counter()
    try:
        with np.errstate(all="ignore"):
            out = getattr(effect, hook)(*args)
    except EffectError:
        raise
    except Exception as error:  # noqa: BLE001 - a user's code: any exception is reported with its origin
        raise EffectError(f"effect {name!r}: its hook {hook} raised {type(error).__name__}: {error}"
                          f"{_origin(error)}") from error
    elapsed = time.perf_counter() - start
    if elapsed > HOOK_SECONDS:
        raise EffectError(f"effect {name!r}: one call of its hook {hook} took {elapsed:.1f} s (at most "
                          f"{HOOK_SECONDS:g} s is allowed: a diagnosis calls each hook thousands of times); "
                          "vectorise it over the batch")
    signs = SIGNS.get(hook, (None,))
    shape = _batch_shape(args) if shape is None else tuple(shape)
    if len(signs) > 1:
        if not isinstance(out, tuple) or len(out) != len(signs):
            raise EffectError(f"effect {name!r}: its hook {hook} must return {len(signs)} arrays, "
                              f"returned {type(out).__name__}")
        for i, (value, sign) in enumerate(zip(out, signs)):
            _check(name, hook, value, sign, shape, f" (value {i + 1} of {len(signs)})")
    else:
        _check(name, hook, out, signs[0], shape, "")
    return out


# the modules of the catalogue's own effect classes: a class defined elsewhere (a user's, even a subclass of
# a catalogue effect) keeps every check
CATALOGUE_MODULES = frozenset({"physics.effects.support", "physics.effects.drivetrain"})


def call_hook_checked_once(checked: set, effect, hook: str, *args):
    """:func:`call_hook`, or for a catalogue effect whose ``hook`` is in ``checked`` the hook called directly.

    ``checked`` is the caller's set of ``(id(effect), hook)`` already checked in this run (one
    simulation): a catalogue effect's first call is checked in full and recorded there; a user's
    effect is never recorded, so every call of its hooks is checked.
    """
    key = (id(effect), hook)
    if key in checked:
        with np.errstate(all="ignore"):
            return getattr(effect, hook)(*args)
    out = call_hook(effect, hook, *args)
    if type(effect).__module__ in CATALOGUE_MODULES:
        checked.add(key)
    return out
