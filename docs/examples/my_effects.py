"""A user effect for ``twinrig diagnose --effects docs/examples/my_effects.py`` (docs/user-effects.md)."""
from dataclasses import dataclass

from physics.effects import BaseEffect, Parameter


@dataclass(frozen=True)
class WarmHousing(BaseEffect):
    """A compliance h = h0 T_s / 50 degC in series with the bearing: the housing fit loosens when warm."""

    name: str = "warm_housing"
    parameters: tuple = (
        Parameter("h0", neutral=0.0, bounds=(0.0, 2e-8), prior_sd=1e-8, unit="m/N", scale=2e-9),
    )

    def bearing_stiffness(self, p, K_b, T_s):
        return K_b / (1.0 + K_b * p["h0"] * (T_s / 50.0))

    def series_compliance(self, p, T_s):  # the same compliance for the virtual rig's time domain
        return p["h0"] * (T_s / 50.0)


EFFECTS = (WarmHousing(),)
