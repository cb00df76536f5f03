"""The leave-one-out error field (uq.adaptive_loo) against brute-force conditioning, and what it does to a batch."""
import numpy as np

from uq.adaptive_imse import Kernel, VariancePlan, loo_residuals
from uq.adaptive_loo import error_field, loo_z2

# a well-conditioned 1-D GP (as tests/uq/test_adaptive.py's): unit amplitude, length 0.3, noise 1e-6
KERNEL_1D = Kernel(np.array([1.0]), np.array([[0.3]]), np.array([1e-6]), 2.5)
U_1D = np.linspace(0.0, 1.0, 257)[:, None]
C_1D = np.linspace(0.0, 1.0, 41)[:, None] + 0.01


def test_loo_z2_equals_conditioning_on_the_other_points():
    kernel = Kernel(np.array([1.0, 0.5]), np.array([[0.3, 0.5], [0.4, 0.4]]), np.array([1e-6, 1e-6]), 2.5)
    rng = np.random.default_rng(0)
    Z = rng.random((20, 2))
    T = np.column_stack([np.sin(6 * Z[:, 0]) + Z[:, 1], Z[:, 0] ** 2])
    K = kernel(Z, Z) + kernel.noise[:, None, None] * np.eye(20)
    expected = np.empty((20, 2))
    for j in range(2):
        for i in range(20):  # the GP on the 19 others: residual^2 over its predictive variance (noise included)
            keep = np.arange(20) != i
            A, b = K[j][np.ix_(keep, keep)], K[j][i, keep]
            mu, var = b @ np.linalg.solve(A, T[keep, j]), K[j][i, i] - b @ np.linalg.solve(A, b)
            expected[i, j] = (T[i, j] - mu) ** 2 / var
    # closed form against 40 solves: round-off only (measured 1.2e-11 relative, condition number ~1e6)
    np.testing.assert_allclose(loo_z2(kernel, Z, T), expected, rtol=1e-8)
    # and it is uq.adaptive_imse.loo_residuals' residual squared over the leave-one-out variance 1 / [K^-1]_ii
    inverse_diag = np.stack([np.diag(np.linalg.inv(K[j])) for j in range(2)], axis=1)
    np.testing.assert_allclose(loo_residuals(kernel, Z, T) ** 2 * inverse_diag, expected, rtol=1e-8)


def test_error_field_takes_the_nearest_point_in_the_gp_metric():
    # length scales 0.1 along x, 10 along y: the point (0, 0.9) is nearer to (0, 0) than (0.2, 0) is
    kernel = Kernel(np.array([1.0]), np.array([[0.1, 10.0]]), np.array([1e-6]), 2.5)
    Z = np.array([[0.0, 0.9], [0.2, 0.0]])
    z2 = np.array([[3.0], [7.0]])
    c = error_field(kernel, Z, z2, np.array([[0.0, 0.0], [0.19, 0.5]]))
    assert c.tolist() == [[3.0, 7.0]]  # exact: a copy of the nearest point's value


def test_a_large_loo_error_draws_the_batch_to_its_cell():
    Z = np.linspace(0.05, 0.95, 10)[:, None]  # evenly spaced: the plain IMSE's first point goes to an end
    T = np.sin(4.0 * Z)  # smooth on the length scale 0.3
    T[3] += 0.3  # but the point at 0.35 off it: its leave-one-out error far above the GP's variance
    z2 = loo_z2(KERNEL_1D, Z, T)
    # the outlier shows: its z^2 is the largest (measured 9.9 against a median of 1.9)
    assert np.argmax(z2[:, 0]) == 3 and z2[3, 0] > 3 * np.median(z2)
    plain = VariancePlan(KERNEL_1D, Z, U_1D, C_1D)
    weighted = VariancePlan(KERNEL_1D, Z, U_1D, C_1D, error_field(KERNEL_1D, Z, z2, U_1D))
    first_plain, first_weighted = C_1D[plain.greedy(1)[0][0], 0], C_1D[weighted.greedy(1)[0][0], 0]
    # the plain IMSE: the end of the box (measured 0.985); recalibrated: beside the outlier, between its
    # neighbours 0.25 and 0.45 (measured 0.31)
    assert first_plain > 0.9
    assert 0.25 < first_weighted < 0.45
