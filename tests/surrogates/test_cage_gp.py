"""Tests of surrogates.cage_gp: the GP of the FE cage stiffness, save/load, use in the support model.

The training and held-out sets in tests/data are FE runs at the default mesh written by
``twinrig study cage-fe -o DIR`` (fe-train.csv, fe-test.csv copied as cage-fe-*.csv).
"""

import json

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from physics.support.cage.fe import CageGeometry, fe_stiffness
from physics.support.model import SupportModel
from studies.cage_fe import GEOMETRY_RANGES
from surrogates import load as load_surrogate
from surrogates.cage_gp import CAGE_INPUTS, CAGE_OUTPUT, CageStiffnessGP, cage_stiffness, q2
from surrogates.gp import GPSurrogate
from tests.paths import DATA


@pytest.fixture(scope="module")
def data():
    return pd.read_csv(DATA / "cage-fe-train.csv"), pd.read_csv(DATA / "cage-fe-test.csv")


@pytest.fixture(scope="module")
def gp(data):
    train, _ = data
    return CageStiffnessGP(seed=0).fit(train, train[CAGE_OUTPUT], bounds=GEOMETRY_RANGES)


def test_q2_on_held_out_geometries(gp, data):
    # acceptance: Q^2 >= 0.99 on FE geometries the GP has not seen
    _, test = data
    assert q2(test[CAGE_OUTPUT], gp.predict(test)) >= 0.99


def test_predictive_std_covers_errors(gp, data):
    # the std of log K must be an honest error bar: most held-out errors within 3 sigma
    _, test = data
    mean, std = gp.predict(test, return_std=True)
    z = np.abs(np.log(test[CAGE_OUTPUT].to_numpy() / mean)) / std
    assert np.mean(z < 3.0) >= 0.8


def test_save_load_roundtrip(gp, data, tmp_path):
    # the common surrogate folder: surrogates.load finds the cage GP from its kind
    _, test = data
    gp.save(tmp_path / "gp", {"note": "test"})
    meta = json.loads((tmp_path / "gp" / "metadata.json").read_text())
    assert meta["kind"] == "cage_gp" and meta["cage"]["inputs"] == list(CAGE_INPUTS)
    for back in (CageStiffnessGP.load(tmp_path / "gp"), load_surrogate(tmp_path / "gp")):
        assert type(back) is CageStiffnessGP
        np.testing.assert_array_equal(back.predict(test), gp.predict(test))  # same model, bit for bit
        np.testing.assert_array_equal(back.predict(test, return_std=True)[1], gp.predict(test, return_std=True)[1])
        assert back.metadata_["inputs"] == list(CAGE_INPUTS) and back.metadata_["note"] == "test"
        assert back.bounds_ == gp.bounds_ and back.kernel_ == gp.kernel_
    np.testing.assert_array_equal(back.evaluate(test)[CAGE_OUTPUT].to_numpy(), gp.predict(test))
    with pytest.raises(ValueError, match="bar_length"):
        back.predict(test.assign(bar_length=0.2))  # the design box comes back too


def test_save_refuses_unfitted_and_load_refuses_other_kinds(gp, data, tmp_path):
    with pytest.raises(ValueError, match="fit"):
        CageStiffnessGP().save(tmp_path / "empty")
    train, _ = data
    X = train[list(CAGE_INPUTS)]
    GPSurrogate(kernel="rbf", n_restarts_optimizer=0).fit(X, train[[CAGE_OUTPUT]]).save(tmp_path / "plain")
    with pytest.raises(ValueError, match="not a cage GP"):
        CageStiffnessGP.load(tmp_path / "plain")
    gp.save(tmp_path / "gp")
    gp.save(tmp_path / "gp", overwrite=True)  # its own folder may be replaced
    assert type(load_surrogate(tmp_path / "gp")) is CageStiffnessGP


def test_support_model_takes_cage_stiffness(gp):
    # the GP's K_sc fed as cage_stiffness_N_per_m gives what the support model gives for that value
    geometry = pd.DataFrame({k: [getattr(CageGeometry(), k)] * 2 for k in CAGE_INPUTS})
    K_sc = cage_stiffness(gp, geometry)
    points = pd.DataFrame({"temperature_C": [40.0, 80.0], "force_N": [1200.0, 2200.0],
                           "frequency_Hz": [60.0, 120.0], "cage_stiffness_N_per_m": K_sc})
    model = SupportModel.reference()
    out = model.evaluate(points)
    direct = model.with_(cage=type(model.cage)(K_sc=float(K_sc[0]))).evaluate(points.iloc[:1, :3])
    assert out["stiffness_N_per_m"].iloc[0] == pytest.approx(direct["stiffness_N_per_m"].iloc[0], rel=1e-9)


def test_gp_matches_fresh_fe_run(gp):
    # a geometry inside the box but not in the data: GP within 2 % of a new FE solve
    g = CageGeometry(n_bars=21, bar_width=7.3e-3, bar_thickness=5.1e-3, bar_length=71e-3,
                     ring_thickness=11.5e-3)
    fe = fe_stiffness(g).stiffness
    pred = gp.predict(pd.DataFrame({k: [getattr(g, k)] for k in CAGE_INPUTS}))[0]
    assert pred == pytest.approx(fe, rel=0.02)


def test_rejects_geometry_outside_training_box(gp):
    geometry = pd.DataFrame({k: [getattr(CageGeometry(), k)] for k in CAGE_INPUTS})
    geometry["bar_length"] = 0.2
    with pytest.raises(ValueError, match="bar_length"):
        gp.predict(geometry)
    with pytest.raises(ValueError, match="missing"):
        gp.predict(geometry.drop(columns="n_bars"))


@settings(max_examples=20, deadline=None)
@given(value=st.one_of(st.floats(max_value=0.0), st.just(np.nan), st.just(np.inf)))
def test_rejects_garbage(gp, value):
    geometry = pd.DataFrame({k: [getattr(CageGeometry(), k)] for k in CAGE_INPUTS})
    geometry["bar_width"] = value
    with pytest.raises(ValueError):
        gp.predict(geometry)
