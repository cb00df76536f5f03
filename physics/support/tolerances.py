"""How well the user's machine is known: the widths of the diagnosis' nuisance priors.

The diagnosis (:mod:`uq.diagnosis`) calibrates the clearance, cage stiffness, bearing gap and
moving mass about the configuration's values with normal priors of these widths (one standard
deviation); a configuration file sets them in its ``[tolerances]`` table, the reference's are in
``reference.toml``.
"""
from __future__ import annotations

from dataclasses import dataclass

from physics.support.ranges import check_value
from physics.support.reference import REFERENCE

_REFERENCE = REFERENCE["tolerances"]


@dataclass(frozen=True)
class NuisanceTolerances:
    """One standard deviation of each nuisance prior.

    Attributes
    ----------
    clearance_rel : float
        Radial clearance of the damper, relative to its nominal value [-].
    cage_stiffness_rel : float
        Cage stiffness, relative to its nominal value [-].
    bearing_gap_m : float
        Bearing fit clearance, absolute [m] (its nominal value may be 0).
    mass_kg : float
        Moving mass, absolute [kg].
    """

    clearance_rel: float = float(_REFERENCE["clearance_rel"])
    cage_stiffness_rel: float = float(_REFERENCE["cage_stiffness_rel"])
    bearing_gap_m: float = float(_REFERENCE["bearing_gap_m"])
    mass_kg: float = float(_REFERENCE["mass_kg"])

    def __post_init__(self) -> None:
        for name in ("clearance_rel", "cage_stiffness_rel", "bearing_gap_m", "mass_kg"):
            check_value(f"tolerances.{name}", getattr(self, name))


__all__ = ["NuisanceTolerances"]
