"""The slips engineers make, on honest data of two configurations each (the reference and a user's machine):
each is named as a slip with its fix, and no effect is claimed. Data the reader refuses as given (a
temperature of 303 "degC") are refused with the slip in the message; valid data get the verdict ``mismatch``
with the status ``unit slip``."""
import numpy as np
import pytest

from tests.uq.diagnosis.machines import user_drivetrain, user_support
from uq.diagnosis import diagnose
from uq.diagnosis.calibration.slips import UnitSlipError
from uq.diagnosis.synthetic import drivetrain_measurements, hidden_effect_measurements

MACHINES = {"reference": "support", "user": user_support()}
DRIVES = {"reference": "drivetrain", "user": user_drivetrain()}
SUPPORT_SLIPS = {  # name -> (the slip on the file's values, the words of its fix)
    "rad/s": (lambda d: d.assign(frequency_Hz=d.frequency_Hz * 2 * np.pi), "divide frequency_Hz by 2 pi"),
    "kHz": (lambda d: d.assign(frequency_Hz=d.frequency_Hz / 1000), "multiply frequency_Hz by 1000"),
    "degF": (lambda d: d.assign(temperature_C=d.temperature_C * 1.8 + 32), "(T - 32) / 1.8"),
    "K": (lambda d: d.assign(temperature_C=d.temperature_C + 273.15), "subtract 273.15"),
    "lbf s/in": (lambda d: d.assign(damping_Ns_per_m=d.damping_Ns_per_m / 175.127), "by 175.1"),
    "swapped": (lambda d: d.assign(temperature_C=d.frequency_Hz, frequency_Hz=d.temperature_C), "swap the columns"),
    "relative sigma": (lambda d: d.assign(stiffness_sigma=0.01, damping_sigma=0.02), "by the measured value"),
}
DRIVE_SLIPS = {
    "rad/s": (lambda d: d.assign(frequency_Hz=d.frequency_Hz * 2 * np.pi), "divide frequency_Hz by 2 pi"),
    "lbf in": (lambda d: d.assign(torque_Nm=d.torque_Nm / 0.112985), "multiply torque_Nm by 0.113"),
    "relative sigma": (lambda d: d.assign(frequency_sigma=0.002), "by the measured value"),
}


def named_as_slip(slipped, model, fix: str) -> None:
    """Refused with the slip and its fix, or diagnosed ``mismatch``/``unit slip`` naming it; no effect either way."""
    try:
        d = diagnose(slipped, model=model)
    except UnitSlipError as error:
        assert fix in str(error) and "slip" in str(error)
        return
    out = d.to_dict()
    assert out["verdict"] == "mismatch" and out["selected"] == [] and out["discrepancy"] == []
    (slip,) = out["configuration_check"]["unit_slips"]
    assert out["configuration_check"]["status"] == "unit slip" and fix in slip["fix"]
    assert slip["chi2_per_dof_fixed"] < 3.0  # honest data, fixed: the nominal model fits within the noise
    assert d.summary().index(fix) < d.summary().index("Calibrated nuisances")  # said first


def support_frame(model):
    df = hidden_effect_measurements({}, seed=0, model=None if model == "support" else model)
    return df.assign(stiffness_sigma=0.01 * df.stiffness_N_per_m, damping_sigma=0.02 * df.damping_Ns_per_m)


@pytest.mark.slow
@pytest.mark.parametrize("machine", MACHINES)
@pytest.mark.parametrize("slip", SUPPORT_SLIPS)
def test_a_support_slip_is_named_with_its_fix(machine, slip):
    make, fix = SUPPORT_SLIPS[slip]
    named_as_slip(make(support_frame(MACHINES[machine])), MACHINES[machine], fix)


@pytest.mark.slow
@pytest.mark.parametrize("machine", DRIVES)
@pytest.mark.parametrize("slip", DRIVE_SLIPS)
def test_a_drivetrain_slip_is_named_with_its_fix(machine, slip):
    model = DRIVES[machine]
    df = drivetrain_measurements({}, torques=np.geomspace(2.0, 100.0, 6), n_modes=5, repeats=2, seed=1,
                                 model=None if model == "drivetrain" else model)
    make, fix = DRIVE_SLIPS[slip]
    named_as_slip(make(df.assign(frequency_sigma=0.002 * df.frequency_Hz)), model, fix)


def test_a_refused_file_names_its_slip():
    """Temperatures in K are refused by the reader (303 is no valid degC); the refusal says K, and the fix."""
    with pytest.raises(UnitSlipError, match=r"look like K, not degC: subtract 273\.15"):
        diagnose(SUPPORT_SLIPS["K"][0](support_frame("support")))


def test_honest_data_are_no_slip():
    """The wrong answer: honest data, or data with a large real effect, are not read as a slip."""
    from uq.diagnosis.calibration import slips
    from uq.diagnosis.targets import as_target

    target = as_target("support")
    df = support_frame("support")
    assert slips.find(df, target, slips.nominal_chi2(df, target)) is None
    seals = hidden_effect_measurements({"end_seals": {"seal_fraction": 3e-3}}, seed=0)
    assert slips.find(seals, target, slips.nominal_chi2(seals, target)) is None
