"""The virtual bidirectional-excitation test rig: parameters, forces, time integration,
first-harmonic balance, sensors, identification, sweeps and raw files.

>>> from physics.rig import Rig, simulate, harmonic_balance
"""
from physics.rig.forces import BearingLaw, Film, FilmLaw, ball_force, cage_force, film_damping_matrix, film_force
from physics.rig.harmonic_balance import LinearCoefficients, harmonic_balance, linear_impedance, stable_substeps
from physics.rig.model import LINEAR_COLUMNS, SAMPLE_RATE_HZ, LinearSweep, Rig, RigRecord, Sine, linear_coefficients
from physics.rig.simulation import simulate, step_counts, with_one_step_count

__all__ = [
           "LINEAR_COLUMNS",
           "SAMPLE_RATE_HZ",
           "BearingLaw",
           "Film",
           "FilmLaw",
           "LinearCoefficients",
           "LinearSweep",
           "Rig",
           "RigRecord",
           "Sine",
           "ball_force",
           "cage_force",
           "film_damping_matrix",
           "film_force",
           "harmonic_balance",
           "linear_coefficients",
           "linear_impedance",
           "simulate",
           "stable_substeps",
           "step_counts",
           "with_one_step_count",
]
