"""Damping ratios of the default modal(): the fast exact block against the full state-space solve;
the inputs of modal() (scalar -> 1-D, 2-D and text refused, a guard on huge batches)."""
import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

from physics.drivetrain import DrivetrainModel
from physics.drivetrain.damping import block_eigenvalues, damping_ratios, exact_block_size
from physics.drivetrain.modal import MAX_RESULT_BYTES, undamped_modes

MODEL = DrivetrainModel.reference()
TORQUES = np.array([2.0, 12.0, 40.0, 100.0])


@pytest.fixture(scope="module")
def modes():
    asm = MODEL.assemble(TORQUES)
    lam, phi = undamped_modes(asm.K, asm.M)
    return lam, phi, asm.C


def test_single_oscillator_matches_closed_form():
    k, m, c = 4.0e6, 2.0, 80.0
    lam, phi = undamped_modes(np.array([[[k]]]), np.array([[m]]))
    for method in ("fast", "state-space", "projection"):
        zeta = damping_ratios(lam, phi, np.array([[[c]]]), method)
        assert zeta[0, 0] == pytest.approx(c / (2 * np.sqrt(k * m)), rel=1e-12)  # zeta = c / (2 sqrt(k m))


def test_two_dof_nonproportional_fast_equals_state_space():
    """Two modes coupled by a damper on one DOF only: the block holds both, so exact (round-off)."""
    K = np.array([[[2.0e6, -1.0e6], [-1.0e6, 1.5e6]]])
    M = np.diag([1.0, 2.0])
    C = np.array([[[300.0, 0.0], [0.0, 0.0]]])
    lam, phi = undamped_modes(K, M)
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-np.linalg.solve(M, K[0]), -np.linalg.solve(M, C[0])]])
    s = np.linalg.eigvals(A)
    s = s[s.imag > 0][np.argsort(np.abs(s[s.imag > 0]))]
    np.testing.assert_allclose(damping_ratios(lam, phi, C, "fast")[0], -s.real / np.abs(s), rtol=1e-10)


def test_fast_within_1e3_of_state_space_for_modes_under_20_percent(modes):
    lam, phi, C = modes
    Cm = np.swapaxes(phi, 1, 2) @ C @ phi
    b = exact_block_size(np.sqrt(lam) / (2 * np.pi))
    f_b = np.sqrt(lam[:, b - 1]).max() / (2 * np.pi)
    assert 15e3 <= f_b <= 30e3 and b >= 30  # the block ends at the 18 -> 20 kHz gap here (38 modes)
    exact = block_eigenvalues(lam, Cm, lam.shape[1])[:, :b]  # all modes in one state matrix
    fast = block_eigenvalues(lam, Cm, b)

    def zeta(s):  # the damping ratio of an eigenvalue
        return -s.real / np.abs(s)

    light = zeta(exact) < 0.2
    # the same eigenvalues on the same modes, but for a damping-mixed pair (2.52 / 2.59 kHz at 40 N m,
    # eigenvectors ~50/50 over both shapes) whose assignment flips: at most one pair per load point
    assert np.sum(np.abs(zeta(fast) - zeta(exact)) > 1e-3) <= 2 * len(TORQUES)
    for t in range(len(TORQUES)):  # as sets: every exact eigenvalue has its fast one
        rows, cols = linear_sum_assignment(np.abs(exact[t][:, None] - fast[t][None, :]))
        # acceptance: 1e-3 absolute below 20 % damping (measured 9e-5 with the first-order Schur correction)
        assert np.abs(zeta(fast[t, cols]) - zeta(exact[t, rows]))[light[t, rows]].max() < 1e-3
    # the projection alone is far off: the damping is not proportional (0.01-0.07 absolute)
    projection = damping_ratios(lam, phi, C, "projection")[:, :b]
    assert np.abs(projection - damping_ratios(lam, phi, C, "state-space")[:, :b]).max() > 0.01


def test_default_modal_uses_the_fast_exact_damping(modes):
    lam, phi, C = modes
    res = MODEL.modal(TORQUES)
    np.testing.assert_array_equal(res.damping_ratio, damping_ratios(lam, phi, C, "fast"))
    with pytest.raises(ValueError, match="damping method"):
        MODEL.modal(TORQUES, damped="exact")


def test_scalar_torque_gives_1d_arrays():
    one = MODEL.modal(5.0)
    batch = MODEL.modal(np.array([5.0]))
    assert one.frequency_Hz.shape == (MODEL.n_dof,) and one.shapes.shape == (MODEL.n_dof, MODEL.n_dof)
    assert one.torque_Nm.shape == () and batch.frequency_Hz.shape == (1, MODEL.n_dof)
    np.testing.assert_array_equal(one.frequency_Hz, batch.frequency_Hz[0])  # the same computation
    assert len(one.to_frame()) == MODEL.n_dof


@pytest.mark.parametrize("bad, error, needle", [
    (np.full((2, 3), 10.0), ValueError, "shape \\(2, 3\\)"),
    ("20", TypeError, "not text"),
    (np.array(["20"]), TypeError, "not text"),
])
def test_bad_torque_input_refused(bad, error, needle):
    with pytest.raises(error, match=needle):
        MODEL.modal(bad)


def test_huge_batch_refused_before_any_work():
    n = MAX_RESULT_BYTES // (MODEL.n_dof**2 * 8) + 1  # the guard counts the shapes' bytes first
    with pytest.raises(ValueError, match="split torque_Nm"):
        MODEL.modal(np.full(200_000, 10.0))
    assert n < 200_000  # 200 000 torques hold 13.7 GiB of shapes: refused
