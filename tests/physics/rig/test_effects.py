"""The catalogue's effects inside the virtual rig: neutral = baseline, time domain = harmonic balance."""
import numpy as np
import pytest

from physics.effects import EffectValues, catalogue, find_effect
from physics.rig import Rig, harmonic_balance, simulate
from physics.rig.identification import identify
from uq.diagnosis.synthetic import DEMO_MAGNITUDES

SUPPORT_CATALOGUE = [e.name for e in catalogue("support")]

COND = dict(temperature_C=np.array([30.0, 80.0]), force_N=np.array([1200.0, 2200.0]),
            frequency_Hz=np.array([30.0, 30.0]))


def _identified(rig, cond, duration=0.15):
    record = simulate(rig, cond, duration)
    ident = identify(record.force_N, record.disp_m, record.sample_rate_Hz, cond["frequency_Hz"], record.mass_kg)
    return ident.stiffness_N_per_m[:, 0], ident.damping_Ns_per_m[:, 0], record


def _hb(rig, cond):
    hb = harmonic_balance(rig, cond)
    w = 2 * np.pi * cond["frequency_Hz"]
    Z = cond["force_N"] / hb.shaft_phasor
    return Z.real + rig.support.mass * w**2, Z.imag / w


def test_neutral_effects_give_the_baseline_rig():
    base = Rig(settle_s=0.05, substeps=2)  # fixed steps: a film effect would otherwise double them
    neutral = base.with_(effects=tuple(EffectValues(e) for e in catalogue("support")))
    short = {k: v[:1] for k, v in COND.items()}
    r0, r1 = simulate(base, short, 0.05), simulate(neutral, short, 0.05)
    # neutral values reduce every hook to the identity: the same orbit to round-off (the blend
    # adds 0 x F_pi(-v), the series Newton solves u = d)
    assert np.allclose(r1.disp_m, r0.disp_m, rtol=0, atol=1e-12 * np.abs(r0.disp_m).max())
    K0, C0 = _hb(base, COND)
    K1, C1 = _hb(neutral, COND)
    assert np.allclose(K1, K0, rtol=1e-12) and np.allclose(C1, C0, rtol=1e-12)


def test_each_effect_in_the_time_domain_matches_its_harmonic_balance():
    """All seven effects in one batch: row pair j carries effect j at its demo size, the others neutral."""
    n = len(SUPPORT_CATALOGUE)
    cond = {k: np.tile(v, n) for k, v in COND.items()}
    spec = []
    for j, name in enumerate(SUPPORT_CATALOGUE):
        values = {}
        for q in find_effect(name, catalogue("support")).parameters:
            v = np.full(2 * n, q.neutral)
            v[2 * j:2 * j + 2] = DEMO_MAGNITUDES[name][q.name]
            values[q.name] = v
        spec.append((name, values))
    rig = Rig(settle_s=0.1, effects=tuple(spec))
    K, C, _ = _identified(rig, cond)
    K_hb, C_hb = _hb(rig, cond)
    K_0, C_0 = _hb(Rig(), cond)
    # the time-domain force laws reduce to the network hooks on a circular orbit: what is left is
    # the harmonics and the ripple (~2e-4, up to 8e-4 for the series compliance at 2200 N) ...
    assert np.allclose(K / K_hb, 1.0, atol=1.5e-3), np.round(K / K_hb - 1, 5)
    assert np.allclose(C / C_hb, 1.0, atol=1.5e-3), np.round(C / C_hb - 1, 5)
    # ... far below the effects themselves (fluid inertia, growing as w^2, is the smallest here: 0.56 %)
    change = np.maximum(np.abs(K_hb / K_0 - 1), np.abs(C_hb / C_0 - 1)).reshape(n, 2).max(axis=1)
    mismatch = np.maximum(np.abs(K / K_hb - 1), np.abs(C / C_hb - 1)).reshape(n, 2).max(axis=1)
    assert np.all(change > 4e-3) and np.all(change > 5 * mismatch), dict(zip(SUPPORT_CATALOGUE, np.round(change, 4)))


def test_full_film_blend_is_the_2pi_film_force():
    from physics.rig.effects import FilmMotion
    from physics.rig.forces import Film, film_force

    rng = np.random.default_rng(3)
    c = np.full(50, 1.5e-4)
    x, y = rng.normal(0, 4e-5, (2, 50))
    vx, vy = rng.normal(0, 0.05, (2, 50))
    mu = np.full(50, 0.02)
    motion = FilmMotion(x, y, vx, vy, mu, mu * 0 + 850, 0.10088, 0.019, c, 64)
    F = film_force(x, y, vx, vy, mu, c, Film(0.10088, 0.019, "pi", 64))
    got = find_effect("full_film", catalogue("support")).film_force({"film_blend": np.ones(50)}, F, motion)
    ref = film_force(x, y, vx, vy, mu, c, Film(0.10088, 0.019, "2pi", 400))
    # b = 1 is the short 2pi film of physics.support.sfd (the pi film on both halves); the two quadratures
    # (64 Gauss nodes per half, 400 over the circle) agree to ~1e-5 at these eps <= 0.9
    assert np.allclose(got, ref, rtol=1e-4, atol=1e-3)


def test_series_compliance_solves_the_series_spring():
    from physics.rig.effects import series_ball_force
    from physics.rig.forces import ball_force

    b = Rig().support.bearing
    rng = np.random.default_rng(5)
    dx, dy = rng.normal(0, 2e-5, (2, 40))
    h = np.full(40, 5e-9)
    Fx, Fy, u = series_ball_force(dx, dy, h, b, b.gap)
    bx, by = ball_force(u[:, 0], u[:, 1], b, b.gap)
    assert np.allclose([Fx, Fy], [bx, by])
    # u + h F = d to Newton's convergence (1e-15 m against orbits of 1e-5 m)
    assert np.allclose(u[:, 0] + h * Fx, dx, atol=1e-13) and np.allclose(u[:, 1] + h * Fy, dy, atol=1e-13)


def test_effects_need_the_nonlinear_laws_and_a_time_domain_film_hook():
    from dataclasses import dataclass

    from physics.effects import BaseEffect, Parameter

    with pytest.raises(ValueError, match="film_law"):
        Rig(film_law="linear", effects=(("end_seals", {"seal_fraction": 1e-3}),))

    @dataclass(frozen=True)
    class OnlyCoefficients(BaseEffect):
        name: str = "only_coefficients"
        parameters: tuple = (Parameter("a", 0.0, (0.0, 1.0), 0.1),)

        def film(self, p, K, C, film):
            return K, C * (1 + p["a"])

    with pytest.raises(ValueError, match="film_force"):
        rig = Rig(effects=(EffectValues(OnlyCoefficients(), {"a": 0.1}),))
        simulate(rig, {k: v[:1] for k, v in COND.items()}, 0.05)
