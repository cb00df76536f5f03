"""surrogates.gp: predictive intervals calibrated on the closed-form leave-one-out residuals."""
import numpy as np
import pandas as pd
import pytest
from scipy import stats

from surrogates import GPSurrogate, exact_gp, load
from surrogates.gp import CALIBRATION_MIN_POINTS, leave_one_out_z
from surrogates.validation import interval, validate
from tests.support_data import SPACE, support_data
from uq.space import ParameterSpace

BOX = ParameterSpace.uniform({"x": (0.0, 1.0), "z": (0.0, 1.0)})


def smooth(X: pd.DataFrame) -> pd.DataFrame:
    return pd.DataFrame({"f": np.exp(np.sin(3 * X["x"]) + X["z"] ** 2), "g": np.cos(4 * X["z"]) + 2 * X["x"]})


def test_leave_one_out_z_is_the_gp_conditioned_without_the_point():
    # fixed hyper-parameters with noise 1e-4 (cond K ~ 1e5): the closed form and 40 re-conditioned GPs
    # agree to rounding, 1e-9 in z (|z| ~ 1)
    rng = np.random.default_rng(3)
    Z = rng.uniform(size=(40, 2))
    T = np.column_stack([np.sin(3 * Z[:, 0]) + Z[:, 1], np.cos(2 * Z[:, 1])])
    theta = np.log([[1.5, 0.4, 0.7, 1e-4], [0.8, 0.9, 0.3, 1e-4]])
    z = leave_one_out_z(exact_gp.Posterior(Z, T, theta, 3.5))
    brute = np.empty_like(z)
    for i in range(len(Z)):
        keep = np.arange(len(Z)) != i
        mean, std = exact_gp.Posterior(Z[keep], T[keep], theta, 3.5).predict(Z[i:i + 1])
        brute[i] = (T[i] - mean[0]) / std[0]
    assert np.abs(brute).max() > 0.2  # the residuals are not trivially zero (measured max 0.35)
    np.testing.assert_allclose(z, brute, rtol=0, atol=1e-9)


def test_the_multipliers_are_the_conformal_quantiles_of_those_residuals():
    X = BOX.sample(80, "sobol", seed=0)
    gp = GPSurrogate().fit(X, smooth(X), space=BOX)
    z = np.sort(np.abs(leave_one_out_z(gp.posterior_)), axis=0)  # not sorted_abs_residuals: checked independently
    # rank ceil(81 * 0.95) = 77 and ceil(81 * 0.6827) = 56 of 80, exactly (a copy of the sorted values)
    np.testing.assert_array_equal(gp.interval_multipliers(0.95), z[76])
    np.testing.assert_array_equal(gp.interval_multipliers(0.6827), z[55])
    np.testing.assert_array_equal(gp.interval_multipliers(0.999), z[79])  # rank 81 > 80: the largest
    gaussian = GPSurrogate(calibrate_intervals=False).fit(X, smooth(X), space=BOX)
    np.testing.assert_allclose(gaussian.interval_multipliers(0.95), 1.959964, rtol=1e-6)
    few = BOX.sample(CALIBRATION_MIN_POINTS - 1, "sobol", seed=0)
    few_gp = GPSurrogate().fit(few, smooth(few))  # too few residuals for a 95 % quantile: Gaussian
    np.testing.assert_allclose(few_gp.interval_multipliers(0.6827), stats.norm.ppf(0.84135), rtol=1e-12)
    with pytest.raises(ValueError, match=r"level = 95: give the interval's probability in \(0, 1\)"):
        gp.interval_multipliers(95)


def test_validate_and_interval_use_the_stated_multipliers(tmp_path):
    X, Xt = BOX.sample(80, "sobol", seed=0), BOX.sample(400, "random", seed=5)
    gp = GPSurrogate().fit(X, smooth(X), space=BOX)
    result = validate(gp, Xt, smooth(Xt))
    for level, column in ((0.6827, "coverage_68"), (0.95, "coverage_95")):
        inside = np.abs(result.z.to_numpy()) <= gp.interval_multipliers(level)
        np.testing.assert_array_equal(result.metrics[column].to_numpy(), inside.mean(axis=0))
        gaussian = np.abs(result.z.to_numpy()) <= stats.norm.ppf(0.5 + level / 2)
        np.testing.assert_array_equal(result.metrics[column + "_gaussian"].to_numpy(), gaussian.mean(axis=0))
    lower, upper = interval(gp, Xt, 0.95)
    m, s = gp.predict_latent(Xt)
    np.testing.assert_allclose(np.log(lower["f"]), m["f"] - gp.interval_multipliers(0.95)[0] * s["f"], rtol=1e-12)
    np.testing.assert_allclose(upper["g"], m["g"] + gp.interval_multipliers(0.95)[1] * s["g"], rtol=1e-12)
    back = load(gp.save(tmp_path / "gp"))  # the residuals travel with the weights
    np.testing.assert_array_equal(back.interval_multipliers(0.95), gp.interval_multipliers(0.95))


def test_calibrated_intervals_cover_held_out_support_points():
    # the acceptance band, 0.60-0.76 (68 %) and 0.90-0.99 (95 %), at 300 Sobol points on 1000 random ones.
    # measured: calibrated 0.676 / 0.709 and 0.921 / 0.974 (K / C); the Gaussian intervals 0.712 /
    # 0.744 and 0.908 / 0.949 (on 4000 test points K's Gaussian 95 % is 0.898, under the band:
    # heavy-tailed errors, see GPSurrogate); the band's edges are 0.02-0.06 from the calibrated values
    X, y = support_data(300, "sobol", 0)
    Xt, yt = support_data(1000, "random", 2026)
    m = validate(GPSurrogate().fit(X, y, space=SPACE), Xt, yt).metrics
    print(m.to_string())
    assert m["coverage_68"].between(0.60, 0.76).all()
    assert m["coverage_95"].between(0.90, 0.99).all()
