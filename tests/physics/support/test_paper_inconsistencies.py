"""The paper's inconsistencies (docs/support-model.md, "What the paper gets wrong"), each verified in numbers."""
import numpy as np
import pytest

from physics.support import sfd
from physics.support.bearing import FourPointContactBearing
from physics.support.cage import beam_formula_stiffness
from physics.support.cage.fe import CageGeometry
from physics.support.model import SupportModel
from physics.support.reference import CAGE_STIFFNESS_N_PER_M, CLEARANCE_M, RIG_MASS_KG

MU, R, L, C = 0.025, 0.10088, 0.019, 0.15e-3


def test_eq2_as_printed_lacks_omega_and_has_eps_squared():
    # printed: K = mu R L^3 / c^3 * 2 eps^2 / (1 - eps^2)^2 (units N s/m). The pressure integral of
    # Eq. 1 on a circular orbit gives K = 2 mu R L^3 omega eps / (c^3 (1 - eps^2)^2): printed * omega / eps
    eps = 0.5
    printed = MU * R * L**3 / C**3 * 2 * eps**2 / (1 - eps**2) ** 2
    for omega in (2 * np.pi * 40, 2 * np.pi * 120):
        K, _ = sfd.orbit_coefficients_from_pressure(MU, omega, eps, R, L, C)
        assert pytest.approx(printed * omega / eps, rel=1e-6) == K  # adaptive quadrature tolerance


def test_eq5_correction_factor_is_not_dimensionless():
    g = CageGeometry()
    n, E, b, h, Lb = g.n_bars, g.E, g.bar_width, g.bar_thickness, g.bar_length
    si = beam_formula_stiffness(n, E, b, h, Lb)
    # the same formula in mm and N/mm^2 (k = 1 / (1 + 2 b h / L)^3 with b h / L in mm), back to N/m
    mm = beam_formula_stiffness(n, E * 1e-6, b * 1e3, h * 1e3, Lb * 1e3) * 1e3
    assert si == pytest.approx(4.06e7, rel=2e-3)  # the paper's 4.06e7 (the stand-in length is fitted to it)
    assert mm == pytest.approx(2.70e7, rel=5e-3)  # a third lower in other units: k carries a length


def test_240_percent_bearing_hardening_is_out_of_reach_of_hertz_contact():
    # a secant F / delta: delta grows with F, so K(3200) / K(1200) <= 3200 / 1200 = 2.667 (+167 %), for any gap
    forces = np.array([1200.0, 3200.0])
    changes = []
    for gap in (0.0, 6e-6, 20e-6, 50e-6, 100e-6, 200e-6):
        delta, _ = FourPointContactBearing(gap=gap).deflection(forces)
        changes.append(100 * ((forces[1] / delta[1]) / (forces[0] / delta[0]) - 1))
    assert max(changes) < 100 * (3200 / 1200 - 1)  # +166.7 %, approached as the gap dominates the deflection
    assert max(changes) == pytest.approx(157.6, abs=0.5)  # 200 um: the closest, still far short of +240 %
    assert changes[1] == pytest.approx(90.8, abs=0.5)  # the reference gap, 6 um: +91 %


def test_15_percent_film_stiffness_change_contradicts_k_growing_as_fast_as_eps():
    # dlnK/dln eps = 1 + 4 eps^2 / (1 - eps^2) >= 1; force control: F = e (K_sc + K_sfd(e)), so F from
    # 1200 to 3200 N needs eps to grow (K_sc dominates) and K_sfd grows more than eps does
    out = SupportModel.reference().evaluate(np.array([[30.0, 1200.0, 40.0], [30.0, 3200.0, 40.0]]))
    eps_ratio = out.eccentricity_ratio.iloc[1] / out.eccentricity_ratio.iloc[0]
    k_ratio = out.sfd_stiffness_N_per_m.iloc[1] / out.sfd_stiffness_N_per_m.iloc[0]
    assert eps_ratio > 1.15 and k_ratio > eps_ratio  # +15 % would need the orbit to grow less than 15 %
    assert 100 * (k_ratio - 1) == pytest.approx(404.0, abs=1.0)  # the reference configuration: +404 %


def test_static_load_of_a_horizontal_rig_would_sag_the_cage_by_0p9_c():
    weight = RIG_MASS_KG * 9.81
    assert weight == pytest.approx(3.06e3, rel=2e-3)
    assert weight / CAGE_STIFFNESS_N_PER_M / CLEARANCE_M == pytest.approx(0.90, abs=0.01)  # so centring is assumed
