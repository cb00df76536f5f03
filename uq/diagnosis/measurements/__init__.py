"""The measurements the diagnosis reads: support K and C (:mod:`~uq.diagnosis.measurements.support`), drivetrain modal
frequencies (:mod:`~uq.diagnosis.measurements.modal`)."""
