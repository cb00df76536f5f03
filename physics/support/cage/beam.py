"""Squirrel-cage radial stiffness by beam theory: [Flexible supports, Eq. 5] generalised and corrected.

[Flexible supports, Eq. 5] is the Euler-Bernoulli stiffness of n bars clamped in one ring and guided in the
other, summed over the bars with cos^2 / sin^2 of their angle. Here each compliance that
the 3-D FE model (:mod:`physics.support.cage.fe`) shows can be switched in: shear deformation,
rotation of the bar ends in the rings, and bending of the ring strips.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from physics.numerics.checks import InputError, require_in_range, require_positive
from physics.support.cage.spring import bar_bending_stiffness

ODONNELL = 16.67 / np.pi  # root rotation theta = ODONNELL M / (E w d^2), O'Donnell (1960)


@dataclass(frozen=True, kw_only=True)
class BeamCorrections:
    """Which compliances of the guided-fixed beam model are switched in beside bending.

    Attributes
    ----------
    shear : bool
        Timoshenko shear deformation of the bars.
    root : bool
        Rotation of the bar ends in the rings (O'Donnell 1960).
    ring : bool
        Bending of the ring strips between the bars and the constrained faces.
    """

    shear: bool = True
    root: bool = True
    ring: bool = True

    def __post_init__(self) -> None:
        for name in ("shear", "root", "ring"):
            value = getattr(self, name)
            if not isinstance(value, (bool, np.bool_)):
                raise InputError(f"{name} = {value!r} must be True or False")


def beam_stiffness(n_bars, bar_width, bar_thickness, bar_length, ring_thickness, ring_length,
                   inner_radius, E, nu, *, corrections: BeamCorrections = BeamCorrections()) -> np.ndarray:
    """Guided-fixed beam model of the cage with shear, root and ring compliances [N/m].

    Each bar is a beam clamped in one ring and guided (translating without rotation) in the
    other. Its compliance along its radial (depth d = h, width w = b) and tangential (d = b,
    w = h) direction is the sum of

    - bending:  L^3 / (12 E I),  I = w d^3 / 12  (:func:`~physics.support.cage.spring.bar_bending_stiffness`;
      alone: [Flexible supports, Eq. 5] with k = 1);
    - shear (Timoshenko):  L / (kappa G b h),  kappa = 10 (1 + nu) / (12 + 11 nu) (Cowper);
    - root rotation at both ends:  L^2 / (2 k_theta),  k_theta = E w d^2 / ODONNELL, the
      rotation of a beam built into an elastic continuation (O'Donnell 1960);
    - ring strips: each ring as a strip of width p (the bar pitch), depth t_r (radial) or p
      (tangential), length L_r, continuing the guided-fixed beam to the constrained faces:
      (2/3) ((L/2 + L_r)^3 - (L/2)^3) / (E' I_ring), E' = E / (1 - nu^2).

    The cage stiffness is sum_i (k_r cos^2 theta_i + k_t sin^2 theta_i) = n (k_r + k_t) / 2.
    The geometry and material arguments broadcast (SI units, as :class:`CageGeometry`);
    ``corrections`` says which compliances beside bending are added (default all).

    Returns
    -------
    ndarray
        Radial stiffness [N/m], the broadcast shape of the inputs.
    """
    n, b, h, L = (np.asarray(v, dtype=float) for v in (n_bars, bar_width, bar_thickness, bar_length))
    tr, Lr, R, E, nu = (np.asarray(v, dtype=float) for v in (ring_thickness, ring_length,
                                                              inner_radius, E, nu))
    for name, value in (("n_bars", n), ("bar_width", b), ("bar_thickness", h), ("bar_length", L),
                        ("ring_thickness", tr), ("ring_length", Lr), ("inner_radius", R), ("E", E)):
        require_positive(name, value)
    require_in_range("nu", nu, 0.0, 0.5, high_open=True)
    shear, root, ring = corrections.shear, corrections.root, corrections.ring
    G = E / (2.0 * (1.0 + nu))
    kappa = 10.0 * (1.0 + nu) / (12.0 + 11.0 * nu)
    pitch = 2.0 * np.pi * (R + 0.5 * tr) / n
    arm = (2.0 / 3.0) * ((0.5 * L + Lr) ** 3 - (0.5 * L) ** 3)
    total = 0.0
    for depth, width, ring_depth, ring_width in ((h, b, tr, pitch), (b, h, pitch, tr)):
        c = 1.0 / bar_bending_stiffness(E, width, depth, L)
        if shear:
            c = c + L / (kappa * G * b * h)
        if root:
            c = c + L**2 * ODONNELL / (2.0 * E * width * depth**2)
        if ring:
            c = c + arm * 12.0 * (1.0 - nu**2) / (E * ring_width * ring_depth**3)
        total = total + 1.0 / c
    return 0.5 * n * total
