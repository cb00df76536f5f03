import numpy as np
import pytest

from physics.support import sfd
from physics.support.lubricant import Lubricant

R, L, c = 0.10088, 0.019, 0.15e-3
MU = Lubricant.iso_vg32().dynamic_viscosity(30.0)


@pytest.mark.parametrize("eps", [0.05, 0.3, 0.6, 0.9])
def test_pi_film_closed_forms_match_the_integrated_pressure_field(eps):
    omega = 2 * np.pi * 40.0
    K, C = sfd.coefficients(MU, omega, eps, R, L, c, "pi")
    K_num, C_num = sfd.orbit_coefficients_from_pressure(MU, omega, eps, R, L, c, "pi")
    # adaptive quadrature to 1e-12: the closed forms must hold to the acceptance's 1e-6
    assert K_num == pytest.approx(K, rel=1e-6)
    assert C_num == pytest.approx(C, rel=1e-6)


@pytest.mark.parametrize("eps", [0.2, 0.7])
def test_2pi_film_closed_forms_match_the_integrated_pressure_field(eps):
    omega = 2 * np.pi * 80.0
    K, C = sfd.coefficients(MU, omega, eps, R, L, c, "2pi")
    K_num, C_num = sfd.orbit_coefficients_from_pressure(MU, omega, eps, R, L, c, "2pi")
    assert K == 0.0
    assert abs(K_num) < 1e-6 * C * omega  # the full film has no radial force on a centred orbit
    assert C_num == pytest.approx(C, rel=1e-6)


def test_vectorised_film_forces_match_the_closed_forms():
    # journal at (e, 0) moving +y at omega e: force (-K e, -C omega e); Gauss-Legendre with 48
    # nodes on a smooth integrand is accurate far below 1e-6 for eps <= 0.8
    eps = np.array([0.1, 0.4, 0.8])
    omega = 2 * np.pi * 120.0
    e = eps * c
    Fx, Fy = sfd.film_forces(e, 0 * e, 0 * e, omega * e, MU, R, L, c)
    K, C = sfd.coefficients(MU, omega, eps, R, L, c, "pi")
    np.testing.assert_allclose(-Fx / e, K, rtol=1e-6)
    np.testing.assert_allclose(-Fy / (omega * e), C, rtol=1e-6)


def test_film_force_is_rotation_invariant():
    # the same orbit state rotated by 1 rad gives the rotated force: no preferred direction
    e, v, a = 0.5 * c, 0.02, 1.0
    Fx0, Fy0 = sfd.film_forces(e, 0.0, 0.0, v, MU, R, L, c)
    rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    (x, y), (vx, vy) = rot @ [e, 0.0], rot @ [0.0, v]
    Fx1, Fy1 = sfd.film_forces(x, y, vx, vy, MU, R, L, c)
    np.testing.assert_allclose([Fx1, Fy1], rot @ [Fx0, Fy0], rtol=1e-10)


def test_paper_flavour_is_the_small_motion_form():
    eps = 0.4
    _, C = sfd.coefficients(MU, 1.0, eps, R, L, c, "paper")
    expected = MU * R * L**3 / c**3 * np.pi * (1 + 2 * eps**2) / (2 * (1 - eps**2) ** 2.5)
    assert pytest.approx(expected, rel=1e-14) == C


def test_thermal_balance_of_the_reference_point():
    # 30 degC, 1200 N, 40 Hz row of support-reference.csv: C = 16479.3, e = 4.89394e-5
    rho = Lubricant.iso_vg32().density(30.1828)
    P = sfd.dissipated_power(16479.3, 2 * np.pi * 40, 4.89394e-5)
    rise = sfd.film_temperature_rise(P, rho, 1900.0, 0.5e-3 / 60)
    assert rise == pytest.approx(0.1828, rel=5e-3)  # the csv gives the film temperature to 6 digits


def test_eccentricity_limit_is_enforced():
    with pytest.raises(ValueError, match=r"eccentricity_ratio.*\[0, 0.95\)"):
        sfd.check_eccentricity(np.array([0.3, 0.95]))
    with pytest.raises(ValueError, match="flavour"):
        sfd.SqueezeFilmDamper(flavour="long")


@pytest.mark.parametrize("flavour", ["pi", "2pi", "paper"])
def test_eccentricity_slopes_are_the_log_derivatives_of_the_coefficients(flavour):
    eps = np.array([0.05, 0.3, 0.6, 0.9])
    h = 1e-6 * eps
    K0, C0 = sfd.coefficients(0.02, 250.0, eps, 0.1, 0.02, 1.5e-4, flavour)
    K1, C1 = sfd.coefficients(0.02, 250.0, eps + h, 0.1, 0.02, 1.5e-4, flavour)
    s_K, s_C = sfd.eccentricity_slopes(eps, flavour)
    # forward differences of ln K, ln C in ln eps: O(h) = 1e-6 relative truncation
    np.testing.assert_allclose(s_C, np.log(C1 / C0) / np.log1p(h / eps), rtol=1e-5)
    if flavour != "2pi":
        np.testing.assert_allclose(s_K, np.log(K1 / K0) / np.log1p(h / eps), rtol=1e-5)
