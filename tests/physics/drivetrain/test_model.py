"""The assembled drivetrain: seed relations (Eqs. 18-24), the targets table, statics, bad input."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from physics.drivetrain import DrivetrainModel
from physics.drivetrain.geometry import SHAFTS

MODEL = DrivetrainModel.reference()
LOW, HIGH = MODEL.torque_range
GRID = np.linspace(LOW, HIGH, 25)
RES = MODEL.modal(torque_Nm=GRID, damped=False)


def test_size_about_100_dof():
    assert 80 <= MODEL.n_dof <= 120


def test_eq_20_22_inertia_from_the_mass_matrix():
    i1, i2 = MODEL.ratios
    rel = MODEL.torsional_relations(2.0)
    assert rel.i_total == pytest.approx(i1 * i2) and i1 * i2 == pytest.approx((60 / 12) * (70 / 14))  # Eq. 18
    # kinetic energy of the kinematically consistent unit rotation of the rotor (gears roll without slip)
    lay = MODEL.layout
    r = np.zeros(MODEL.n_dof)
    for name, speed in zip(SHAFTS, (1.0, -1.0 / i1, 1.0 / (i1 * i2))):
        cb = lay.reductions[SHAFTS.index(name)]
        r[lay.offsets[name] + 3 : lay.offsets[name] + cb.n_boundary : 6] = speed
    assert r @ lay.M @ r == pytest.approx(rel.J_total, rel=1e-12)  # Eq. 20
    assert rel.J_out == pytest.approx((i1 * i2) ** 2 * rel.J_total, rel=1e-12)  # Eq. 22 = i^2 Eq. 20
    assert rel.J_total < 1.1 * MODEL.polar_inertias()[0]  # Eq. 21: the rotor dominates


def test_eq_24_first_torsional_frequency_with_stiff_gears_and_shafts():
    stiff = MODEL.with_(mesh_scale=1e3, shaft_E_scale=1e3)
    f = stiff.modal(torque_Nm=LOW, damped=False).frequency_Hz[0]
    # sqrt(k_out / i^2 / J_total) / 2 pi; remaining bearing/housing compliance ~1.5 % at low torque
    assert f == pytest.approx(stiff.torsional_relations(LOW).frequency_Hz[0], rel=0.02)
    # all other compliances stiff: Eq. 24 over the whole load range (the chainring inertia is left out of Eq. 20)
    rigid = MODEL.with_(mesh_scale=1e3, shaft_E_scale=1e3, bearing_scale=1e3, housing_scale=1e3)
    T = np.array([LOW, 30.0, HIGH])
    f = rigid.modal(torque_Nm=T, damped=False).frequency_Hz[:, 0]
    np.testing.assert_allclose(f, rigid.torsional_relations(T).frequency_Hz, rtol=0.02)


def test_targets_table():
    f0 = RES.frequency_Hz[:, 0]
    assert abs(f0[0] - 24.0) <= 1.0  # first torsional mode 24 +- 1 Hz at low torque
    assert np.all(np.diff(f0) > 0) and f0[0] < 35 < f0[-1] and f0[-1] > 60  # rises through 35, past 60 Hz
    assert np.all((RES.frequency_Hz < 500).sum(axis=1) == 1)  # one mode below 500 Hz
    band = ((RES.frequency_Hz >= 500) & (RES.frequency_Hz <= 1e4)).sum(axis=1)
    assert np.all((band >= 20) & (band <= 35))  # 20 to 35 modes 0.5-10 kHz
    assert set(np.unique(RES.label)) <= {"rigid", "flexible", "combined", "damped"}
    assert np.all(RES.dominant_body[:, 0] == "rotor") and np.all(RES.dominant_motion[:, 0] == "torsion")


def test_first_mode_damping_and_damped_frequency():
    res = MODEL.modal(torque_Nm=LOW)
    zeta = res.damping_ratio[0]
    assert 0.001 < zeta < 0.004  # seed: 0.2 %
    np.testing.assert_allclose(
        res.damped_frequency_Hz, res.frequency_Hz * np.sqrt(1 - res.damping_ratio**2), rtol=1e-12
    )
    approx = MODEL.modal(torque_Nm=LOW, damped=False).damping_ratio
    np.testing.assert_allclose(res.damping_ratio[:5], approx[:5], rtol=0.05)  # light damping: projection ~ exact


def test_static_bearing_loads_balance_the_applied_forces():
    T = np.array([10.0, 80.0])
    loads = MODEL.static_loads(T)
    F = loads.tooth_force_N
    _i1, _ = MODEL.ratios
    r_b = MODEL.gear_geometry.r_base
    np.testing.assert_allclose(F[:, 1] * r_b[3], T, rtol=1e-12)  # output gear torque = output torque
    np.testing.assert_allclose(
        F[:, 0] * r_b[1], F[:, 1] * r_b[2], rtol=1e-12
    )  # intermediate shaft: z2 torque = z3 torque
    for shaft in SHAFTS:
        assert loads.bearing_load_N[shaft].shape == (2, 2, 2)
    total = loads.bearing_load_N["rotor"].sum(axis=1)
    np.testing.assert_allclose(np.linalg.norm(total, axis=1), F[:, 0], rtol=1e-12)  # the pinion force, shared


def test_batch_equals_single_points():
    single = np.array([MODEL.modal(torque_Nm=t, damped=False).frequency_Hz for t in GRID[[0, 7, 24]]])
    np.testing.assert_allclose(
        RES.frequency_Hz[[0, 7, 24]], single, rtol=1e-7
    )  # bearing Newton stops at 1e-10 of the load
    frame = MODEL.modal(torque_Nm=5.0, damped=False).to_frame()
    assert len(frame) == MODEL.n_dof and {"frequency_Hz", "damping_ratio", "label"} <= set(frame.columns)


def test_singular_assembly_is_reported():
    with pytest.raises(ValueError, match="singular assembly"):
        MODEL.with_(chain_scale=1e-14).modal(torque_Nm=10.0, damped=False)


@settings(max_examples=20, deadline=None)
@given(st.one_of(st.floats(max_value=0.49), st.floats(min_value=151.0, allow_infinity=True), st.just(float("nan"))))
def test_torque_outside_the_curves_is_rejected(torque):
    with pytest.raises(ValueError, match="torque_Nm"):
        MODEL.modal(torque_Nm=np.array([10.0, torque]), damped=False)


@settings(max_examples=10, deadline=None)
@given(
    st.floats(max_value=0.0, allow_nan=False),
    st.sampled_from(["bearing_scale", "mesh_scale", "freewheel_scale", "chain_scale", "housing_scale"]),
)
def test_negative_stiffness_is_rejected(bad, name):
    with pytest.raises(ValueError, match=name):
        MODEL.with_(**{name: bad})
    with pytest.raises(ValueError, match=name):
        MODEL.assemble(np.array([10.0, 20.0]), **{name: np.array([1.0, bad])})


def test_schur_effective_stiffness_limits_eqs_15_16():
    from physics.drivetrain.modal import effective_stiffness

    asm = MODEL.assemble(20.0)
    K, M, f = asm.K[0], asm.M, MODEL.flexible_dofs()
    r = np.setdiff1d(np.arange(MODEL.n_dof), f)
    static = K[np.ix_(r, r)] - K[np.ix_(r, f)] @ np.linalg.solve(K[np.ix_(f, f)], K[np.ix_(f, r)])  # Eq. 15
    mass = M[np.ix_(r, r)] - M[np.ix_(r, f)] @ np.linalg.solve(M[np.ix_(f, f)], M[np.ix_(f, r)])  # Eq. 16
    low, high = effective_stiffness(K, M, f, np.array([1e-3, 1e9]))
    np.testing.assert_allclose(low, static, rtol=1e-6, atol=1e-9 * np.abs(static).max())  # w -> 0
    np.testing.assert_allclose(-high / 1e18, mass, rtol=1e-4, atol=1e-6 * np.abs(mass).max())  # w -> inf, O(1/w^2)


# [E-bike drive units, Table 2]: (label, damping ratio %) of the seed's 30 modes under low torque
SEED_TABLE_2 = [("rigid", 0.2), ("rigid", 0.7), ("rigid", 3.2), ("rigid", 0.7), ("rigid", 9.5), ("damped", 99.5),
                ("rigid", 1.0), ("rigid", 0.4), ("rigid", 12.6), ("rigid", 1.8), ("rigid", 1.3), ("combined", 4.6),
                ("combined", 2.6), ("rigid", 3.9), ("rigid", 15.3), ("combined", 3.4), ("flexible", 4.3),
                ("flexible", 2.8), ("damped", 86.1), ("damped", 41.3), ("combined", 14.2), ("damped", 50.5),
                ("combined", 9.0), ("flexible", 1.9), ("damped", 96.7), ("flexible", 0.8), ("flexible", 1.3),
                ("flexible", 8.1), ("flexible", 6.0), ("combined", 7.0)]


def test_damped_label_threshold_reproduces_the_seeds_classes():
    from physics.drivetrain.modal import DAMPED_ABOVE

    zeta = np.array([z for _, z in SEED_TABLE_2]) / 100
    seed_damped = np.array([label == "damped" for label, _ in SEED_TABLE_2])
    # the threshold splits Table 2 exactly as the seed does: all 5 damped, none of the 25 others
    np.testing.assert_array_equal(zeta > DAMPED_ABOVE, seed_damped)
    res = MODEL.modal(2.0)
    band = (res.frequency_Hz >= 500) & (res.frequency_Hz <= 1e4)
    # the reference model's damping stays below the seed's damped class (max 0.19 at 2 N m): none labelled so
    assert res.damping_ratio[band].max() < DAMPED_ABOVE and "damped" not in set(res.label[band])
    assert res.label[0] == "rigid"  # the 24 Hz rotor torsion, rigid as in the seed (flexible fraction 0.027)
