"""Craig-Bampton reduction: statics exact, rigid modes kept, convergence from above, seed case."""
import numpy as np
import pytest
import scipy.linalg as sla
from threadpoolctl import threadpool_limits

from physics.drivetrain.beam import BeamSection, ShaftMesh
from physics.drivetrain.craig_bampton import craig_bampton, node_dofs

MESH = ShaftMesh.uniform(0.5, 40, BeamSection(0.02))
K, M = MESH.matrices()
ENDS = node_dofs(np.array([0, 40]))
TARGETS = np.array([368.345, 1015.358, 1990.514, 3290.442])


def _hz(K, M):
    with threadpool_limits(1, user_api="blas"):  # small dense problems: threads only contend
        return np.sqrt(np.abs(sla.eigh(K, M, eigvals_only=True))) / (2 * np.pi)


def _bending(f):
    """Frequencies nearest to each target (each bending frequency is a y/z pair)."""
    return np.array([f[np.argmin(np.abs(f - t))] for t in TARGETS])


def test_verification_case_eight_modes_within_1e_3():
    # one bending plane (uy, rz) of the 3-D mesh, both end nodes as the interface, 8 modes
    plane = np.sort(np.r_[6 * np.arange(41) + 1, 6 * np.arange(41) + 5])
    Kp, Mp = K[np.ix_(plane, plane)], M[np.ix_(plane, plane)]
    red = craig_bampton(Kp, Mp, np.array([0, 1, 80, 81]), 8)
    f = np.sort(_hz(red.K, red.M))
    assert np.all(f[:2] < 1.0)  # the two planar rigid-body modes are kept
    np.testing.assert_allclose(f[2:6], TARGETS, rtol=1e-3)  # docs/drivetrain-model.md: 1e-3 with 8 modes
    assert np.all(f[2:6] > TARGETS * (1 - 2e-6))  # from above (targets printed to 1e-6 relative)


def test_verification_case_in_3d():
    # the 3-D shaft needs 8 modes per bending plane plus the torsion and axial ones among them
    red = craig_bampton(K, M, ENDS, 20)
    f = _hz(red.K, red.M)
    assert np.sum(f < 1.0) == 6  # the six rigid-body modes are kept
    np.testing.assert_allclose(_bending(f), TARGETS, rtol=1e-3)


def test_frequencies_converge_from_above():
    full = np.sort(_hz(K, M))[6:12]
    previous = None
    for n in (0, 2, 4, 8, 16, 24):
        f = np.sort(_hz(*(lambda r: (r.K, r.M))(craig_bampton(K, M, ENDS, n))))[6:12]
        assert np.all(f >= full * (1 - 1e-9))  # Rayleigh-Ritz upper bound
        if previous is not None:
            assert np.all(f <= previous * (1 + 1e-9))  # nested bases: monotone
        previous = f
    np.testing.assert_allclose(previous, full, rtol=2e-4)


def test_statics_exact_for_interface_loads():
    # clamp node 0, load node 40 and the mid node as interface: Guyan reproduces the full solution
    boundary = node_dofs(np.array([0, 20, 40]))
    red = craig_bampton(K, M, boundary, 0)
    F = np.zeros(MESH.n_dof)
    F[node_dofs(np.array([40]))] = [10.0, 50.0, -20.0, 1.0, 2.0, -3.0]
    F[node_dofs(np.array([20]))[1]] = 30.0
    free = np.arange(6, MESH.n_dof)
    u = np.zeros(MESH.n_dof)
    u[free] = np.linalg.solve(K[np.ix_(free, free)], F[free])
    Fr = red.T.T @ F
    q = np.zeros(red.K.shape[0])
    q[6:] = np.linalg.solve(red.K[6:, 6:], Fr[6:])
    np.testing.assert_allclose(red.expand(q), u, rtol=1e-9, atol=1e-12 * np.abs(u).max())


def test_guyan_rigid_body_mass_exact():
    red = craig_bampton(K, M, ENDS, 0)
    rigid = np.zeros(red.K.shape[0])
    rigid[[1, 7]] = 1.0  # uy of both ends: a rigid translation
    assert rigid @ red.M @ rigid == pytest.approx(MESH.sections[0].rho * MESH.sections[0].A * 0.5, rel=1e-12)
    assert np.abs(red.K @ rigid).max() < 1e-12 * np.abs(red.K).max()  # round-off only


def test_bad_inputs():
    with pytest.raises(ValueError, match="n_modes"):
        craig_bampton(K, M, ENDS, 10_000)
    with pytest.raises(ValueError, match="boundary"):
        craig_bampton(K, M, np.array([0, 0]), 2)
    with pytest.raises(ValueError, match="singular"):
        craig_bampton(K, M, np.array([1]), 2)  # one DOF does not fix a free shaft
