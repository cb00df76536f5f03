import numpy as np
import pandas as pd
import pytest

from physics.support.model import SupportModel
from surrogates import EnsembleSurrogate, GPSurrogate
from surrogates.ensemble import TrainingSettings
from uq.datasets import generate
from uq.sobol import convergence, ishigami, ishigami_indices, sobol_indices
from uq.space import ParameterSpace

BOX = ParameterSpace.uniform({"x1": (-np.pi, np.pi), "x2": (-np.pi, np.pi), "x3": (-np.pi, np.pi)})


def test_ishigami_indices_with_salib_at_8192():
    result = sobol_indices(ishigami, BOX, n=8192, seed=0, n_resamples=50)
    S1, ST = ishigami_indices()
    # acceptance: 0.01 at N = 8192 (measured errors below 5e-4)
    np.testing.assert_allclose(result.S1[0], S1, atol=0.01)
    np.testing.assert_allclose(result.ST[0], ST, atol=0.01)
    assert result.n_evaluations == 8192 * 5
    frame = result.to_frame()
    assert list(frame.columns[:6]) == ["output", "input", "S1", "S1_conf", "ST", "ST_conf"]


def test_analytic_ishigami_values():
    # Homma & Saltelli (1996) for a = 7, b = 0.1: S1 = (0.3139, 0.4424, 0), ST = (0.5576, 0.4424, 0.2437)
    S1, ST = ishigami_indices()
    np.testing.assert_allclose(S1, [0.3139, 0.4424, 0.0], atol=1e-4)
    np.testing.assert_allclose(ST, [0.5576, 0.4424, 0.2437], atol=1e-4)


def test_ishigami_indices_through_a_gp_of_500_points():
    X = BOX.sample(500, "sobol", seed=1)
    gp = GPSurrogate(transforms={"y": "none"}).fit(X, pd.DataFrame({"y": ishigami(X.to_numpy())}), space=BOX)
    result = sobol_indices(gp, BOX, n=8192, seed=0, n_resamples=20)
    S1, ST = ishigami_indices()
    # acceptance: within 0.01 through a GP on at most 500 points (measured: 0.004 and 0.006)
    np.testing.assert_allclose(result.S1[0], S1, atol=0.01)
    np.testing.assert_allclose(result.ST[0], ST, atol=0.01)


def test_gp_draws_carry_the_surrogate_uncertainty_into_the_indices():
    small = BOX.sample(40, "sobol", seed=1)
    large = BOX.sample(300, "sobol", seed=1)
    spreads = []
    for X in (small, large):
        gp = GPSurrogate(transforms={"y": "none"}).fit(X, pd.DataFrame({"y": ishigami(X.to_numpy())}), space=BOX)
        result = sobol_indices(gp, BOX, n=512, seed=0, n_resamples=10, surrogate_draws=8)
        assert result.spread_ST.shape == (8, 1, 3)
        spreads.append(result.spread_ST.std(axis=0).max())
    # a GP that has seen 7.5x more points is surer of its indices
    assert spreads[1] < 0.5 * spreads[0]


@pytest.mark.parametrize("exact_limit", [4096, 0])  # exact joint draws, and pathwise ones
def test_gp_draws_have_the_predictive_mean_and_std(exact_limit, monkeypatch):
    monkeypatch.setattr("surrogates.gp.EXACT_DRAW_POINTS", exact_limit)
    X = BOX.sample(60, "sobol", seed=1)
    gp = GPSurrogate(transforms={"y": "none"}).fit(X, pd.DataFrame({"y": ishigami(X.to_numpy())}), space=BOX)
    test = BOX.sample(100, "random", seed=5)
    mean, std = gp.predict(test, return_std=True)
    draws = gp.sample_predictions(test, 300, seed=0)[:, :, 0]
    # 300 draws: the std of a std estimate is ~4 %; the mean within ~6 % of a std (4 sigma)
    assert np.abs(draws.mean(axis=0) - mean.y.to_numpy()).max() < 0.3 * std.y.mean()
    assert np.mean(draws.std(axis=0) / std.y.to_numpy()) == pytest.approx(1.0, abs=0.08)


def test_ensemble_draws_are_its_members():
    X = BOX.sample(200, "sobol", seed=2)
    y = pd.DataFrame({"y": ishigami(X.to_numpy())})
    nn = EnsembleSurrogate(n_members=5, training=TrainingSettings(max_epochs=30), seed=0).fit(X, y, space=BOX)
    draws = nn.sample_predictions(X.iloc[:50], 5, seed=0)
    assert draws.shape == (5, 50, 1)
    mean, _std = nn.predict(X.iloc[:50], return_std=True)
    np.testing.assert_allclose(draws.mean(axis=0)[:, 0], mean.y, rtol=1e-5, atol=1e-6)


def test_convergence_reports_evaluations_per_size():
    frame = convergence(ishigami, BOX, sizes=[256, 1024], seed=0)
    assert sorted(frame.n_evaluations.unique()) == [256 * 5, 1024 * 5]
    error = frame.assign(exact=np.tile(ishigami_indices()[1], 2)).eval("abs(ST - exact)").groupby(frame.n_base).max()
    assert error[1024] < error[256] + 0.01  # no worse with 4x the points (Monte Carlo noise allowed)


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match="power of two"):
        sobol_indices(ishigami, BOX, n=1000)
    with pytest.raises(ValueError, match="no outputs"):
        sobol_indices(SupportModel.reference(), SupportModel.reference().default_space(), n=64, outputs=["rpm"])


def test_base_size_as_a_float_too_small_or_unconverged():
    as_float = sobol_indices(ishigami, BOX, n=64.0, n_resamples=20)  # a TypeError before
    np.testing.assert_array_equal(as_float.S1, sobol_indices(ishigami, BOX, n=64, n_resamples=20).S1)  # same draws
    for bad in (2, 8, 64.5, "64", True):  # n = 2 gave S1 = 1.3 without a word
        with pytest.raises(ValueError, match="base sample size"):
            sobol_indices(ishigami, BOX, n=bad)
    # n = 16: x1's S1 = 0.82 +- 0.7 against the exact 0.31; the confidence half-width above 0.5 says so
    with pytest.warns(UserWarning, match=r"not converged with n = 16: for input 'x1'"):
        sobol_indices(ishigami, BOX, n=16, n_resamples=50)


@pytest.mark.slow
def test_support_surrogate_total_indices_match_the_model_with_100x_fewer_evaluations():
    model = SupportModel.reference()
    space = model.default_space()
    outputs = ["stiffness_N_per_m", "damping_Ns_per_m", "natural_frequency_Hz"]
    direct = sobol_indices(model, space, n=16384, seed=0, outputs=outputs, n_resamples=20)
    train = generate(model, space, n=512, sampler="sobol", seed=1, progress=False)
    gp = GPSurrogate().fit(train.inputs, train.outputs[outputs], space=space)
    through = sobol_indices(gp, space, n=8192, seed=0, n_resamples=20)
    # acceptance: ST within 0.02 for every input with >= 100x fewer model evaluations
    # (measured: 0.0019 with 131072 / 512 = 256x fewer)
    assert np.abs(through.ST - direct.ST).max() < 0.02
    assert direct.n_evaluations / len(train.inputs) >= 100


def test_support_surrogate_stiffness_indices_small_budget():
    model = SupportModel.reference()
    space = model.default_space()
    direct = sobol_indices(model, space, n=4096, seed=0, outputs=["stiffness_N_per_m"], n_resamples=10)
    train = generate(model, space, n=256, sampler="sobol", seed=1, progress=False)
    gp = GPSurrogate().fit(train.inputs, train.outputs[["stiffness_N_per_m"]], space=space)
    through = sobol_indices(gp, space, n=2048, seed=0, n_resamples=10)
    # the surrogate at half the base size and 1/128 of the evaluations; 0.03 allows the
    # Monte Carlo error of both estimates at these sizes (about 0.01 each)
    assert np.abs(through.ST - direct.ST).max() < 0.03
    assert direct.n_evaluations / 256 >= 100


def test_models_and_surrogates_follow_the_declared_interfaces():
    from uq.protocols import Model, SamplingSurrogate, Surrogate

    X = BOX.sample(40, "sobol", seed=1)
    gp = GPSurrogate().fit(X, pd.DataFrame({"y": ishigami(X.to_numpy())}), space=BOX)
    assert isinstance(gp, Model) and isinstance(gp, Surrogate) and isinstance(gp, SamplingSurrogate)
    assert isinstance(GPSurrogate(), Surrogate) and not isinstance(GPSurrogate(), SamplingSurrogate)  # not fitted
    assert not isinstance(ishigami, Model)
    with pytest.raises(ValueError, match="surrogate_draws needs a fitted surrogate"):
        sobol_indices(ishigami, BOX, n=64, surrogate_draws=2)


def test_confidence_intervals_are_reproducible_at_seed_zero():
    # SALib reads seed=0 as "unseeded": the bootstrap must be seeded all the same
    space = ParameterSpace.uniform({"a": (0.0, 1.0), "b": (0.0, 1.0)})

    def f(X):
        return X[:, 0] + X[:, 1] ** 2

    first, again = (sobol_indices(f, space, n=64, seed=0) for _ in range(2))
    np.testing.assert_array_equal(first.S1_conf, again.S1_conf)
    np.testing.assert_array_equal(first.ST_conf, again.ST_conf)
