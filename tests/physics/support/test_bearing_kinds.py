"""The radial (deep-groove) bearing, the measured force-deflection table and no bearing: each against a
closed form or a published number, then in the network."""
import numpy as np
import pandas as pd
import pytest
from scipy.special import beta

from physics.numerics.checks import InputError
from physics.support.bearing import FourPointContactBearing
from physics.support.bearing_kinds import J_R_ZERO_CLEARANCE, NoBearing, RadialBallBearing, TableBearing
from physics.support.model import SupportModel
from physics.support.sfd import coefficients

# Harris' radial integral for zero clearance, (1 / 2 pi) int_{-pi/2}^{pi/2} cos^2.5: B(1/2, 7/4) / (2 pi)
J_R_EXACT = beta(0.5, 1.75) / (2.0 * np.pi)
POINTS = pd.DataFrame({"temperature_C": [30.0, 80.0], "force_N": [600.0, 1500.0], "frequency_Hz": [40.0, 120.0]})


@pytest.mark.parametrize("Z", [9, 22])
def test_radial_bearing_with_zero_clearance_is_harris_radial_integral(Z):
    bearing = RadialBallBearing(Z=Z, D_w=12.7e-3, d_m=0.1, gap=0.0)
    delta = np.array([1e-6, 1e-5, 4e-5])
    force = bearing.orbit_force(delta)[0]
    # the orbit mean of the ball sum is the integral to 1e-6 already at 9 balls; Harris' table rounds to 4 digits
    assert force / (Z * bearing.K_n * delta**1.5) == pytest.approx(J_R_EXACT, rel=1e-6)
    assert pytest.approx(J_R_ZERO_CLEARANCE, rel=2e-4) == J_R_EXACT


def test_radial_bearing_stribeck_load_share_of_the_most_loaded_ball():
    # Stribeck with Hertz point contact and zero clearance: Q_max = 4.37 F / Z (Harris), here with 22 balls
    bearing = RadialBallBearing(gap=0.0)
    delta = 2e-5
    force, _ = bearing.radial_force(np.array([delta]), 0.0)  # the load line through a ball
    assert bearing.Z * bearing.K_n * delta**1.5 / force[0] == pytest.approx(4.37, rel=1e-3)


def test_radial_bearing_is_one_contact_of_the_four_point_law_at_angle_zero():
    radial = RadialBallBearing(gap=5e-6)
    four = FourPointContactBearing(alpha0_deg=0.0, gap=5e-6)
    delta = np.array([8e-6, 2e-5])
    assert radial.K_n == four.K_n  # same balls, grooves and pitch: the same Hertz contacts
    assert radial.orbit_force(delta)[0] == pytest.approx(0.5 * four.orbit_force(delta)[0], rel=1e-12)
    assert float(radial.contact_onset()) == pytest.approx(5e-6, rel=1e-12)  # the radial clearance per ball
    got, _tangent = radial.deflection(np.array([300.0, 2000.0]))
    # the tabulated inversion: balls engage one by one (each a delta^1.5 onset), so the Hermite table holds
    # 5e-7 here, not the 1e-9 of the four-point bearing whose contacts all close together
    assert radial.orbit_force(got)[0] == pytest.approx([300.0, 2000.0], rel=2e-6)


def test_table_bearing_passes_through_its_points_and_inverts_itself():
    table = TableBearing(deflection_m=(5e-6, 1e-5, 2e-5, 4e-5), force_N=(300.0, 800.0, 2000.0, 5000.0))
    F, _ = table.orbit_force(np.array(table.deflection_m))
    assert pytest.approx(table.force_N, rel=1e-14) == F
    forces = np.array([10.0, 300.0, 1234.5, 4999.0])
    delta, tangent = table.deflection(forces)
    assert table.orbit_force(delta)[0] == pytest.approx(forces, rel=1e-12)  # 60 bisections: to rounding
    assert np.all(np.diff(delta) > 0) and np.all(tangent > 0)
    with pytest.raises(InputError, match="beyond the bearing's force-deflection table"):
        table.deflection(np.array([6000.0]))
    # the rig's 2-D force and tangent: radial along the displacement, tangent matching finite differences
    x, y, h = 1.2e-5, -0.7e-5, 1e-10
    K = table.tangent_2d(np.array(x), np.array(y))
    fd = np.array([[(table.force_2d(x + h, y)[i] - table.force_2d(x - h, y)[i]) / (2 * h) for i in (0, 1)],
                   [(table.force_2d(x, y + h)[i] - table.force_2d(x, y - h)[i]) / (2 * h) for i in (0, 1)]]).T
    assert pytest.approx(fd, rel=1e-5) == K


def test_no_bearing_leaves_the_parallel_branch_alone():
    model = SupportModel.reference().with_(bearing=NoBearing())
    out = model.evaluate(POINTS)
    assert "bearing_secant_N_per_m" not in out.columns  # a rigid element has no finite stiffness to report
    assert np.all(out.bearing_deflection_m == 0.0) and np.all(out.bearing_share == 0.0)
    # K, C of the support are the cage plus the film at the converged orbit and film temperature
    lub, sfd = model.lubricant, model.sfd
    mu = lub.dynamic_viscosity(out.film_temperature_C.to_numpy())
    K_f, C_f = coefficients(mu, 2 * np.pi * POINTS.frequency_Hz.to_numpy(), out.eccentricity_ratio.to_numpy(),
                            sfd.R, sfd.L, sfd.c, sfd.flavour)
    assert out.stiffness_N_per_m.to_numpy() == pytest.approx(model.cage.K_sc + K_f, rel=1e-12)
    assert out.damping_Ns_per_m.to_numpy() == pytest.approx(C_f, rel=1e-12)
    with pytest.raises(ValueError, match="no bearing gap"):
        model.evaluate(POINTS.assign(bearing_gap_m=3e-6))


def test_a_softer_bearing_lowers_k_in_series_and_a_table_of_the_reference_curve_reproduces_it():
    ref = SupportModel.reference()
    b = ref.bearing
    delta = b.contact_onset() + np.geomspace(1e-7, 1e-4, 400)
    force = b.orbit_force(delta)[0]
    # the reference bearing's own orbit-mean curve, gap float included, as a measured table of 400 points:
    # K within the 0.5 % of support-reference.csv (the cubic between the points and from the origin differs)
    table = TableBearing(deflection_m=tuple(delta), force_N=tuple(force))
    got = ref.with_(bearing=table).evaluate(POINTS)
    want = ref.evaluate(POINTS)
    assert got.stiffness_N_per_m.to_numpy() == pytest.approx(want.stiffness_N_per_m.to_numpy(), rel=5e-3)
    rigid = ref.with_(bearing=NoBearing()).evaluate(POINTS)
    assert np.all(rigid.stiffness_N_per_m > want.stiffness_N_per_m)  # a series bearing only softens


def test_a_compliance_in_series_with_no_bearing_is_that_compliance_alone():
    from physics.effects.base import EffectValues
    from physics.effects.support import InterfaceCompliance

    h = 2e-8  # m/N: a housing fit of 5e7 N/m
    model = SupportModel.reference().with_(bearing=NoBearing())
    soft = model.with_(effects=(EffectValues(InterfaceCompliance(), {"compliance": h}),)).evaluate(POINTS)
    stiff = model.evaluate(POINTS)
    w = 2 * np.pi * POINTS.frequency_Hz.to_numpy()
    Z_p = stiff.stiffness_N_per_m.to_numpy() + 1j * w * stiff.damping_Ns_per_m.to_numpy()
    # the effect acts before the parallel solve only through K_b: the parallel branch is the same, Z_s = Z_p/(1+h Z_p)
    Z_s = Z_p / (1.0 + h * Z_p)
    assert soft.stiffness_N_per_m.to_numpy() == pytest.approx(Z_s.real, rel=1e-9)
    assert soft.damping_Ns_per_m.to_numpy() == pytest.approx(Z_s.imag / w, rel=1e-9)
