"""MAC, tracking, the two-mode veering model, and veering vs crossing on constructed cases."""
import numpy as np
import pytest

from physics.drivetrain.modal import (
    detect_events,
    fit_veering,
    mac,
    state_space_modes,
    track_modes,
    undamped_modes,
    veering_branches,
)

RNG = np.random.default_rng(3)
Q, _ = np.linalg.qr(RNG.normal(size=(6, 6)))  # a fixed random orthogonal basis hides the structure


def _family(p, a, b, c):
    """K(p) = Q diag-block([[a, c], [c, b]], 5, 7, 9, 11) Q^T with M = I: a known two-mode veering."""
    K = np.zeros((p.size, 6, 6))
    K[:, 0, 0], K[:, 1, 1], K[:, 0, 1], K[:, 1, 0] = a, b, c, c
    K[:, 2:, 2:] = np.diag([5.0, 7.0, 9.0, 11.0])
    return Q @ K @ Q.T


def test_mac_properties():
    phi = RNG.normal(size=(8, 3))
    m = mac(phi, 2.5 * phi)
    np.testing.assert_allclose(np.diag(m), 1.0, rtol=1e-12)  # scale invariant
    e = np.eye(4)
    np.testing.assert_allclose(mac(e, e), np.eye(4), atol=1e-15)  # orthogonal shapes: 0
    assert np.all((m >= 0) & (m <= 1 + 1e-12))


def test_tracking_undoes_a_permutation():
    phi = np.linalg.qr(RNG.normal(size=(10, 5)))[0]
    perm = np.array([2, 0, 4, 1, 3])
    shapes = np.stack([phi, phi[:, perm] + 1e-3 * RNG.normal(size=(10, 5))])
    order = track_modes(shapes)
    np.testing.assert_array_equal(perm[order[1]], np.arange(5))


def test_fit_recovers_known_coefficients():
    p = np.linspace(0.2, 0.6, 15)
    a, b, c = 1.0 + 2.0 * (p - 0.4), 1.0 - 0.5 * (p - 0.4), 0.03
    lo, hi = veering_branches(p, a, b, c)
    fit = fit_veering(p, lo, hi)
    assert fit.parameter == pytest.approx(0.4, rel=1e-8)
    assert fit.gap == pytest.approx(0.06, rel=1e-8)


@pytest.mark.parametrize("c", [0.02, 0.05])
def test_detector_finds_veering_parameter_and_gap_within_1_percent(c):
    p = np.linspace(0.0, 1.0, 41)
    a, b = 1.0 + 2.0 * p, 2.0 - 0.5 * p  # a = b at p = 0.4
    lam, shapes = undamped_modes(_family(p, a, b, c), np.eye(6))
    events = detect_events(p, lam, shapes)
    assert [e.kind for e in events] == ["veering"]
    assert events[0].parameter == pytest.approx(0.4, rel=0.01)  # acceptance: within 1 %
    assert events[0].gap == pytest.approx(2 * c, rel=0.01)


def test_true_crossing_is_not_a_veering():
    p = np.linspace(0.0, 1.0, 40)  # a = b at 0.4 falls between grid points
    lam, shapes = undamped_modes(_family(p, 1.0 + 2.0 * p, 2.0 - 0.5 * p, 0.0), np.eye(6))
    events = detect_events(p, lam, shapes)
    assert [e.kind for e in events] == ["crossing"]
    assert abs(events[0].parameter - 0.4) <= p[1] - p[0]


def test_far_apart_modes_give_no_event():
    p = np.linspace(0.0, 1.0, 30)
    lam, shapes = undamped_modes(_family(p, 1.0 + 0.2 * p, 3.0 - 0.2 * p, 0.01), np.eye(6))
    assert detect_events(p, lam, shapes) == []


def test_state_space_of_a_damped_oscillator():
    k, m, c = 4.0e6, 2.0, 80.0
    w, zeta = state_space_modes(np.array([[[k]]]), np.array([[[c]]]), np.array([[m]]))
    assert w[0, 0] == pytest.approx(np.sqrt(k / m), rel=1e-12)
    assert zeta[0, 0] == pytest.approx(c / (2 * np.sqrt(k * m)), rel=1e-12)


def test_singular_assembly_rejected():
    K = np.diag([0.0, 1e6, 2e6])[None]
    with pytest.raises(ValueError, match="singular assembly at load point 0"):
        undamped_modes(K, np.eye(3))
