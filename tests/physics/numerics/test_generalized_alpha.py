"""Generalised-alpha integrator: order of accuracy, algorithmic damping, equivalences, bad input."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from physics.numerics.generalized_alpha import (
    GeneralizedAlpha,
    InitialState,
    IntegratorSettings,
    _one_step,
    _step_matrices,
    integrate,
)

SCHEMES = {
    "chung-hulbert 0.8": GeneralizedAlpha.chung_hulbert(0.8),
    "chung-hulbert 0.5": GeneralizedAlpha.chung_hulbert(0.5),
    "hht 0.1": GeneralizedAlpha.hht(0.1),
    "trapezoidal": GeneralizedAlpha.chung_hulbert(1.0),
}


def sdof_exact(t, w, zeta, Om, F):
    """Forced, damped SDOF from rest: x'' + 2 zeta w x' + w^2 x = F cos(Om t), x(0) = x'(0) = 0."""
    wd = w * np.sqrt(1 - zeta**2)
    H = F / (w**2 - Om**2 + 2j * zeta * w * Om)
    X, ph = abs(H), np.angle(H)
    A = -X * np.cos(ph)
    B = (zeta * w * A + X * Om * np.sin(ph)) / wd
    return X * np.cos(Om * t + ph) + np.exp(-zeta * w * t) * (A * np.cos(wd * t) + B * np.sin(wd * t))


@pytest.mark.parametrize("name", SCHEMES)
def test_second_order_convergence(name):
    w, zeta, Om, F = 2 * np.pi * 5.0, 0.02, 2 * np.pi * 3.0, 1.0
    steps = np.array([100, 200, 400, 800])
    errors = []
    for n in steps:
        r = integrate(
            np.eye(1),
            [[2 * zeta * w]],
            [[w * w]],
            [[1.0]],
            lambda t: F * np.cos(Om * t)[:, None],
            1.0 / n,
            n + 1,
            settings=IntegratorSettings(scheme=SCHEMES[name]),
        )
        errors.append(np.max(np.abs(r.q[:, 0] - sdof_exact(r.t, w, zeta, Om, F))))
    slope = -np.polyfit(np.log(steps), np.log(errors), 1)[0]
    assert abs(slope - 2.0) < 0.1  # the acceptance: second order within 0.1


def free_decay(scheme, omega_h, cycles=40, steps_per_output=1):
    """Undamped unit SDOF released from q = 1: per-step amplitude ratio and period from the simulation."""
    w = 1.0
    h = omega_h / w
    n = int(cycles * 2 * np.pi / omega_h) + 1
    r = integrate(
        np.eye(1), [[0.0]], [[w * w]], np.zeros((1, 1)), lambda t: np.zeros((t.size, 1)), h, n,
        settings=IntegratorSettings(scheme=scheme), initial=InitialState(q0=[1.0]),
    )
    q = r.q[:, 0]
    # energy-like amplitude from q and v: exact for a harmonic of frequency w_bar ~ w, fit its log decay
    amp = np.hypot(q, r.v[:, 0] / w)
    rate = -np.polyfit(r.t, np.log(amp), 1)[0]  # xi_bar * w_bar
    # period: interpolated upward zero crossings of q
    s = np.flatnonzero((q[:-1] < 0) & (q[1:] >= 0))
    tz = r.t[s] - q[s] * h / (q[s + 1] - q[s])
    period = np.mean(np.diff(tz))
    w_bar = 2 * np.pi / period
    return rate / w_bar, period / (2 * np.pi / w) - 1


@pytest.mark.parametrize("name", ["chung-hulbert 0.8", "chung-hulbert 0.5", "hht 0.1"])
@pytest.mark.parametrize("omega_h", [0.3, 0.8])
def test_algorithmic_damping_and_period_match_the_scheme(name, omega_h):
    scheme = SCHEMES[name]
    xi_sim, period_sim = free_decay(scheme, omega_h)
    theory = scheme.algorithmic_properties(omega_h).iloc[0]
    # the simulated decay and period follow the principal roots of the scheme's amplification
    # matrix; 3 % covers the small spurious-root transient and the zero-crossing interpolation
    assert xi_sim == pytest.approx(theory.damping_ratio, rel=0.03)
    assert period_sim == pytest.approx(theory.period_error, rel=0.03)


@pytest.mark.parametrize(
    "scheme, rho",
    [
        (GeneralizedAlpha.chung_hulbert(0.8), 0.8),
        (GeneralizedAlpha.chung_hulbert(0.3), 0.3),
        (GeneralizedAlpha.hht(0.1), 0.9 / 1.1),
        (GeneralizedAlpha.hht(0.3), 0.7 / 1.3),
    ],
)
def test_high_frequency_spectral_radius(scheme, rho):
    # closed forms: rho_inf = af / (1 - af) (Chung-Hulbert), (1 - alpha) / (1 + alpha) (HHT)
    assert scheme.rho_inf == pytest.approx(rho, abs=3e-4)  # evaluated at omega h = 1e6 (see below)
    # and the implementation: the one-step matrix that integrate() uses, for omega h = 1e5
    lu, R = _step_matrices(np.eye(1), np.zeros((1, 1)), np.array([[1e10]]), 1.0, scheme)
    A, _, _ = _one_step(lu, R, np.eye(1), 1.0, scheme)
    # 2e-3: Chung-Hulbert's root is triple at infinity, so a finite omega h splits it by ~ (omega h)^(-2/3)
    assert np.abs(np.linalg.eigvals(A)).max() == pytest.approx(rho, rel=2e-3)
    # and a simulated stiff mode dies at that rate (the root is repeated, so compare over many steps)
    r = integrate(
        np.eye(1),
        [[0.0]],
        [[1e10]],
        np.zeros((1, 1)),
        lambda t: np.zeros((t.size, 1)),
        1.0,
        400,
        settings=IntegratorSettings(scheme=scheme),
        initial=InitialState(q0=[1.0]),
    )
    rate = np.exp(np.log(abs(r.q[399, 0] / r.q[199, 0])) / 200)
    assert rate == pytest.approx(rho, rel=0.01)  # 1 %: the repeated root adds a factor (n + 200)^2 / n^2


def test_low_frequency_accuracy_of_the_damping():
    # second-order schemes dissipate like (omega h)^3: halving omega h divides xi_bar by ~8
    for scheme in (GeneralizedAlpha.chung_hulbert(0.8), GeneralizedAlpha.hht(0.1)):
        xi = scheme.algorithmic_properties([0.05, 0.1]).damping_ratio.to_numpy()
        assert np.log2(xi[1] / xi[0]) == pytest.approx(3.0, abs=0.1)


def chain(n=6, seed=0):
    rng = np.random.default_rng(seed)
    m = rng.uniform(0.5, 2.0, n)
    k = rng.uniform(1e4, 1e6, n)
    K = np.diag(k + np.r_[k[1:], 0.0]) - np.diag(k[1:], 1) - np.diag(k[1:], -1)
    return np.diag(m), 1e-4 * K + 0.5 * np.diag(m), K


def test_lifted_substeps_equal_plain_steps():
    M, C, K = chain()
    B = np.zeros((6, 2))
    B[0, 0], B[3, 1] = 1.0, 1.0

    def u(t):
        return np.stack([np.sin(300 * t + 2 * t**2), np.cos(1000 * t)], -1)

    eight = IntegratorSettings(substeps=8)
    lifted = integrate(M, C, K, B, u, 1e-3, 600, settings=eight)
    fine = integrate(M, C, K, B, u, 1e-3 / 8, 8 * 599 + 1, settings=IntegratorSettings(substeps=1))
    stepped = integrate(M, C, K, B, u, 1e-3, 600, settings=eight, schedule=lambda t: (K, C))
    segments = integrate(M, C, K, B, u, 1e-3, 600, settings=IntegratorSettings(substeps=8, update_every=50),
                         schedule=lambda t: (K, C))
    scale = np.abs(fine.q).max()
    # the same arithmetic reordered: agreement to round-off
    assert np.abs(lifted.q - fine.q[::8]).max() < 1e-9 * scale
    assert np.abs(lifted.q - stepped.q).max() < 1e-9 * scale
    assert np.abs(lifted.a - stepped.a).max() < 1e-9 * np.abs(stepped.a).max()
    assert np.abs(lifted.q - segments.q).max() < 1e-9 * scale


@pytest.mark.parametrize("update_every", [None, 10])
def test_schedule_follows_a_stiffness_change(update_every):
    # an undamped SDOF whose stiffness doubles at t = 1 s: afterwards it oscillates at sqrt(2) w
    w = 2 * np.pi * 2.0

    def schedule(t):
        return np.array([[w**2 * (1.0 if t < 1.0 else 2.0)]]), np.zeros((1, 1))

    r = integrate(
        np.eye(1),
        np.zeros((1, 1)),
        [[w**2]],
        np.zeros((1, 1)),
        lambda t: np.zeros((t.size, 1)),
        1e-3,
        4001,
        settings=IntegratorSettings(substeps=4, update_every=update_every),
        schedule=schedule,
        initial=InitialState(q0=[1.0]),
    )
    q, t = r.q[:, 0], r.t
    late = t > 1.5
    s = np.flatnonzero((q[:-1] < 0) & (q[1:] >= 0) & late[:-1])
    period = np.mean(np.diff(t[s]))
    assert period == pytest.approx(2 * np.pi / (np.sqrt(2) * w), rel=2e-3)  # 2e-3: zero-crossing grid 1 ms


def test_segments_of_one_sample_equal_plain_steps():
    M, C, K = chain()
    B = np.zeros((6, 1))
    B[2, 0] = 1.0

    def schedule(t):  # stiffness rising along the run
        return K * (1 + 2 * t), C


    def u(t):
        return np.sin(400 * t)[:, None]

    plain = integrate(M, C, K, B, u, 1e-3, 300, settings=IntegratorSettings(substeps=4), schedule=schedule)
    seg = integrate(M, C, K, B, u, 1e-3, 300, settings=IntegratorSettings(substeps=4, update_every=1),
                    schedule=schedule)
    assert np.abs(plain.q - seg.q).max() < 1e-9 * np.abs(plain.q).max()  # same arithmetic, reordered


@settings(max_examples=25, deadline=None)
@given(rho=st.one_of(st.floats(-10, -1e-9), st.floats(1.0 + 1e-9, 10), st.just(float("nan"))))
def test_bad_spectral_radius_rejected(rho):
    with pytest.raises(ValueError, match="rho_inf"):
        GeneralizedAlpha.chung_hulbert(rho)


@settings(max_examples=25, deadline=None)
@given(alpha=st.one_of(st.floats(-1, -1e-9), st.floats(1 / 3 + 1e-9, 5)))
def test_bad_hht_alpha_rejected(alpha):
    with pytest.raises(ValueError, match="alpha"):
        GeneralizedAlpha.hht(alpha)


def test_bad_inputs_rejected():
    M, C, K = chain(3)
    B = np.ones((3, 1))

    def ok(t):
        return np.zeros((t.size, 1))

    with pytest.raises(ValueError, match="K must be"):
        integrate(M, C, K[:2], B, ok, 1e-3, 10)
    with pytest.raises(ValueError, match="input matrix B"):
        integrate(M, C, K, np.ones((2, 1)), ok, 1e-3, 10)
    with pytest.raises(ValueError, match="dt"):
        integrate(M, C, K, B, ok, -1e-3, 10)
    with pytest.raises(ValueError, match="substeps"):
        integrate(M, C, K, B, ok, 1e-3, 10, settings=IntegratorSettings(substeps=0))
    with pytest.raises(ValueError, match="inputs"):
        integrate(M, C, K, B, lambda t: np.full((t.size, 1), np.nan), 1e-3, 10)
    with pytest.raises(ValueError, match=r"inputs\(t\) must return"):
        integrate(M, C, K, B, lambda t: np.zeros((t.size, 2)), 1e-3, 10)
    K_bad = K.copy()
    K_bad[0, 0] = np.inf
    with pytest.raises(ValueError, match="K"):
        integrate(M, C, K_bad, B, ok, 1e-3, 10)


def test_settings_refuse_what_the_integrator_cannot_take():
    from physics.numerics.checks import InputError

    for kwargs, field in ((dict(substeps=1.5), "substeps"), (dict(update_every=0), "update_every"),
                          (dict(observe=np.ones(3)), "observe"), (dict(scheme="hht"), "scheme")):
        with pytest.raises(InputError, match=field):
            IntegratorSettings(**kwargs)
    with pytest.raises(InputError, match="q0"):
        InitialState(q0=[[1.0]])
    with pytest.raises(InputError, match="v0"):
        InitialState(v0=[np.nan])
    with pytest.raises(TypeError):
        IntegratorSettings(4)  # keyword-only
