"""Veering prediction: surrogates of (a, b, c) against direct computation on held-out sets."""
import numpy as np
import pandas as pd
import pytest

from physics.drivetrain import DrivetrainModel
from uq.veering import (
    VEERING_RANGES,
    VeeringSurrogate,
    VeeringTarget,
    sample_parameters,
    tracked_frequencies,
    validate,
    veering_dataset,
)

MODEL = DrivetrainModel.reference()
PAIR = 4  # the study's veering pair


def test_sampling_in_bounds_and_seeded():
    a = sample_parameters(16, seed=1)
    b = sample_parameters(16, seed=1)
    pd.testing.assert_frame_equal(a, b)
    for name, (low, high) in VEERING_RANGES.items():
        assert a[name].between(low, high).all()
    with pytest.raises(ValueError, match="range of chain_scale"):
        sample_parameters(4, {"chain_scale": (1.2, 0.8)})


def test_direct_fit_agrees_with_direct_minimum():
    reference = pd.DataFrame({name: [1.0] for name in VEERING_RANGES})
    row = VeeringTarget(pair=PAIR, T0=20.0).locate(MODEL, reference).iloc[0]
    assert 2.0 < row["torque_Nm"] < 100.0  # inside the load range
    # the local (a, b, c) model: a = b where the gap is least, and 2 c is that gap
    assert row["fit_torque_Nm"] == pytest.approx(row["torque_Nm"], abs=0.01 * 98)
    assert row["fit_gap"] == pytest.approx(row["gap"], rel=0.03)


def _held_out(n_train, n_test):
    target = VeeringTarget(pair=PAIR, T0=20.0, torque_grid=np.linspace(2.0, 100.0, 40))
    train = sample_parameters(n_train, seed=0)
    test = sample_parameters(n_test, seed=1, method="lhs")
    direct_train = veering_dataset(MODEL, train, target, progress=False)
    direct_test = veering_dataset(MODEL, test, target, progress=False)
    assert direct_train["torque_Nm"].notna().all() and direct_test["torque_Nm"].notna().all()
    sur = VeeringSurrogate(T0=target.T0).fit(train, direct_train)
    return validate(sur.predict(test), direct_test, MODEL.torque_range)


def test_surrogate_predicts_veering_torque_and_gap_small():
    table = _held_out(64, 4)  # 5 inputs: 32 sets leave corners of the box under-resolved (gap error up to 15 %)
    assert table["torque_error_of_range"].max() < 0.05  # acceptance: 5 % of the load range
    assert table["gap_relative_error"].max() < 0.10  # acceptance: 10 %


@pytest.mark.slow
def test_surrogate_predicts_veering_torque_and_gap_full():
    table = _held_out(64, 16)
    assert table["torque_error_of_range"].max() < 0.05
    assert table["gap_relative_error"].max() < 0.10


def test_tracked_frequencies_follow_the_first_torsional_mode():
    params = sample_parameters(2, seed=5)
    grid = np.linspace(2.0, 100.0, 12)
    frame = tracked_frequencies(MODEL, params, grid, n_modes=3, progress=False)
    assert len(frame) == 24
    first = frame.groupby("chain_scale")["f0_Hz"].apply(lambda s: np.all(np.diff(s.to_numpy()) > 0))
    assert first.all()  # the tracked first torsional mode rises with torque in every set
