"""A GP is not fitted silently on data it cannot learn from."""
import numpy as np
import pandas as pd
import pytest

from physics.numerics.checks import InputError
from surrogates import GPSurrogate


def data(n, y=None, seed=0):
    rng = np.random.default_rng(seed)
    X = pd.DataFrame({"x": rng.uniform(0, 1, n)})
    return X, pd.DataFrame({"y": np.exp(X["x"]) if y is None else y(X["x"])})


def test_too_few_rows_are_refused_and_few_warned():
    with pytest.raises(InputError, match="2 training rows"):
        GPSurrogate().fit(*data(2))
    with pytest.warns(UserWarning, match="only 5 training rows"):
        GPSurrogate().fit(*data(5))


def test_a_constant_output_is_refused():
    with pytest.raises(InputError, match="'y' is constant"):
        GPSurrogate().fit(*data(20, lambda x: 0 * x + 3.0))


def test_a_few_non_positive_values_say_the_log_is_dropped_and_it_is_recorded():
    def y(x):
        out = np.exp(x).to_numpy().copy()
        out[0] = -0.1
        return out

    with pytest.warns(UserWarning, match="without the log transform"):
        gp = GPSurrogate().fit(*data(40, y))
    assert gp.transforms_ == {"y": "none"} and gp.metadata()["transforms"] == {"y": "none"}
