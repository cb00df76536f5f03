"""The support's one table of ranges: the network, the rig and the configuration loader read the same entries."""
import numpy as np
import pytest

from physics.rig import Rig
from physics.rig.model import condition_parameters
from physics.support import SupportModel, network
from physics.support.ranges import POINT_RANGES, RANGES, require_point, temperature_range

MODEL = SupportModel.reference()
GOOD = dict(temperature_C=[30.0], force_N=[1200.0], frequency_Hz=[40.0])


def test_point_and_configuration_gap_share_one_interval():
    assert (POINT_RANGES["bearing_gap_m"].low, POINT_RANGES["bearing_gap_m"].high) == \
        (RANGES["bearing.gap"].low, RANGES["bearing.gap"].high)
    rng = temperature_range(MODEL.lubricant)
    assert (rng.low, rng.high) == (MODEL.lubricant.T_min_C, MODEL.lubricant.T_max_C) == (-10.0, 150.0)


@pytest.mark.parametrize("column, value", [
    ("temperature_C", 160.0), ("temperature_C", -20.0), ("force_N", 2e5), ("frequency_Hz", 6000.0),
    ("clearance_m", 0.15), ("cage_stiffness_N_per_m", 10.0), ("bearing_gap_m", 6e-4), ("bearing_gap_m", -1e-4),
    ("mass_kg", 0.1),
])
def test_rig_and_network_refuse_the_same_values(column, value):
    cond = {k: np.array(v) for k, v in GOOD.items()}
    cond[column] = np.array([value])
    with pytest.raises(ValueError, match=column):
        condition_parameters(Rig(), cond)
    with pytest.raises(ValueError, match=column):
        network.solve(MODEL, **cond)
    with pytest.raises(ValueError, match=column):
        require_point(column, value, MODEL.lubricant)


def test_rig_takes_the_lubricants_whole_range():
    cond = {k: np.array(v) for k, v in GOOD.items()}
    cond["temperature_C"] = np.array([-5.0])  # inside the oil's viscosity fit
    assert condition_parameters(Rig(), cond).T_s[0] == -5.0
