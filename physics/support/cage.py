"""Squirrel-cage spring: the constant radial stiffness of the reference, and seed Eq. 5.

The reference baseline uses the seed's finite-element value K_sc = 2.27e7 N/m. Seed Eq. 5,
the beam formula of a cage of n bars (width b, radial thickness h, effective length L),

    K_sc = n E b h (b^2 + k h^2) / (2 L^3),   k = 1 / (1 + 2 b h / L)^3,

is offered for comparison; the seed finds it 44 % stiffer than its FE model (4.06e7 N/m).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from physics.numerics.checks import require_positive

REFERENCE_CAGE_STIFFNESS = 2.27e7


@dataclass(frozen=True)
class SquirrelCage:
    """Linear, temperature-independent radial spring.

    Attributes
    ----------
    K_sc : float
        Radial stiffness [N/m].
    """

    K_sc: float = REFERENCE_CAGE_STIFFNESS

    def __post_init__(self) -> None:
        require_positive("K_sc", self.K_sc, "N/m")

    @classmethod
    def from_beam_formula(cls, n: int, E: float, b: float, h: float, L: float) -> "SquirrelCage":
        """A cage whose stiffness is seed Eq. 5 (see :func:`beam_formula_stiffness`)."""
        return cls(K_sc=float(beam_formula_stiffness(n, E, b, h, L)))


def beam_formula_stiffness(n: int, E: float, b: float, h: float, L: float) -> np.ndarray:
    """Seed Eq. 5: radial stiffness [N/m] of n bars of width b, thickness h, length L [m], modulus E [Pa]."""
    for name, value in (("n", n), ("E", E), ("b", b), ("h", h), ("L", L)):
        require_positive(name, value)
    k = 1.0 / (1.0 + 2.0 * b * h / L) ** 3
    return n * E * b * h * (b * b + k * h * h) / (2.0 * L**3)
