"""Points are read by their names and as real numbers: a labelled Series, booleans, complex."""
import numpy as np
import pandas as pd
import pytest

from physics.drivetrain import DrivetrainModel
from physics.support.model import SupportModel


def test_a_series_is_read_by_its_labels():
    model = SupportModel.reference()
    point = pd.Series({"force_N": 1200.0, "frequency_Hz": 40.0, "temperature_C": 30.0})  # not the column order
    frame = pd.DataFrame({"temperature_C": [30.0], "force_N": [1200.0], "frequency_Hz": [40.0]})
    assert model.evaluate(point)["stiffness_N_per_m"].iloc[0] == model.evaluate(frame)["stiffness_N_per_m"].iloc[0]


@pytest.mark.parametrize("points", [
    pd.DataFrame({"temperature_C": [True], "force_N": [1200.0], "frequency_Hz": [40.0]}),
    pd.DataFrame({"temperature_C": [30.0 + 1j], "force_N": [1200.0], "frequency_Hz": [40.0]}),
    np.array([[30.0 + 1j, 1200.0, 40.0]]),
    np.array([[True, False, True]]),
])
def test_booleans_and_complex_numbers_are_refused(points):
    with pytest.raises(ValueError, match="real numbers"):
        SupportModel.reference().evaluate(points)


@pytest.mark.parametrize("torque, error", [([], ValueError), (True, TypeError), ([True, 2.0], TypeError)])
def test_modal_refuses_no_torque_and_booleans(torque, error):
    with pytest.raises(error, match="torque_Nm"):
        DrivetrainModel.reference().modal(torque_Nm=torque)


def test_a_large_latin_hypercube_starts_at_once_and_says_so():
    import time

    from physics.numerics.sampling import unit_sample

    start = time.perf_counter()
    with pytest.warns(UserWarning, match="plain Latin hypercube"):
        x = unit_sample(300_000, 6, "lhs", seed=0)
    assert time.perf_counter() - start < 10.0  # the optimised one is quadratic: minutes at this size
    strata = np.floor(x * 300_000).astype(int)
    assert all(len(np.unique(strata[:, j])) == 300_000 for j in range(6))  # still one point per stratum
