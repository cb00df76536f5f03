"""Where a surrogate pays (docs/surrogate-costs.md): the break-even and the verdict a study states.

A surrogate trained on ``n_train`` model runs, fitted in ``t_fit`` seconds, predicting at ``c_pred``
seconds per point, replaces ``N`` model evaluations of ``c_model`` seconds each when

    N c_model > n_train c_model + t_fit + N c_pred,  i.e.  N > N* = (n_train c_model + t_fit) / (c_model - c_pred)

and never when ``c_pred >= c_model``. :func:`verdict` says which a study should use and why, in
the words its report prints.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from physics.numerics.checks import InputError


@dataclass(frozen=True)
class Verdict:
    """What a study used (``"surrogate"`` or ``"direct model"``) and the numbers behind it.

    Costs in seconds; ``break_even`` is N* (inf where the surrogate never pays); ``direct_s`` and
    ``surrogate_s`` the study's ``n_evaluations`` through the model and through the surrogate
    (training runs and fit included).
    """

    use: str
    model: str
    n_evaluations: int
    c_model_s: float
    n_train: int
    t_fit_s: float
    c_pred_s: float
    break_even: float
    direct_s: float
    surrogate_s: float

    def sentence(self) -> str:
        """The verdict in words, for a report's headline: ``"Surrogate used: ..."``."""
        return f"{self.use.capitalize()} used: {self.reason()}"

    def reason(self) -> str:
        """Why, in words: both costs of the study and the break-even."""
        n_star = "never pays (it predicts no faster than the model)" if math.isinf(self.break_even) else (
            f"pays after N* = {self.break_even:.3g} evaluations")
        return (f"{self.n_evaluations} evaluations of the {self.model} would take {_duration(self.direct_s)} "
                f"directly ({self.c_model_s:.3g} s each) against {_duration(self.surrogate_s)} through the surrogate "
                f"({self.n_train} model runs, a {self.t_fit_s:.2g} s fit, {self.c_pred_s * 1e6:.3g} µs per "
                f"prediction); the surrogate {n_star}")

    def to_dict(self) -> dict:
        return asdict(self)


def break_even(n_train: int, c_model: float, t_fit: float, c_pred: float) -> float:
    """N* of the module docstring (inf where ``c_pred >= c_model``)."""
    if c_pred >= c_model:
        return math.inf
    return (n_train * c_model + t_fit) / (c_model - c_pred)


def verdict(model: str, n_evaluations: int, c_model: float, n_train: int, t_fit: float, c_pred: float) -> Verdict:
    """Surrogate or direct model for a study of ``n_evaluations`` evaluations (costs in seconds)."""
    for name, value in (("c_model", c_model), ("t_fit", t_fit), ("c_pred", c_pred)):
        if not (math.isfinite(value) and value >= 0):
            raise InputError(f"{name} = {value!r} s must be a finite cost >= 0")
    direct = n_evaluations * c_model
    through = n_train * c_model + t_fit + n_evaluations * c_pred
    n_star = break_even(n_train, c_model, t_fit, c_pred)
    use = "surrogate" if through < direct else "direct model"
    return Verdict(use, model, int(n_evaluations), float(c_model), int(n_train), float(t_fit), float(c_pred),
                   n_star, direct, through)


def _duration(seconds: float) -> str:
    if seconds >= 3600:
        return f"{seconds / 3600:.2g} h"
    if seconds >= 60:
        return f"{seconds / 60:.2g} min"
    return f"{seconds:.2g} s"
