"""surrogates.validation: metrics against closed forms, calibration data, cross-validation."""
from typing import ClassVar

import numpy as np
import pandas as pd
import pytest

from surrogates import GPSurrogate
from surrogates.validation import calibration_curve, coverage, cross_validate, q2, rmse, validate
from uq.space import ParameterSpace


def test_q2_and_rmse_closed_forms():
    y = np.array([1.0, 2.0, 3.0, 4.0])
    assert q2(y, y) == 1.0
    assert q2(y, np.full(4, 2.5)) == pytest.approx(0.0, abs=1e-15)  # predicting the mean scores 0
    # SSE = 4 * 0.25, SST = 5: Q2 = 0.8
    assert q2(y, y + 0.5) == pytest.approx(0.8, rel=1e-14)
    assert rmse(y, y + 0.5) == pytest.approx(0.5, rel=1e-14)


def test_coverage_of_standard_normal_residuals():
    z = np.random.default_rng(0).standard_normal((20000, 2))
    # binomial standard error at n = 20000 is 0.0015 (95 %) and 0.0033 (68 %): 4 sigma tolerances
    assert coverage(z, 0.95) == pytest.approx([0.95, 0.95], abs=0.006)
    assert coverage(z, 0.6827) == pytest.approx([0.6827, 0.6827], abs=0.013)
    curve = calibration_curve(z[:, 0])
    np.testing.assert_allclose(curve[0].to_numpy(), curve.index.to_numpy(), atol=0.015)
    # overconfident residuals (std too small by 2) undercover: P(|z| < 1.96 / 2) = 0.67
    assert coverage(2 * z[:, 0], 0.95) == pytest.approx(0.672, abs=0.013)


class Exact:
    """A 'surrogate' that knows the truth up to a known Gaussian error (std 0.1)."""

    output_names_: ClassVar[list[str]] = ["f"]

    def __init__(self, rng):
        self.rng = rng

    def predict(self, X, return_std=False):
        mean = pd.DataFrame({"f": X["x"] + 0.1 * self.rng.standard_normal(len(X))}, index=X.index)
        return (mean, pd.DataFrame({"f": np.full(len(X), 0.1)}, index=X.index)) if return_std else mean


def test_validate_generic_surrogate_without_latent_space():
    X = pd.DataFrame({"x": np.linspace(0, 10, 4000)})
    res = validate(Exact(np.random.default_rng(1)), X, pd.DataFrame({"f": X["x"]}))
    m = res.metrics.loc["f"]
    assert m["rmse"] == pytest.approx(0.1, rel=0.05)  # the error std by construction
    assert m["coverage_95"] == pytest.approx(0.95, abs=0.015)
    assert m["q2"] == pytest.approx(1 - 0.01 / np.var(X["x"]), abs=1e-3)
    assert set(res.to_dict()["f"]) >= {"q2", "rmse", "max_abs_error", "coverage_68", "coverage_95"}


def test_kfold_and_loo_cross_validation_of_a_gp():
    space = ParameterSpace.uniform({"x": (0.0, 1.0), "z": (0.0, 1.0)})
    X = space.sample(32, "sobol", seed=0)
    y = pd.DataFrame({"f": np.sin(4 * X["x"]) * X["z"] + 2.0})
    kfold = cross_validate(GPSurrogate(), X, y, cv=4, seed=0, space=space)
    assert kfold.metrics.loc["f", "n"] == 32 and kfold.z.shape == (32, 1)
    assert kfold.metrics.loc["f", "q2"] > 0.99  # a smooth 2-D function from 24 points per fold
    loo = cross_validate(GPSurrogate(), X.iloc[:12], y.iloc[:12], cv="loo", space=space)
    assert loo.metrics.loc["f", "n"] == 12
    with pytest.raises(ValueError, match="cv = 1"):
        cross_validate(GPSurrogate(), X, y, cv=1)


def test_validate_refuses_missing_outputs_and_nan():
    space = ParameterSpace.uniform({"x": (0.0, 1.0)})
    X = space.sample(10, "sobol", seed=0)
    gp = GPSurrogate().fit(X, pd.DataFrame({"f": 1 + X["x"]}))
    with pytest.raises(ValueError, match=r"lack the outputs \['f'\]"):
        validate(gp, X, pd.DataFrame({"g": X["x"]}))
    with pytest.raises(ValueError, match="'f' is nan at row 0"):
        validate(gp, X, pd.DataFrame({"f": np.where(X.index == 0, np.nan, 1.0)}))
