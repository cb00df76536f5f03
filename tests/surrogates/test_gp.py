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
    # a GP with fitted hyper-parameters on a smooth function is roughly calibrated
    assert (m["coverage_95"].between(0.85, 1.0)).all()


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


def test_identity_transform_for_signed_outputs():
    space = ParameterSpace.uniform({"x": (-1.0, 1.0)})
    X = space.sample(20, "sobol", seed=0)
    gp = GPSurrogate().fit(X, pd.DataFrame({"g": X["x"] ** 3 - 0.2}))
    assert gp.transforms_ == {"g": "none"}
    with pytest.raises(ValueError, match="cannot take a log transform"):
        GPSurrogate(transforms={"g": "log"}).fit(X, pd.DataFrame({"g": X["x"]}))


@pytest.mark.slow
def test_acceptance_gp_on_500_sobol_points():
    m = acceptance_metrics(GPSurrogate(), 500)
    assert m.loc["stiffness_N_per_m", "q2"] >= 0.999
    assert m.loc["damping_Ns_per_m", "q2_latent"] >= 0.995
    assert m["coverage_95"].between(0.90, 0.99).all()
