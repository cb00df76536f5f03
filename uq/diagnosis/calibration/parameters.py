"""The fitted parameter vector of a forward model: the nuisances, then each effect's parameters.

Every entry is a :class:`physics.effects.Parameter` (nuisances and effect parameters are one
type: a neutral or nominal value that is also the prior's mean, a prior sd, bounds, a unit);
an effect's parameters are named ``"effect.parameter"`` in the vector.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np

from physics.effects import EffectValues, Parameter


@dataclass(frozen=True)
class ParameterVector:
    """Parameters (p,) and their owners: "" for a nuisance, the effect's name for an effect parameter."""

    parameters: tuple[Parameter, ...]
    owners: tuple[str, ...]

    @classmethod
    def of(cls, nuisances, effects) -> ParameterVector:
        params = list(nuisances) + [replace(q, name=f"{e.name}.{q.name}") for e in effects for q in e.parameters]
        owners = [""] * len(nuisances) + [e.name for e in effects for _ in e.parameters]
        return cls(tuple(params), tuple(owners))

    @cached_property
    def names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.parameters)

    @cached_property
    def is_effect(self) -> np.ndarray:
        return np.array([bool(o) for o in self.owners], dtype=bool)

    @cached_property
    def mean(self) -> np.ndarray:
        return np.array([p.neutral for p in self.parameters], dtype=float)

    @cached_property
    def sd(self) -> np.ndarray:
        return np.array([p.prior_sd for p in self.parameters], dtype=float)

    @cached_property
    def lower(self) -> np.ndarray:
        return np.array([p.bounds[0] for p in self.parameters], dtype=float)

    @cached_property
    def upper(self) -> np.ndarray:
        return np.array([p.bounds[1] for p in self.parameters], dtype=float)

    @cached_property
    def typical(self) -> np.ndarray:
        """Typical magnitude of each effect parameter; 0 for the nuisances."""
        return np.array([p.typical if o else 0.0 for p, o in zip(self.parameters, self.owners)], dtype=float)


class ParameterisedForward:
    """What the forward models share: the nuisances and effects, their parameter vector and its arrays.

    ``names``, ``mean`` (prior means and neutral values), ``sd``, ``lower``, ``upper`` are
    arrays (p,) in the order of the vector.
    """

    def __init__(self, nuisances, effects):
        self.nuisances, self.effects = tuple(nuisances), tuple(effects)
        self.vector = ParameterVector.of(self.nuisances, self.effects)
        self.names = self.vector.names
        self.mean, self.sd = self.vector.mean, self.vector.sd
        self.lower, self.upper = self.vector.lower, self.vector.upper

    @property
    def n_effect_params(self) -> int:
        return int(self.vector.is_effect.sum())

    def start(self) -> np.ndarray:
        """Prior means (nuisances) and neutral values (effects)."""
        return self.mean.copy()

    def effect_values(self, values: dict) -> tuple[EffectValues, ...]:
        """The active effects with their values taken from ``values`` (vector name -> array)."""
        return tuple(EffectValues(e, {q.name: values[f"{e.name}.{q.name}"] for q in e.parameters})
                     for e in self.effects)
