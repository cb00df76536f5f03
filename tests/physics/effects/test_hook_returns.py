"""What a user's hook may return, what it may not do, and a hook that never returns.

A hook's result is taken as float arrays when it broadcasts to the batch (a list, a Python or numpy scalar, a
float32 array, a pandas Series), refused naming the effect and the hook otherwise, and held to the physical
range of the quantity (:data:`physics.effects.hooks.LIMITS`). A user's hook gets read-only inputs, and a call
still running at :data:`~physics.effects.hooks.HOOK_SECONDS` is stopped.
"""
import contextlib
import decimal
import fractions
import signal
import time
from dataclasses import dataclass

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from physics.effects import BaseEffect, EffectValues, Parameter, hooks
from physics.effects.base import check_effect
from physics.effects.hooks import EffectError, call_hook
from physics.numerics.checks import InputError
from physics.support.model import SupportModel
from tests.helpers import POINTS, effect_returning, evaluate

K = np.array([1.0e8, 2.0e8])
T = np.array([30.0, 80.0])

# every numeric type a hook might hand back for a stiffness: accepted where it broadcasts to the batch
ACCEPTED = {
    "list": lambda K: list(K),
    "tuple of floats": lambda K: tuple(float(v) for v in K),
    "Python float": lambda K: 1.5e8,
    "Python int": lambda K: 150_000_000,
    "numpy float64 scalar": lambda K: np.float64(1.5e8),
    "numpy float32 scalar": lambda K: np.float32(1.5e8),
    "numpy float16 array": lambda K: (K / 1e8).astype(np.float16),  # 1 and 2 N/m: soft, but numbers
    "numpy int64 scalar": lambda K: np.int64(150_000_000),
    "numpy uint32 array": lambda K: (K / 10).astype(np.uint32),
    "numpy longdouble": lambda K: K.astype(np.longdouble),
    "0-d array": lambda K: np.array(1.5e8),
    "one value in a (1,) array": lambda K: K[:1],
    "pandas Series": lambda K: pd.Series(K),
    "pandas Series with another index": lambda K: pd.Series(K, index=["a", "b"]),
    "pandas Index": lambda K: pd.Index(K),
}
REFUSED = {  # -> the words the refusal names
    "numpy bool": (lambda K: np.bool_(True), "bool"),
    "Python bool": (lambda K: True, "bool"),
    "bool array": (lambda K: K > 0, "bool"),
    "Fraction": (lambda K: fractions.Fraction(10**8), "Fraction"),
    "Decimal": (lambda K: decimal.Decimal("1e8"), "Decimal"),
    "dict": (lambda K: {"K": K}, "dict"),
    "ragged list": (lambda K: [1e8, [1e8, 1e8]], "list"),
    "object array": (lambda K: np.array([1e8, "x"], dtype=object), "object"),
    "complex scalar": (lambda K: 1e8 + 1j, "complex"),
    "string": (lambda K: "1e8", "not numbers"),
    "None": (lambda K: None, "not numbers"),
    "three values for two points": (lambda K: np.ones(3) * 1e8, "shape"),
    "pandas DataFrame": (lambda K: pd.DataFrame({"a": K, "b": K}), "shape"),
    "a column (n, 1) that would make a matrix": (lambda K: K.reshape(-1, 1), "shape"),
    "masked NaN": (lambda K: np.ma.masked_invalid(np.array([np.nan, 1e8])).filled(np.nan), "non-finite"),
}


def _user(make, hook="bearing_stiffness"):
    return effect_returning(make, hook)


@pytest.mark.parametrize("kind", ACCEPTED)
def test_a_result_that_broadcasts_is_taken_as_float_values(kind):
    out = call_hook(_user(ACCEPTED[kind]), "bearing_stiffness", {"a": np.full(2, 0.5)}, K, T)
    assert isinstance(out, np.ndarray) and out.dtype == np.float64  # what the models compute with
    expected = np.broadcast_to(np.asarray(ACCEPTED[kind](K), dtype=float), np.broadcast_shapes(np.shape(out), (2,)))
    np.testing.assert_allclose(np.broadcast_to(out, expected.shape), expected, rtol=1e-3)  # float16: 3 digits


@pytest.mark.parametrize("kind", ["list", "Python float", "numpy float32 scalar", "pandas Series"])
def test_the_support_model_runs_with_such_a_hook(kind):
    out = evaluate(_user(ACCEPTED[kind]))
    assert np.all(np.isfinite(out["stiffness_N_per_m"])) and np.all(out["stiffness_N_per_m"] > 0)


@pytest.mark.parametrize("kind", REFUSED)
def test_a_result_that_is_not_numbers_of_the_batch_is_refused_naming_the_hook(kind):
    make, words = REFUSED[kind]
    with pytest.raises(EffectError, match=words) as info:
        call_hook(_user(make), "bearing_stiffness", {"a": np.full(2, 0.5)}, K, T)
    assert "'bad'" in str(info.value) and "bearing_stiffness" in str(info.value)


@given(value=st.one_of(
    st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**30, 10**30), st.booleans(), st.none(),
    st.text(max_size=3), st.complex_numbers(max_magnitude=1e9),
    st.lists(st.floats(1e6, 1e9), min_size=0, max_size=4),
    st.sampled_from([np.float32(2e8), np.int8(3), np.uint64(2**40), np.float16(1.0), np.complex64(1),
                     np.datetime64("2026-01-01"), np.str_("1e8"), pd.NA, pd.NaT, np.bytes_(b"x")]),
    st.builds(pd.Series, st.lists(st.floats(1e6, 1e9), min_size=1, max_size=3)),
))
@settings(max_examples=150, deadline=None)
def test_any_return_value_is_taken_or_refused_as_an_effect_error_never_a_crash(value):
    try:
        out = call_hook(_user(lambda K: value), "bearing_stiffness", {"a": np.full(2, 0.5)}, K, T)
    except EffectError as error:
        assert "'bad'" in str(error) and "bearing_stiffness" in str(error)
        return
    assert out.dtype == np.float64 and np.all(np.isfinite(out)) and np.all(out > 0) and np.all(out <= 1e11)
    np.broadcast_shapes(out.shape, (2,))


@pytest.mark.parametrize("hook, make, unit", [
    ("clearance", lambda c: c * 0 + 1e30, "m"),
    ("bearing_stiffness", lambda Kb: Kb * 1e32, "N/m"),
    ("cage_stiffness", lambda Ksc: Ksc * 1e12, "N/m"),
    ("added_mass", lambda film: 1e6, "kg"),
])
def test_a_result_beyond_the_physical_range_of_its_quantity_is_refused(hook, make, unit):
    effect = _user(make, hook)
    with pytest.raises(EffectError, match=f"physical range.*{unit}|{unit}.*physical range") as info:
        evaluate(effect)
    assert hook in str(info.value)


def test_the_catalogue_stays_inside_the_physical_ranges():
    """The limits are far beyond any catalogue effect at its bounds: the reference with every effect evaluates."""
    from physics.effects import catalogue

    for effect in catalogue("support"):
        values = {q.name: q.bounds[1] for q in effect.parameters}
        out = SupportModel.reference().with_(effects=(EffectValues(effect, values),)).evaluate(POINTS)
        assert np.all(np.isfinite(out["stiffness_N_per_m"])), effect.name


def test_a_hook_that_writes_into_its_input_is_refused_and_moves_nothing():
    @dataclass(frozen=True)
    class Heater(BaseEffect):
        name: str = "heater"
        parameters: tuple = (Parameter("a", neutral=0.0, bounds=(0.0, 1.0), prior_sd=0.5),)

        def clearance(self, p, c, T_f):
            T_f += 40.0  # the film temperature the rest of the solve uses
            return c

    with pytest.raises(EffectError, match="must not write into the arrays") as info:
        SupportModel.reference().with_(effects=(EffectValues(Heater(), {"a": 0.5}),)).evaluate(POINTS)
    assert "'heater'" in str(info.value) and "clearance" in str(info.value)


def test_a_hook_that_never_returns_is_stopped_at_its_time_limit(monkeypatch):
    monkeypatch.setattr(hooks, "HOOK_SECONDS", 0.2)

    def forever(K):
        while True:
            with contextlib.suppress(Exception):  # a hook that swallows every exception is stopped all the same
                time.sleep(0.01)

    start = time.monotonic()
    with pytest.raises(EffectError, match="was stopped there") as info:
        evaluate(effect_returning(forever))
    assert time.monotonic() - start < 10 and "bearing_stiffness" in str(info.value)
    assert signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)  # no timer left behind


def test_the_time_limit_keeps_a_callers_own_timer(monkeypatch):
    monkeypatch.setattr(hooks, "HOOK_SECONDS", 0.2)
    fired = []
    previous = signal.signal(signal.SIGALRM, lambda *a: fired.append(True))
    signal.setitimer(signal.ITIMER_REAL, 30.0)
    try:
        call_hook(_user(lambda K: K), "bearing_stiffness", {"a": np.full(2, 0.5)}, K, T)
        left, _ = signal.getitimer(signal.ITIMER_REAL)
        assert 25.0 < left <= 30.0 and signal.getsignal(signal.SIGALRM) is not None and not fired
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


@pytest.mark.parametrize("scale", [0.0, -1.0, float("nan"), float("inf"), True, "1"])
def test_a_parameter_scale_that_is_not_a_positive_number_is_refused(scale):
    with pytest.raises(InputError, match="scale"):
        Parameter("q", neutral=0.0, bounds=(0.0, 1.0), prior_sd=0.5, scale=scale)


def test_parameters_of_one_name_and_an_effect_without_parameters_are_refused():
    @dataclass(frozen=True)
    class Twice(BaseEffect):
        name: str = "twice"
        parameters: tuple = (Parameter("a", neutral=0.0, bounds=(0.0, 1.0), prior_sd=0.5),
                             Parameter("a", neutral=0.0, bounds=(0.0, 2.0), prior_sd=1.0))

    @dataclass(frozen=True)
    class Bare(BaseEffect):
        name: str = "bare"
        parameters: tuple = ()

    with pytest.raises(InputError, match=r"'twice'.*\['a'\] appear more than once"):
        check_effect(Twice())
    with pytest.raises(InputError, match=r"'bare'.*no parameters"):
        check_effect(Bare())


def test_an_input_handed_back_comes_back_as_an_array_the_solver_may_write_into():
    """A user's hook gets read-only views; one that returns its input unchanged (every identity hook of
    BaseEffect does) must not hand the solver a read-only array: the network's step halving writes into it."""
    out = call_hook(_user(lambda K: K), "bearing_stiffness", {"a": np.full(2, 0.5)}, K, T)
    out[0] = 3.0e8  # as the solver does
    np.testing.assert_array_equal(K, [1.0e8, 2.0e8])  # and the caller's array is untouched


def test_a_value_the_model_hands_in_beyond_the_range_comes_back_unrefused():
    """A support without a bearing hands the bearing hook a rigid element's 1e30 N/m (beyond the 1e11 N/m of any
    real stiffness): handed back unchanged, or made softer, it is the model's own value, not the hook's error."""
    rigid = np.full(2, 1e30)
    out = call_hook(_user(lambda K: K), "bearing_stiffness", {"a": np.full(2, 0.5)}, rigid, T)
    np.testing.assert_array_equal(out, rigid)
    with pytest.raises(EffectError, match="beyond the physical range"):
        call_hook(_user(lambda K: K * 1e25), "bearing_stiffness", {"a": np.full(2, 0.5)}, K, T)
