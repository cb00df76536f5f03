"""A user's hook is checked where it is called: NaN, a wrong shape, complex, a wrong sign, an exception
or a slow call stops the run with a message naming the effect and the hook."""
import time
from dataclasses import dataclass

import numpy as np
import pytest

from physics.effects import Parameter, hooks
from physics.effects.hooks import EffectError
from physics.support.model import SupportModel
from tests.helpers import POINTS, effect_returning, evaluate


@pytest.mark.parametrize("make, words", [
    (lambda K: K * np.nan, "non-finite"),
    (lambda K: np.concatenate([K, K]), "shape"),
    (lambda K: K + 0j, "complex"),
    (lambda K: -K, "must be positive"),
    (lambda K: "stiff", "not numbers"),
    (lambda K: 1 / 0, "ZeroDivisionError"),
])
def test_a_misbehaving_hook_is_refused_naming_effect_and_hook(make, words):
    with pytest.raises(EffectError, match=words) as info:
        evaluate(effect_returning(make))
    assert "'bad'" in str(info.value) and "bearing_stiffness" in str(info.value)


def test_an_exception_names_the_file_and_line_of_the_hook():
    with pytest.raises(EffectError, match=r"test_hooks\.py, line \d+"):
        evaluate(effect_returning(lambda K: 1 / 0))


def test_a_slow_hook_is_stopped_after_one_call(monkeypatch):
    monkeypatch.setattr(hooks, "HOOK_SECONDS", 0.05)

    def slow(K):
        time.sleep(0.1)
        return K

    start = time.perf_counter()
    with pytest.raises(EffectError, match="took"):
        evaluate(effect_returning(slow))
    assert time.perf_counter() - start < 5.0  # refused after its first call, not after thousands


def test_a_good_hook_passes_unchanged():
    out = evaluate(effect_returning(lambda K: 0.9 * K))
    base = SupportModel.reference().evaluate(POINTS)
    assert np.all(out["stiffness_N_per_m"] < base["stiffness_N_per_m"])  # a softer bearing: a softer support


@pytest.mark.parametrize("kwargs, words", [
    (dict(bounds=(1.0, 1.0)), "low < high"),
    (dict(prior_sd=0.0), "prior_sd"),
    (dict(bounds=(0.0, np.inf)), "finite"),
])
def test_degenerate_parameters_are_refused(kwargs, words):
    args = dict(name="q", neutral=1.0, bounds=(0.0, 2.0), prior_sd=1.0) | kwargs
    with pytest.raises(ValueError, match=words):
        Parameter(**args)


def test_catalogue_hooks_are_checked_at_their_first_call_only_user_hooks_at_every_call():
    from physics.effects import catalogue, find_effect
    from physics.effects.hooks import call_hook_checked_once
    from physics.effects.support import CageSoftening

    builtin = find_effect("cage_softening", catalogue("support"))
    p = {"softening": np.full(3, 1e-4)}
    checked = set()
    first = call_hook_checked_once(checked, builtin, "cage_stiffness", p, np.full(3, 2e7), np.full(3, 50.0))
    assert (id(builtin), "cage_stiffness") in checked
    again = call_hook_checked_once(checked, builtin, "cage_stiffness", p, np.full(3, 2e7), np.full(3, 50.0))
    np.testing.assert_array_equal(first, again)

    @dataclass(frozen=True)
    class Sometimes(CageSoftening):  # a user's subclass: its own code, checked at every call
        name: str = "sometimes"

        def cage_stiffness(self, p, K_sc, T_s):
            return K_sc * np.where(T_s > 100.0, np.nan, 1.0)

    user = Sometimes()
    call_hook_checked_once(checked, user, "cage_stiffness", p, np.full(3, 2e7), np.full(3, 50.0))
    assert (id(user), "cage_stiffness") not in checked
    with pytest.raises(EffectError, match=r"sometimes.*non-finite"):
        call_hook_checked_once(checked, user, "cage_stiffness", p, np.full(3, 2e7), np.full(3, 150.0))
