"""The drivetrain catalogue's spring effects against closed forms: claw-clutch lash, ISO 6336 mesh stiffening."""
import numpy as np
import pytest

from physics.drivetrain import DrivetrainModel, effect_modes, effect_rates
from physics.drivetrain.loads import stiffness_curves
from physics.effects import catalogue, find_effect

MODEL = DrivetrainModel.reference()
T = np.array([2.0, 10.0, 100.0])
GROUP = MODEL.springs.group


def test_clutch_law_is_the_models():
    lash = find_effect("clutch_lash", catalogue("drivetrain"))
    cl = MODEL.config["clutch"]
    assert (lash.k, lash.b, lash.n_claws, lash.radius) == (cl["k"], cl["b"], cl["n_claws"], cl["radius"])
    k, _ = MODEL.spring_rates(T)
    freewheel, _ = stiffness_curves(MODEL.config)
    series = 1.0 / (1.0 / freewheel(T) + 1.0 / lash.clutch_rate(T))
    np.testing.assert_allclose(k[:, MODEL.springs.columns("freewheel")[0]], series, rtol=1e-12)  # same law


def test_clutch_lash_closed_form():
    lash = find_effect("clutch_lash", catalogue("drivetrain"))
    T_l = 15.0
    k0 = effect_rates(MODEL, T)
    k = effect_rates(MODEL, T, (lash,), {"clutch_lash": {"lash_torque_Nm": T_l}})
    freewheel, _ = stiffness_curves(MODEL.config)
    k_cl = lash.clutch_rate(T) * T**2 / (T**2 + T_l**2)  # the claws take the torque in turn below T_l
    col = MODEL.springs.columns("freewheel")[0]
    np.testing.assert_allclose(k[:, col], 1.0 / (1.0 / freewheel(T) + 1.0 / k_cl), rtol=1e-10)
    others = np.arange(k.shape[1]) != col
    assert np.array_equal(k[:, others], k0[:, others])  # only the torsional path
    lam0, _ = effect_modes(MODEL, T)
    lam, _ = effect_modes(MODEL, T, (lash,), {"clutch_lash": {"lash_torque_Nm": T_l}})
    drop = 1 - np.sqrt(lam[:, 0] / lam0[:, 0])
    # 2 N m: the lashed clutch (k_cl x 0.018) becomes comparable to the freewheel: the 24 Hz mode drops
    assert drop[0] > 0.15
    assert drop[-1] < 0.005  # 100 N m: the clutch 50x stiffer than the freewheel and factor 0.98


def test_mesh_load_stiffening_iso_form():
    effect = find_effect("mesh_load_stiffening", catalogue("drivetrain"))
    T_k = 10.0
    k0 = effect_rates(MODEL, T)
    k = effect_rates(MODEL, T, (effect,), {"mesh_load_stiffening": {"knee_torque_Nm": T_k}})
    mesh = np.char.startswith(GROUP.astype(str), "mesh:")
    ratio = k[:, mesh] / k0[:, mesh]
    np.testing.assert_allclose(ratio, np.repeat(((T / (T + T_k)) ** 0.25)[:, None], 2, axis=1), rtol=1e-14)
    assert ratio[1, 0] == pytest.approx(2**-0.25, rel=1e-14)  # at T = T_k: 0.841
    assert np.all(np.diff(ratio[:, 0]) > 0)  # stiffens with load, as ISO 6336-1
    assert np.array_equal(k[:, ~mesh], k0[:, ~mesh])


def test_neutral_catalogue_bit_identical():
    k0 = effect_rates(MODEL, T)
    assert np.array_equal(effect_rates(MODEL, T, catalogue("drivetrain")), k0)
    names = {e.name for e in catalogue("drivetrain")}
    assert {"mesh_softening", "freewheel_lash"}.isdisjoint(names)  # removed: not physical
