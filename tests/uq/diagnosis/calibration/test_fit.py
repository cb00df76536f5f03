"""MAP calibration: recovers hidden parameters within the Laplace uncertainty; batches agree."""
import numpy as np
import pytest

from physics.effects import catalogue, find_effect
from uq.diagnosis.calibration.fit import calibrate
from uq.diagnosis.calibration.forward_support import CAGE_STIFFNESS_N_PER_M, DEFAULT_NUISANCES, SupportForward
from uq.diagnosis.measurements.support import validate_measurements
from uq.diagnosis.synthetic import hidden_effect_matrix, hidden_effect_measurements

END_SEALS = find_effect("end_seals", catalogue("support"))


@pytest.fixture(scope="module")
def cond():
    return hidden_effect_matrix()


def test_batch_prediction_equals_one_by_one(cond):
    fw = SupportForward(cond, [END_SEALS])
    theta = np.array([[q.neutral for q in DEFAULT_NUISANCES] + [s] for s in (0.0, 1e-3, 4e-3)])
    batch = fw.predict(theta)
    for b in range(3):
        # each point converges independently: agreement to the solver tolerance
        np.testing.assert_allclose(batch[b], fw.predict(theta[b]), rtol=1e-9)


def test_rig_mass_shifts_stiffness_as_omega_squared(cond):
    fw = SupportForward(cond)
    theta = np.array([q.neutral for q in DEFAULT_NUISANCES])
    heavier = theta.copy()
    heavier[3] += 1.0
    dK = fw.predict(heavier)[:, 0] - fw.predict(theta)[:, 0]
    w = 2 * np.pi * cond["frequency_Hz"].to_numpy()
    np.testing.assert_allclose(dK, -w**2, rtol=1e-9)  # K_id = K + (m0 - m) w^2, exact


def test_recovers_hidden_effect_within_laplace_sigma(cond):
    df = hidden_effect_measurements({"end_seals": {"seal_fraction": 2e-3}}, seed=11)
    meas = validate_measurements(df)
    cal = calibrate(meas, [END_SEALS])
    i = cal.names.index("end_seals.seal_fraction")
    # a Laplace 1-sigma band holds the truth 68 % of the time; 4 sigma makes a flake ~1e-4
    assert abs(cal.theta[i] - 2e-3) < 4 * cal.sd[i]
    assert cal.sd[i] < 0.1 * 2e-3  # and the data pin it down to better than 10 %
    assert 0.7 < cal.chi2 / (cal.n_obs - len(cal.theta)) < 1.4  # right model: chi2/nu near 1


def test_nuisance_recovered_and_prior_pulls(cond):
    conditions = cond.assign()
    df = hidden_effect_measurements({}, seed=5)
    # shift the cage stiffness of the data by 5 % (one prior sd): the fit follows, its sd below the prior's
    fw = SupportForward(conditions)
    theta = np.array([q.neutral for q in DEFAULT_NUISANCES])
    theta[1] *= 1.05
    truth = fw.predict(theta)
    idx = np.repeat(np.arange(len(conditions)), 5)
    df[["stiffness_N_per_m", "damping_Ns_per_m"]] *= truth[idx] / fw.predict(theta / np.r_[1, 1.05, 1, 1])[idx]
    cal = calibrate(validate_measurements(df))
    assert abs(cal.theta[1] / CAGE_STIFFNESS_N_PER_M - 1.05) < 3 * cal.sd[1] / CAGE_STIFFNESS_N_PER_M
    assert cal.sd[1] < DEFAULT_NUISANCES[1].prior_sd


def test_rows_subset_for_cross_validation(cond):
    meas = validate_measurements(hidden_effect_measurements({}, seed=2))
    rows = meas.frame["temperature_C"].to_numpy() != 30.0
    cal = calibrate(meas, rows=rows)
    assert cal.n_obs == 2 * rows.sum()
    assert cal.prediction.shape == (len(meas.conditions), 2)  # predicts the held-out conditions too
