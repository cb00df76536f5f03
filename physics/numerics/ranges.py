"""Physical ranges of a model's parameters, written once and read by the constructors, the
configuration loaders and the command line alike.

A :class:`PhysicalRange` says what a parameter is, its unit and the range a real machine of the
kind has. :func:`check` refuses a value outside it with one line naming the parameter, the value,
the range and, where a value looks like a unit slip (a length given in millimetres where metres
are meant), what it would be in the intended unit:

    sfd.c = 0.25 m (radial clearance) is outside (1e-05, 0.005] m; a unit slip? 0.25 m is a 250 mm
    radial clearance; 0.25 mm in m is 0.00025

Each model keeps its table of ranges beside its reference configuration.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from physics.numerics.checks import InputError

# units a value of each kind is often given in by mistake, with the factor to the intended SI unit
_SLIPS = {
    "m": (("mm", 1e-3), ("um", 1e-6)),
    "kg": (("g", 1e-3),),
    "N/m": (("N/mm", 1e3), ("kN/mm", 1e6)),
    "N s/m": (("kN s/m", 1e3),),
    "Pa": (("MPa", 1e6), ("GPa", 1e9)),
    "m^3/s": (("L/min", 1e-3 / 60.0),),
    "cSt": (),
    "degC": (),
}


@dataclass(frozen=True)
class PhysicalRange:
    """The valid range of one parameter.

    Attributes
    ----------
    name : str
        Dotted name as in the configuration file (``"sfd.c"``).
    meaning : str
        What it is, in a few words (``"radial clearance"``).
    unit : str
        Its unit (``"m"``, ``"N/m"``, ``"-"``).
    low, high : float
        The range a real machine of the kind has (inclusive; ``low_open`` excludes ``low``).
    low_open : bool
        True where ``low`` itself is invalid (a stiffness of 0).
    """

    name: str
    meaning: str
    unit: str
    low: float
    high: float
    low_open: bool = False

    def contains(self, value: ArrayLike) -> np.ndarray:
        """Elementwise: is ``value`` finite and inside the range?"""
        value = np.asarray(value, dtype=float)
        above_low = value > self.low if self.low_open else value >= self.low
        return np.isfinite(value) & above_low & (value <= self.high)

    def describe(self) -> str:
        """``[low, high] unit``, as messages and templates print it."""
        left = "(" if self.low_open else "["
        unit = "" if self.unit in ("", "-") else f" {self.unit}"
        return f"{left}{self.low:g}, {self.high:g}]{unit}"

    def unit_slip(self, value: float) -> str:
        """A hint when ``value`` reads as a valid one given in another unit, else ``""``."""
        for wrong_unit, factor in _SLIPS.get(self.unit, ()):
            if bool(self.contains(value * factor)):
                shown = _si_text(value, self.unit)
                said = f"{value:g} {self.unit} is {shown} {self.meaning}; " if shown else ""
                return (f"; a unit slip? {said}{value:g} {wrong_unit} in {self.unit} is "
                        f"{value * factor:.6g}")
        return ""


def _si_text(value: float, unit: str) -> str:
    """A length or mass in the unit a person would say it in (0.25 m -> 'a 250 mm'), else ``""``."""
    if unit == "m" and abs(value) < 10:
        return f"a {value * 1e3:g} mm"
    if unit == "kg" and abs(value) >= 1e3:
        return f"a {value / 1e3:g} t"
    return ""


def check(rng: PhysicalRange, value: ArrayLike, *, where: str = "") -> np.ndarray:
    """Return ``value`` as floats, or raise :class:`InputError` naming the parameter, range and fix.

    Parameters
    ----------
    rng : PhysicalRange
    value : float or array
    where : str
        Prefix of the message, e.g. the configuration file's name (``"my.toml: "``).
    """
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{where}{rng.name} = {value!r} is not a number; give the {rng.meaning} in "
                         f"{rng.unit}, {rng.describe()}") from None
    ok = rng.contains(array)
    if not ok.all():
        bad = float(array.ravel()[int(np.argmin(ok.ravel()))])
        if not np.isfinite(bad):
            raise InputError(f"{where}{rng.name} = {bad!r} is not finite; give the {rng.meaning} in "
                             f"{rng.unit}, {rng.describe()}")
        raise InputError(f"{where}{rng.name} = {bad:g} {rng.unit} ({rng.meaning}) is outside "
                         f"{rng.describe()}{rng.unit_slip(bad)}")
    return array


__all__ = ["PhysicalRange", "check"]
