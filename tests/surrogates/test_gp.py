"""surrogates.gp: accuracy and calibration of the GP on the support model's six-input space."""
import numpy as np
import pandas as pd
import pytest

from surrogates import GPSurrogate
from surrogates.validation import validate
from tests.support_data import SPACE, acceptance_metrics, support_data
from uq.space import ParameterSpace


def test_gp_on_150_sobol_points_of_the_support_model():
    X, y = support_data(150, "sobol", 0)
    Xt, yt = support_data(1000, "random", 2026)
    gp = GPSurrogate().fit(X, y, space=SPACE)
    assert gp.transforms_ == {"stiffness_N_per_m": "log", "damping_Ns_per_m": "log"}
    m = validate(gp, Xt, yt).metrics
    # measured 0.998 (K) and 0.999 (ln C) at n = 150; the acceptance run (slow) uses 500 points
    assert m.loc["stiffness_N_per_m", "q2"] >= 0.99
    assert m.loc["damping_Ns_per_m", "q2_latent"] >= 0.99
    # a GP with fitted hyper-parameters on a smooth function is roughly calibrated: the Gaussian 95 %
    # interval of the default Matern 7/2 covered 0.875 (K) and 0.912 (ln C), slightly over-confident
    # at 150 points; the leave-one-out calibrated one (the default) 0.923 and 0.968 (68 %: 0.605 / 0.712)
    assert (m["coverage_95_gaussian"].between(0.85, 1.0)).all()
    assert (m["coverage_95"].between(0.90, 0.99)).all()


def test_gp_recovers_a_closed_form_and_its_std_is_lognormal():
    space = ParameterSpace.uniform({"x": (0.0, 1.0), "z": (1.0, 2.0)})
    X = space.sample(64, "sobol", seed=0)

    def f(X):  # positive: log transform by default
        return np.exp(np.sin(3 * X["x"]) + X["z"] ** 2 / 4)

    gp = GPSurrogate(kernel="rbf").fit(X, pd.DataFrame({"f": f(X)}), space=space)
    Xt = space.sample(200, "random", seed=1)
    mean, std = gp.predict(Xt, return_std=True)
    np.testing.assert_allclose(mean["f"], f(Xt), rtol=1e-3)  # 64 points of a smooth 2-D function
    m, s = gp.predict_latent(Xt)
    # moments of the log-normal predictive distribution
    np.testing.assert_allclose(mean["f"], np.exp(m["f"] + s["f"] ** 2 / 2), rtol=1e-14)
    np.testing.assert_allclose(std["f"], mean["f"] * np.sqrt(np.expm1(s["f"] ** 2)), rtol=1e-14)
    assert list(mean.columns) == ["f"] and mean.index.equals(Xt.index)


@pytest.mark.parametrize("kernel, nu", [("matern", 2.5), ("rbf", 2.5), ("matern", 1.5), ("matern", 0.5),
                                        ("matern", 3.5)])
def test_torch_gp_predicts_as_scikit_learn_with_the_same_hyper_parameters(kernel, nu):
    X, y = support_data(60, "sobol", 0)
    Xt, _ = support_data(200, "random", 2026)
    gp = GPSurrogate(kernel=kernel, nu=nu).fit(X, y, space=SPACE)
    mean, std = gp.predict_latent(Xt)
    Z = (Xt[gp.features_].to_numpy() - gp.input_low_) / (gp.input_high_ - gp.input_low_)
    for j, name in enumerate(gp.output_names_):
        reference = gp.sklearn_reference(name)
        ref_mean, ref_std = reference.predict(Z, return_std=True)
        # the same model in float64 (measured differences <= 5e-10 of the standardised output,
        # from the order of the sums): 1e-8 is the issue's bound
        np.testing.assert_allclose((mean[name] - gp.y_mean_[j]) / gp.y_scale_[j], ref_mean, rtol=0, atol=1e-8)
        np.testing.assert_allclose(std[name] / gp.y_scale_[j], ref_std, rtol=0, atol=1e-8)
        # and the maximised likelihood is scikit-learn's log marginal likelihood at these values
        assert -gp.nll_[j] == pytest.approx(reference.log_marginal_likelihood_value_, rel=1e-9, abs=1e-9)
    assert set(gp.hyperparameters_[name]) == {"amplitude", "length_scales", "noise"}


def test_the_batched_fit_finds_each_outputs_own_optimum():
    # two outputs fitted in one batch have the hyper-parameters of two separate fits
    # (independent members of the summed likelihood). L-BFGS-B stops when an iteration gains less
    # than about exact_gp.NLL_TOL = 1e-4 per member, so the two runs stop at different points of
    # the same optimum: measured 1.7e-4 apart; 1e-3 (ten times the stopping test) bounds it
    X, y = support_data(60, "sobol", 0)
    both = GPSurrogate(kernel="rbf").fit(X, y, space=SPACE)
    alone = GPSurrogate(kernel="rbf").fit(X, y[["damping_Ns_per_m"]], space=SPACE)
    assert both.nll_[1] == pytest.approx(alone.nll_[0], abs=1e-3)
    # and the length scales agree to the optimum's flatness (measured 0.15 % apart)
    np.testing.assert_allclose(both.theta_[1, 1:-1], alone.theta_[0, 1:-1], atol=0.02)


def test_bad_kernel_settings_are_named():
    X, y = support_data(10, "sobol", 0)
    with pytest.raises(ValueError, match="kernel = 'cubic'"):
        GPSurrogate(kernel="cubic").fit(X, y, space=SPACE)
    closed_forms = r"nu = 2.0: the Matern kernel has closed forms for nu in \(0.5, 1.5, 2.5, 3.5\)"
    with pytest.raises(ValueError, match=closed_forms):
        GPSurrogate(nu=2.0).fit(X, y, space=SPACE)
    with pytest.raises(ValueError, match=r"noise_level = 0.5 must be in"):
        GPSurrogate(noise_level=0.5).fit(X, y, space=SPACE)


def test_identity_transform_for_signed_outputs():
    space = ParameterSpace.uniform({"x": (-1.0, 1.0)})
    X = space.sample(20, "sobol", seed=0)
    gp = GPSurrogate().fit(X, pd.DataFrame({"g": X["x"] ** 3 - 0.2}))
    assert gp.transforms_ == {"g": "none"}
    with pytest.raises(ValueError, match="cannot take a log transform"):
        GPSurrogate(transforms={"g": "log"}).fit(X, pd.DataFrame({"g": X["x"]}))


@pytest.mark.slow
@pytest.mark.parametrize("n, q2_min", [(500, 0.9997), (1000, 0.9998)])
def test_acceptance_default_gp_intervals(n, q2_min):
    # the acceptance band: 68 % coverage in 0.60-0.76 and 95 % in 0.90-0.99 on held-out points (2000 random),
    # Matern 7/2 (the default) with the leave-one-out calibrated intervals (see GPSurrogate).
    # Measured (K / C): n = 500: Q2 0.99983 / 0.99986, 68 % 0.675 / 0.655, 95 % 0.927 / 0.944;
    # n = 1000: Q2 0.99995 / 0.99994, 68 % 0.657 / 0.667, 95 % 0.928 / 0.941.
    # The plain Gaussian intervals missed the band by 0.005-0.008 (95 % of K at 500: 0.895; 68 % of C
    # at 1000: 0.765): the support model is rougher at low frequency than at high (68 % coverage
    # 0.47 in the lowest fifth of the frequency range, 0.82-0.89 in the highest), which a stationary
    # kernel averages into heavy-tailed errors
    m = acceptance_metrics(GPSurrogate(), n)
    assert (m["q2_latent"] >= q2_min).all()
    assert m["coverage_68"].between(0.60, 0.76).all()
    assert m["coverage_95"].between(0.90, 0.99).all()


@pytest.mark.slow
def test_acceptance_rbf_gp_intervals_on_500_sobol_points():
    # the acceptance band: coverage of the 68 % interval in 0.60-0.76 and of the 95 % one in 0.90-0.99 on
    # held-out points (2000 random); measured with the RBF kernel and calibrated intervals 0.730 / 0.713
    # and 0.937 / 0.947 (the Gaussian ones 0.724 / 0.739 and 0.917 / 0.917)
    m = acceptance_metrics(GPSurrogate(kernel="rbf"), 500)
    assert m["coverage_68"].between(0.60, 0.76).all()
    assert m["coverage_95"].between(0.90, 0.99).all()
    assert (m["q2_latent"] >= 0.9998).all()  # measured 0.99983 (ln K), 0.99986 (ln C)


@pytest.mark.parametrize("nu", [0.5, 1.5, 2.5, 3.5, np.inf])
def test_the_analytic_gradient_of_the_likelihood_is_its_finite_difference(nu):
    # central differences of -log p in each log parameter (step 1e-5: truncation ~1e-10, rounding
    # ~1e-16 |nll| / 1e-5 ~ 1e-9 at n = 40): agreement to 1e-5 relative checks every term
    import torch

    from surrogates import exact_gp

    rng = np.random.default_rng(3)
    Z = torch.as_tensor(rng.uniform(size=(40, 3)))
    T = torch.as_tensor(np.sin(3 * Z.numpy() @ [1.0, 0.5, -0.7])[None, :].repeat(2, 0))
    theta = torch.as_tensor([[0.3, -0.5, 0.2, 0.8, np.log(1e-3)], [-0.2, 0.1, -1.0, 0.4, np.log(3e-2)]])
    _, grad = exact_gp.negative_log_likelihood(theta, Z, T, nu, gradient=True)
    step = 1e-5
    for j in range(theta.shape[1]):
        up, down = theta.clone(), theta.clone()
        up[:, j] += step
        down[:, j] -= step
        nll = exact_gp.negative_log_likelihood
        fd = (nll(up, Z, T, nu) - nll(down, Z, T, nu)) / (2 * step)
        np.testing.assert_allclose(grad[:, j].numpy(), fd.numpy(), rtol=1e-5, atol=1e-7)
