"""Compare a model with measurements, see where it fails, and learn which physical effect is missing.

>>> from uq.diagnosis import diagnose
>>> from physics.effects import catalogue
>>> from physics.support import SupportModel
>>> machine = SupportModel.from_toml("my_machine.toml")  # or "support", "rig", "drivetrain": the reference
>>> d = diagnose("measurements.csv", model=machine, candidates=catalogue("support") + (MyEffect(),))
>>> d.verdict, d.selected, d.to_dict()

Modules, in the order of the method: :mod:`~uq.diagnosis.targets` (what is diagnosed: the model
object of the user's machine, its catalogue, nuisances, forward model and checks),
:mod:`~uq.diagnosis.measurements` (readers),
:mod:`~uq.diagnosis.forward_support`, :mod:`~uq.diagnosis.forward_rig`,
:mod:`~uq.diagnosis.forward_drivetrain` (forward models over a parameter vector,
:mod:`~uq.diagnosis.parameters`), :mod:`~uq.diagnosis.calibration` (MAP fits),
:mod:`~uq.diagnosis.adequacy` (step 0), :mod:`~uq.diagnosis.screening` (step 1),
:mod:`~uq.diagnosis.limits` (plausible ranges and physical limits), :mod:`~uq.diagnosis.mismatch` (data from another
machine or with a unit slip, said before any effect), :mod:`~uq.diagnosis.steps`
(refits, grouped CV, candidates), :mod:`~uq.diagnosis.discrepancy`,
:mod:`~uq.diagnosis.discrepancy_drivetrain` and :mod:`~uq.diagnosis.shapes` (the hook-level
discrepancy), :mod:`~uq.diagnosis.explain` (nuisances, step gates, the best explanation),
:mod:`~uq.diagnosis.ladder_support` and :mod:`~uq.diagnosis.ladder_drivetrain` (the ladders),
:mod:`~uq.diagnosis.selection` (:func:`diagnose`), :mod:`~uq.diagnosis.report` (the result),
:mod:`~uq.diagnosis.synthetic` (data with hidden effects).
"""
from uq.diagnosis.measurements import MeasurementError, Measurements, ModalMeasurements
from uq.diagnosis.report import Diagnosis, DrivetrainDiagnosis, SupportDiagnosis
from uq.diagnosis.selection import diagnose

__all__ = ["Diagnosis", "DrivetrainDiagnosis", "MeasurementError", "Measurements", "ModalMeasurements",
           "SupportDiagnosis", "diagnose"]
