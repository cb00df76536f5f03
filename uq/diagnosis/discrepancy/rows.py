"""A hook-level correction as the diagnosis reports it: :class:`Shape` and :class:`DiscrepancyRow`.

``DiscrepancyRow.to_dict()`` is the JSON contract's ``{hook, explains, delta_bic, input, shape: {x, y,
y_std}, statement}`` (docs/measurements.md); :meth:`DiscrepancyRow.details` the fit's degree, chi2/nu,
sign check and unit, written under ``discrepancy_details``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def significant(y, y_std, additive: bool) -> bool:
    """Whether a correction differs from none: somewhere over its range its one-sigma band leaves out the value
    of no correction (0 for an element, 1 for a factor). A band that holds it everywhere is no significant
    discrepancy, whatever its mean."""
    null = 0.0 if additive else 1.0
    return bool(np.any(np.abs(np.asarray(y, float) - null) > np.asarray(y_std, float)))


@dataclass(frozen=True, kw_only=True)
class Shape:
    """A correction against its input over the measured range: ``x`` (the input), ``y`` (a factor, or an element
    in ``unit``) and its one-sigma band ``y_std``; ``unit`` "-" for a factor."""

    x: tuple[float, ...]
    y: tuple[float, ...]
    y_std: tuple[float, ...]
    unit: str

    @property
    def significant(self) -> bool:
        """Whether the one-sigma band leaves out no correction (0, or a factor 1 where ``unit`` is "-") somewhere:
        a band that holds it everywhere is no significant discrepancy."""
        return significant(self.y, self.y_std, additive=self.unit != "-")

    def to_dict(self) -> dict:
        """The contract's ``shape`` (the unit goes to the details)."""
        return {"x": list(self.x), "y": list(self.y), "y_std": list(self.y_std)}


@dataclass(frozen=True, kw_only=True)
class DiscrepancyRow:
    """The correction at one hook against one input: its shape and statement, the share of the chi2 excess it
    removes (``explains``), its delta BIC weighed against the model-discrepancy variance, the polynomial
    degree, chi2/nu of the corrected model and whether its sign is physical; for the support also the hook
    of :mod:`physics.effects` it acts through and the chi2 it removes (None for the drivetrain)."""

    hook: str
    input: str
    shape: Shape
    statement: str
    explains: float
    delta_bic: float
    degree: int
    chi2_per_dof: float
    physical: bool
    physics_hook: str | None = None
    chi2_drop: float | None = None

    def to_dict(self) -> dict:
        return {"hook": self.hook, "explains": self.explains, "delta_bic": self.delta_bic, "input": self.input,
                "shape": self.shape.to_dict(), "statement": self.statement}

    @property
    def significant(self) -> bool:
        """Whether the correction differs from none beyond its one-sigma band somewhere (:attr:`Shape.significant`)."""
        return self.shape.significant

    def details(self) -> dict:
        """The fit's degree, chi2/nu, sign check and the shape's unit."""
        return {"hook": self.hook, "degree": self.degree, "chi2_per_dof": self.chi2_per_dof,
                "physical": self.physical, "unit": self.shape.unit}
