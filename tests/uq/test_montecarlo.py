import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats

from physics.rig import Rig
from physics.rig.identification import IdentificationSettings, identify
from surrogates import GPSurrogate
from uq.montecarlo import (
    SEED_CONDITIONS,
    Scatter,
    actual_conditions,
    apply_sensors,
    draw,
    record_samples,
    rig_identify,
    scatter_space,
    surrogate_scatter,
    surrogate_space,
    training_runs,
    whole_chain_scatter,
)

SPACE = scatter_space()
FS = 5120.0


def test_the_space_holds_the_documented_distributions():
    assert SPACE["temperature_error_C"].bounds == (-0.1, 0.1)
    assert SPACE["force_error"].std == 0.01
    assert SPACE["probe_sensitivity_error"].bounds == (-0.01, 0.01)
    np.testing.assert_allclose(SPACE["clearance_m"].bounds, (147e-6, 153e-6), rtol=1e-12)
    assert SPACE["force_noise_N"].is_fixed and SPACE["disp_noise_m"].value == 0.2e-6
    assert SPACE.dim == 7  # the two noise levels are fixed


def test_record_lengths_are_six_equally_likely_whole_blocks():
    X = SPACE.sample(6000, "random", seed=0)
    lengths = record_samples(X.record_length_s, FS) / FS
    values, counts = np.unique(lengths, return_counts=True)
    np.testing.assert_allclose(values, [0.25, 0.30, 0.35, 0.40, 0.45, 0.50], rtol=1e-12)
    # 1000 expected per level: binomial std about 29, so 15 % is over 5 sigma
    np.testing.assert_allclose(counts, 1000, rtol=0.15)


def test_draw_repeats_each_condition():
    X = draw(SPACE, SEED_CONDITIONS, 4, seed=1)
    assert len(X) == 28 and list(X.condition[:5]) == [0, 0, 0, 0, 1]
    assert (X.groupby("condition").temperature_C.first().to_numpy() == SEED_CONDITIONS.temperature_C.to_numpy()).all()
    a = actual_conditions(X, FS)
    np.testing.assert_allclose(a.force_N, X.force_N * (1 + X.force_error), rtol=1e-15)


@settings(max_examples=20, deadline=None)
@given(st.integers(-5, 1))
def test_draw_refuses_too_few_samples(n):
    with pytest.raises(ValueError, match="at least 2"):
        draw(SPACE, SEED_CONDITIONS, n)


def test_analytic_sensors_match_the_chain_on_the_same_records():
    # noise off: gain and lag errors act on the identified Z exactly as apply_sensors says
    X = draw(SPACE, SEED_CONDITIONS.iloc[[0, 4, 6]], 1 + 1, seed=2).assign(force_noise_N=0.0, disp_noise_m=0.0)
    X["record_length_s"] = 0.25
    X["probe_sensitivity_error"] = [0.01, -0.01, 0.005, -0.004, 0.0, 0.008]
    X["lag_error_rad"] = [2e-3, -1e-3, 0.0, 3e-3, -2e-3, 1e-3]
    rig = Rig(settle_s=0.15)
    a = actual_conditions(X, FS)
    chain = rig_identify(a, rig, sensors=X, seed=0)
    clean = rig_identify(a, rig)
    K, C = apply_sensors(clean.stiffness_N_per_m, clean.damping_Ns_per_m, a, X, rig.support.mass, FS)
    # the identification is linear in the gain and the lag: agreement to round-off (measured 1e-12)
    np.testing.assert_allclose(K, chain.stiffness_N_per_m, rtol=1e-9)
    np.testing.assert_allclose(C, chain.damping_Ns_per_m, rtol=1e-9)
    # and the errors are not negligible: 1 % gain moves C by about 1 %
    assert np.abs(chain.damping_Ns_per_m / clean.damping_Ns_per_m - 1).max() > 5e-3


def test_the_noise_term_has_the_least_squares_std():
    # synthetic records Z = K - m w^2 + i w C with white noise, identified as on the rig
    rng = np.random.default_rng(3)
    n_rec, n, f, m = 1000, 1280, 40.0, 311.6
    w = 2 * np.pi * f
    K, C, F = 2.7e7, 2.3e4, 1200.0
    Z = K - m * w**2 + 1j * w * C
    t = np.arange(n) / FS
    z = F / Z
    force = F * np.stack([np.cos(w * t), np.sin(w * t)], axis=-1)
    disp = np.stack([(z * np.exp(1j * w * t)).real, (z * np.exp(1j * w * t)).imag], axis=-1)
    sigma_F, sigma_z = 20.0, 2e-6  # ten times the paper rig's, so the noise shows
    f_meas = force + sigma_F * rng.standard_normal((n_rec, n, 2))
    z_meas = disp + sigma_z * rng.standard_normal((n_rec, n, 2))
    ident = identify(f_meas, z_meas, FS, f, m, settings=IdentificationSettings(refine_frequency=False))
    frame = pd.DataFrame({"frequency_Hz": np.full(n_rec, f), "force_N": F, "record_length_s": n / FS})
    inputs = pd.DataFrame({"probe_sensitivity_error": np.zeros(n_rec), "lag_error_rad": 0.0,
                           "force_noise_N": sigma_F, "disp_noise_m": sigma_z})
    K_a, C_a = apply_sensors(np.full(n_rec, K), np.full(n_rec, C), frame, inputs, m, FS, seed=4)
    # the std of a std from 1000 samples has 2.2 %, their ratio 3.2 %: 10 % is 3 sigma
    np.testing.assert_allclose(np.std(K_a), np.std(ident.stiffness_N_per_m[:, 0]), rtol=0.10)
    np.testing.assert_allclose(np.std(C_a), np.std(ident.damping_Ns_per_m[:, 0]), rtol=0.10)


def _synthetic(values_of) -> Scatter:
    X = draw(SPACE, SEED_CONDITIONS.iloc[:2], 20000, seed=5)
    v = values_of(X).reshape(2, 20000, 2)
    return Scatter("synthetic", SEED_CONDITIONS.iloc[:2], X, v, 0)


def test_five_repeats_of_a_normal_output():
    s = _synthetic(lambda X: np.random.default_rng(6).standard_normal((len(X), 2)))
    r = s.repeats(5)
    assert r.n_groups == 4000
    # median sample std of 5 normal values: sigma sqrt(chi2_4 median / 4) = 0.916; 4000 groups give about 0.5 %
    np.testing.assert_allclose(r.std_quantiles[:, :, 1], np.sqrt(stats.chi2.ppf(0.5, 4) / 4), rtol=0.03)
    # the median range of 5 normal values is 2.26 sigma (studentised-range tables)
    np.testing.assert_allclose(r.range_quantiles[:, :, 1], 2.26, rtol=0.03)
    assert set(r.to_frame().columns) >= {"std_median", "range_q95"}


def test_dominance_finds_the_input_that_drives_the_output():
    def f(X):
        u = (X.cage_stiffness_N_per_m.to_numpy() / 2.27e7 - 1) / 0.05  # uniform in [-1, 1]
        e = X.lag_error_rad.to_numpy() / 1e-3  # standard normal
        return np.stack([u + 0.3 * e, e], axis=-1)

    d = _synthetic(f).dominance(SPACE, n_bins=20)
    k, lag = d.names.index("cage_stiffness_N_per_m"), d.names.index("lag_error_rad")
    # 20 equal-count bins keep the variance of the bin means only: 1 - 1/400 of a linear uniform
    # input's, sum_b (phi(a_b) - phi(b_b))^2 / p_b (0.983) of a linear normal one's
    edges = stats.norm.ppf(np.linspace(0, 1, 21))
    normal_kept = np.sum(np.diff(-stats.norm.pdf(edges)) ** 2 / 0.05)
    var_u, var_e = 1 / 3, 0.09
    # Var(u) = 1/3, Var(0.3 e) = 0.09: shares 0.787 and 0.213 before binning; noise of 20000 samples below 0.01
    np.testing.assert_allclose(d.share[:, 0, k], var_u * (1 - 1 / 400) / (var_u + var_e), atol=0.01)
    np.testing.assert_allclose(d.share[:, 0, lag], var_e * normal_kept / (var_u + var_e), atol=0.01)
    np.testing.assert_allclose(d.share[:, 1, lag], normal_kept, atol=0.005)
    assert (d.dominant().input.to_numpy() == ["cage_stiffness_N_per_m", "lag_error_rad"] * 2).all()


def _scatter_pair(conditions, n_chain, n_train, n_surrogate, seed=0):
    X, y = training_runs(SPACE, conditions, n_train, seed=seed + 1)
    gp = GPSurrogate().fit(X, y, space=surrogate_space(X))
    inputs = draw(SPACE, conditions, n_chain, seed=seed + 2)
    chain = whole_chain_scatter(inputs, conditions, seed=seed + 3)
    same = surrogate_scatter(gp, inputs, conditions, seed=seed + 3)
    big = surrogate_scatter(gp, draw(SPACE, conditions, n_surrogate, seed=seed + 4), conditions, seed=seed + 5)
    return chain, same, big


def test_a_small_surrogate_scatter_matches_the_whole_chain():
    conditions = SEED_CONDITIONS.iloc[[0, 4]]  # 30 and 100 degC at 1200 N
    chain, same, big = _scatter_pair(conditions, n_chain=12, n_train=10, n_surrogate=4000)
    ratio = same.to_frame()["std"] / chain.to_frame()["std"]
    # on the same inputs the GP (20 clean runs) reproduces the chain's scatter: measured within 1 %
    np.testing.assert_allclose(ratio, 1.0, atol=0.05)
    # the identified means sit at the rig's K and C (30 degC: 27.4 MN/m, 23 kN s/m)
    np.testing.assert_allclose(chain.to_frame()["mean"][:2], [2.74e7, 2.30e4], rtol=0.03)
    # the damping is thinner hot: viscosity falls about 5x from 30 to 100 degC, the orbit grows
    assert chain.values[1, :, 1].mean() < 0.6 * chain.values[0, :, 1].mean()
    conv = big.convergence()
    assert conv.n.max() == 4000 and set(conv.method) == {"surrogate"}


@pytest.mark.slow
def test_acceptance_surrogate_std_within_10_percent_of_the_whole_chain():
    chain, same, big = _scatter_pair(SEED_CONDITIONS, n_chain=400, n_train=16, n_surrogate=20000)
    c, s, b = chain.to_frame(), same.to_frame(), big.to_frame()
    print(c.assign(surrogate_std=b["std"], ratio=b["std"] / c["std"], same=s["std"] / c["std"]).to_string())
    # acceptance: within 10 % at each seed condition; the chain's own std carries 1 / sqrt(2 n) = 3.5 %
    np.testing.assert_allclose(b["std"] / c["std"], 1.0, atol=0.10)
    np.testing.assert_allclose(s["std"] / c["std"], 1.0, atol=0.10)


def test_training_runs_take_one_step_count_for_the_whole_design():
    # 100 degC at 3300 N needs 3 integration steps per sample, 30 degC at 1200 N 2 (physics.rig.step_counts): a
    # surrogate's clean runs take the largest for every row, so that no jump sits between its training points
    # where the count steps (~2e-3 of K's spread over the multi-fidelity box); bit for bit the fixed-count runs
    from physics.rig import Rig

    conditions = pd.DataFrame({"temperature_C": [100.0, 30.0], "force_N": [3300.0, 1200.0], "frequency_Hz": 40.0})
    X, y = training_runs(SPACE, conditions, 2, seed=1)
    X3, y3 = training_runs(SPACE, conditions, 2, rig=Rig(substeps=3), seed=1)
    pd.testing.assert_frame_equal(X, X3, check_exact=True)
    pd.testing.assert_frame_equal(y, y3, check_exact=True)
