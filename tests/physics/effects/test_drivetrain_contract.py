"""The drivetrain effects' contract is checked before any work, as the support effects' is."""
from dataclasses import dataclass

import pytest

from physics.effects import DrivetrainEffect, Parameter, catalogue, check_drivetrain_effect
from physics.effects.drivetrain import BODY_EFFECTS
from physics.numerics.checks import InputError

LASH = Parameter("lash_torque_Nm", 0.0, (0.0, 20.0), 10.0, "N m")


@pytest.mark.parametrize("effect", catalogue("drivetrain") + BODY_EFFECTS, ids=lambda e: e.name)
def test_the_catalogue_keeps_the_contract(effect):
    check_drivetrain_effect(effect)  # raises on a broken contract


@dataclass(frozen=True)
class Plain(DrivetrainEffect):
    name: str = "my_lash"
    parameters: tuple = (LASH,)


@pytest.mark.parametrize("broken, words", [
    (object(), "subclass physics.effects.DrivetrainEffect"),
    (Plain(name="base"), "name = 'base'"),
    (Plain(name="my lash"), "Python identifier"),
    (Plain(parameters=[LASH]), "tuple of physics.effects.Parameter"),
    (Plain(parameters=(("lash", 0.0),)), "tuple of physics.effects.Parameter"),
    (Plain(parameters=(LASH, LASH)), "distinct"),
    (Plain(parameters=()), "no parameters"),
])
def test_a_broken_contract_is_refused_naming_the_fix(broken, words):
    with pytest.raises(InputError, match=words.replace("(", r"\(").replace(")", r"\)")):
        check_drivetrain_effect(broken)


def test_a_hook_that_is_not_a_method_is_refused():
    effect = Plain()
    object.__setattr__(effect, "rates", 3.0)
    with pytest.raises(InputError, match="rates must be a method"):
        check_drivetrain_effect(effect)
