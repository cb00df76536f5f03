"""Every hook of an effect is called through :func:`call_hook`, which checks what it gives back.

A user's effect is code twinrig did not write: a hook may raise, return NaN, an array of the
wrong shape, a complex number, a negative stiffness, or take minutes. Each of these stops the
run with an :class:`EffectError` naming the effect, the hook and what is wrong (for an
exception, the file and line it came from), instead of a ranking built on nonsense:

- the result must be real and finite, and broadcast to the batch the hook was handed;
- where physics fixes a sign it must hold it (clearance, cage and bearing stiffness, body
  factors > 0, spring rates and series compliance >= 0; see :data:`SIGNS`; film and parallel
  terms may be corrections of either sign);
- a user's hook must stay inside the physical range of the quantity it returns (:data:`LIMITS`: a
  clearance of 1e30 m is a bug, not a film);
- one call may take at most :data:`HOOK_SECONDS` (a hook is called many times per diagnosis); on POSIX
  a call still running then is interrupted (a signal timer), so a hook that never returns stops the
  run instead of hanging it.

What a hook returns is given back as float arrays (a list, a Python or numpy scalar, a pandas Series
that broadcasts is taken as its values), and a user's hook gets read-only views of its inputs: a hook
that writes into an array it was handed raises, instead of moving another output that shares it.

:func:`call_hook_checked_once` is the time-stepping loop's variant: the catalogue's own effects
(classes defined in :data:`CATALOGUE_MODULES`) are checked at their first call of a run and then
called directly, a user's effect at every call.
"""
from __future__ import annotations

import dataclasses
import signal
import threading
import time
import traceback
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from physics.numerics.checks import InputError

HOOK_SECONDS = 5.0  # one call of a hook (the catalogue's take microseconds; a diagnosis calls them thousands of times)
_PACKAGE = str(Path(__file__).resolve().parents[2])
# hook -> the sign each returned value must have: "+" positive, "0+" non-negative, None any finite value
SIGNS: dict[str, tuple[str | None, ...]] = {
    "clearance": ("+",), "cage_stiffness": ("+",), "bearing_stiffness": ("+",), "film": (None, None),
    "parallel": (None, None), "added_mass": (None,), "film_force": (None, None), "film_damping": (None,),
    "series_compliance": ("0+",), "rates": ("0+",), "bodies": ("+", "+"),
}

# hook -> the largest magnitude of each returned value, with its unit: far beyond any machine support (a 5 mm
# squeeze-film clearance; a stiffness of 1e11 N/m, a steel block; 1e9 N s/m; an added mass of 10 t)
Limit = tuple[float, str]  # the largest magnitude of a returned value, and its unit
LIMITS: dict[str, tuple[Limit, ...]] = {
    "clearance": ((5e-3, "m"),), "cage_stiffness": ((1e11, "N/m"),), "bearing_stiffness": ((1e11, "N/m"),),
    "film": ((1e11, "N/m"), (1e9, "N s/m")), "parallel": ((1e11, "N/m"), (1e9, "N s/m")),
    "added_mass": ((1e4, "kg"),), "series_compliance": ((1e-3, "m/N"),),
}


# hooks handed the quantities they return (after ``p``): a value the model itself handed in (a rigid element's
# 1e30 N/m) is within range on the way back
HANDED = {"clearance": 1, "cage_stiffness": 1, "bearing_stiffness": 1, "film": 2}


def _admitting(limit: Limit | None, handed: object) -> Limit | None:
    """``limit`` widened to the largest value the model handed the hook (what comes back unchanged is no error)."""
    if limit is None or not isinstance(handed, np.ndarray) or handed.size == 0:
        return limit
    largest = float(np.nanmax(np.abs(handed.astype(float)), initial=0.0))
    return (max(limit[0], largest), limit[1])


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


def _check(name: str, hook: str, value, sign: str | None, shape: tuple | None, which: str,
           limit: Limit | None = None) -> np.ndarray:
    """``value`` as a float array, after the checks of the module docstring (an :class:`EffectError` naming it)."""
    label = f"effect {name!r}: its hook {hook}{which}"
    try:
        array = np.asarray(value)
    except (ValueError, TypeError) as error:  # a ragged list, an object numpy cannot hold
        raise EffectError(f"{label} returned {type(value).__name__} that is not an array of numbers ({error})"
                          ) from None
    if isinstance(value, (bool, np.bool_)) or (array.ndim == 0 and not isinstance(value, (int, float, np.number))
                                               and not isinstance(value, np.ndarray)):
        raise EffectError(f"{label} returned {type(value).__name__}, not numbers")
    if array.dtype.kind not in "iuf":
        raise EffectError(f"{label} returned values of type {array.dtype} (complex or not numbers); return real floats")
    with np.errstate(over="ignore"):  # a longdouble beyond float64 becomes inf: refused as non-finite below
        array = array.astype(float, copy=False)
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
    if limit is not None and np.any(np.abs(array) > limit[0]):
        raise EffectError(f"{label} returned {array[np.abs(array) > limit[0]].ravel()[0]:.4g} {limit[1]}, beyond "
                          f"the physical range of the quantity (at most {limit[0]:g} {limit[1]} in size); check "
                          "its units and formula")
    return array


class _HookTimeout(BaseException):
    """Raised inside a hook by the timer (a BaseException: a hook's own ``except Exception`` does not swallow it)."""


@contextmanager
def _time_limit(seconds: float | None):
    """Interrupt the block after ``seconds`` with :class:`_HookTimeout` (POSIX, main thread; None or elsewhere:
    no limit).

    A timer already running (a caller's own limit) is kept: restored afterwards with the time left, and
    left to fire first where it is the shorter."""
    if seconds is None or not hasattr(signal, "setitimer") or threading.current_thread() is not threading.main_thread():
        yield
        return
    left, interval = signal.getitimer(signal.ITIMER_REAL)
    if 0 < left <= seconds:
        yield
        return

    def interrupt(signum, frame):
        raise _HookTimeout()

    previous = signal.signal(signal.SIGALRM, interrupt)
    start = time.monotonic()
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
        if left > 0:
            signal.setitimer(signal.ITIMER_REAL, max(left - (time.monotonic() - start), 1e-3), interval)


def _read_only(value):
    """``value`` with its arrays as read-only views (a dict's values, a dataclass's fields: one level down)."""
    if isinstance(value, np.ndarray):
        view = value.view()
        view.flags.writeable = False
        return view
    if isinstance(value, dict):
        return {k: _read_only(v) if isinstance(v, np.ndarray) else v for k, v in value.items()}
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        arrays = {f.name: _read_only(getattr(value, f.name)) for f in dataclasses.fields(value)
                  if f.init and isinstance(getattr(value, f.name), np.ndarray)}
        return dataclasses.replace(value, **arrays) if arrays else value
    return value


def call_hook(effect, hook: str, *args, shape: tuple | None = None):
    """``effect.<hook>(*args)``, checked (see the module docstring); returns what the hook returned.

    ``shape``: the batch shape the result must broadcast to (default: that of the array arguments).
    """
    name = getattr(effect, "name", type(effect).__name__)
    users = type(effect).__module__ not in CATALOGUE_MODULES
    handed = tuple(_read_only(a) for a in args) if users else args
    start = time.perf_counter()
    slow = (f"effect {name!r}: one call of its hook {hook} took {{:.1f}} s (at most {HOOK_SECONDS:g} s is allowed: "
            "a diagnosis calls each hook thousands of times){}; vectorise it over the batch")
    try:
        with np.errstate(all="ignore"), _time_limit(HOOK_SECONDS if users else None):
            out = getattr(effect, hook)(*handed)
    except EffectError:
        raise
    except _HookTimeout:
        raise EffectError(slow.format(time.perf_counter() - start, ", and was stopped there")) from None
    except Exception as error:  # noqa: BLE001 - a user's code: any exception is reported with its origin
        hint = ("; a hook must not write into the arrays it is handed: return a new array"
                if isinstance(error, ValueError) and "read-only" in str(error) else "")
        raise EffectError(f"effect {name!r}: its hook {hook} raised {type(error).__name__}: {error}"
                          f"{_origin(error)}{hint}") from error
    elapsed = time.perf_counter() - start
    if elapsed > HOOK_SECONDS:
        raise EffectError(slow.format(elapsed, ""))
    signs = SIGNS.get(hook, (None,))
    unbounded: tuple[Limit | None, ...] = (None,) * len(signs)
    limits = LIMITS.get(hook, unbounded) if _outside(effect) else unbounded
    limits = tuple(_admitting(limit, args[1 + i]) if i < HANDED.get(hook, 0) else limit
                   for i, limit in enumerate(limits))
    shape = _batch_shape(args) if shape is None else tuple(shape)
    if len(signs) > 1:
        if not isinstance(out, (tuple, list)) or len(out) != len(signs):
            raise EffectError(f"effect {name!r}: its hook {hook} must return {len(signs)} arrays, "
                              f"returned {type(out).__name__}")
        checked = tuple(_check(name, hook, value, sign, shape, f" (value {i + 1} of {len(signs)})", limit)
                        for i, (value, sign, limit) in enumerate(zip(out, signs, limits)))
        return tuple(_batch(v, shape) for v in checked) if users else checked
    value = _check(name, hook, out, signs[0], shape, "", limits[0])
    return _batch(value, shape) if users else value


def _outside(effect) -> bool:
    """Whether ``effect`` is a user's (its class defined outside twinrig's packages): held to :data:`LIMITS`. The
    diagnosis' own hook-level corrections (:mod:`uq.diagnosis.discrepancy`) scan factors far beyond them."""
    return type(effect).__module__.split(".")[0] not in PACKAGES


PACKAGES = frozenset({"physics", "uq", "surrogates", "studies"})


def _batch(array: np.ndarray, shape: tuple | None) -> np.ndarray:
    """A user's result spread over the batch (a constant, one value for all points) as its own array; an input
    handed back unchanged (a read-only view) is copied, so the solver may write into what it gets."""
    if shape is None or array.shape == shape:
        return array if array.flags.writeable else array.copy()
    return np.array(np.broadcast_to(array, shape))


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
