"""The multi-fidelity surrogate (AR(1) co-kriging, NARGP) against closed forms and known cases."""
import json

import numpy as np
import pandas as pd
import pytest

from surrogates import GPSurrogate, load
from surrogates.multifidelity import MultiFidelitySurrogate, rig_harmonic_balance, support_network

NONE = {"y": "none"}


def bumpy(X: pd.DataFrame, frequency_Hz: float = 40.0) -> pd.DataFrame:
    """A low fidelity of two inputs with curvature in both."""
    return pd.DataFrame({"y": np.sin(3.0 * X.a) + X.b**2 + 2.0}, index=X.index)


def points(n: int, seed: int) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    return pd.DataFrame({"a": rng.random(n), "b": rng.random(n)})


def test_ar1_with_twice_the_low_fidelity_gives_rho_two_and_no_discrepancy():
    X, Xt = points(12, 0), points(50, 1).clip(0.05, 0.9)
    y = pd.DataFrame({"y": 2.0 * bumpy(X).y})
    mf = MultiFidelitySurrogate(low_fidelity=bumpy, method="ar1", transforms=NONE).fit(X, y)
    c = mf.coefficients_["y"]
    # exact data: least squares gives rho = 2 and a = 0 up to round-off (cond of [1, y_L] ~ 10)
    assert c["rho"] == pytest.approx(2.0, abs=1e-10)
    assert abs(c["offset"]) < 1e-10 and c["delta_rms"] < 1e-10
    mean, std = mf.predict(Xt, return_std=True)
    # the discrepancy GP learns zeros: predictions are 2 y_L to round-off, and it claims no error
    np.testing.assert_allclose(mean.y, 2.0 * bumpy(Xt).y, rtol=1e-10)
    assert std.y.max() < 1e-8


def test_ar1_in_log_space_recovers_a_power_law():
    """y_H = 3 y_L^0.8: ln y_H = ln 3 + 0.8 ln y_L, so rho = 0.8 and the offset ln 3 (log transform)."""
    X = points(10, 2)
    y = pd.DataFrame({"y": 3.0 * bumpy(X).y ** 0.8})
    mf = MultiFidelitySurrogate(low_fidelity=bumpy).fit(X, y)
    assert mf.transforms_ == {"y": "log"}
    c = mf.coefficients_["y"]
    assert c["rho"] == pytest.approx(0.8, abs=1e-10)  # exact data: round-off only
    assert c["offset"] == pytest.approx(np.log(3.0), abs=1e-10)


@pytest.mark.parametrize("method", ["ar1", "nargp"])
def test_predictions_reproduce_the_training_runs_within_the_noise(method):
    X = points(20, 3)
    truth = 1.5 * bumpy(X).y + 0.3 * np.sin(5.0 * X.a) * X.b  # a discrepancy the GP has to learn
    mf = MultiFidelitySurrogate(low_fidelity=bumpy, method=method, transforms=NONE).fit(X, pd.DataFrame({"y": truth}))
    mean, _std = mf.predict(X, return_std=True)
    noise = np.sqrt(mf.inner_.hyperparameters_["y"]["noise"]) * mf.inner_.y_scale_[0] * mf.y_scale_[0]
    # an interpolating GP misses its data by at most a few noise std (fitted white noise, 1e-5 relative or less)
    assert np.max(np.abs(mean.y - truth)) <= 4.0 * noise + 1e-9
    assert np.max(np.abs(mean.y - truth)) < 1e-3 * truth.std()


def test_draws_follow_the_predictive_mean_and_std():
    X, Xt = points(10, 10), points(4, 11).clip(0.1, 0.8)
    truth = 1.5 * bumpy(X).y + 0.3 * np.sin(5.0 * X.a) * X.b
    mf = MultiFidelitySurrogate(low_fidelity=bumpy, transforms=NONE, rho_estimate="least-squares")
    mf.fit(X, pd.DataFrame({"y": truth}))
    mean, std = mf.predict(Xt, return_std=True)
    draws = mf.sample_predictions(Xt, 4000, seed=0)[:, :, 0]
    # 4000 draws: the sample mean is within 4 std / sqrt(4000) of the mean, the sample std within 10 %
    assert np.all(np.abs(draws.mean(axis=0) - mean.y.to_numpy()) < 4 * std.y.to_numpy() / np.sqrt(4000))
    np.testing.assert_allclose(draws.std(axis=0), std.y.to_numpy(), rtol=0.1)


def test_nargp_learns_a_nonlinear_map_ar1_cannot():
    """Perdikaris et al. 2017 (Proc. R. Soc. A 473, 20160751), Sec. 3a: f_L = sin(8 pi x),
    f_H = (x - sqrt 2) f_L^2, 15 high-fidelity points; NARGP recovers f_H, AR(1) (linear in f_L) cannot."""
    def low(X, frequency_Hz=40.0):
        return pd.DataFrame({"y": np.sin(8 * np.pi * X.x)}, index=X.index)

    def high(X):
        return (X.x - np.sqrt(2.0)) * low(X).y ** 2

    X, Xt = pd.DataFrame({"x": (np.arange(15) + 0.5) / 15}), pd.DataFrame({"x": np.linspace(0.04, 0.96, 200)})
    error = {}
    for method in ("ar1", "nargp"):
        mf = MultiFidelitySurrogate(low_fidelity=low, method=method, transforms=NONE)
        mf.fit(X, pd.DataFrame({"y": high(X)}))
        error[method] = float(np.sqrt(np.mean((mf.predict(Xt).y - high(Xt)) ** 2)))
    # f_H has std 0.37 over [0, 1]; the paper's NARGP error with 15 points is about 1e-2 relative;
    # AR(1) can only scale f_L, which oscillates at twice the frequency of f_L^2
    assert error["nargp"] < 0.03 and error["ar1"] > 10 * error["nargp"], error


def test_low_fidelities_at_a_rig_condition():
    X = pd.DataFrame({"temperature_C": [30.0, 80.0], "force_N": [1200.0, 3200.0]})
    hb, net = rig_harmonic_balance(X), support_network(X)
    # the seed's rig-identified values at 30 degC, 1200 N, 40 Hz: K ~ 27.4 MN/m, C ~ 23 kN s/m
    # (tests/studies/test_scatter.py); the harmonic balance matches the rig chain to a few 1e-4
    assert hb.stiffness_N_per_m[0] == pytest.approx(2.74e7, rel=0.02)
    assert hb.damping_Ns_per_m[0] == pytest.approx(2.3e4, rel=0.05)
    # the network at the shaker force sees a fraction of the support's force: softer, less damped
    assert (net.stiffness_N_per_m < 0.8 * hb.stiffness_N_per_m).all()
    assert (net.damping_Ns_per_m < 0.6 * hb.damping_Ns_per_m).all()


def rig_like(X: pd.DataFrame) -> pd.DataFrame:
    """The network scaled by a smooth factor of the temperature: a stand-in high fidelity."""
    factor = 1.0 + 0.05 * np.sin(X.temperature_C.to_numpy() / 20.0)
    return support_network(X) * [1.4, 2.0] * factor[:, None]


def network_data(n: int, seed: int):
    rng = np.random.default_rng(seed)
    X = pd.DataFrame({"temperature_C": rng.uniform(30, 100, n), "force_N": rng.uniform(1200, 3200, n)})
    return X, rig_like(X)


@pytest.mark.parametrize("method", ["ar1", "nargp"])
def test_save_load_round_trip(tmp_path, method):
    X, y = network_data(12, 4)
    Xt = network_data(30, 5)[0].clip(X.min(), X.max(), axis=1)
    # least-squares rho: the persistence is the point here (the likelihood path is tested above)
    mf = MultiFidelitySurrogate(low_fidelity="support-network", method=method, rho_estimate="least-squares").fit(X, y)
    folder = mf.save(tmp_path / "mf")
    back = load(folder)
    assert type(back) is MultiFidelitySurrogate and back.method == method
    for a, b in zip(mf.predict(Xt, return_std=True), back.predict(Xt, return_std=True)):
        np.testing.assert_allclose(b.to_numpy(), a.to_numpy(), rtol=1e-12)  # same weights, same arithmetic
    assert back.coefficients_ == mf.coefficients_
    meta = json.loads((folder / "metadata.json").read_text())
    assert meta["kind"] == "multifidelity" and sorted(meta["integrity"]["files"]) == ["gp.npz", "multifidelity.npz"]
    # the integrity hash covers the AR(1) coefficients: a changed weight file is refused
    np.savez(folder / "multifidelity.npz", offset=np.zeros(2), rho=np.ones(2))
    with pytest.raises(ValueError, match="integrity check failed"):
        load(folder)


def test_a_function_as_low_fidelity_is_not_saved(tmp_path):
    X = points(8, 6)
    mf = MultiFidelitySurrogate(low_fidelity=bumpy, transforms=NONE).fit(X, pd.DataFrame({"y": bumpy(X).y}))
    with pytest.raises(ValueError, match="cannot be saved; use one of"):
        mf.save(tmp_path / "mf")
    assert not (tmp_path / "mf").exists()


def test_bad_settings_are_named():
    X, y = points(6, 7), pd.DataFrame({"y": np.arange(6.0) + 1})
    with pytest.raises(ValueError, match="method = 'kriging'; choose one of"):
        MultiFidelitySurrogate(low_fidelity=bumpy, method="kriging").fit(X, y)
    with pytest.raises(ValueError, match="low_fidelity = 'cfd'; choose one of"):
        MultiFidelitySurrogate(low_fidelity="cfd").fit(X, y)
    with pytest.raises(ValueError, match="needs the input 'temperature_C'"):
        MultiFidelitySurrogate(low_fidelity="support-network").fit(X, y)


def test_multifidelity_beats_the_rig_only_gp_on_the_same_points():
    """The multi-fidelity surrogate carries the network's shape; a plain GP on the same 12 points has to learn it."""
    X, y = network_data(12, 8)
    Xt = network_data(200, 9)[0].clip(X.min(), X.max(), axis=1)
    yt = rig_like(Xt)
    err, models = {}, {"mf": MultiFidelitySurrogate(low_fidelity="support-network"), "gp": GPSurrogate(),
                       "mf-ls": MultiFidelitySurrogate(low_fidelity="support-network", rho_estimate="least-squares")}
    for name, model in models.items():
        err[name] = np.sqrt(np.mean(np.log(model.fit(X, y).predict(Xt) / yt) ** 2, axis=0))
    # ln y_H = ln y_L + ln 1.4 (or ln 2) + ln(1 + 0.05 sin(T / 20)): rho = 1 exactly; the likelihood
    # finds it to the golden-section tolerance (2e-3), and the discrepancy, smooth in T alone, is easy
    for c in models["mf"].coefficients_.values():
        assert c["rho"] == pytest.approx(1.0, abs=2e-3)
    assert (err["mf"] < err["gp"] / 10).all(), err
    # least squares is biased here (ln K_L also depends on T): measured rho 1.25 for K, no gain on K
    assert models["mf-ls"].coefficients_["stiffness_N_per_m"]["rho"] > 1.1
