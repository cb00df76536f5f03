"""surrogates.gp_predict: the product-form correlation and the predict built on it, against the
difference-based arithmetic (``Posterior.cross`` and one triangular solve of all points).

The fixture is the GP of 300 Sobol points of the support model (Matern 7/2, cond K ~ 1e10). There the
mean sum_i k_i alpha_i cancels from terms up to ~1e4 to a result of order 1 and the variance
s^2 + sigma^2 - k^T K^-1 k cancels to 1e-9..1e-5 of the prior, so two correct orders of the same
sums differ by a few eps of the summed sizes, and by far more relative to the result: the
tolerances are stated on those sizes (the measured values are in the comments), and the relative
errors of the std follow from them.
"""
import math

import numpy as np
import pytest
import torch

from surrogates import GPSurrogate, exact_gp, gp_predict
from tests.support_data import SPACE, support_data


@pytest.fixture(scope="module")
def support_posterior():
    X, y = support_data(300, "sobol", 0)
    return GPSurrogate().fit(X, y, space=SPACE).posterior_


def difference_moments(post, Zs: np.ndarray):
    """(mean, var, sum_i |k_i alpha_i|), each (m, k): distances from differences, one triangular solve."""
    with torch.no_grad():
        Ks = post.cross(torch.as_tensor(Zs))  # (k, m, n)
        mean = torch.einsum("kmn,kn->mk", Ks, post.alpha)
        V = torch.linalg.solve_triangular(post.L, Ks.transpose(1, 2), upper=False)
        var = (post.amplitude + post.noise)[:, None] - (V * V).sum(1)
        scale = torch.einsum("kmn,kn->mk", Ks.abs(), post.alpha.abs())
    return mean.numpy(), np.maximum(var.T.numpy(), post.noise.numpy()), scale.numpy()


@pytest.mark.parametrize("nu", exact_gp.NUS + (math.inf,))
def test_product_form_correlation_equals_the_difference_form(nu):
    rng = np.random.default_rng(0)
    Z = torch.as_tensor(rng.uniform(size=(300, 6)))
    near = Z[5:10] + 1e-6
    Zs = torch.cat([torch.as_tensor(rng.uniform(size=(200, 6))), Z[:5], near])
    ell = torch.as_tensor([0.5, 0.7, 1.0, 2.0, 3.0, 5.0], dtype=torch.float64)
    expected = exact_gp.correlation(exact_gp.distance(Zs / ell, Z / ell), nu)
    cross = gp_predict.CrossCorrelation(Z, ell, nu)
    assert cross.product_form == (nu != 0.5)  # exp(-r) has slope 1 at r = 0: differences
    got = cross(Zs)
    # rho <= 1: a few ulps of the exponential, the polynomial and r^2 (measured <= 5.6e-16)
    np.testing.assert_allclose(got.numpy(), expected.numpy(), rtol=0, atol=4e-15)
    # at a training point rho = 1 to an ulp: r^2 cancels to ~eps |a|^2, and rho is flat there
    np.testing.assert_allclose(got[200:205, :5].diagonal().numpy(), 1.0, rtol=0, atol=4e-16)


def test_short_length_scales_keep_the_differences():
    Z = torch.as_tensor(np.random.default_rng(1).uniform(size=(50, 6)))
    short = gp_predict.CrossCorrelation(Z, torch.full((6,), 0.2, dtype=torch.float64), 3.5)
    # |a|^2 up to 6 / 4 * 7 log2(e)^2 / 0.2^2 ~ 550 > PRODUCT_FORM_MAX: r^2 would lose ~1e-13
    assert not short.product_form
    expected = exact_gp.correlation(exact_gp.distance(Z / 0.2, Z / 0.2), 3.5)
    np.testing.assert_allclose(short(Z).numpy(), expected.numpy(), rtol=0, atol=4e-15)


def test_predict_against_the_difference_arithmetic(support_posterior):
    post = support_posterior
    rng = np.random.default_rng(5)
    Z = post.Z.numpy()
    points = {"random": rng.uniform(size=(20000, 6))}
    for step in (1e-2, 1e-3, 1e-5):  # near the data, where the variance cancels most
        points[f"near {step:g}"] = np.clip(Z[:200] + step * rng.standard_normal((200, 6)), 0.0, 1.0)
    prior = (post.amplitude + post.noise).numpy()
    for name, Zs in points.items():
        mean, std = post.predict(Zs)
        ref_mean, ref_var, scale = difference_moments(post, Zs)
        # measured max |dmean| / sum|k alpha| 2.5e-16 (n eps = 3e-14 bounds the sum's rounding)
        assert np.all(np.abs(mean - ref_mean) <= 1e-14 * scale), name
        # measured max |dvar| / prior 1.4e-14 (n eps = 3e-14 of the prior bounds the cancelling sum)
        assert np.all(np.abs(std**2 - ref_var) <= 1e-13 * prior), name
        rel_std = np.abs(std / np.sqrt(ref_var) - 1)
        # so |dstd| / std <= 1e-13 prior / (2 var): measured max 7.6e-8 on the random points,
        # 2.5e-7 next to the data (std down to 7e-5 of the prior std)
        assert np.all(rel_std <= 0.5e-13 * prior / ref_var + 1e-15), name
        # measured median 5.9e-10 on the random points, 1.1e-8..1.8e-8 near the data
        assert np.median(rel_std) <= (1e-8 if name == "random" else 1e-7), name
        assert np.median(np.abs(mean / ref_mean - 1)) <= 1e-8, name  # measured ~1e-10
    assert np.min(std / np.sqrt(prior)) < 1e-4  # the near points do reach the cancelling regime


def test_block_points():
    assert gp_predict.block_points(500) == gp_predict.block_points(1000) == 512
    assert gp_predict.block_points(2000) == 256
    assert gp_predict.block_points(10**6) == 64


def test_the_benchmark_scores_the_stated_intervals():
    """bench_gp_fit's coverage columns are those of the intervals GPSurrogate states (its calibrated
    multipliers), the same numbers validate reports; the plain Gaussian ones are a separate row."""
    from benchmarks.bench_gp_fit import KC, scores
    from surrogates.validation import validate

    X, y = support_data(300, "sobol", 0)
    gp = GPSurrogate().fit(X, y, space=SPACE)
    Xt, yt = support_data(2000, "random", 2026)
    latent = (np.log(yt[KC].to_numpy()) - gp.y_mean_) / gp.y_scale_
    mean, std = gp.predict_latent(Xt)
    mean, std = (mean[KC].to_numpy() - gp.y_mean_) / gp.y_scale_, std[KC].to_numpy() / gp.y_scale_
    _, c68, c95 = scores(latent, mean, std, gp.interval_multipliers(0.6827), gp.interval_multipliers(0.95))
    metrics = validate(gp, Xt, yt).metrics
    np.testing.assert_allclose(c68, metrics["coverage_68"].to_numpy(), atol=0.5 / len(Xt))  # 1 point in 2000
    np.testing.assert_allclose(c95, metrics["coverage_95"].to_numpy(), atol=0.5 / len(Xt))
    _, g68, _ = scores(latent, mean, std)
    np.testing.assert_allclose(g68, metrics["coverage_68_gaussian"].to_numpy(), atol=0.5 / len(Xt))
    assert np.all(np.abs(g68 - c68) > 0.01)  # the two differ here: the test tells them apart


def test_solve_lower_equals_the_triangular_solve():
    rng = np.random.default_rng(4)
    M = torch.as_tensor(rng.uniform(size=(300, 300)))
    L = torch.linalg.cholesky(M @ M.T + 300 * torch.eye(300, dtype=torch.float64))  # column-major strides
    rho = torch.as_tensor(rng.uniform(size=(70, 300)))
    expected = torch.linalg.solve_triangular(L, rho.T, upper=False)
    for factor in (L, L.contiguous()):  # MKL's solve, then OpenBLAS's in place where it is found
        got = gp_predict.solve_lower(factor, rho.clone())
        assert got.shape == (300, 70)
        # a well-conditioned L (cond ~ 10): two solves agree to a few ulps of the result (max ~0.05)
        np.testing.assert_allclose(got.numpy(), expected.numpy(), rtol=0, atol=1e-15)
    if gp_predict.DTRSM is not None:
        solved = rho.clone()
        assert gp_predict.solve_lower(L.contiguous(), solved).data_ptr() == solved.data_ptr()  # in place
