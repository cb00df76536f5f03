"""diagnose() refuses nonsensical arguments before any work, naming the argument."""
import numpy as np
import pandas as pd
import pytest

from physics.numerics.checks import InputError
from uq.diagnosis import diagnose
from uq.diagnosis.measurements.modal import validate_modal
from uq.diagnosis.measurements.support import MeasurementError

MEAS = pd.DataFrame({"temperature_C": [30.0, 80.0], "force_N": [1200.0, 1200.0], "frequency_Hz": [40.0, 40.0],
                     "stiffness_N_per_m": [2e7, 1.5e7], "damping_Ns_per_m": [9000.0, 7000.0]})


@pytest.mark.parametrize("kwargs, words", [
    (dict(candidates=[]), "no effect to try"),
    (dict(candidates="end_seals"), r"\['end_seals'\]"),
    (dict(candidates=3), "sequence"),
    (dict(max_effects=-1), "max_effects"),
    (dict(max_effects=0), "max_effects"),
    (dict(max_effects=True), "max_effects"),
    (dict(max_effects=1.5), "max_effects"),
    (dict(n_boot=0), "n_boot"),
    (dict(n_boot=5), "n_boot"),
    (dict(seed=-1), "seed"),
    (dict(seed="0"), "seed"),
    (dict(discrepancy="no"), "discrepancy"),
])
def test_bad_arguments_are_refused_first(kwargs, words):
    with pytest.raises(InputError, match=words):
        diagnose(MEAS, **kwargs)


@pytest.mark.parametrize("measurements", [None, 3.0, [1, 2], MEAS.iloc[:0]])
def test_measurements_that_are_not_measurements(measurements):
    with pytest.raises(InputError, match="measurements"):
        diagnose(measurements)


MODAL = pd.DataFrame({"torque_Nm": [5.0, 5.0, 20.0, 20.0], "mode": [0, 1, 0, 1], "repeat": [1, 1, 1, 1],
                      "frequency_Hz": [60.0, 600.0, 61.0, 610.0]})


def test_duplicated_modal_keys_are_refused():
    twice = pd.concat([MODAL, MODAL.iloc[:1]], ignore_index=True)
    with pytest.raises(MeasurementError, match=r"same \(torque_Nm, mode, repeat\)"):
        validate_modal(twice)
    without_repeat = twice.drop(columns="repeat")  # then equal keys are repeats of one measurement
    assert validate_modal(without_repeat).n == 5


def test_one_torque_is_refused_naming_it():
    with pytest.raises(MeasurementError, match="one torque"):
        validate_modal(MODAL[MODAL.torque_Nm == 5.0])


def test_swapped_mode_labels_are_said():
    from uq.diagnosis.calibration.forward_drivetrain import note_reassigned

    meas = validate_modal(MODAL)
    idx = np.array([[1, 0], [0, 1]])  # at the first torque the two labels matched the other way round
    with pytest.warns(UserWarning, match="re-assigned by frequency at 2"):
        notes = note_reassigned(meas, idx)
    # counted from 1, as the reports count modes: the CSV's labels 0 and 1 are modes 1 and 2
    assert notes == ["mode 1 at 5 N m matched to the model's mode 2", "mode 2 at 5 N m matched to the model's mode 1"]
