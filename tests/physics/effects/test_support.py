"""Effects act inside the support physics; neutral values give back the baseline bit for bit."""
from dataclasses import dataclass

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import physics.effects as fx
from physics.effects import EffectValues, FilmState, catalogue, find_effect
from physics.effects.support import STEEL_MODULUS_COEFFICIENT, CageSoftening, EndSeals, ORingSupport, seal_blend
from physics.support.model import SupportModel
from physics.support.sfd import SqueezeFilmDamper
from tests.paths import DATA

REF = pd.read_csv(DATA / "support-reference.csv")
POINTS = REF[["temperature_C", "force_N", "frequency_Hz"]]
KC = ["stiffness_N_per_m", "damping_Ns_per_m"]
NAMES = [e.name for e in catalogue("support")]


@pytest.fixture(scope="module")
def model():
    return SupportModel.reference()


@pytest.fixture(scope="module")
def baseline(model):
    return model.evaluate(POINTS)


def test_baseline_reproduces_reference_with_hook(baseline):
    cols = [c for c in REF.columns if c not in POINTS.columns]
    # the project's golden file tests/data/support-reference.csv, 0.5 % (docs/support-model.md)
    assert np.max(np.abs(baseline[cols].to_numpy() / REF[cols].to_numpy() - 1.0)) < 5e-3


@pytest.mark.parametrize("name", NAMES)
def test_neutral_is_baseline_bit_for_bit(model, baseline, name):
    effect = find_effect(name, catalogue("support"))
    out = model.with_(effects=(EffectValues(effect, effect.neutral),)).evaluate(POINTS)
    assert np.array_equal(out.to_numpy(), baseline.to_numpy())  # exact: neutral multiplies by 1, adds 0


@pytest.mark.parametrize("name", NAMES)
def test_effect_changes_outputs(model, baseline, name):
    effect = find_effect(name, catalogue("support"))
    p = {q.name: 3 * q.typical for q in effect.parameters}
    out = model.with_(effects=(EffectValues(effect, p),)).evaluate(POINTS)
    # every effect at three typical sizes changes K or C by more than 1 % somewhere (the noise level)
    assert np.max(np.abs(out[KC].to_numpy() / baseline[KC].to_numpy() - 1.0)) > 0.01


def test_full_film_blend_one_is_the_2pi_flavour(model):
    out = model.with_(effects=(("full_film", {"film_blend": 1.0}),)).evaluate(POINTS)
    ref = model.with_(sfd=SqueezeFilmDamper(flavour="2pi")).evaluate(POINTS)
    # the same physics two ways: agree to the solver tolerance (1e-9) times a margin
    np.testing.assert_allclose(out[KC], ref[KC], rtol=1e-7)


def test_cage_softening_equals_a_softer_cage(model):
    b = 3e-4
    out = model.with_(effects=(("cage_softening", {"softening": b}),)).evaluate(POINTS)
    K_sc = 2.27e7 * (1.0 - b * (POINTS["temperature_C"] - 20.0))
    ref = model.evaluate(POINTS.assign(cage_stiffness_N_per_m=K_sc))
    np.testing.assert_allclose(out[KC], ref[KC], rtol=1e-12)  # identical arithmetic up to rounding


def test_thermal_clearance_is_a_fixed_point_of_the_clearance(model):
    a = 2e-3
    out = model.with_(effects=(("thermal_clearance", {"expansion": a}),)).evaluate(POINTS)
    c = 0.15e-3 * (1.0 + a * (out["film_temperature_C"] - 20.0))
    ref = model.evaluate(POINTS.assign(clearance_m=c))
    # the converged state at c(T_f) is the baseline at that clearance, to the solver tolerance
    np.testing.assert_allclose(out[KC], ref[KC], rtol=1e-6)


def test_interface_compliance_in_series_with_bearing(model, baseline):
    h = 5e-9
    out = model.with_(effects=(("interface_compliance", {"compliance": h}),)).evaluate(POINTS)
    K_b = baseline["bearing_secant_N_per_m"].to_numpy()
    np.testing.assert_allclose(out["bearing_secant_N_per_m"], 1.0 / (1.0 / K_b + h), rtol=1e-12)
    # the parallel branch does not see the interface
    np.testing.assert_allclose(out["sfd_damping_Ns_per_m"], baseline["sfd_damping_Ns_per_m"], rtol=1e-12)


@pytest.mark.parametrize("form", ["hysteretic", "viscous"])
def test_oring_and_added_mass_in_the_network(model, form):
    K_o, second, g = 2e6, (5.2e5 if form == "hysteretic" else 1500.0), 2.0
    oring = ORingSupport(form=form)
    name = oring.parameters[1].name
    out = model.with_(effects=(EffectValues(oring, {"K_o": K_o, name: second}),
                               ("fluid_inertia", {"inertia_factor": g}))).evaluate(POINTS)
    T, w = POINTS["temperature_C"].to_numpy(), 2 * np.pi * POINTS["frequency_Hz"].to_numpy()
    soft = 1.0 - 5e-3 * (T - 20.0)
    # hysteretic ring: C = K_q / omega with the loss factor falling 3e-3 per K; viscous: C_o
    C_o = second * (1.0 - 3e-3 * (T - 20.0)) / w if form == "hysteretic" else second
    lub, sfd = model.lubricant, model.sfd
    m_a = g * np.pi * lub.density(out["film_temperature_C"].to_numpy()) * sfd.R * sfd.L**3 / (12 * sfd.c)
    K_par = out["parallel_stiffness_N_per_m"].to_numpy()
    Z_p = K_par - m_a * w**2 + 1j * w * (out["sfd_damping_Ns_per_m"].to_numpy() + C_o * soft)
    K_b = out["bearing_secant_N_per_m"].to_numpy()
    Z = K_b * Z_p / (K_b + Z_p)
    # closed-form network with the reported component values: rounding only
    np.testing.assert_allclose(out["stiffness_N_per_m"], Z.real, rtol=1e-12)
    np.testing.assert_allclose(out["damping_Ns_per_m"], Z.imag / w, rtol=1e-12)
    # the O-ring stiffness is in the parallel branch
    e = out["sfd_orbit_m"].to_numpy()
    np.testing.assert_allclose(e * K_par, POINTS["force_N"], rtol=1e-12)
    assert np.all(K_par > 2.27e7 + out["sfd_stiffness_N_per_m"])


def test_vectorised_over_parameter_values(model):
    values = np.array([0.0, 1e-3, 3e-3])
    pts = pd.concat([POINTS.iloc[:4]] * 3, ignore_index=True)
    batch = model.with_(effects=(("end_seals", {"seal_fraction": np.repeat(values, 4)}),)).evaluate(pts)
    for i, v in enumerate(values):
        one = model.with_(effects=(("end_seals", {"seal_fraction": v}),)).evaluate(POINTS.iloc[:4])
        # the batch solve iterates each point independently: same numbers to the tolerance
        np.testing.assert_allclose(batch[KC].to_numpy()[4 * i : 4 * i + 4], one[KC], rtol=1e-9)


def test_end_seals_at_one_is_the_long_bearing_damping(model):
    # sealed limit: C_long = 12 pi mu R^3 L / (c^3 (2 + eps^2) sqrt(1 - eps^2))
    out = model.with_(effects=(("end_seals", {"seal_fraction": 0.05}),)).evaluate(POINTS.iloc[:1])
    lub, sfd = model.lubricant, model.sfd
    T_f, eps = out["film_temperature_C"].iloc[0], out["eccentricity_ratio"].iloc[0]
    mu = lub.dynamic_viscosity(T_f)
    C_short = np.pi * mu * sfd.R * sfd.L**3 / (2 * sfd.c**3 * (1 - eps**2) ** 1.5)
    C_long = 12 * np.pi * mu * sfd.R**3 * sfd.L / (sfd.c**3 * (2 + eps**2) * np.sqrt(1 - eps**2))
    phi = seal_blend(0.05, eps, sfd.R, sfd.L)  # the blend at the converged orbit (seal conductance)
    np.testing.assert_allclose(out["sfd_damping_Ns_per_m"].iloc[0], (1 - phi) * C_short + phi * C_long, rtol=1e-9)


def test_user_effect_in_twenty_lines(model, baseline):
    @dataclass(frozen=True)
    class SoftHousing(fx.BaseEffect):
        name: str = "soft_housing_test"
        parameters: tuple = (fx.Parameter("h0", neutral=0.0, bounds=(0.0, 2e-8), prior_sd=1e-8, unit="m/N"),)

        def bearing_stiffness(self, p, K_b, T_s):
            return K_b / (1.0 + K_b * p["h0"] * (1.0 + T_s / 100.0))

    effect = SoftHousing()
    assert effect.hooks == ("bearing_stiffness",)
    out = model.with_(effects=(EffectValues(effect, {"h0": 5e-9}),)).evaluate(POINTS)
    assert np.all(out["stiffness_N_per_m"] < baseline["stiffness_N_per_m"])  # a series compliance softens
    # composition: the catalogue is an immutable tuple, a user's effect is added to a copy of it
    candidates = catalogue("support") + (effect,)
    assert find_effect("soft_housing_test", candidates) is effect
    assert "soft_housing_test" not in [e.name for e in catalogue("support")]
    # the old pair form is converted at the model's boundary
    pair = model.with_(effects=((effect, {"h0": 5e-9}),)).evaluate(POINTS)
    assert np.array_equal(pair.to_numpy(), out.to_numpy())


def test_bad_effect_input_is_refused(model):
    with pytest.raises(ValueError, match="unknown effect 'nope'; known: \\['cage_softening'"):
        find_effect("nope", catalogue("support"))
    with pytest.raises(ValueError, match="has no parameters"):
        model.with_(effects=(("end_seals", {"seal": 0.1}),)).evaluate(POINTS)
    with pytest.raises(TypeError):
        fx.check_effect(object())
    with pytest.raises(ValueError, match=r"neutral 2.0 outside its bounds"):
        fx.Parameter("a", 2.0, (0.0, 1.0), 0.1)
    with pytest.raises(ValueError, match="no effect catalogue for model 'gearbox'"):
        catalogue("gearbox")
    assert isinstance(catalogue("support"), tuple) and catalogue("rig") == catalogue("support")


@settings(max_examples=25, deadline=None)
@given(st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.just(-1.0), st.just(1e3)))
def test_out_of_bounds_parameter_names_effect_and_range(value):
    model = SupportModel.reference()
    if np.isfinite(value) and 0.0 <= value <= 0.05:
        return
    with pytest.raises(ValueError, match=r"end_seals\.seal_fraction"):
        model.with_(effects=(("end_seals", {"seal_fraction": value}),)).evaluate(POINTS.iloc[:2])


def test_neutral_effects_are_skipped_by_the_solve():
    from physics.effects import ComponentModifiers

    spec = [EffectValues(effect) for effect in catalogue()]
    mods = ComponentModifiers.from_spec(spec, (3,))
    assert len(mods.effects) == len(spec)
    assert mods.without_neutral().effects == ()
    first = catalogue()[0]
    q = first.parameters[0]
    kept = ComponentModifiers.from_spec([EffectValues(first, {q.name: [q.neutral, q.bounds[1], q.bounds[1]]})], (3,))
    assert kept.without_neutral().effects == (first,)  # non-neutral at some point: kept


def _film(eps, mu=0.02, f=40.0):
    sfd = SqueezeFilmDamper()
    eps = np.atleast_1d(np.asarray(eps, dtype=float))
    return FilmState(np.full_like(eps, mu), np.full_like(eps, 860.0), np.full_like(eps, 2 * np.pi * f), eps, sfd.R,
                     sfd.L, np.full_like(eps, sfd.c))


def test_end_seal_first_order_is_the_seal_boundary_condition():
    # Reynolds with a seal conductance G_s at z = +-L/2: the squeeze flow -h' L / 2 out of each end
    # raises the end pressure to p_end = -h' L / (2 G_s); integrated over the pi film (journal at (e, 0),
    # velocity (0, w e), h' = -w e sin(theta)) it adds C_seal = R L^2 / (2 G_s) * int_0^pi sin^2 = pi R L^2 / (4 G_s)
    from scipy.integrate import quad

    film = _film([0.2, 0.6, 0.85])
    s = 1e-5  # first order in the seal
    r0 = 12 * film.R**2 / film.L**2
    beta0 = s * (r0 - 1) / (1 - s)
    G_s = film.c**3 / (2 * beta0 * film.mu * film.L)  # beta0 = c^3 / (2 G_s mu L) by the definition
    e = film.eps * film.c
    w = film.omega
    F_y = np.array([-film.R * film.L * quad(lambda t, k=k: (w[k] * e[k] * np.sin(t) * film.L / (2 * G_s[k]))
                                            * np.sin(t), 0, np.pi)[0] for k in range(3)])
    C_seal = -F_y / (w * e)
    K0, C0 = np.zeros(3), np.pi * film.mu * film.R * film.L**3 / (2 * film.c**3 * (1 - film.eps**2) ** 1.5)
    _, C = EndSeals().film({"seal_fraction": np.full(3, s)}, K0, C0, film)
    # independent of the orbit, to first order in s (the second-order term is s^2 r0 ~ 3e-3 relative)
    np.testing.assert_allclose(C - C0, C_seal, rtol=5e-3)


def test_end_seal_blend_limits():
    eps = np.array([0.0, 0.5, 0.8])
    R, L = SqueezeFilmDamper().R, SqueezeFilmDamper().L
    # centred orbit: the former constant blend; s = 0 open ends; s -> 1 the long bearing at every orbit
    assert seal_blend(0.02, 0.0, R, L) == pytest.approx(0.02, rel=1e-12)
    assert np.all(seal_blend(0.0, eps, R, L) == 0.0)
    np.testing.assert_allclose(seal_blend(1.0 - 1e-12, eps, R, L), 1.0, rtol=1e-9)
    # the seal matters less as the land's film thins: the weight falls with the eccentricity
    assert np.all(np.diff(seal_blend(0.01, eps, R, L)) < 0)


def test_end_seals_sealed_limit_is_vance_long_bearing():
    film = _film([0.3, 0.7])
    _, C = EndSeals().film({"seal_fraction": np.full(2, 1 - 1e-12)}, np.zeros(2), np.ones(2), film)
    # Vance (2010), long-bearing pi film: C = 12 pi mu R^3 L / (c^3 (2 + eps^2) sqrt(1 - eps^2))
    eps = film.eps
    C_vance = 12 * np.pi * film.mu * film.R**3 * film.L / (film.c**3 * (2 + eps**2) * np.sqrt(1 - eps**2))
    np.testing.assert_allclose(C, C_vance, rtol=1e-9)


def test_oring_hysteretic_loss_factor_is_the_published_0p26():
    # San Andres et al., ASME GT2021 V09AT24A004: O-ring quadrature stiffness K0 ~ 0.26 K_OR, frequency independent
    oring = ORingSupport()
    T = np.full(3, 20.0)
    omega = 2 * np.pi * np.array([10.0, 40.0, 120.0])
    K, C = oring.parallel({"K_o": np.full(3, 4e6), "K_q": np.full(3, 0.26 * 4e6)}, T, omega)
    np.testing.assert_allclose(C * omega / K, 0.26, rtol=1e-12)  # C = eta K / omega, eta the same at every f
    # hot: K falls 5e-3 per K, the loss factor 3e-3 per K (elastomer above its glass transition)
    K80, C80 = oring.parallel({"K_o": 4e6, "K_q": 1.04e6}, 80.0, omega[1])
    assert pytest.approx(4e6 * 0.7, rel=1e-12) == K80
    assert C80 * omega[1] / K80 == pytest.approx(0.26 * 0.82, rel=1e-12)
    with pytest.raises(ValueError, match="form"):
        ORingSupport(form="elastic")


def test_cage_softening_bounded_by_steel_modulus_drop():
    # ASME BPVC II-D Table TM-1, carbon steel: 29.5e6 psi at 70 degF, 28.8e6 psi at 200 degF
    drop = (29.5 - 28.8) / 29.5 / ((200 - 70) / 1.8)
    assert pytest.approx(drop, rel=0.02) == STEEL_MODULUS_COEFFICIENT
    hi = CageSoftening().parameters[0].bounds[1]
    assert drop <= hi <= 1.1 * drop  # the bound is the modulus drop, rounded up by less than 10 %


def test_long_bearing_coefficients_closed_form_and_ratio_to_the_short_film():
    # Vance's long-bearing pi film; C_long / C_short is the ratio r of seal_blend
    from physics.effects.support import long_bearing_coefficients
    from physics.support import sfd

    mu, R, L, c, omega = 0.02, 0.1, 0.02, 2e-4, 300.0
    eps = np.array([0.0, 0.3, 0.8])
    k, C = long_bearing_coefficients(mu, eps, R, L, c)
    e2 = eps * eps
    np.testing.assert_allclose(k * omega, 24 * mu * R**3 * L * omega * eps / (c**3 * (2 + e2) * (1 - e2)), rtol=1e-14)
    np.testing.assert_allclose(C, 12 * np.pi * mu * R**3 * L / (c**3 * (2 + e2) * np.sqrt(1 - e2)), rtol=1e-14)
    _, C_short = sfd.coefficients(mu, omega, eps, R, L, c, "pi")
    np.testing.assert_allclose(C / C_short, 24 * R * R * (1 - e2) / (L * L * (2 + e2)), rtol=1e-13)
