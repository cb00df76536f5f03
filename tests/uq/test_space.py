"""uq.space: parameters, distributions, unit-cube transforms, SALib problem, TOML, validation."""
import math

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats

from physics.support.model import DEFAULT_RANGES, SupportModel
from uq.space import Parameter, ParameterSpace


def mixed_space():
    return ParameterSpace(
        (
            Parameter("a", "uniform", "m", low=-1.0, high=3.0),
            Parameter("b", "normal", "N", mean=10.0, std=2.0),
            Parameter("c", "truncnormal", "K", mean=0.0, std=1.0, low=-0.5, high=2.0),
            Parameter("d", "lognormal", "Pa s", median=0.02, sigma=0.3),
            Parameter("e", "fixed", "kg", value=311.6),
        )
    )


def test_uniform_constructor_matches_support_default_space():
    space = SupportModel.reference().default_space()
    assert space.names == list(DEFAULT_RANGES)
    assert space.units["force_N"] == "N"
    np.testing.assert_array_equal(space.bounds, np.array(list(DEFAULT_RANGES.values())))
    assert space.dim == 6


def test_ppf_maps_the_unit_cube_through_each_distribution():
    space = mixed_space()
    u = np.array([[0.5, 0.5, 0.5, 0.5], [0.975, 0.8413447460685429, 0.0, 0.5]])
    x = space.from_unit(u)
    # closed forms: uniform midpoint, normal mean and mean + 1 std, lognormal median, fixed value
    assert x["a"].tolist() == pytest.approx([1.0, 2.9], rel=1e-12)
    assert x["b"].tolist() == pytest.approx([10.0, 12.0], rel=1e-12)
    assert x["c"].iloc[1] == pytest.approx(-0.5, abs=1e-12)  # truncnormal ppf(0) is the lower bound
    assert x["d"].tolist() == pytest.approx([0.02, 0.02], rel=1e-12)
    assert x["e"].tolist() == [311.6, 311.6]
    assert list(x.columns) == space.names


def test_to_unit_inverts_from_unit():
    space = mixed_space()
    u = np.random.default_rng(3).uniform(0.01, 0.99, size=(50, 4))
    np.testing.assert_allclose(space.to_unit(space.from_unit(u)), u, atol=1e-10)  # cdf(ppf(u)) = u to round-off


def test_sample_follows_the_distribution():
    space = mixed_space()
    x = space.sample(4096, "sobol", seed=1)
    # Sobol' means: error well below 1e-2 of the std at n = 4096
    assert x["b"].mean() == pytest.approx(10.0, abs=0.02)
    assert x["b"].std() == pytest.approx(2.0, rel=0.01)
    assert np.median(x["d"]) == pytest.approx(0.02, rel=0.01)
    assert x["c"].between(-0.5, 2.0).all()
    assert stats.kstest(x["a"], stats.uniform(-1, 4).cdf).statistic < 0.01


def test_salib_problem_conventions():
    problem = mixed_space().to_salib_problem()
    assert problem["names"] == ["a", "b", "c", "d"]  # the fixed parameter is left out
    assert problem["dists"] == ["unif", "norm", "truncnorm", "lognorm"]
    assert problem["bounds"][3] == pytest.approx([math.log(0.02), 0.3])
    assert problem["bounds"][2] == [-0.5, 2.0, 0.0, 1.0]


def test_dict_and_toml_round_trip(tmp_path):
    space = mixed_space()
    assert ParameterSpace.from_dict(space.to_dict()) == space
    toml = tmp_path / "space.toml"
    toml.write_text(
        """
[parameters.temperature_C]
distribution = "uniform"
unit = "degC"
low = 30.0
high = 100.0

[parameters.force_N]
distribution = "normal"
unit = "N"
mean = 1500.0
std = 100.0

[parameters.mass_kg]
distribution = "fixed"
value = 311.6
"""
    )
    loaded = ParameterSpace.from_toml(toml)
    assert loaded.names == ["temperature_C", "force_N", "mass_kg"]
    assert loaded["force_N"].std == 100.0
    assert loaded.varying == ["temperature_C", "force_N"]


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(name="x", low=1.0, high=1.0), "must be below"),
        (dict(name="x", distribution="beta", low=0, high=1), "unknown"),
        (dict(name="x", distribution="normal", mean=0.0), "needs 'std'"),
        (dict(name="x", distribution="normal", mean=0.0, std=-1.0), "must be > 0"),
        (dict(name="x", low=0.0, high=float("nan")), "not finite"),
        (dict(name="x", low=0.0, high=1.0, mean=0.5), "does not take 'mean'"),
        (dict(name="", low=0.0, high=1.0), "non-empty"),
    ],
)
def test_bad_parameters_raise_clear_errors(kwargs, message):
    with pytest.raises(ValueError, match=message):
        Parameter(**kwargs)


def test_bad_spaces_raise_clear_errors():
    with pytest.raises(ValueError, match="unique"):
        ParameterSpace.uniform({"x": (0, 1)}) and ParameterSpace(
            (Parameter("x", low=0, high=1), Parameter("x", low=0, high=2))
        )
    with pytest.raises(ValueError, match="pair"):
        ParameterSpace.uniform({"x": 3.0})
    with pytest.raises(ValueError, match="unknown parameters"):
        ParameterSpace.uniform({"x": (0, 1)}, units={"y": "m"})
    with pytest.raises(ValueError, match="every parameter is fixed"):
        ParameterSpace((Parameter("x", "fixed", value=1.0),))


def test_check_names_column_row_and_range():
    space = ParameterSpace.uniform({"x": (0.0, 1.0), "y": (2.0, 3.0)}, units={"y": "m"})
    good = pd.DataFrame({"y": [2.5], "x": [0.5]})
    assert list(space.check(good).columns) == ["x", "y"]
    with pytest.raises(ValueError, match=r"missing \['y'\], unknown \['z'\]"):
        space.check(pd.DataFrame({"x": [0.5], "z": [1.0]}))
    with pytest.raises(ValueError, match="'y' is nan at row 1"):
        space.check(pd.DataFrame({"x": [0.5, 0.5], "y": [2.5, np.nan]}))
    with pytest.raises(ValueError, match=r"'x' = 1.5 at row 0 is outside \[0, 1\]"):
        space.check(pd.DataFrame({"x": [1.5], "y": [2.5]}))
    with pytest.raises(ValueError, match="outside"):
        space.from_unit(np.array([[0.5, 1.2]]))


@settings(max_examples=40, deadline=None)
@given(low=st.floats(allow_nan=True, allow_infinity=True), high=st.floats(allow_nan=True, allow_infinity=True))
def test_uniform_accepts_only_finite_increasing_bounds(low, high):
    if math.isfinite(low) and math.isfinite(high) and low < high and math.isfinite(high - low):
        assert ParameterSpace.uniform({"x": (low, high)}).bounds.tolist() == [[low, high]]
    else:
        with pytest.raises(ValueError):
            ParameterSpace.uniform({"x": (low, high)})
