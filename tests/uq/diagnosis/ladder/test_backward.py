"""The backward check of the one ladder, on a model kind of a dozen lines: whichever kind it runs over (the
drivetrain's included), an earlier effect the new set no longer needs is dropped, and one it needs is kept."""
from dataclasses import dataclass
from types import SimpleNamespace
from typing import ClassVar

import numpy as np

from physics.effects import Parameter
from uq.diagnosis.calibration.evidence import chi2_per_dof
from uq.diagnosis.calibration.rungs import Rung
from uq.diagnosis.ladder.ladder import backward
from uq.diagnosis.ladder.refit import refit

N = 100  # residuals


@dataclass(frozen=True)
class Fit:
    effects: tuple
    chi2: float
    penalty: float = 0.0
    n_obs: int = N

    @property
    def names(self):
        return ("scale", *(f"{e}.x" for e in self.effects))

    @property
    def owners(self):
        return ("", *self.effects)

    @property
    def theta(self):
        return np.ones(len(self.names))

    @property
    def chi2_per_dof(self):
        return chi2_per_dof(self.chi2, self.n_obs, len(self.theta))


@dataclass
class Kind:
    """A kind whose chi2 per effect set is a table; its held-out error is the calibration's mean square."""

    chi2: dict
    kind = "table"
    limit_refits = False
    reports_misfit_scale = False
    folds: ClassVar[list] = [np.arange(N) < N // 2, np.arange(N) >= N // 2]

    def forward(self, effects):
        return SimpleNamespace(effects=tuple(effects))

    def calibrate(self, effects, forward=None, x0=None):
        names = tuple(e.name for e in effects)
        return Fit(names, self.chi2[names])

    def held_out(self, effects, full, held, forward):
        return np.full(int(held.sum()), np.sqrt(full.chi2 / N))


EFFECTS = {n: SimpleNamespace(name=n, parameters=(Parameter("x", 0.0, (-1.0, 1.0), 1.0),)) for n in "ab"}


def run(chi2: dict) -> tuple[list, Fit]:
    """Select a, then b on top of it; the rung before b is a's."""
    kind = Kind(chi2)
    a = kind.calibrate([EFFECTS["a"]])
    previous = Rung(effects=("a",), rmse_rel={}, chi2_per_dof=a.chi2_per_dof, lack_of_fit_p=0.0,
                    cv_error=a.chi2 / N)
    both = refit(kind, [EFFECTS["a"], EFFECTS["b"]], a, previous.cv_error)
    selected = ["a", "b"]
    current, _ = backward(kind, selected, EFFECTS, both.cal, both.cv, previous, threshold=3.0)
    return selected, current


def test_an_effect_the_new_set_no_longer_needs_is_dropped():
    # b alone fits as well as a and b (chi2 95 against 94, one parameter fewer: delta BIC 3.6 for dropping a)
    selected, current = run({("a",): 300.0, ("b",): 95.0, ("a", "b"): 94.0})
    assert selected == ["b"] and current.effects == ("b",)


def test_an_effect_the_set_still_needs_is_kept():
    # without a, chi2 rises from 94 to 160: dropping it loses 66 - 4.6 in BIC, far beyond the threshold of 3
    selected, current = run({("a",): 300.0, ("b",): 160.0, ("a", "b"): 94.0})
    assert selected == ["a", "b"] and current.effects == ("a", "b")
