"""uq.veering's sweeps: one eigen-solve per (model, parameter set, torque grid), reused by detection and tracking."""
import numpy as np
import pandas as pd
import pytest

from physics.drivetrain import DrivetrainModel
from physics.drivetrain.modal import modal_analysis
from uq import veering


@pytest.fixture()
def counted(monkeypatch):
    calls = []
    solve = veering.undamped_frequencies

    def counting(model, torques, **scales):
        calls.append(np.size(torques))
        return solve(model, torques, **scales)

    monkeypatch.setattr(veering, "undamped_frequencies", counting)
    monkeypatch.setattr(veering, "_SWEEPS", type(veering._SWEEPS)())
    return calls


def test_a_repeated_sweep_is_reused_and_equals_the_modal_analysis(counted):
    model = DrivetrainModel.reference()
    params = pd.DataFrame({"bearing_scale": [0.9, 1.1], "chain_scale": [1.0, 1.2]})
    grid = np.tile(np.linspace(5.0, 60.0, 4), (2, 1))
    lam, shapes = veering._sweep(model, params, grid)
    again = veering._sweep(model, params.copy(), grid.copy())  # equal values, other objects
    assert counted == [8] and again[0] is lam and again[1] is shapes
    res = modal_analysis(model, grid[1], damped=False, bearing_scale=1.1, chain_scale=1.2)
    np.testing.assert_array_equal(lam[1], (2 * np.pi * res.frequency_Hz) ** 2)  # bit for bit, as before the reuse
    np.testing.assert_array_equal(shapes[1], res.shapes)
    with pytest.raises(ValueError, match="read-only"):
        lam[0, 0, 0] = 0.0  # a reused sweep cannot be changed by one of its users
    other = params.assign(chain_scale=[1.0, 1.1])  # another set, another torque grid, another model: solved anew
    veering._sweep(model, other, grid)
    veering._sweep(model, params, grid[:, :3])
    veering._sweep(model.with_(mesh_scale=1.05), params, grid)
    assert counted == [8, 8, 6, 8]


def test_the_cache_keeps_at_most_its_bytes(counted, monkeypatch):
    model = DrivetrainModel.reference()
    params = pd.DataFrame({"bearing_scale": [1.0]})
    one = veering._sweep(model, params, np.array([[10.0]]))
    monkeypatch.setattr(veering, "SWEEP_CACHE_BYTES", sum(a.nbytes for a in one) + 1)  # room for one sweep
    veering._sweep(model, params, np.array([[20.0]]))
    assert len(veering._SWEEPS) == 1
    veering._sweep(model, params, np.array([[10.0]]))  # pushed out: solved again
    assert counted == [1, 1, 1]
