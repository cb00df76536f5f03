"""Tests of physics.support.cage.fe: assembly, mesh, beam formulas, FE against closed forms, Richardson."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from skfem import Basis, ElementHex2, ElementVector, MeshHex
from skfem.models.elasticity import lame_parameters, linear_elasticity

from physics.numerics.richardson import richardson
from physics.support.cage import beam_formula_stiffness
from physics.support.cage.beam import beam_stiffness
from physics.support.cage.fe import (
    UNIFORM_FAMILY,
    CageGeometry,
    MeshSpec,
    assemble_elasticity,
    build_mesh,
    fe_stiffness,
    sector_angle,
)

SEED = CageGeometry()
# a slender cage: L/h = 30, L/b = 20 (the switches of the study use the same)
SLENDER = CageGeometry(bar_width=6.0e-3, bar_thickness=4.0e-3, bar_length=120.0e-3)


def test_assembly_equals_skfem_form():
    # the vectorised element matrices must equal skfem's own elasticity form (round-off only)
    mesh = MeshHex.init_tensor(np.linspace(0, 1, 3), np.linspace(0, 2, 3), np.linspace(0, 1, 3))
    mesh = mesh.morphed(lambda p: p[0] + 0.1 * p[1] * p[2], None, None)  # non-affine elements
    A, _ = assemble_elasticity(mesh, np.full(mesh.nelements, 2.0), 0.3)
    lam, mu = lame_parameters(2.0, 0.3)
    B = linear_elasticity(lam, mu).assemble(Basis(mesh, ElementVector(ElementHex2()), intorder=4))
    assert abs(A - B).max() < 1e-12 * abs(B).max()


def test_mesh_volume_matches_geometry():
    # sector volume: rings are annuli, bars annular sectors; the chords of the polygonal mesh
    # lose (dtheta^2 / 12) of the area, below 1e-3 here
    g = SEED
    mesh, regions = build_mesh(g)
    volume = Basis(mesh, ElementHex2(), intorder=2).dx.sum()
    R, h, tr = g.inner_radius, g.bar_thickness, g.ring_thickness
    beta = g.bar_width / (2 * (R + h / 2))
    full = (2 * np.pi * ((R + tr) ** 2 - R**2) / 2 * 2 * g.ring_length
            + g.n_bars * beta * ((R + h) ** 2 - R**2) * g.bar_length)
    assert volume == pytest.approx(full * sector_angle(g.n_bars) / (2 * np.pi), rel=1e-3)
    assert set(regions) == {"fixed_ring", "loaded_ring", "bars", "roots"}


def test_euler_bernoulli_is_seed_eq5_without_k():
    # guided-fixed bending of n bars summed with cos^2/sin^2 is [Flexible supports, Eq. 5] with k = 1; in SI
    # units 2 b h / L is ~1e-3 m so k differs from 1 by that much (the formula is not
    # dimensionally consistent; see the report)
    g = SEED
    eb = g.beam_stiffness(shear=False, root=False, ring=False)
    closed = g.n_bars * g.E * g.bar_width * g.bar_thickness * (g.bar_width**2 + g.bar_thickness**2) / (
        2 * g.bar_length**3)
    assert eb == pytest.approx(closed, rel=1e-12)
    assert float(beam_formula_stiffness(g.n_bars, g.E, g.bar_width, g.bar_thickness, g.bar_length)) == \
        pytest.approx(4.06e7, rel=2e-3)  # the reference geometry chosen for 4.06e7 N/m


def test_shear_correction_closed_form():
    # square bar: both directions alike, K_timo / K_eb = 1 / (1 + E h^2 / (kappa G L^2))
    g = SEED.with_(bar_width=6e-3, bar_thickness=6e-3)
    nu, h, L = g.nu, g.bar_thickness, g.bar_length
    kappa = 10 * (1 + nu) / (12 + 11 * nu)
    ratio = g.beam_stiffness(True, False, False) / g.beam_stiffness(False, False, False)
    assert ratio == pytest.approx(1 / (1 + 2 * (1 + nu) * h**2 / (kappa * L**2)), rel=1e-12)


def test_beam_stiffness_vectorised():
    L = np.array([50e-3, 70e-3, 90e-3])
    K = beam_stiffness(**{**SEED.to_dict(), "bar_length": L})
    assert K.shape == (3,) and np.all(np.diff(K) < 0)
    assert K[1] == pytest.approx(SEED.with_(bar_length=70e-3).beam_stiffness(), rel=1e-12)


@pytest.mark.parametrize("level", [0.5, pytest.param(1.0, marks=pytest.mark.slow)])
def test_rigid_rings_slender_bars_match_timoshenko(level):
    # acceptance: slender bars with rigid rings are guided-fixed Timoshenko beams; 5 % allowed
    # for the FE discretisation and the 3-D (Poisson, sector cross-section) effects
    fe = fe_stiffness(SLENDER, MeshSpec(level=level), rigid=("fixed_ring", "loaded_ring")).stiffness
    assert fe == pytest.approx(SLENDER.beam_stiffness(True, False, False), rel=0.05)


def test_elastic_rings_slender_bars_match_corrected_formula():
    # with elastic rings the root-rotation and ring-strip estimates must bring the formula to
    # within 5 % of the FE for slender bars (they are estimates, not exact)
    fe = fe_stiffness(SLENDER).stiffness
    assert fe == pytest.approx(SLENDER.beam_stiffness(True, True, True), rel=0.05)
    assert fe < SLENDER.beam_stiffness(True, False, False)  # elastic rings only soften


def test_switches_order_at_coarse_mesh():
    # removing compliance can only stiffen: rigid rings >= rigid roots >= elastic
    spec = MeshSpec(level=0.5)
    full = fe_stiffness(SEED, spec).stiffness
    roots = fe_stiffness(SEED, spec, rigid=("roots",)).stiffness
    rings = fe_stiffness(SEED, spec, rigid=("fixed_ring", "loaded_ring")).stiffness
    assert full < roots < rings


def test_odd_bar_count_half_model_is_consistent():
    # n odd uses the half model, n even the quarter: K must be smooth in n (per-bar stiffness
    # nearly constant) -> K(23) between K(22) and K(24) within 1 %
    spec = MeshSpec(level=0.5)
    k22, k23, k24 = (fe_stiffness(SEED.with_(n_bars=n), spec).stiffness for n in (22, 23, 24))
    assert k22 < k23 < k24
    assert k23 == pytest.approx(0.5 * (k22 + k24), rel=0.01)


@pytest.mark.slow
def test_mesh_convergence_default_mesh_error_below_2_percent():
    # acceptance: Richardson estimate from the uniform family, default-mesh error < 2 %
    levels = (1.0, 1.5, 2.0)
    specs = [MeshSpec(level=lv, **UNIFORM_FAMILY) for lv in levels]
    K = [fe_stiffness(SEED, s).stiffness for s in specs]
    est = richardson([s.size(SEED) for s in specs], K)
    default = fe_stiffness(SEED).stiffness
    assert abs(default / est.extrapolated - 1) < 0.02


@settings(max_examples=25, deadline=None)
@given(name=st.sampled_from(["bar_width", "bar_thickness", "bar_length", "ring_thickness",
                             "ring_length", "inner_radius", "E"]),
       value=st.floats(max_value=0.0, allow_nan=False))
def test_geometry_rejects_non_positive(name, value):
    with pytest.raises(ValueError, match=name):
        CageGeometry(**{name: value})


@settings(max_examples=25, deadline=None)
@given(n=st.integers(max_value=2))
def test_geometry_rejects_few_bars(n):
    with pytest.raises(ValueError, match="n_bars"):
        CageGeometry(n_bars=n)


def test_bad_inputs_named():
    with pytest.raises(ValueError, match="window"):
        CageGeometry(n_bars=60, bar_width=12e-3)
    with pytest.raises(ValueError, match="nu"):
        CageGeometry(nu=0.5)
    with pytest.raises(ValueError, match="rigid"):
        fe_stiffness(SEED, MeshSpec(level=0.5), rigid=("shaft",))
    with pytest.raises(ValueError, match="level"):
        MeshSpec(level=0.0)
    with pytest.raises(ValueError, match="bar_length"):
        beam_stiffness(**{**SEED.to_dict(), "bar_length": -1.0})


def test_beam_corrections_are_keyword_only_flags():
    from physics.numerics.checks import InputError
    from physics.support.cage.beam import BeamCorrections

    bending = beam_stiffness(**SEED.to_dict(), corrections=BeamCorrections(shear=False, root=False, ring=False))
    assert bending == pytest.approx(SEED.beam_stiffness(False, False, False), rel=1e-15)
    with pytest.raises(InputError, match="ring"):
        BeamCorrections(ring="yes")
    with pytest.raises(TypeError):
        BeamCorrections(True)
