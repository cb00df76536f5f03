"""The rig with a radial bearing, a measured force-deflection table and no bearing: the time integration
identifies what its first-harmonic balance predicts."""
import numpy as np
import pytest

from physics.rig import Rig, harmonic_balance, simulate
from physics.rig.identification import identify
from physics.support.bearing_kinds import NoBearing, RadialBallBearing, TableBearing
from physics.support.model import SupportModel

REF = SupportModel.reference()
_D = np.linspace(2e-6, 60e-6, 12)
KINDS = {
    "radial": RadialBallBearing(),
    "table": TableBearing(tuple(_D), tuple(REF.bearing.orbit_force(_D + REF.bearing.contact_onset())[0])),
    "none": NoBearing(),
}


@pytest.mark.parametrize("kind", sorted(KINDS))
def test_each_bearing_kind_runs_in_the_rig_and_matches_its_harmonic_balance(kind):
    rig = Rig(support=REF.with_(bearing=KINDS[kind]), settle_s=0.1)
    cond = dict(temperature_C=np.array([30.0, 65.0]), force_N=np.array([1200.0, 2200.0]),
                frequency_Hz=np.array([40.0, 60.0]))
    record = simulate(rig, cond, 0.2)
    hb = harmonic_balance(rig, cond)
    w = 2 * np.pi * cond["frequency_Hz"]
    Z = cond["force_N"] / hb.shaft_phasor
    ident = identify(record.force_N, record.disp_m, record.sample_rate_Hz, cond["frequency_Hz"], record.mass_kg)
    # the rig's own acceptance, 0.5 % (the reference bearing reaches ~1e-4 with 2 steps per sample)
    assert ident.stiffness_N_per_m / (Z.real + rig.support.mass * w**2)[:, None] == pytest.approx(1.0, abs=5e-3)
    assert ident.damping_Ns_per_m / (Z.imag / w)[:, None] == pytest.approx(1.0, abs=5e-3)
    if kind == "none":  # shaft and journal are one body
        assert np.array_equal(record.disp_m, record.journal_disp_m)


def test_a_bearing_without_gap_refuses_a_gap_column():
    rig = Rig(support=REF.with_(bearing=NoBearing()))
    with pytest.raises(ValueError, match="no fit gap"):
        harmonic_balance(rig, dict(temperature_C=[30.0], force_N=[1200.0], frequency_Hz=[40.0], bearing_gap_m=[3e-6]))
