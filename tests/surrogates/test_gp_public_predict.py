"""GPSurrogate.predict as users call it: on the caller's threads, the log-normal moments of the latent Gaussian."""
import numpy as np
import pandas as pd
import torch

from surrogates import GPSurrogate, exact_gp, gp_predict
from uq.space import ParameterSpace

BOX = ParameterSpace.uniform({"x": (0.0, 1.0), "z": (0.0, 1.0)})


def fitted():
    X = BOX.sample(60, "sobol", seed=0)
    y = pd.DataFrame({"f": np.exp(np.sin(3 * X["x"]) + X["z"] ** 2), "g": np.cos(4 * X["z"]) + 2 * X["x"]})
    return GPSurrogate(n_threads=1).fit(X, y, space=BOX)


def test_predict_runs_on_the_callers_threads_and_not_on_n_threads(monkeypatch):
    gp = fitted()
    points = BOX.sample(1500, "random", seed=3)  # 3 blocks of 512 points: up to 3 workers
    seen = []
    inner = gp_predict.Predictor.predict

    def recording(self, Zs, return_std=True):
        seen.append(torch.get_num_threads())
        return inner(self, Zs, return_std)

    monkeypatch.setattr(gp_predict.Predictor, "predict", recording)
    before = torch.get_num_threads()
    try:
        results = {}
        for threads in (1, 2):
            torch.set_num_threads(threads)
            results[threads] = gp.predict(points, return_std=True)
            assert torch.get_num_threads() == threads  # left as the caller set it
    finally:
        torch.set_num_threads(before)
    assert seen == [1, 2]  # n_threads = 1 (the fit's) did not override the caller's 2
    # a block's arithmetic does not depend on the worker that runs it: equal to the last bit
    for a, b in zip(results[1], results[2]):
        pd.testing.assert_frame_equal(a, b, check_exact=True)


def test_the_log_output_gets_the_lognormal_moments_and_the_other_the_gaussian():
    gp = fitted()
    points = BOX.sample(700, "random", seed=4)
    m, s = gp.predict_latent(points)
    mean, std = gp.predict(points, return_std=True)
    assert list(mean.columns) == ["f", "g"] and mean.index.equals(points.index) and std.index.equals(points.index)
    # E = exp(m + s^2 / 2), SD = E sqrt(e^(s^2) - 1) (expm1: s^2 ~ 1e-10 here): a few ulp of rounding apart
    np.testing.assert_allclose(mean["f"], np.exp(m["f"] + s["f"] ** 2 / 2), rtol=1e-14)
    np.testing.assert_allclose(std["f"], mean["f"] * np.sqrt(np.expm1(s["f"] ** 2)), rtol=1e-14)
    pd.testing.assert_series_equal(mean["g"], m["g"], check_exact=True)  # "none": the latent Gaussian itself
    pd.testing.assert_series_equal(std["g"], s["g"], check_exact=True)
    # the s^2 / 2 term shows: the mean is not the median exp(m)
    np.testing.assert_allclose(np.log(mean["f"] / np.exp(m["f"])), s["f"] ** 2 / 2, rtol=1e-3, atol=1e-15)
    assert (s["f"] ** 2 / 2).max() > 1e-12
    assert np.array_equal(gp.predict(points).to_numpy(), mean.to_numpy())  # mean alone: the same numbers


def test_the_fit_on_two_threads_is_the_one_thread_fit_to_the_last_bit(monkeypatch):
    # 400 points: large enough that torch's own threads would change the last bits of the Cholesky factors
    X = BOX.sample(400, "sobol", seed=1)
    noise = 1e-2 * np.random.default_rng(0).normal(size=(400, 2))
    y = pd.DataFrame({"f": np.exp(np.sin(3 * X["x"]) + X["z"] ** 2 + noise[:, 0]),
                      "g": np.cos(4 * X["z"]) + 2 * X["x"] + noise[:, 1]})
    one = GPSurrogate(n_threads=1, n_restarts_optimizer=1).fit(X, y, space=BOX)
    groups = []
    split = exact_gp.negative_log_likelihood

    def recording(theta, *args, **kwargs):
        groups.append(len(theta))
        return split(theta, *args, **kwargs)

    monkeypatch.setattr(exact_gp, "negative_log_likelihood", recording)
    two = GPSurrogate(n_threads=2, n_restarts_optimizer=1).fit(X, y, space=BOX)
    assert 2 in groups  # 2 outputs x 2 starts went to two workers, two members each
    np.testing.assert_array_equal(two.theta_, one.theta_)
    np.testing.assert_array_equal(two.nll_, one.nll_)
    np.testing.assert_array_equal(two.posterior_.L.numpy(), one.posterior_.L.numpy())
    np.testing.assert_array_equal(two.loo_abs_z_, one.loo_abs_z_)
    points = BOX.sample(50, "random", seed=2)
    for a, b in zip(one.predict(points, return_std=True), two.predict(points, return_std=True)):
        pd.testing.assert_frame_equal(a, b, check_exact=True)
