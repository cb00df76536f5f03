"""Drivetrain connection elements against closed forms."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import Akima1DInterpolator

from physics.drivetrain.components import (
    BallBearing,
    Bushing,
    StiffnessCurve,
    contact_tangent_stiffness,
    mesh_stiffness_per_width,
)
from physics.support.bearing import combined_load_constant, hertz_contact

B = BallBearing()


def test_ball_constant_is_the_hertz_series_constant():
    gamma = B.D_w * np.cos(B.alpha) / B.d_m
    Ki = hertz_contact(B.D_w * (1 - gamma) / 2, B.f_i * B.D_w / (2 * B.f_i - 1), B.E, B.nu).load_constant
    Ko = hertz_contact(B.D_w * (1 + gamma) / 2, B.f_o * B.D_w / (2 * B.f_o - 1), B.E, B.nu).load_constant
    assert B.K_n == pytest.approx(combined_load_constant(Ki, Ko), rel=1e-12)


def test_stiffness_at_preload_matches_closed_forms():
    K = B.stiffness(0.0, 0.0)
    k_ball = 1.5 * B.K_n * np.sqrt(B.delta_0)  # every contact at delta_0
    s, c, R = np.sin(B.alpha), np.cos(B.alpha), B.d_m / 2
    # two rows of Z contacts: sum cos^2 phi = Z / 2 per row
    assert K[0, 0] == pytest.approx(2 * B.Z * k_ball * s**2, rel=1e-9)  # axial
    assert K[1, 1] == pytest.approx(B.Z * k_ball * c**2, rel=1e-9)  # radial
    assert K[4, 4] == pytest.approx(B.Z * k_ball * (R * s) ** 2, rel=1e-9)  # tilt
    assert K[3, 3] == 0.0  # no torsion (Table 1: 5 DOF)
    # the preload itself: Z K_n delta_0^1.5 sin(alpha) per row
    assert B.Z * B.K_n * B.delta_0**1.5 * s == pytest.approx(B.preload_N, rel=1e-12)


def test_static_equilibrium_and_tangent_by_finite_difference():
    Fy, Fz = np.array([300.0, 1500.0]), np.array([-200.0, 400.0])
    u, _k = B.solve(Fy, Fz)
    g = B.directions()[:, :3]

    def force(v):
        return (B.K_n * np.maximum(B.delta_0 + v @ g.T, 0.0) ** 1.5) @ g

    for i in range(2):
        np.testing.assert_allclose(force(u[i]), [0.0, Fy[i], Fz[i]], atol=1e-8 * 1500)  # Newton tolerance
        h = 1e-10
        fd = np.column_stack([(force(u[i] + h * e) - force(u[i] - h * e)) / (2 * h) for e in np.eye(3)])
        Kt = B.stiffness(Fy[i], Fz[i])[:3, :3]
        np.testing.assert_allclose(Kt, fd, rtol=1e-4, atol=1e-4 * np.abs(fd).max())  # central difference error


def test_batch_equals_single_and_stiffening_at_high_load():
    loads = np.array([10.0, 500.0, 3000.0, 8000.0])
    kr, ka = B.radial_axial_stiffness(loads)
    single = np.array([B.radial_axial_stiffness(np.array([v]))[0][0] for v in loads])
    np.testing.assert_allclose(kr, single, rtol=1e-12)
    assert kr[-1] > kr[-2] > kr[1]  # Hertz stiffening once the opposite balls have unloaded
    assert np.all(ka > 0)


def test_mesh_stiffness_iso_low_load_and_saturation():
    c_max, w_ref = 1.4e10, 1e5
    w = np.array([1e2, 1e3, 1e7, 1e9])
    c = mesh_stiffness_per_width(w, c_max, w_ref)
    np.testing.assert_allclose(c[:2], c_max * (w[:2] / w_ref) ** 0.25, rtol=3e-3)  # ISO 6336 (w/100)^0.25, w << w_ref
    assert c[-1] == pytest.approx(c_max, rel=1e-4)  # saturated
    assert np.all(np.diff(c) > 0)


def test_akima_curve_is_scipys_and_rejects_outside_range():
    curve = StiffnessCurve("freewheel", (0.5, 2.0, 10.0, 50.0, 150.0), (1e3, 2e3, 5e3, 1.5e4, 3e4), "N m")
    T = np.array([0.5, 1.0, 7.0, 120.0])
    ref = Akima1DInterpolator(np.array(curve.load), np.array(curve.stiffness))(T)
    np.testing.assert_allclose(curve(T), ref, rtol=1e-14)
    assert curve(2.0) == pytest.approx(2e3, rel=1e-14)  # passes through its points
    with pytest.raises(ValueError, match=r"freewheel load .*outside the valid range \[0.5, 150\] N m"):
        curve(np.array([1.0, 151.0]))


def test_contact_tangent_matches_derivative():
    k, b, F = 1.7e10, 1.5, np.array([100.0, 1000.0])
    u = (F / k) ** (1 / b)
    h = 1e-6 * u
    fd = (k * (u + h) ** b - k * (u - h) ** b) / (2 * h)
    np.testing.assert_allclose(contact_tangent_stiffness(F, k, b), fd, rtol=1e-8)


@settings(max_examples=25, deadline=None)
@given(st.floats(max_value=0.0, allow_nan=False))
def test_negative_inputs_rejected(bad):
    with pytest.raises(ValueError):
        mesh_stiffness_per_width(np.array([1e3, bad]))
    with pytest.raises(ValueError):
        contact_tangent_stiffness(np.array([bad]), 1e9, 1.5)
    with pytest.raises(ValueError):
        StiffnessCurve("chain", (1.0, 2.0, 3.0), (1e5, bad, 3e5))
    with pytest.raises(ValueError):
        Bushing(k_translation=(1e8, bad, 1e8))
    with pytest.raises(ValueError):
        BallBearing(preload_N=bad)


def test_nan_load_rejected():
    with pytest.raises(ValueError, match="radial_load_y"):
        B.solve(np.array([np.nan]), np.array([0.0]))
