"""Beam elements against analytic beams (Euler-Bernoulli and Timoshenko)."""
import numpy as np
import pytest
import scipy.linalg as sla

from physics.drivetrain.beam import BeamSection, ShaftMesh, element_matrices

STEEL = BeamSection(0.02)
BETA_L_FREE = np.array([4.73004, 7.85320, 10.99561, 14.13717])


def _eig_Hz(K, M):
    w2 = sla.eigh(K, M, eigvals_only=True)
    return np.sqrt(np.abs(w2)) / (2 * np.pi)


def test_free_free_bending_matches_reference_and_analytic():
    mesh = ShaftMesh.uniform(0.5, 40, STEEL)
    K, M = mesh.matrices()
    f = _eig_Hz(K, M)
    assert np.sum(f < 1e-3 * f.max() ** 0.5) == 6  # six rigid-body modes of a free 3-D beam
    # the full FE numbers of docs/drivetrain-model.md, each bending frequency appears twice (y and z)
    for target in (368.345, 1015.358, 1990.514, 3290.442):
        close = np.abs(f / target - 1) < 2e-6  # same element, same mesh: agreement to print precision
        assert close.sum() == 2
    analytic = BETA_L_FREE**2 / (2 * np.pi * 0.5**2) * np.sqrt(STEEL.E * STEEL.I / (STEEL.rho * STEEL.A))
    # 40 cubic elements: discretisation error well below 0.1 % for the first four
    np.testing.assert_allclose(np.array([368.345, 1015.358, 1990.514, 3290.442]), analytic, rtol=1e-3)


def test_axial_and_torsion_fixed_free_rods():
    L = 0.5
    mesh = ShaftMesh.uniform(L, 40, STEEL)
    K, M = mesh.matrices()
    keep = np.arange(6, mesh.n_dof)  # clamp node 0
    f = _eig_Hz(K[np.ix_(keep, keep)], M[np.ix_(keep, keep)])
    f_axial = np.sqrt(STEEL.E / STEEL.rho) / (4 * L)
    f_torsion = np.sqrt(STEEL.G / STEEL.rho) / (4 * L)
    for target in (f_axial, f_torsion):
        assert np.min(np.abs(f / target - 1)) < 1e-4  # linear elements, 40 of them: O(1e-4) error


def test_cantilever_tip_deflection_exact():
    L, P = 0.3, 100.0
    mesh = ShaftMesh.uniform(L, 4, STEEL)
    K, _ = mesh.matrices()
    keep = np.arange(6, mesh.n_dof)
    F = np.zeros(mesh.n_dof)
    F[-6 + 1] = P  # uy at the tip
    u = np.zeros(mesh.n_dof)
    u[keep] = np.linalg.solve(K[np.ix_(keep, keep)], F[keep])
    # cubic Hermite elements are nodally exact for point loads
    assert u[-6 + 1] == pytest.approx(P * L**3 / (3 * STEEL.E * STEEL.I), rel=1e-10)
    assert u[-1] == pytest.approx(P * L**2 / (2 * STEEL.E * STEEL.I), rel=1e-10)  # rz = dv/dx


def test_timoshenko_adds_shear_deflection_and_lowers_frequencies():
    L, P = 0.05, 100.0  # a stubby shaft: shear matters
    sec = BeamSection(0.03)
    mesh = ShaftMesh.uniform(L, 2, sec, timoshenko=True)
    K, _M = mesh.matrices()
    keep = np.arange(6, mesh.n_dof)
    F = np.zeros(mesh.n_dof)
    F[-6 + 2] = P  # uz at the tip
    u = np.linalg.solve(K[np.ix_(keep, keep)], F[keep])
    exact = P * L**3 / (3 * sec.E * sec.I) + P * L / (sec.kappa * sec.G * sec.A)
    assert u[-6 + 2] == pytest.approx(exact, rel=1e-10)  # the Timoshenko element is nodally exact too
    eb = ShaftMesh.uniform(L, 20, sec).matrices()
    tim = ShaftMesh.uniform(L, 20, sec, timoshenko=True).matrices()
    assert _eig_Hz(*tim)[8] < _eig_Hz(*eb)[8]


def test_element_matrices_symmetric_and_rigid_motion_free():
    K, M = element_matrices(np.array([0.1, 0.2]), STEEL, timoshenko=True)
    np.testing.assert_allclose(K, np.swapaxes(K, 1, 2), atol=1e-6)
    np.testing.assert_allclose(M, np.swapaxes(M, 1, 2), atol=1e-16)
    # rigid rotation about z through node 1: uy = x rz
    r = np.zeros(12)
    r[5] = r[11] = 1.0
    r[7] = 0.1
    assert np.abs(K[0] @ r).max() < 1e-6 * np.abs(K[0]).max()
    # total mass
    t = np.zeros(12)
    t[[1, 7]] = 1.0
    assert t @ M[0] @ t == pytest.approx(STEEL.rho * STEEL.A * 0.1, rel=1e-12)


@pytest.mark.parametrize("bad", [dict(d=-0.01), dict(d=0.02, d_inner=0.03), dict(d=0.02, E=-1.0)])
def test_bad_section_rejected(bad):
    with pytest.raises(ValueError):
        BeamSection(**bad)


def test_bad_lengths_rejected():
    with pytest.raises(ValueError, match="L"):
        element_matrices(np.array([0.1, -0.1]), STEEL)
