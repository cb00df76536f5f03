"""Squirrel-cage spring: the constant radial stiffness of the reference, and [Flexible supports, Eq. 5].

The reference baseline uses the paper's finite-element value K_sc = 2.27e7 N/m
(:data:`physics.support.reference.CAGE_STIFFNESS_N_PER_M`). [Flexible supports, Eq. 5], the beam
formula of a cage of n bars (width b, radial thickness h, effective length L),

    K_sc = n E b h (b^2 + k h^2) / (2 L^3),   k = 1 / (1 + 2 b h / L)^3,

is offered for comparison; the paper finds it 44 % stiffer than its FE model (4.06e7 N/m).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from physics.numerics.checks import require_positive
from physics.support.ranges import check_value
from physics.support.reference import CAGE_STIFFNESS_N_PER_M


@dataclass(frozen=True)
class SquirrelCage:
    """Linear, temperature-independent radial spring.

    Attributes
    ----------
    K_sc : float
        Radial stiffness [N/m].
    """

    K_sc: float = CAGE_STIFFNESS_N_PER_M

    def __post_init__(self) -> None:
        check_value("cage.K_sc", self.K_sc)

    @classmethod
    def from_beam_formula(cls, n: int, E: float, b: float, h: float, L: float) -> "SquirrelCage":
        """A cage whose stiffness is [Flexible supports, Eq. 5] (see :func:`beam_formula_stiffness`)."""
        return cls(K_sc=float(beam_formula_stiffness(n, E, b, h, L)))


def beam_formula_stiffness(n: int, E: float, b: float, h: float, L: float) -> np.ndarray:
    """[Flexible supports, Eq. 5]: radial stiffness [N/m] of n bars.

    Bars of width b, thickness h and length L [m], modulus E [Pa].
    """
    for name, value in (("n", n), ("E", E), ("b", b), ("h", h), ("L", L)):
        require_positive(name, value)
    k = 1.0 / (1.0 + 2.0 * b * h / L) ** 3
    return n * E * b * h * (b * b + k * h * h) / (2.0 * L**3)
