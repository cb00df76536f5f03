import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from physics.support.lubricant import Lubricant


def test_vg32_walther_constants_match_the_reference():
    # docs/support-model.md quotes A and B to 7 significant digits
    lub = Lubricant.iso_vg32()
    assert pytest.approx(9.530815, abs=5e-7) == lub.A
    assert pytest.approx(3.746578, abs=5e-7) == lub.B


def test_fit_passes_through_its_two_points():
    lub = Lubricant.from_two_points(40.0, 46.0, 100.0, 6.8)
    # the Walther form is fitted exactly through its two points: round-off only
    assert lub.kinematic_viscosity(np.array([40.0, 100.0])) == pytest.approx([46.0e-6, 6.8e-6], rel=1e-12)


def test_density_and_dynamic_viscosity():
    lub = Lubricant.iso_vg32()
    rho = lub.density(40.0)
    assert rho == pytest.approx(870.0 * (1 - 6.5e-4 * 25.0), rel=1e-14)
    assert lub.dynamic_viscosity(40.0) == pytest.approx(rho * 32.0e-6, rel=1e-12)


def test_viscosity_falls_monotonically_with_temperature():
    T = np.linspace(-10, 150, 200)
    assert np.all(np.diff(Lubricant.iso_vg32().dynamic_viscosity(T)) < 0)


@pytest.mark.parametrize("T", [-40.0, 151.0, np.nan, np.inf])
def test_outside_the_validity_range_is_refused(T):
    with pytest.raises(ValueError, match="temperature_C"):
        Lubricant.iso_vg32().dynamic_viscosity(np.array([50.0, T]))


@given(st.floats(allow_nan=True, allow_infinity=True))
def test_any_temperature_gives_a_finite_value_or_a_clear_error(T):
    lub = Lubricant.iso_vg32()
    try:
        mu = lub.dynamic_viscosity(T)
    except ValueError as error:
        assert "temperature_C" in str(error)
    else:
        assert np.isfinite(mu) and mu > 0


def test_fit_refuses_bad_points():
    with pytest.raises(ValueError, match="differ"):
        Lubricant.from_two_points(40.0, 32.0, 40.0, 5.4)
    with pytest.raises(ValueError, match="fall as the temperature rises"):
        Lubricant.from_two_points(40.0, 5.4, 100.0, 32.0)


def test_an_oil_below_astm_d341s_range_is_fitted_with_a_warning():
    # ISO VG 2: 2.2 cSt at 40 degC, about 1.0 cSt at 100 degC; the two points are met exactly
    with pytest.warns(UserWarning, match="ASTM D341"):
        oil = Lubricant.from_two_points(40.0, 2.2, 100.0, 1.0)
    assert oil.kinematic_viscosity(np.array([40.0, 100.0])) * 1e6 == pytest.approx([2.2, 1.0], rel=1e-12)


def test_a_viscosity_table_is_fitted_by_least_squares_and_a_stray_point_refused():
    # three points on the reference oil's Walther line: the fit returns its constants (to rounding)
    ref = Lubricant.iso_vg32()
    T = np.array([40.0, 70.0, 100.0])
    oil = Lubricant.from_points(np.c_[T, ref.kinematic_viscosity(T) * 1e6])
    assert pytest.approx((ref.A, ref.B), rel=1e-10) == (oil.A, oil.B)
    with pytest.raises(ValueError, match="misses"):
        Lubricant.from_points([[40.0, 32.0], [70.0, 30.0], [100.0, 5.4]])


def test_log_slopes_are_the_derivatives_of_ln_nu_and_ln_rho():
    lub = Lubricant.iso_vg32()
    T = np.array([0.0, 30.0, 80.0, 140.0])
    h = 1e-4
    d_ln_nu, d_ln_rho = lub.log_slopes(T)
    fd_nu = (np.log(lub.kinematic_viscosity(T + h)) - np.log(lub.kinematic_viscosity(T - h))) / (2 * h)
    fd_rho = (np.log(lub.density(T + h)) - np.log(lub.density(T - h))) / (2 * h)
    # central differences with h = 1e-4 K are accurate to ~1e-8 relative here
    np.testing.assert_allclose(d_ln_nu, fd_nu, rtol=1e-6)
    np.testing.assert_allclose(d_ln_rho, fd_rho, rtol=1e-6)
