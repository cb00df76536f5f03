"""physics.numerics.sampling: seeded Sobol', optimised LHS and random designs."""
import numpy as np
import pytest
from scipy.stats import qmc

from physics.numerics.sampling import sample, unit_sample
from uq.space import ParameterSpace


@pytest.mark.parametrize("sampler", ["sobol", "lhs", "random"])
def test_designs_are_seeded_and_in_the_cube(sampler):
    a = unit_sample(64, 3, sampler, seed=7)
    assert a.shape == (64, 3)
    assert np.all((a >= 0) & (a < 1))
    np.testing.assert_array_equal(a, unit_sample(64, 3, sampler, seed=7))  # same seed, same points
    assert not np.array_equal(a, unit_sample(64, 3, sampler, seed=8))


def test_lhs_has_one_point_per_stratum():
    n = 50
    strata = np.floor(unit_sample(n, 4, "lhs", seed=0) * n)
    for column in strata.T:
        assert sorted(column) == list(range(n))


def test_space_filling_beats_random():
    # centred L2 discrepancy: Sobol' and optimised LHS are markedly more uniform than random draws
    rand = qmc.discrepancy(unit_sample(256, 4, "random", seed=0))
    assert qmc.discrepancy(unit_sample(256, 4, "sobol", seed=0)) < 0.5 * rand
    assert qmc.discrepancy(unit_sample(256, 4, "lhs", seed=0)) < 0.5 * rand


def test_sample_maps_to_the_space():
    space = ParameterSpace.uniform({"T": (30.0, 100.0), "F": (500.0, 3200.0)})
    x = sample(space, 128, "sobol", seed=0)
    assert list(x.columns) == ["T", "F"]
    assert x["T"].between(30, 100).all() and x["F"].between(500, 3200).all()
    assert x["T"].mean() == pytest.approx(65.0, abs=0.5)  # Sobol' mean error ~ 1/n of the range


@pytest.mark.parametrize("n, d, sampler", [(0, 2, "sobol"), (3.5, 2, "lhs"), (4, 0, "random"), (4, 2, "halton?")])
def test_bad_arguments(n, d, sampler):
    with pytest.raises(ValueError):
        unit_sample(n, d, sampler)
