"""surrogates.ensemble: the deep ensemble's accuracy, calibration and determinism."""
import numpy as np
import pandas as pd
import pytest

from surrogates import EnsembleSurrogate
from surrogates.ensemble import TrainingSettings
from surrogates.validation import validate
from tests.support_data import SPACE, acceptance_metrics, support_data
from uq.space import ParameterSpace


def test_small_ensemble_on_400_support_points():
    X, y = support_data(400, "sobol", 0)
    Xt, yt = support_data(1000, "random", 2026)
    training = TrainingSettings(max_epochs=150, batch_size=32)
    nn = EnsembleSurrogate(n_members=5, hidden=(32, 32), training=training).fit(X, y, space=SPACE)
    m = validate(nn, Xt, yt).metrics
    # measured 0.997 (K) and 0.998 (ln C) with this budget; the acceptance run (slow) uses 2000 points
    assert m.loc["stiffness_N_per_m", "q2"] >= 0.99
    assert m.loc["damping_Ns_per_m", "q2_latent"] >= 0.99
    # variance scaling on the validation split makes the 95 % intervals roughly right
    assert m["coverage_95"].between(0.85, 1.0).all()
    assert nn.weights_[0].shape == (5, 6, 32) and all(e <= 150 for e in nn.epochs_)


def tiny(seed=0, **kw):
    space = ParameterSpace.uniform({"a": (0.0, 1.0), "b": (-1.0, 1.0)})
    X = space.sample(64, "sobol", seed=0)
    y = pd.DataFrame({"f": np.sin(3 * X["a"]) + X["b"], "g": 1 + X["a"] ** 2})
    params = dict(n_members=3, hidden=(16,), training=TrainingSettings(max_epochs=15), seed=seed) | kw
    return EnsembleSurrogate(**params).fit(X, y, space=space), space.sample(10, "random", seed=1)


def test_same_seed_same_ensemble_and_other_seed_differs():
    a, Xt = tiny(seed=1)
    b, _ = tiny(seed=1)
    c, _ = tiny(seed=2)
    pd.testing.assert_frame_equal(a.predict(Xt), b.predict(Xt), check_exact=True)
    assert not np.allclose(a.predict(Xt).to_numpy(), c.predict(Xt).to_numpy(), rtol=1e-6)


def test_spread_is_members_std_and_nll_head_adds_variance():
    nn, Xt = tiny(calibrate=False)
    m, s = nn.predict_latent(Xt)
    Z = (Xt[nn.features_].to_numpy() - nn.input_low_) / (nn.input_high_ - nn.input_low_)
    members = nn.member_predictions(Z) * nn.y_scale_ + nn.y_mean_
    np.testing.assert_allclose(m.to_numpy(), members.mean(axis=0), rtol=1e-12)
    np.testing.assert_allclose(s.to_numpy(), members.std(axis=0, ddof=1), rtol=1e-10)
    heteroscedastic, _ = tiny(nll=True, calibrate=False)
    assert heteroscedastic.weights_[-1].shape == (3, 1, 4)  # mean and variance per output
    assert np.all(heteroscedastic.predict_latent(Xt)[1].to_numpy() > 0)


def test_bad_hyper_parameters():
    with pytest.raises(ValueError, match="at least 2 members"):
        tiny(n_members=1)
    with pytest.raises(ValueError, match="activation"):
        tiny(activation="swish!")
    with pytest.raises(ValueError, match="TrainingSettings"):
        tiny(training={"max_epochs": 15})


@pytest.mark.parametrize("field, value", [("max_epochs", 0), ("batch_size", 2.5), ("learning_rate", 0.0),
                                          ("weight_decay", -1e-3), ("patience", True), ("val_fraction", 0.7)])
def test_training_settings_refuse_values_outside_their_range(field, value):
    from physics.numerics.checks import InputError

    with pytest.raises(InputError, match=field):
        TrainingSettings(**{field: value})
    with pytest.raises(TypeError):
        TrainingSettings(400)  # keyword-only


@pytest.mark.parametrize("dtype, atol", [("float64", 1e-12), ("float32", 1e-5)])
def test_the_stacked_network_is_each_members_mlp(dtype, atol):
    # member j of the batch is the plain torch MLP Linear-SiLU-Linear with its weights (to rounding:
    # 1e-12 in float64; in float32 eps 6e-8 times sums of ~20 terms of size ~1: 1e-5)
    import torch

    nn, Xt = tiny(n_members=3, dtype=dtype)
    Z = (Xt[nn.features_].to_numpy() - nn.input_low_) / (nn.input_high_ - nn.input_low_)
    batched = nn.member_predictions(Z)
    for j in range(3):
        mlp = torch.nn.Sequential(torch.nn.Linear(2, 16), torch.nn.SiLU(), torch.nn.Linear(16, 2)).double()
        with torch.no_grad():
            for layer, (W, b) in zip(mlp[::2], zip(nn.weights_[::2], nn.weights_[1::2])):
                layer.weight.copy_(W[j].T)
                layer.bias.copy_(b[j, 0])
            np.testing.assert_allclose(batched[j], mlp(torch.as_tensor(2 * Z - 1)).numpy(), rtol=0, atol=atol)
    assert len(set(nn.epochs_)) >= 1 and all(1 <= e <= 15 for e in nn.epochs_)


@pytest.mark.slow
def test_acceptance_ensemble_on_2000_sobol_points():
    m = acceptance_metrics(EnsembleSurrogate(), 2000)
    assert m.loc["stiffness_N_per_m", "q2"] >= 0.995
    assert m.loc["damping_Ns_per_m", "q2_latent"] >= 0.995
    assert m.loc["damping_Ns_per_m", "q2"] >= 0.995
    assert m["coverage_95"].between(0.90, 0.99).all()


def test_float32_training_follows_the_float64_one():
    # the same seed gives the same initial weights (drawn in float64, rounded) and batches; the
    # rounding of float32 (6e-8) has moved the latent predictions by 2e-8 (measured) after 15 epochs
    # of Adam; 1e-6 bounds it with a margin for other BLAS summation orders
    a, Xt = tiny(dtype="float32")
    b, _ = tiny(dtype="float64")
    mean_32, mean_64 = a.predict_latent(Xt)[0].to_numpy(), b.predict_latent(Xt)[0].to_numpy()
    np.testing.assert_allclose(mean_32, mean_64, rtol=0, atol=1e-6)
    assert a.weights_[0].dtype != b.weights_[0].dtype and a.epochs_ == b.epochs_
    with pytest.raises(ValueError, match="dtype = 'float16'"):
        tiny(dtype="float16")
