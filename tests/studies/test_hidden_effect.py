"""The hidden-effect study's statement of the truth: each hidden value with its unit."""
import pytest

from physics.effects import catalogue
from studies.hidden_effect import hidden_words

SUPPORT, DRIVETRAIN = catalogue("support"), catalogue("drivetrain")


@pytest.mark.parametrize("hidden, pool, words", [
    ({"oring_support": {"K_o": 3e6, "K_q": 7.8e5}}, SUPPORT, "oring_support (K_o = 3 MN/m, K_q = 780 kN/m)"),
    ({"end_seals": {"seal_fraction": 0.003}}, SUPPORT, "end_seals (seal_fraction = 0.003)"),  # no unit: -
    ({"clutch_lash": {"lash_torque_Nm": 4.0}}, DRIVETRAIN, "clutch_lash (lash_torque_Nm = 4 N m)"),
    ({"oring_support": {"K_o": 3e6}}, (), "oring_support (K_o = 3e+06)"),  # an effect outside the pool: bare
])
def test_the_truth_states_each_value_with_its_unit(hidden, pool, words):
    assert hidden_words(hidden, pool) == words
