"""IMSE machinery against brute-force refits, the leave-one-out closed form, the stopping rule."""
import warnings

import numpy as np
import pandas as pd
import pytest
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import ConstantKernel, Matern

from physics.numerics.checks import InputError
from surrogates import GPSurrogate
from surrogates.validation import q2
from uq.adaptive import AcquisitionSettings, AdaptiveSettings, adaptive_design, candidate_points, output_weights, scores
from uq.adaptive_imse import Kernel, VariancePlan, batch_reduction, kernel_of, loo_residuals
from uq.space import ParameterSpace

# a well-conditioned 1-D GP: unit amplitude, length 0.3, noise 1e-6 (condition number ~1e5)
KERNEL_1D = Kernel(np.array([1.0]), np.array([[0.3]]), np.array([1e-6]), 2.5)
Z_1D = np.array([[0.05], [0.3], [0.45], [0.8], [0.95]])
U_1D = np.linspace(0.0, 1.0, 257)[:, None]
C_1D = np.linspace(0.0, 1.0, 41)[:, None] + 0.01


def refit_imse(Z: np.ndarray) -> float:
    """Integrated posterior variance over U_1D of scikit-learn's GP with KERNEL_1D conditioned on Z."""
    gp = GaussianProcessRegressor(ConstantKernel(1.0, "fixed") * Matern(0.3, "fixed", nu=2.5), alpha=1e-6,
                                  optimizer=None).fit(Z, np.zeros(len(Z)))
    return float(np.mean(gp.predict(U_1D, return_std=True)[1] ** 2))


def test_one_point_reduction_equals_the_brute_force_refit():
    plan = VariancePlan(KERNEL_1D, Z_1D, U_1D, C_1D)
    before = refit_imse(Z_1D)
    expected = np.array([before - refit_imse(np.vstack([Z_1D, c])) for c in C_1D])
    assert plan.imse[0] == pytest.approx(before, abs=1e-12)
    # the rank-one formula is exact: the two differ by round-off only (measured 5e-15 on falls up to 1.5e-2)
    np.testing.assert_allclose(plan.reduction(), expected, rtol=0, atol=1e-12)
    assert expected.max() > 1e-3  # the candidates in the gaps reduce the variance visibly


def test_greedy_batch_equals_the_block_update_and_the_refit():
    plan = VariancePlan(KERNEL_1D, Z_1D, U_1D, C_1D)
    chosen, falls = plan.greedy(4)
    B = C_1D[chosen]
    assert len(set(chosen)) == 4
    # the batch's fall in one block solve equals the sum of the greedy rank-one steps (measured 0 to 1e-17)
    assert batch_reduction(KERNEL_1D, Z_1D, U_1D, B).sum() == pytest.approx(sum(falls), rel=0, abs=1e-12)
    # and the variance left equals a refit on the augmented design (measured 5e-18)
    assert plan.imse[0] == pytest.approx(refit_imse(np.vstack([Z_1D, B])), rel=0, abs=1e-12)
    # the first point goes to the widest gap of the design, (0.45, 0.8)
    assert 0.45 < B[0, 0] < 0.8


def test_weighted_imse_and_two_outputs_add():
    """Two outputs (different length scales) and integration weights: the fall of each output adds."""
    kernel = Kernel(np.array([1.0, 2.0]), np.array([[0.3, 0.5], [0.6, 0.2]]), np.array([1e-6, 1e-5]), 1.5)
    rng = np.random.default_rng(1)
    Z, U, C = rng.random((8, 2)), rng.random((300, 2)), rng.random((30, 2))
    weights = rng.uniform(0.5, 2.0, (2, 300))
    plan = VariancePlan(kernel, Z, U, C, weights)
    gain = plan.reduction()
    per_output = [batch_reduction(kernel, Z, U, C[i : i + 1], weights) for i in range(len(C))]
    # one-point block solves against the vectorised fall (identical algebra: round-off only)
    np.testing.assert_allclose(gain, [p.sum() for p in per_output], rtol=1e-10)


def test_leave_one_out_closed_form_equals_refits():
    kernel = Kernel(np.array([1.5]), np.array([[0.4, 0.7]]), np.array([1e-4]), 2.5)
    rng = np.random.default_rng(2)
    Z = rng.random((12, 2))
    T = np.sin(3 * Z[:, :1]) + Z[:, 1:] ** 2
    residual = loo_residuals(kernel, Z, T)[:, 0]
    sk_kernel = ConstantKernel(1.5, "fixed") * Matern([0.4, 0.7], "fixed", nu=2.5)
    expected = []
    for i in range(len(Z)):
        keep = np.arange(len(Z)) != i
        gp = GaussianProcessRegressor(sk_kernel, alpha=1e-4, optimizer=None).fit(Z[keep], T[keep, 0])
        expected.append(T[i, 0] - gp.predict(Z[i : i + 1])[0])
    # R&W eq. 5.12 is exact; round-off of 12-point solves is ~1e-13
    np.testing.assert_allclose(residual, expected, rtol=0, atol=1e-10)


@pytest.fixture(scope="module")
def fitted_gp():
    rng = np.random.default_rng(3)
    space = ParameterSpace.uniform({"a": (0.0, 2.0), "b": (-1.0, 1.0)})
    X = space.sample(25, seed=4)
    noise = 1 + 0.01 * rng.standard_normal(len(X))  # 1 % noise: the fitted noise keeps K well conditioned
    y = pd.DataFrame({"f": np.sin(2 * X.a) + X.b * noise, "g": np.exp(X.a * X.b) * noise})
    return space, X, y, GPSurrogate(kernel="matern").fit(X, y, space=space)


def test_the_kernel_read_from_the_gp_gives_its_predictive_variance(fitted_gp):
    space, X, _, gp = fitted_gp
    U = np.random.default_rng(5).random((200, 2))
    plan = VariancePlan(kernel_of(gp), (X.to_numpy() - [0.0, -1.0]) / 2.0, U, U[:3])
    _, std = gp.predict_latent(space.from_unit(U))
    expected = (std.to_numpy() / gp.y_scale_) ** 2  # the GP's std includes its white noise
    # same kernel and data: agreement to round-off, relative to the amplitude (measured 5e-14)
    np.testing.assert_allclose(plan.var_U.T + kernel_of(gp).noise, expected, rtol=0,
                               atol=1e-12 * kernel_of(gp).amplitude.max())


def test_output_weights_turn_the_latent_variance_into_the_output_variance(fitted_gp):
    space, _, _, gp = fitted_gp
    points = space.from_unit(np.random.default_rng(6).random((100, 2)))
    w = output_weights(gp, points)
    mean, std = gp.predict(points, return_std=True)
    _, latent_std = gp.predict_latent(points)
    var_t = (latent_std.to_numpy() / gp.y_scale_) ** 2
    # delta method against the exact log-normal variance of the log output g: equal to
    # O(s^2) relative, s (the latent std of ln g) is below 0.04 here: measured 1.7e-3, 1 % allowed
    var_y = np.var(mean.to_numpy(), axis=0)
    np.testing.assert_allclose(w.T * var_t * var_y, std.to_numpy() ** 2, rtol=0.01)


def test_leave_one_out_q2_of_the_gp_matches_refits(fitted_gp):
    space, X, y, gp = fitted_gp
    loo = scores(gp, X, y, "loo")
    kern = kernel_of(gp)
    expected = []
    for j, name in enumerate(["f", "g"]):
        sk = ConstantKernel(kern.amplitude[j], "fixed") * Matern(kern.length_scales[j], "fixed", nu=kern.nu)
        t = ((np.log(y[name]) if gp.transforms_[name] == "log" else y[name]) - gp.y_mean_[j]) / gp.y_scale_[j]
        Z = space.to_unit(X)
        pred = []
        for i in range(len(X)):
            keep = np.arange(len(X)) != i
            refit = GaussianProcessRegressor(sk, alpha=kern.noise[j], optimizer=None).fit(Z[keep], t[keep])
            value = refit.predict(Z[i : i + 1])[0] * gp.y_scale_[j] + gp.y_mean_[j]
            pred.append(np.exp(value) if gp.transforms_[name] == "log" else value)
        expected.append(q2(y[name].to_numpy(), np.array(pred)))
    # closed form against 25 refits per output, same hyper-parameters (round-off: 1e-10)
    assert [loo["q2_loo_f"], loo["q2_loo_g"]] == pytest.approx(expected, abs=1e-8)
    assert loo["q2_loo"] == min(loo["q2_loo_f"], loo["q2_loo_g"])


SPACE_2D = ParameterSpace.uniform({"x1": (0.0, 1.0), "x2": (0.0, 1.0)})


def branin_like(X: np.ndarray) -> np.ndarray:
    return np.sin(4 * X[:, 0]) + (X[:, 1] - 0.3) ** 2 + 0.5 * X[:, 0] * X[:, 1]


def test_the_design_stops_at_the_target_q2_and_the_estimate_is_honest():
    test_X = SPACE_2D.sample(500, sampler="random", seed=11)
    test_y = pd.DataFrame({"y": branin_like(test_X.to_numpy())})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        first, result = (adaptive_design(branin_like, SPACE_2D, AdaptiveSettings(target_q2=0.999, batch=4, budget=60,
                                                                                 n_initial=6, patience=p),
                                         seed=0, test=(test_X, test_y), progress=False)
                         for p in (1, 2))
    h = first.history  # patience 1: the first fit whose estimate reaches the target stops
    assert first.stopped == "target" and len(first.inputs) == h["runs"].iloc[-1] < 60
    assert h["q2_loo"].iloc[-1] >= 0.999 and (h["q2_loo"].iloc[:-1] < 0.999).all()
    assert list(h["runs"]) == list(range(6, len(first.inputs) + 1, 4))
    # the leave-one-out estimate is close to the held-out truth (measured truth 0.99996 when the
    # estimate passed 0.999: the LOO of a space-filling design is pessimistic, holes where a point is left out)
    assert h["q2_test"].iloc[-1] >= 0.999
    np.testing.assert_array_equal(first.outputs["y"], branin_like(first.inputs.to_numpy()))
    # patience 2 (the default): two fits in a row at the target, one batch more, the same design before it
    h2 = result.history
    assert result.stopped == "target" and len(result.inputs) == len(first.inputs) + 4
    assert (h2["q2_loo"].iloc[-2:] >= 0.999).all() and (h2["q2_loo"].iloc[:-2] < 0.999).all()
    pd.testing.assert_frame_equal(result.inputs.head(len(first.inputs)), first.inputs)


def test_the_design_ends_on_the_budget_with_a_smaller_last_batch():
    result = adaptive_design(branin_like, SPACE_2D, AdaptiveSettings(target_q2=2.0, batch=4, budget=13, n_initial=6),
                             seed=1, progress=False)
    assert result.stopped == "budget" and list(result.history["runs"]) == [6, 10, 13]
    assert len(result.inputs) == 13 and len(np.unique(result.inputs.to_numpy(), axis=0)) == 13


@pytest.mark.parametrize("kwargs, match", [
    ({"budget": 0}, "budget = 0 must be a positive integer"),
    ({"n_initial": 2}, "n_initial = 2 must be between 3"),
    ({"batch": 1.5}, "batch = 1.5 must be a positive integer"),
    ({"target_q2": -1.0}, "target_q2 = -1.0 must be positive"),
    ({"sampler": "halton"}, "sampler = .halton.; choose one of"),
    ({"kernel": "cubic"}, "kernel = 'cubic'; choose one of"),
    ({"n_restarts": -1}, "n_restarts = -1 must be an integer >= 0"),
    ({"chunk_size": 0}, "chunk_size = 0 must be a positive integer"),
    ({"nu": -2.5}, "nu = -2.5 must be a positive number"),
])
def test_bad_settings_are_refused(kwargs, match):
    with pytest.raises(InputError, match=match):
        AdaptiveSettings(**{"budget": 20, **kwargs})


@pytest.mark.parametrize("kwargs, match", [
    ({"weighting": "x"}, "weighting = 'x'; choose one of"),
    ({"criterion": "ei"}, "criterion = 'ei'; choose one of"),
    ({"n_integration": 0}, "n_integration = 0 must be a positive integer"),
    ({"n_candidates": 2.5}, "n_candidates = 2.5 must be a positive integer"),
])
def test_bad_acquisition_settings_are_refused(kwargs, match):
    with pytest.raises(InputError, match=match):
        AcquisitionSettings(**kwargs)


def test_a_default_initial_design_larger_than_the_budget_is_refused():
    with pytest.raises(ValueError, match=r"n_initial = 2 must be between 3 .* and budget = 2"):
        adaptive_design(branin_like, SPACE_2D, AdaptiveSettings(budget=2), progress=False)


def test_a_space_that_is_not_a_uniform_box_is_refused():
    space = ParameterSpace.from_dict({"parameters": {"a": {"distribution": "normal", "mean": 0.0, "std": 1.0}}})
    with pytest.raises(ValueError, match=r"\['a \(normal\)'\] are not uniform"):
        adaptive_design(lambda X: X[:, 0], space, progress=False)


def test_batches_on_dask_give_the_in_process_design():
    distributed = pytest.importorskip("distributed")
    kwargs = dict(settings=AdaptiveSettings(target_q2=2.0, batch=4, budget=14, n_initial=6, chunk_size=3), seed=2,
                  progress=False)
    local = adaptive_design(branin_like, SPACE_2D, **kwargs)
    with distributed.Client(processes=False, n_workers=1, threads_per_worker=2, dashboard_address=None) as client:
        remote = adaptive_design(branin_like, SPACE_2D, scheduler=client, **kwargs)
    # the same points and the same numbers: the design does not depend on where the batches run
    pd.testing.assert_frame_equal(remote.inputs, local.inputs, check_exact=True)
    pd.testing.assert_frame_equal(remote.outputs, local.outputs, check_exact=True)


def test_candidates_put_a_share_on_the_faces_of_the_box():
    u = candidate_points(np.random.default_rng(7), 4000, 2, on_faces=0.5)
    on_face = ((u == 0.0) | (u == 1.0)).any(axis=1)
    assert u.min() >= 0.0 and u.max() <= 1.0
    # half the rows may snap, each coordinate with probability 1/2: 0.5 (1 - 0.5^2) = 0.375 of the rows
    # on a face (binomial std 0.008 at 4000 rows: 4 std allowed)
    assert on_face.mean() == pytest.approx(0.375, abs=0.032)


def test_datasets_evaluate_runs_given_points_in_chunks_in_order():
    from uq.datasets import evaluate

    points = SPACE_2D.sample(20, sampler="random", seed=8)
    out = evaluate(branin_like, points, chunk_size=7)  # three chunks, the last of six rows
    np.testing.assert_array_equal(out["y"], branin_like(points.to_numpy()))  # same code, same numbers
    with pytest.raises(ValueError, match="chunk_size = 0 must be a positive integer"):
        evaluate(branin_like, points, chunk_size=0)
