"""Virtual rig: component forces, harmonic balance, linear limit against the closed form, nonlinear run."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from physics.rig import (
    Film,
    Rig,
    ball_force,
    film_force,
    harmonic_balance,
    linear_coefficients,
    linear_impedance,
    simulate,
    step_counts,
)
from physics.rig.identification import identify
from physics.support.bearing import FourPointContactBearing
from physics.support.sfd import coefficients, film_forces

SEED = dict(temperature_C=np.array([30.0, 65.0, 100.0, 30.0, 30.0]), force_N=np.array([1200.0, 1200, 1200, 2200, 3200]),
            frequency_Hz=40.0)


def test_ball_force_equals_the_bearing_module():
    b = FourPointContactBearing()
    rng = np.random.default_rng(0)
    x, y = rng.normal(0, 2e-5, (2, 200))
    gap = rng.uniform(0, 1e-5, 200)
    got, ref = ball_force(x, y, b, gap), b.force_2d(x, y, gap)
    assert np.allclose(got, ref, rtol=1e-12, atol=1e-9)  # the same formula without the stiffness terms


def test_film_force_equals_the_sfd_module_and_the_closed_form():
    rng = np.random.default_rng(1)
    c = 1.5e-4
    r, ang = rng.uniform(0, 0.8 * c, 100), rng.uniform(0, 2 * np.pi, 100)
    x, y = r * np.cos(ang), r * np.sin(ang)
    vx, vy = rng.normal(0, 0.05, (2, 100))
    mu = np.full(100, 0.02)
    got = film_force(x, y, vx, vy, mu, np.full(100, c), Film(0.10088, 0.019, "pi", 24))
    ref = film_forces(x, y, vx, vy, mu, 0.10088, 0.019, c, "pi", 24)
    assert np.allclose(got, ref, rtol=1e-10, atol=1e-9)  # same quadrature, built without trig calls
    # centred circular orbit: -K e radially, -C omega e tangentially (16 nodes: 1e-8 at eps 0.7)
    e, w = 0.7 * c, 251.3
    fx, fy = film_force(np.array([e]), np.array([0.0]), np.array([0.0]), np.array([w * e]), 0.02, np.array([c]),
                        Film(0.10088, 0.019, "pi", 16))
    K, C = coefficients(0.02, w, 0.7, 0.10088, 0.019, c, "pi")
    assert -fx[0] / e == pytest.approx(K, rel=1e-7) and -fy[0] / (w * e) == pytest.approx(C, rel=1e-7)


def test_harmonic_balance_linear_laws_is_the_closed_form():
    rig = Rig(bearing_law="linear", film_law="linear", thermal=False)
    cond = dict(temperature_C=np.array([30.0, 80.0]), force_N=np.array([1200.0, 3000.0]),
                frequency_Hz=np.array([40.0, 150.0]))
    hb = harmonic_balance(rig, cond)
    K_b, K_sfd, C_sfd = linear_coefficients(rig, cond)
    w = 2 * np.pi * cond["frequency_Hz"]
    Z, _, _ = linear_impedance(w, rig.support.mass, rig.journal_mass, K_b, rig.support.cage.K_sc, K_sfd, C_sfd)
    assert np.allclose(cond["force_N"] / hb.shaft_phasor, Z, rtol=1e-9)  # bisection to ~1e-13 in logit(eps)


def test_harmonic_balance_on_the_seed_matrix_is_self_consistent():
    rig = Rig()
    hb = harmonic_balance(rig, SEED)
    assert hb.converged.all()
    lub, s = rig.support.lubricant, rig.support
    e = np.abs(hb.journal_phasor)
    w = 2 * np.pi * 40.0
    rho = lub.density(hb.film_temperature_C)
    # thermal balance T_f = T_s + C (w e)^2 / (rho c_p Q), to the fixed-point iterations' ~1e-9 K
    rise = hb.C_sfd * (w * e) ** 2 / (rho * lub.c_p * s.oil_flow)
    assert np.allclose(hb.film_temperature_C, SEED["temperature_C"] + rise, atol=1e-6)
    # near resonance the orbit is amplified: the support carries more than the shaker force
    support_force = np.abs(hb.K_b * (hb.shaft_phasor - hb.journal_phasor))
    assert np.all(support_force > 1.8 * SEED["force_N"])


def test_linear_rig_identifies_the_analytic_series_network_to_0p5_percent():
    rig = Rig(bearing_law="linear", film_law="linear", thermal=False, settle_s=0.05)
    cond = dict(temperature_C=np.array([30.0, 100.0, 30.0]), force_N=np.array([1200.0, 1200.0, 3200.0]),
                frequency_Hz=np.array([40.0, 40.0, 150.0]))
    record = simulate(rig, cond, 0.3)
    K_b, K_sfd, C_sfd = linear_coefficients(rig, cond)
    w = 2 * np.pi * cond["frequency_Hz"]
    _, K, C = linear_impedance(w, rig.support.mass, rig.journal_mass, K_b, rig.support.cage.K_sc, K_sfd, C_sfd)
    ident = identify(record.force_N, record.disp_m, record.sample_rate_Hz, cond["frequency_Hz"], record.mass_kg)
    # acceptance 0.5 %; RK4 at ~4 steps per sample gives ~1e-5
    assert np.allclose(ident.stiffness_N_per_m / K[:, None], 1.0, atol=5e-3)
    assert np.allclose(ident.damping_Ns_per_m / C[:, None], 1.0, atol=5e-3)
    assert np.allclose(ident.stiffness_N_per_m / K[:, None], 1.0, atol=1e-4)  # what it actually reaches


def test_nonlinear_rig_matches_its_harmonic_balance():
    rig = Rig(settle_s=0.05)
    cond = dict(temperature_C=np.array([30.0]), force_N=np.array([1200.0]), frequency_Hz=np.array([40.0]))
    record = simulate(rig, cond, 0.15)
    hb = harmonic_balance(rig, cond)
    ident = identify(record.force_N, record.disp_m, record.sample_rate_Hz, 40.0, record.mass_kg)
    Z_hb = cond["force_N"] / hb.shaft_phasor
    w = 2 * np.pi * 40.0
    # the first harmonic carries all but ~1e-5 (ripple and harmonics); 1e-3 leaves room for the short record
    assert ident.stiffness_N_per_m[0, 0] == pytest.approx(Z_hb.real[0] + rig.support.mass * w**2, rel=1e-3)
    assert ident.damping_Ns_per_m[0, 0] == pytest.approx(Z_hb.imag[0] / w, rel=1e-3)
    assert ident.stiffness_N_per_m[0, 1] == pytest.approx(ident.stiffness_N_per_m[0, 0], rel=1e-3)  # isotropic
    assert record.film_temperature_C[0] == pytest.approx(hb.film_temperature_C[0], abs=0.05)
    assert record.max_eccentricity_ratio[0] == pytest.approx(np.abs(hb.journal_phasor[0]) / 1.5e-4, rel=2e-3)


@pytest.mark.parametrize("changes,match", [
    (dict(force_N=-5.0), "force_N"),
    (dict(temperature_C=400.0), "temperature_C"),
    (dict(frequency_Hz=np.nan), "frequency_Hz"),
    (dict(clearance_m=0.0), "clearance_m"),
])
def test_bad_conditions_are_refused(changes, match):
    cond = dict(temperature_C=30.0, force_N=1200.0, frequency_Hz=40.0, **{})
    cond.update(changes)
    with pytest.raises(ValueError, match=match):
        simulate(Rig(), cond, 0.1)


def test_missing_condition_column_and_bad_rig_settings():
    with pytest.raises(ValueError, match="frequency_Hz"):
        simulate(Rig(), dict(temperature_C=30.0, force_N=1200.0), 0.1)
    with pytest.raises(ValueError, match="journal_mass"):
        Rig(journal_mass=0.0)
    with pytest.raises(ValueError, match="film_law"):
        Rig(film_law="full")


def test_film_damping_matrix_is_minus_the_velocity_jacobian():
    from physics.rig import film_damping_matrix

    rng = np.random.default_rng(4)
    c = np.full(6, 1.5e-4)
    x, y = rng.normal(0, 4e-5, (2, 6))
    vx, vy = rng.normal(0, 0.05, (2, 6))
    mu = np.full(6, 0.02)
    D = film_damping_matrix(x, y, vx, vy, mu, c, Film(0.10088, 0.019, "pi", 16))
    F = np.stack(film_force(x, y, vx, vy, mu, c, Film(0.10088, 0.019, "pi", 16)), -1)
    # the pi film is homogeneous of degree one in v: F = -D v exactly (round-off)
    assert np.allclose(F, -np.einsum("bij,bj->bi", D, np.stack([vx, vy], -1)), rtol=1e-12, atol=1e-9)
    step = 1e-7
    Fp = np.stack(film_force(x, y, vx + step, vy, mu, c, Film(0.10088, 0.019, "pi", 16)), -1)
    # forward difference, error ~ step / |v| ~ 1e-6
    assert np.allclose((Fp - F) / step, -D[:, :, 0], rtol=1e-5, atol=1e-6 * np.abs(D).max())



_bad = st.one_of(st.just(np.nan), st.just(np.inf), st.floats(-1e4, 0.0))


@settings(max_examples=25, deadline=None)
@given(column=st.sampled_from(["force_N", "frequency_Hz", "clearance_m", "cage_stiffness_N_per_m"]), value=_bad)
def test_simulate_refuses_garbage_before_integrating(column, value):
    cond = dict(temperature_C=30.0, force_N=1200.0, frequency_Hz=40.0)
    cond[column] = value
    with pytest.raises(ValueError, match=column):
        simulate(Rig(), cond, 0.1)


def test_harmonic_balance_reports_the_zero_contact_state_above_resonance():
    # at 120 Hz, 1200 N the free shaft orbit F / (m w^2) = 6.8 um is inside the 7.3 um contact onset:
    # no ball touches, the balls carry nothing, the shaft moves as a free mass (closed form)
    rig = Rig()
    f = np.array([40.0, 120.0])
    hb = harmonic_balance(rig, dict(temperature_C=30.0, force_N=1200.0, frequency_Hz=f))
    free = 1200.0 / (rig.support.mass * (2 * np.pi * 120.0) ** 2)
    assert free < float(rig.support.bearing.contact_onset())
    assert list(hb.in_contact) == [True, False]
    assert hb.K_b[1] == 0.0 and hb.journal_phasor[1] == 0.0  # exactly: an open contact has no stiffness
    assert hb.shaft_phasor[1] == pytest.approx(-free, rel=1e-12)
    assert hb.K_b[0] > 1e8  # in contact at the test frequency


def test_a_condition_runs_the_same_whatever_its_batch():
    # each condition integrates with its own step count: a hot, high-force, soft-cage corner needs 3
    # steps per sample, the others 2; the batch's worst condition used to set the step of all, which
    # moved a batch-mate's orbit by 3e-4-5e-4 of its size (and K by 2e-3 of its spread over the box).
    # Now a condition's signals in the batch equal its lone run to rounding (1e-15 measured; 1e-12
    # allows for the batch-size-dependent order of the film's sums)
    rig = Rig()
    c, k = rig.support.sfd.c, rig.support.cage.K_sc
    conditions = dict(temperature_C=np.array([100.0, 30.0, 60.0]), force_N=np.array([3200.0, 1200.0, 2000.0]),
                      frequency_Hz=np.full(3, 40.0), clearance_m=np.array([0.97, 1.03, 1.0]) * c,
                      cage_stiffness_N_per_m=np.array([0.925, 1.075, 1.0]) * k)
    batch = simulate(rig, conditions, 0.05)
    np.testing.assert_array_equal(batch.condition_substeps, [3, 2, 2])  # the mixed case is exercised
    np.testing.assert_array_equal(step_counts(rig, conditions), batch.condition_substeps)  # without integrating
    assert batch.substeps == 3
    for j in range(3):
        alone = simulate(rig, {name: value[j:j + 1] for name, value in conditions.items()}, 0.05)
        assert alone.substeps == batch.condition_substeps[j]
        scale = np.abs(alone.disp_m).max()
        np.testing.assert_allclose(batch.disp_m[j], alone.disp_m[0], rtol=0, atol=1e-12 * scale)
        np.testing.assert_allclose(batch.journal_disp_m[j], alone.journal_disp_m[0], rtol=0,
                                   atol=1e-12 * np.abs(alone.journal_disp_m).max())
