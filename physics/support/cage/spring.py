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
    def from_beam_formula(cls, n: int, E: float, b: float, h: float, L: float) -> SquirrelCage:
        """A cage whose stiffness is [Flexible supports, Eq. 5] (see :func:`beam_formula_stiffness`)."""
        return cls(K_sc=float(beam_formula_stiffness(n, E, b, h, L)))


def bar_bending_stiffness(E, width, depth, length):
    """Bending stiffness [N/m] of one guided-fixed bar along its depth: 12 E I / L^3 = E w d^3 / L^3.

    A bar clamped in one ring and guided (translating without rotation) in the other; ``width`` w and
    ``depth`` d [m] across and along the load, ``length`` L [m], modulus E [Pa]; broadcasts. The one
    bending term of [Flexible supports, Eq. 5] (:func:`beam_formula_stiffness`) and of the corrected beam
    model (:func:`physics.support.cage.beam.beam_stiffness`).
    """
    return E * width * depth**3 / length**3


def beam_formula_stiffness(n: int, E: float, b: float, h: float, L: float) -> np.ndarray:
    """[Flexible supports, Eq. 5]: radial stiffness [N/m] of n bars.

    Bars of width b, thickness h and length L [m], modulus E [Pa]. Summed over the bars with
    cos^2 / sin^2 of their angle, the radial (depth h) and tangential (depth b) bending stiffnesses
    of :func:`bar_bending_stiffness` give n (k k_r + k_t) / 2, the radial one reduced by the paper's
    k = 1 / (1 + 2 b h / L)^3.
    """
    for name, value in (("n", n), ("E", E), ("b", b), ("h", h), ("L", L)):
        require_positive(name, value)
    k = 1.0 / (1.0 + 2.0 * b * h / L) ** 3
    return 0.5 * n * (k * bar_bending_stiffness(E, b, h, L) + bar_bending_stiffness(E, h, b, L))
