"""Tests of physics.support.network's named inputs of the parallel branch."""
import dataclasses

import numpy as np
import pytest

from physics.effects import EffectValues, catalogue, find_effect
from physics.effects.modifiers import ComponentModifiers
from physics.support.network import NetworkInputs


def test_network_inputs_take_the_working_set():
    n = 5
    seals = find_effect("end_seals", catalogue("support"))
    mods = ComponentModifiers.from_spec((EffectValues(seals, {"seal_fraction": np.linspace(0, 0.01, n)}),), (n,))
    inputs = NetworkInputs(*(np.arange(n, dtype=float) + k for k in range(6)), mods)
    sub = inputs.take(np.array([1, 3]))
    for name in ("T_s", "F", "omega", "c", "K_sc", "Q"):
        np.testing.assert_array_equal(getattr(sub, name), getattr(inputs, name)[[1, 3]])
    np.testing.assert_array_equal(sub.mods.params[0]["seal_fraction"], np.linspace(0, 0.01, n)[[1, 3]])
    assert NetworkInputs(*(np.ones(2),) * 6).take(np.array([0])).mods is None
    with pytest.raises(dataclasses.FrozenInstanceError):
        inputs.F = np.zeros(n)
