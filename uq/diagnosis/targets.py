"""What is diagnosed: one target object per kind of model, built around the user's own model.

``diagnose(measurements, model=...)`` turns ``model`` into a target (:func:`as_target`): a
:class:`physics.support.SupportModel` gives a :class:`SupportTarget` (identified K and C against the
force-controlled network), a :class:`physics.rig.Rig` a :class:`RigTarget` (K and C identified on
the rig against its first-harmonic balance), a :class:`physics.drivetrain.DrivetrainModel` a
:class:`DrivetrainTarget` (modal frequencies against torque); the names ``"support"``, ``"rig"``
and ``"drivetrain"`` are shorthands for the reference configurations.

A target carries what the ladder needs to know about its model and nothing else: the catalogue
and which user effects fit it, the nuisances (centred on the model's own values,
:func:`uq.diagnosis.calibration.forward_support.support_nuisances`,
:func:`uq.diagnosis.calibration.forward_drivetrain.drivetrain_nuisances`), the forward model, the hook
corrections of the discrepancy, the grid that tells tied candidates apart, the validity check of
the test conditions, the reader of the measurements, and the configuration's provenance for the JSON.
With its measurements (``case(meas)``) it is what the one ladder runs
(:class:`uq.diagnosis.ladder.protocol.Diagnosable`, one module per kind in :mod:`uq.diagnosis.ladder`).
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from typing import Any, ClassVar

import numpy as np
import pandas as pd

from physics.drivetrain import DrivetrainModel
from physics.effects import DrivetrainEffect, Effect, catalogue, check_drivetrain_effect, check_effect
from physics.numerics.checks import InputError
from physics.rig import Rig
from physics.support import SupportModel
from uq.diagnosis.calibration import forward_rig, forward_support
from uq.diagnosis.calibration.forward_drivetrain import DrivetrainForward, drivetrain_nuisances, reference_drivetrain
from uq.diagnosis.discrepancy.support import CorrectedRig, CorrectedSupport
from uq.diagnosis.ladder.drivetrain import DrivetrainCase
from uq.diagnosis.ladder.ladder import Ladder
from uq.diagnosis.ladder.support import SupportCase
from uq.diagnosis.measurements.modal import ModalMeasurements, read_modal_measurements, validate_modal
from uq.diagnosis.measurements.support import Measurements, check_validity, read_measurements, validate_measurements


def _refuse_effects(model, what: str) -> None:
    if getattr(model, "effects", ()):
        raise InputError(f"the {what} passed as the baseline carries effects "
                         f"{[getattr(e[0], 'name', e[0]) for e in model.effects]}; give the baseline without them "
                         "and pass the effects to try as candidates=")


class _Provenance:
    """What every target says of itself: its catalogue, and the configuration of the machine it was built from
    (``configured``: the model that carries the configuration)."""

    kind: ClassVar[str]

    @property
    def configured(self):
        return self.model

    @property
    def provenance(self):
        """The model's :class:`physics.numerics.configuration.Configuration`; None for a model built in Python."""
        return getattr(self.configured, "configuration", None)

    @property
    def configuration(self) -> dict | None:
        """The configuration's provenance as plain data (``Configuration.to_dict()``), or None."""
        return None if self.provenance is None else self.provenance.to_dict()

    def catalogue(self) -> tuple:
        return catalogue(self.kind)

    def case(self, meas):
        """This target with its measurements: the :class:`uq.diagnosis.ladder.protocol.Diagnosable` the ladder runs."""
        raise NotImplementedError

    def run(self, meas, pool, max_effects: int, n_boot: int, seed, discrepancy: bool):
        """The diagnosis of ``meas``: the one ladder (:class:`uq.diagnosis.ladder.ladder.Ladder`) over this target."""
        return Ladder(tuple(pool), max_effects, n_boot, seed, discrepancy).run(self.case(meas))


@dataclass(frozen=True, eq=False)
class SupportTarget(_Provenance):
    """Identified K and C of a support against its force-controlled network (``model``: a SupportModel)."""

    model: SupportModel | Rig  # a SupportModel here; a Rig in a RigTarget, which overrides every use of it
    kind: ClassVar[str] = "support"
    default_effect: ClassVar[str] = "end_seals"  # what the hidden-effect study hides by default
    max_effects: ClassVar[int] = 3  # default of diagnose(max_effects=None)
    hook_top: ClassVar[int] = 4  # hooks of the discrepancy refitted in full after the linear screen

    def __post_init__(self) -> None:
        _refuse_effects(self.model, "support model")

    @property
    def support(self) -> SupportModel:
        """The support model the network solves (the model itself)."""
        assert isinstance(self.model, SupportModel), "a RigTarget reads its rig's support"
        return self.model

    @property
    def configured(self) -> SupportModel:
        return self.support

    @property
    def nuisances(self) -> tuple:
        return forward_support.support_nuisances(self.support)

    def accepts(self, effect) -> bool:
        """Support effects (the :class:`physics.effects.Effect` protocol) fit the support and the rig."""
        return isinstance(effect, Effect) and not isinstance(effect, DrivetrainEffect)

    def check_effect(self, effect) -> None:
        check_effect(effect)

    def read(self, measurements, **options) -> Measurements:
        """Measurements as they are, validated from a DataFrame, or read from a CSV (``options``: the reader's)."""
        if isinstance(measurements, Measurements):
            return measurements
        if isinstance(measurements, pd.DataFrame):
            return validate_measurements(measurements)
        return read_measurements(measurements, **options)

    def forward(self, conditions: pd.DataFrame, effects=(), nuisances=None):
        """The forward model at ``conditions`` with ``effects`` (``nuisances``: default the model's own)."""
        return forward_support.SupportForward(conditions, effects, model=self.support, nuisances=nuisances)

    def corrected(self, conditions: pd.DataFrame, effects, hook, basis: np.ndarray):
        """The forward model with a hook correction g(x) = basis c (:mod:`uq.diagnosis.discrepancy.support`)."""
        return CorrectedSupport(conditions, effects, hook, basis, model=self.support)

    def check(self, temperature_C, force_N, frequency_Hz) -> None:
        """Raise :class:`physics.numerics.checks.OutsideValidity` where the model is invalid at these conditions."""
        forward_support.check_network(temperature_C, force_N, frequency_Hz, self.support)

    def design_grid(self) -> pd.DataFrame:
        return forward_support.design_grid(self.support)

    def check_measurements(self, meas) -> None:
        """Refuse conditions where the model is invalid (:func:`uq.diagnosis.measurements.support.check_validity`)."""
        check_validity(meas, self.check)

    def case(self, meas: Measurements) -> SupportCase:
        return SupportCase(meas, self)


@dataclass(frozen=True, eq=False)
class RigTarget(SupportTarget):
    """K and C identified on the rig (``model``: a Rig) against its first-harmonic balance."""

    model: Rig
    kind: ClassVar[str] = "rig"
    hook_top: ClassVar[int] = 2  # the harmonic balance costs about ten network solves

    def __post_init__(self) -> None:
        _refuse_effects(self.model, "rig")
        _refuse_effects(self.model.support, "rig's support")

    @property
    def support(self) -> SupportModel:
        return self.model.support

    def forward(self, conditions: pd.DataFrame, effects=(), nuisances=None):
        return forward_rig.RigForward(conditions, effects, model=self.model, nuisances=nuisances)

    def corrected(self, conditions: pd.DataFrame, effects, hook, basis: np.ndarray):
        return CorrectedRig(conditions, effects, hook, basis, model=self.model)

    def check(self, temperature_C, force_N, frequency_Hz) -> None:
        forward_rig.check_rig(temperature_C, force_N, frequency_Hz, self.model)

    def design_grid(self) -> pd.DataFrame:
        return forward_rig.design_grid()


@dataclass(frozen=True, eq=False)
class DrivetrainTarget(_Provenance):
    """Modal frequencies of a drivetrain against torque (``model``: a DrivetrainModel)."""

    model: DrivetrainModel
    kind: ClassVar[str] = "drivetrain"
    default_effect: ClassVar[str] = "clutch_lash"
    max_effects: ClassVar[int] = 2

    @property
    def nuisances(self) -> tuple:
        return drivetrain_nuisances(self.model)

    def accepts(self, effect) -> bool:
        return isinstance(effect, DrivetrainEffect)

    def check_effect(self, effect) -> None:
        check_drivetrain_effect(effect)

    def read(self, measurements, **options) -> ModalMeasurements:
        if isinstance(measurements, ModalMeasurements):
            return measurements
        if isinstance(measurements, pd.DataFrame):
            return validate_modal(measurements, model=self.model)
        return read_modal_measurements(measurements, model=self.model)

    def forward(self, torques, n_modes: int, effects=(), nuisances=None) -> DrivetrainForward:
        return DrivetrainForward(torques, n_modes, effects, model=self.model, nuisances=nuisances)

    def check_measurements(self, meas) -> None:
        """The reader checked the torques against the drivetrain's curves already."""

    def case(self, meas: ModalMeasurements) -> DrivetrainCase:
        return DrivetrainCase(meas, self)


Target = SupportTarget | RigTarget | DrivetrainTarget
KINDS = (RigTarget, SupportTarget, DrivetrainTarget)  # a Rig is checked before a SupportModel: both are supports
MODELS = {RigTarget: Rig, SupportTarget: SupportModel, DrivetrainTarget: DrivetrainModel}


@cache
def reference_target(kind: str) -> Target:
    """The target of a reference configuration: "support", "rig" or "drivetrain" (one per process)."""
    models: dict[str, Callable[[], Any]] = {"support": forward_support.reference_model,
                                            "rig": forward_rig.reference_rig, "drivetrain": reference_drivetrain}
    if kind not in models:
        raise InputError(f"model = {kind!r}; the diagnosis takes {sorted(models)} (the reference configurations) "
                         "or a SupportModel, Rig or DrivetrainModel")
    return next(t for t in KINDS if t.kind == kind)(models[kind]())


def as_target(model: Any) -> Target:
    """The target of ``model``: a name of a reference configuration, a model object, or a target itself."""
    if isinstance(model, str):
        return reference_target(model)
    if isinstance(model, KINDS):
        return model
    if isinstance(model, Rig):  # the rig first, as in KINDS
        return RigTarget(model)
    if isinstance(model, SupportModel):
        return SupportTarget(model)
    if isinstance(model, DrivetrainModel):
        return DrivetrainTarget(model)
    raise InputError(f"model = {type(model).__name__} {model!r:.80}: give 'support', 'rig', 'drivetrain' or a "
                     "SupportModel, Rig or DrivetrainModel instance")
