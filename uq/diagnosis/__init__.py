"""Compare a model with measurements, see where it fails, and learn which physical effect is missing.

>>> from uq.diagnosis import diagnose
>>> from physics.effects import catalogue
>>> from physics.support import SupportModel
>>> machine = SupportModel.from_toml("my_machine.toml")  # doctest: +SKIP
>>> d = diagnose("measurements.csv", model=machine,  # doctest: +SKIP
...              candidates=catalogue("support") + (MyEffect(),))
>>> d.verdict, d.selected, d.to_dict()  # doctest: +SKIP

``model`` is a model object of the user's machine, or "support", "rig", "drivetrain": the reference.

Subpackages, in the order of the method; imports run down this list only (a subpackage never imports
one listed after it, nor the modules at the top):

- :mod:`~uq.diagnosis.measurements`: the readers (:mod:`~uq.diagnosis.measurements.support`,
  :mod:`~uq.diagnosis.measurements.modal`);
- :mod:`~uq.diagnosis.calibration`: parameter vectors (:mod:`~uq.diagnosis.calibration.parameters`), the
  forward models (:mod:`~uq.diagnosis.calibration.forward_support`, ``forward_rig``, ``forward_drivetrain``),
  MAP fits (:mod:`~uq.diagnosis.calibration.fit`), adequacy, step 0
  (:mod:`~uq.diagnosis.calibration.adequacy`), the ladder's rungs (:mod:`~uq.diagnosis.calibration.rungs`),
  plausible ranges and physical limits (:mod:`~uq.diagnosis.calibration.limits`) and the configuration
  check: data from another machine or with a unit slip (:mod:`~uq.diagnosis.calibration.mismatch`);
- :mod:`~uq.diagnosis.discrepancy`: the hook-level discrepancy (:mod:`~uq.diagnosis.discrepancy.support`,
  :mod:`~uq.diagnosis.discrepancy.drivetrain`, the shapes :mod:`~uq.diagnosis.discrepancy.shapes` and the
  rows :mod:`~uq.diagnosis.discrepancy.rows`);
- :mod:`~uq.diagnosis.screening`: step 1, signatures and identifiability
  (:mod:`~uq.diagnosis.screening.signatures`), the candidates and their rows
  (:mod:`~uq.diagnosis.screening.candidates`), refits and grouped CV (:mod:`~uq.diagnosis.screening.steps`),
  the gates of a step (:mod:`~uq.diagnosis.screening.gates`);
- :mod:`~uq.diagnosis.report`: the result (:mod:`~uq.diagnosis.report.diagnosis`,
  :mod:`~uq.diagnosis.report.support`, :mod:`~uq.diagnosis.report.drivetrain`), its words
  (:mod:`~uq.diagnosis.report.words`) and the competing explanations (:mod:`~uq.diagnosis.report.explain`);
- :mod:`~uq.diagnosis.ladder`: the one ladder (:mod:`~uq.diagnosis.ladder.ladder`, its refits
  :mod:`~uq.diagnosis.ladder.refit` and verdict :mod:`~uq.diagnosis.ladder.verdict`) over the protocol of
  :mod:`~uq.diagnosis.ladder.protocol`, and one module per model kind (:mod:`~uq.diagnosis.ladder.support`,
  :mod:`~uq.diagnosis.ladder.drivetrain`).

On top: :mod:`~uq.diagnosis.targets` (what is diagnosed: the model object of the user's machine, its
catalogue, nuisances, forward model and checks), :mod:`~uq.diagnosis.selection` (:func:`diagnose`),
:mod:`~uq.diagnosis.arguments` (its arguments checked) and :mod:`~uq.diagnosis.synthetic` (data with hidden
effects).
"""
from uq.diagnosis.measurements.modal import ModalMeasurements
from uq.diagnosis.measurements.support import MeasurementError, Measurements
from uq.diagnosis.report.diagnosis import Diagnosis
from uq.diagnosis.report.drivetrain import DrivetrainDiagnosis
from uq.diagnosis.report.support import SupportDiagnosis
from uq.diagnosis.selection import diagnose

__all__ = ["Diagnosis", "DrivetrainDiagnosis", "MeasurementError", "Measurements", "ModalMeasurements",
           "SupportDiagnosis", "diagnose"]
