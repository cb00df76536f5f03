
import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from physics.numerics.checks import OutsideValidity
from physics.support import network
from physics.support.model import DEFAULT_RANGES, ConvergenceError, SupportModel
from tests.paths import DATA, REPOSITORY

INPUTS = ["temperature_C", "force_N", "frequency_Hz"]


@pytest.fixture(scope="module")
def model():
    return SupportModel.reference()


@pytest.fixture(scope="module")
def reference():
    return pd.read_csv(DATA / "support-reference.csv")


def test_reference_file_is_the_shared_one():
    shared = REPOSITORY.parent / "shared" / "reference" / "support-reference.csv"
    if not shared.exists():
        pytest.skip("../shared is not beside this checkout")
    assert (DATA / "support-reference.csv").read_bytes() == shared.read_bytes()


@pytest.mark.parametrize("solver", ["newton", "relaxation"])
def test_every_reference_column_is_reproduced_to_half_a_percent(model, reference, solver):
    out = model.with_(solver=solver).evaluate(reference[INPUTS])
    outputs = [c for c in reference.columns if c not in INPUTS]
    rel = (out[outputs] - reference[outputs]).abs() / reference[outputs].abs()
    # acceptance: 0.5 % at every point and column (measured worst: 4.4e-4, the bearing tangent)
    assert rel.to_numpy().max() < 5e-3, rel.max()


def test_reference_statements_of_the_support_model_page(model):
    out = model.evaluate(pd.DataFrame({"temperature_C": [30.0], "force_N": [1200.0], "frequency_Hz": [40.0]}))
    assert out.natural_frequency_Hz[0] == pytest.approx(39.25, abs=0.01)  # m chosen for 39.25 Hz
    assert out.bearing_share[0] == pytest.approx(0.231, abs=5e-4)  # 23.1 %


def test_solvers_agree_to_the_tolerance(model):
    rng = np.random.default_rng(1)
    n = 400
    points = pd.DataFrame({name: rng.uniform(*DEFAULT_RANGES[name], n) for name in DEFAULT_RANGES})
    points = points.drop(columns=["bearing_gap_m"])
    # the paper's fixed factor 0.5 stops contracting at large eccentricity (see the next test)
    points["force_N"] = rng.uniform(500.0, 2000.0, n)
    newton = model.evaluate(points)
    relaxed = model.with_(solver="relaxation", max_iter=5000).evaluate(points)
    cols = ["stiffness_N_per_m", "damping_Ns_per_m", "film_temperature_C", "sfd_orbit_m"]
    # both stop at a 1e-9 relative change; relaxation converges linearly, so allow 1e-7
    np.testing.assert_allclose(relaxed[cols], newton[cols], rtol=1e-7)
    assert newton.iterations.max() <= 10
    assert relaxed.iterations.mean() > 2 * newton.iterations.mean()


def test_the_seed_fixed_factor_fails_where_newton_converges(model):
    # a point of the default space: eccentricity 0.78, where K_sfd(e) is so steep that
    # x <- 0.5 x + 0.5 G(x) oscillates for ever (45 of 1e5 random points); Newton needs 6 steps
    point = dict(temperature_C=[97.32], force_N=[3096.45], frequency_Hz=[140.71], clearance_m=[0.12767e-3],
                 cage_stiffness_N_per_m=[1.82188e7], bearing_gap_m=[6.776e-6])
    out = model.evaluate(pd.DataFrame(point))
    assert out.iterations[0] <= 10 and out.eccentricity_ratio[0] > 0.75
    with pytest.raises(ConvergenceError, match="relaxation"):
        model.with_(solver="relaxation", max_iter=3000).evaluate(pd.DataFrame(point))


def test_converged_state_satisfies_the_network_equations(model):
    state = network.solve(model, [30.0, 90.0], [3200.0, 800.0], [40.0, 250.0])
    e = state.sfd_orbit_m
    # force balance of the parallel branch and the thermal balance, to the solver tolerance
    np.testing.assert_allclose(e * state.parallel_stiffness_N_per_m, [3200.0, 800.0], rtol=1e-8)
    omega = 2 * np.pi * state.frequency_Hz
    rho = model.lubricant.density(state.film_temperature_C)
    rise = state.sfd_damping_Ns_per_m * (omega * e) ** 2 / (rho * model.lubricant.c_p * model.oil_flow)
    np.testing.assert_allclose(state.film_temperature_C - state.temperature_C, rise, rtol=1e-7)
    # series network: 1/K_tot = 1/K_par + 1/K_b and the static limit of the impedance
    K_b = state.bearing_secant_N_per_m
    np.testing.assert_allclose(1 / state.series_stiffness_N_per_m, 1 / state.parallel_stiffness_N_per_m + 1 / K_b)


def test_the_whole_default_space_evaluates(model):
    rng = np.random.default_rng(0)
    n = 20000
    points = pd.DataFrame({name: rng.uniform(*DEFAULT_RANGES[name], n) for name in DEFAULT_RANGES})
    out = model.evaluate(points)
    assert np.isfinite(out.to_numpy()).all()
    assert out.eccentricity_ratio.max() < 0.95
    assert out.index.equals(points.index)


def test_parameters_broadcast_against_the_points(model):
    points = pd.DataFrame({"temperature_C": [50.0] * 3, "force_N": [1200.0] * 3, "frequency_Hz": [40.0] * 3})
    points["clearance_m"] = [0.13e-3, 0.15e-3, 0.17e-3]
    out = model.evaluate(points)
    # a tighter damper is stiffer and more damped (C ~ 1/c^3)
    assert np.all(np.diff(out.sfd_damping_Ns_per_m) < 0)
    one = model.with_(sfd=model.sfd.__class__(c=0.13e-3)).evaluate(points.iloc[[0], :3])
    assert out.damping_Ns_per_m.iloc[0] == pytest.approx(one.damping_Ns_per_m.iloc[0], rel=1e-12)


def test_hot_oil_softens_the_film_and_load_hardens_the_bearing(model, reference):
    hot = model.evaluate(pd.DataFrame({"temperature_C": [30.0, 100.0], "force_N": 1200.0, "frequency_Hz": 40.0}))
    change = hot.sfd_stiffness_N_per_m.iloc[1] / hot.sfd_stiffness_N_per_m.iloc[0] - 1
    assert change == pytest.approx(-0.886, abs=0.002)  # the reference page: -88.6 %
    load = model.evaluate(pd.DataFrame({"temperature_C": 30.0, "force_N": [1200.0, 3200.0], "frequency_Hz": 40.0}))
    secant_change = load.bearing_secant_N_per_m.iloc[1] / load.bearing_secant_N_per_m.iloc[0] - 1
    assert secant_change == pytest.approx(0.91, abs=0.005)  # +91 %


@pytest.mark.parametrize(
    "column, value, message",
    [
        ("temperature_C", np.nan, "temperature_C"),
        ("temperature_C", 200.0, r"temperature_C.*\[-10, 150\]"),
        ("force_N", -1.0, "force_N"),
        ("force_N", np.inf, "force_N"),
        ("frequency_Hz", 0.0, "frequency_Hz"),
        ("frequency_Hz", 1e6, r"frequency_Hz.*\(0, 5000\]"),
        ("force_N", 5000.0, "eccentricity_ratio"),
    ],
)
def test_bad_points_are_refused_with_the_point_and_the_range(model, column, value, message):
    points = pd.DataFrame({"temperature_C": [30.0, 40.0], "force_N": [1200.0, 1200.0], "frequency_Hz": [40.0, 40.0]})
    points.loc[1, column] = value
    if column == "force_N" and value == 5000.0:  # hot oil, slow orbit: the cage alone cannot hold it
        points.loc[1, ["temperature_C", "frequency_Hz"]] = [100.0, 1.0]
    # a bad value is an InputError (a ValueError); a point outside the model's validity an OutsideValidity
    with pytest.raises((ValueError, OutsideValidity), match=message) as error:
        model.evaluate(points)
    assert "point 1" in str(error.value)
    assert isinstance(error.value, OutsideValidity) == (message == "eccentricity_ratio")


def test_bad_columns_are_refused(model):
    with pytest.raises(ValueError, match="lack the required columns"):
        model.evaluate(pd.DataFrame({"temperature_C": [30.0], "force_N": [1.0]}))
    with pytest.raises(ValueError, match="unknown columns"):
        model.evaluate(pd.DataFrame({"temperature_C": [30.0], "force_N": [1.0], "frequency_Hz": [40.0], "rpm": [1]}))
    with pytest.raises(ValueError, match="empty"):
        model.evaluate(pd.DataFrame({c: [] for c in INPUTS}))


def test_non_convergence_is_raised(model):
    with pytest.raises(ConvergenceError, match="did not converge"):
        one = pd.DataFrame({"temperature_C": [30.0], "force_N": [3200.0], "frequency_Hz": [40.0]})
        model.with_(max_iter=2).evaluate(one)


@settings(max_examples=60, deadline=None)
@given(
    T=st.floats(allow_nan=True, allow_infinity=True, width=64),
    F=st.floats(allow_nan=True, allow_infinity=True, width=64),
    f=st.floats(allow_nan=True, allow_infinity=True, width=64),
)
def test_any_point_gives_finite_outputs_or_a_clear_error(model, T, F, f):
    points = pd.DataFrame({"temperature_C": [T], "force_N": [F], "frequency_Hz": [f]})
    try:
        out = model.evaluate(points)
    except (ValueError, OutsideValidity, ConvergenceError) as error:  # a bad input, outside the model, no convergence
        assert any(name in str(error) for name in (*INPUTS, "eccentricity_ratio", "film_temperature_C", "converge"))
    else:
        assert np.isfinite(out.to_numpy()).all()
        assert 0 <= out.eccentricity_ratio[0] < 0.95
