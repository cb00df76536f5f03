"""Tests of physics.support.cage.spring: the constant cage spring and [Flexible supports, Eq. 5]."""
import numpy as np
import pytest

from physics.numerics.checks import InputError
from physics.support.cage import SquirrelCage, bar_bending_stiffness, beam_formula_stiffness
from physics.support.cage.beam import BeamCorrections, beam_stiffness
from physics.support.reference import CAGE_STIFFNESS_N_PER_M

# the reference geometry of physics.support.cage.fe.CageGeometry: 24 steel bars of 8 x 6 x 65.68 mm
N, E, B, H, L = 24, 2.0e11, 8.0e-3, 6.0e-3, 65.68e-3


def test_eq5_closed_form():
    k = 1.0 / (1.0 + 2.0 * B * H / L) ** 3
    closed = N * E * B * H * (B * B + k * H * H) / (2.0 * L**3)
    assert float(beam_formula_stiffness(N, E, B, H, L)) == pytest.approx(closed, rel=1e-14)
    assert float(beam_formula_stiffness(N, E, B, H, L)) == pytest.approx(4.06e7, rel=2e-3)


def test_beam_model_bending_alone_is_eq5_with_k_one():
    # the beam model's bending term and Eq. 5 share bar_bending_stiffness: n (k_r + k_t) / 2
    bending = beam_stiffness(N, B, H, L, 10e-3, 12e-3, 0.1, E, 0.3,
                             corrections=BeamCorrections(shear=False, root=False, ring=False))
    both = 0.5 * N * (bar_bending_stiffness(E, B, H, L) + bar_bending_stiffness(E, H, B, L))
    assert float(bending) == pytest.approx(both, rel=1e-14)
    assert bar_bending_stiffness(E, B, H, L) == pytest.approx(12.0 * E * (B * H**3 / 12.0) / L**3, rel=1e-14)


def test_squirrel_cage_default_and_beam_formula():
    assert SquirrelCage().K_sc == CAGE_STIFFNESS_N_PER_M
    assert SquirrelCage.from_beam_formula(N, E, B, H, L).K_sc == pytest.approx(
        float(beam_formula_stiffness(N, E, B, H, L)), rel=0.0)
    with pytest.raises(InputError, match=r"cage.K_sc"):
        SquirrelCage(K_sc=1.0)
    with pytest.raises(ValueError, match="h"):
        beam_formula_stiffness(N, E, B, -1.0, L)
    assert np.shape(beam_formula_stiffness(N, E, np.array([B, B]), H, L)) == (2,)
