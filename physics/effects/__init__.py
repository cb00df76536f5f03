"""Physical effects the baseline models leave out, passed to them and to the diagnosis by composition.

- :mod:`physics.effects.base`: the contract (:class:`Parameter`, :class:`Effect` with every
  hook, :class:`BaseEffect`, :class:`EffectValues`);
- :mod:`physics.effects.modifiers`: the chain of hooks the solvers hold;
- :mod:`physics.effects.support` and :mod:`physics.effects.drivetrain`: the two catalogues.

There is no registry and no global state: :func:`catalogue` returns an immutable tuple of effect
instances and a user adds their own, ``catalogue("support") + (MyEffect(),)`` (docs/user-effects.md).
"""
from types import MappingProxyType

from physics.effects.base import (
    HOOKS,
    T_ASSEMBLY_C,
    TIME_HOOKS,
    BaseEffect,
    Effect,
    EffectValues,
    FilmState,
    Parameter,
    check_effect,
    effect_values,
    find_effect,
)
from physics.effects.drivetrain import DRIVETRAIN_EFFECTS, DrivetrainEffect, check_drivetrain_effect
from physics.effects.modifiers import ComponentModifiers
from physics.effects.support import SUPPORT_EFFECTS
from physics.numerics.checks import InputError

CATALOGUES = MappingProxyType({"support": SUPPORT_EFFECTS, "rig": SUPPORT_EFFECTS, "drivetrain": DRIVETRAIN_EFFECTS})


def catalogue(model: str = "support") -> tuple:
    """The built-in effects for ``model`` ("support", "rig": the support's effects, or "drivetrain").

    An immutable tuple of effect instances; add your own by concatenation.
    """
    try:
        return CATALOGUES[model]
    except KeyError:
        raise InputError(f"no effect catalogue for model {model!r}; available: {sorted(CATALOGUES)}") from None


__all__ = [
    "CATALOGUES",
    "DRIVETRAIN_EFFECTS",
    "HOOKS",
    "SUPPORT_EFFECTS",
    "TIME_HOOKS",
    "T_ASSEMBLY_C",
    "BaseEffect",
    "ComponentModifiers",
    "DrivetrainEffect",
    "Effect",
    "EffectValues",
    "FilmState",
    "Parameter",
    "catalogue",
    "check_drivetrain_effect",
    "check_effect",
    "effect_values",
    "find_effect",
]
