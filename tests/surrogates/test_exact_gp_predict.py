"""surrogates.exact_gp.Posterior.predict: the cross-covariance, the mean and the std against plain references.

Two fixtures: a synthetic, well-conditioned GP (n = 200, cond K ~ 3e4) and the GP fitted on 300 Sobol
points of the support model (cond K ~ 1e10, s^2 ~ 300: the regime of the n = 1000 benchmark).

Tolerances are stated against the size of what float64 sums, not the size of the result: the mean is
sum_i k_i alpha_i with |alpha_i| up to ~1e4 (the terms cancel to a result of order 1), the variance is
s^2 + sigma^2 - k^T K^-1 k, which cancels to 1e-9..1e-5 of the prior. Two correct implementations that
round differently (here torch.cholesky_solve against one triangular solve) then differ by about
n eps of those sizes, and by far more relative to the result (measured on the support fixture: 4e-7
relative on a mean near 0, 5e-8 relative on the smallest std), so "1e-12 relative" is asserted as
1e-14 of sum_i |k_i alpha_i| for the mean and 1e-13 of the prior variance for the variance.
"""
import math

import numpy as np
import pytest
import torch

from surrogates import GPSurrogate, exact_gp
from tests.support_data import SPACE, support_data

EPS = np.finfo(float).eps


def matern_reference(r: np.ndarray, nu: float) -> np.ndarray:
    """rho(r) in numpy, R&W (2006) eq. 4.17 and the half-integer form of eq. 4.16."""
    if math.isinf(nu):
        return np.exp(-r**2 / 2)
    a = math.sqrt(2 * nu) * r
    poly = {0.5: 1.0, 1.5: 1 + a, 2.5: 1 + a + a**2 / 3, 3.5: 1 + a + 2 * a**2 / 5 + a**3 / 15}[nu]
    return poly * np.exp(-a)


@pytest.fixture(scope="module")
def synthetic():
    rng = np.random.default_rng(0)
    Z = rng.uniform(size=(200, 6))
    T = np.column_stack([np.sin(Z @ np.arange(1.0, 7.0)), np.cos(3 * Z[:, 0]) * Z[:, 1]])
    theta = np.log([[1.0, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1e-6], [2.0, 1.0, 0.8, 0.6, 0.5, 0.4, 0.3, 1e-5]])
    return Z, (T - T.mean(0)) / T.std(0), theta


@pytest.fixture(scope="module")
def support_posterior():
    X, y = support_data(300, "sobol", 0)
    return GPSurrogate().fit(X, y, space=SPACE).posterior_  # Matern 7/2, the default


def test_cross_covariance_equals_the_difference_based_formula(synthetic):
    Z, T, theta = synthetic
    rng = np.random.default_rng(1)
    delta = 1e-6
    near = Z[:3].copy()
    near[:, 0] += delta  # 1e-6 from a training point along x_0
    Zs = np.vstack([rng.uniform(size=(40, 6)), Z[3:6], near])  # random, equal to training points, next to them
    for nu in exact_gp.NUS + (math.inf,):
        post = exact_gp.Posterior(Z, T, theta, nu)
        ell = post.ell.numpy()
        r = np.sqrt((((Zs[None, :, None, :] - Z[None, None, :, :]) / ell[:, None, None, :]) ** 2).sum(-1))
        expected = post.amplitude.numpy()[:, None, None] * matern_reference(r, nu)
        got = post.cross_numpy(Zs)
        # k <= s^2 <= 2: a few ulps of the six-term sum and the exponential, 1e-13 allows ~200 of them
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-13)
        # at a training point r = 0 exactly (differences, not |a|^2 + |b|^2 - 2 a.b), so k = s^2 to the last bit
        for j in range(3):
            np.testing.assert_array_equal(got[:, 40 + j, 3 + j], post.amplitude.numpy())
    # next to the data the distance keeps its relative accuracy (the expansion would give ~1e-8 absolute here)
    scaled = torch.as_tensor(near).unsqueeze(0) / post.ell.unsqueeze(1)
    r = exact_gp.distance(scaled, post.scaled_train).numpy()
    # scaling by 1 / ell before the difference rounds x to eps |x| ~ 1e-16: 1e-10 of a 1e-6 difference
    np.testing.assert_allclose(r[:, [0, 1, 2], [0, 1, 2]], (near[:, 0] - Z[:3, 0]) / ell[:, [0]], rtol=1e-9)


def reference_moments(post, Zs: np.ndarray):
    """(mean, var, sum_i |k_i alpha_i|), each (m, k), from a fresh Cholesky factor and torch.cholesky_solve."""
    with torch.no_grad():
        targets = (post.L @ post.L.transpose(1, 2) @ post.alpha.unsqueeze(-1))  # K alpha = t, (k, n, 1)
        L = torch.linalg.cholesky(exact_gp.covariance(post.Z, post.theta, post.nu))
        alpha = torch.cholesky_solve(targets, L).squeeze(-1)
        Ks = post.cross(torch.as_tensor(Zs))  # (k, m, n), checked against numpy above
        mean = torch.einsum("kmn,kn->mk", Ks, alpha)
        quad = (Ks.transpose(1, 2) * torch.cholesky_solve(Ks.transpose(1, 2), L)).sum(1)  # k^T K^-1 k, (k, m)
        var = (post.amplitude + post.noise)[:, None] - quad
        return mean.numpy(), var.T.numpy(), torch.einsum("kmn,kn->mk", Ks.abs(), alpha.abs()).numpy()


@pytest.mark.parametrize("case", ["synthetic", "support"])
def test_predict_matches_a_cholesky_solve_reference(case, synthetic, support_posterior):
    post = exact_gp.Posterior(*synthetic, 3.5) if case == "synthetic" else support_posterior
    rng = np.random.default_rng(2)
    Zs = np.vstack([rng.uniform(size=(2 * 512 + 37, 6)), post.Z.numpy()[:5] + 1e-4])
    mean, std = post.predict(Zs)
    ref_mean, ref_var, scale = reference_moments(post, Zs)
    prior = (post.amplitude + post.noise).numpy()
    # measured max |dmean| / sum|k alpha| = 2.4e-16 (synthetic), 6.1e-16 (support): rounding of the sums
    assert np.all(np.abs(mean - ref_mean) <= 1e-14 * scale)
    # measured max |dvar| / prior = 1.7e-15, 7.4e-15 (n eps = 2-3e-14 bounds the cancelling sum)
    assert np.all(np.abs(std**2 - ref_var) <= 1e-13 * prior)
    assert np.all(ref_var > 0) and np.all(std > 0)  # no std was clamped at 0: the comparison means something


def test_predict_is_the_same_on_one_and_two_threads(synthetic):
    post = exact_gp.Posterior(*synthetic, 3.5)
    Zs = np.random.default_rng(3).uniform(size=(3 * 512 + 5, 6))  # four blocks of 512 (n = 200), the last short
    with exact_gp.torch_threads(1):
        mean_1, std_1 = post.predict(Zs)
        mean_only, none = post.predict(Zs, return_std=False)
    with exact_gp.torch_threads(2):
        mean_2, std_2 = post.predict(Zs)
    # each block runs the same one-thread arithmetic whichever worker takes it: equal to the last bit
    np.testing.assert_array_equal(mean_2, mean_1)
    np.testing.assert_array_equal(std_2, std_1)
    np.testing.assert_array_equal(mean_only, mean_1)
    assert none is None and mean_1.shape == std_1.shape == (len(Zs), 2)
    with exact_gp.torch_threads(2):
        post.predict(Zs)
        assert torch.get_num_threads() == 2  # predict's one-thread workers leave the caller's count alone
