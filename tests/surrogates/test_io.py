"""Saving and loading surrogates, and the checks on what they are asked to predict."""
import functools
import json

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from physics.numerics.checks import InputError, PathError
from surrogates import EnsembleSurrogate, GPSurrogate, load
from surrogates.base import FORMAT_VERSION, integrity_hash
from surrogates.ensemble import TrainingSettings
from uq.space import Parameter, ParameterSpace

SPACE = ParameterSpace.uniform({"T": (30.0, 100.0), "F": (500.0, 3200.0)}, units={"T": "degC", "F": "N"})


def data(n=40, seed=0):
    X = SPACE.sample(n, "sobol", seed=seed)
    y = pd.DataFrame({"K": 1e7 * (1 + X["F"] / 3200) / (1 + X["T"] / 100), "C": 3e3 * np.exp(-X["T"] / 50)})
    return X, y


@pytest.fixture(scope="module", params=["gp", "nn"])
def fitted(request):
    X, y = data()
    if request.param == "gp":
        return GPSurrogate().fit(X, y, space=SPACE)
    return EnsembleSurrogate(n_members=2, hidden=(8,), training=TrainingSettings(max_epochs=5)).fit(X, y, space=SPACE)


def test_save_and_load_predict_the_same(fitted, tmp_path):
    Xt, _ = data(16, seed=5)
    folder = fitted.save(tmp_path / "s")
    again = load(folder, space=SPACE)
    assert type(again) is type(fitted)
    for a, b in zip(fitted.predict(Xt, return_std=True), again.predict(Xt, return_std=True)):
        pd.testing.assert_frame_equal(a, b, check_exact=True)  # same weights, same numbers
    meta = json.loads((folder / "metadata.json").read_text())
    assert meta["kind"] == fitted.kind and meta["format_version"] == FORMAT_VERSION
    assert meta["input_names"] == ["T", "F"] and meta["output_names"] == ["K", "C"]
    assert meta["transforms"] == {"K": "log", "C": "log"}
    assert meta["space"] == SPACE.to_dict() and len(meta["training_hash"]) == 64
    assert meta["libraries"]["numpy"] and meta["libraries"]["scikit-learn"]
    fitted.save(folder, overwrite=True)  # with overwrite, saving over its own surrogate folder replaces it
    assert sorted(p.name for p in folder.parent.iterdir()) == ["s"]


def test_load_refuses_another_space_or_format(fitted, tmp_path):
    folder = fitted.save(tmp_path / "s")
    other = ParameterSpace.uniform({"T": (30.0, 120.0), "F": (500.0, 3200.0)}, units=SPACE.units)
    with pytest.raises(ValueError, match=r"another parameter space: the parameters \['T'\] differ"):
        load(folder, space=other)
    meta = json.loads((folder / "metadata.json").read_text())
    meta["format_version"] = FORMAT_VERSION + 1
    (folder / "metadata.json").write_text(json.dumps(meta))
    with pytest.raises(ValueError, match="format version 2; this twinrig reads version 1"):
        load(folder)
    with pytest.raises(PathError, match="not a saved surrogate"):
        load(tmp_path / "nothing")


def test_predict_refuses_bad_columns_and_nan(fitted):
    Xt, _ = data(4, seed=3)
    with pytest.raises(ValueError, match=r"missing \['F'\], unknown \[\]"):
        fitted.predict(Xt[["T"]])
    with pytest.raises(ValueError, match=r"missing \[\], unknown \['speed'\]"):
        fitted.predict(Xt.assign(speed=1.0))
    with pytest.raises(ValueError, match="X column 'T' is nan at row 2"):
        fitted.predict(Xt.assign(T=[50.0, 60.0, np.nan, 70.0]))
    with pytest.raises(ValueError, match="must be a DataFrame"):
        fitted.predict(Xt.to_numpy())
    # column order does not matter, names do
    pd.testing.assert_frame_equal(fitted.predict(Xt[["F", "T"]]), fitted.predict(Xt))


def test_fit_refuses_nan_and_mismatched_data():
    X, y = data()
    with pytest.raises(ValueError, match="y column 'C' is nan at row 3"):
        GPSurrogate().fit(X, y.assign(C=np.where(y.index == 3, np.nan, y["C"])))
    with pytest.raises(ValueError, match="X has 40 rows but y has 39"):
        GPSurrogate().fit(X, y.iloc[:39])
    with pytest.raises(ValueError, match="do not match the space"):
        GPSurrogate().fit(X.rename(columns={"T": "temp"}), y, space=SPACE)
    with pytest.raises(ValueError, match="not fitted"):
        GPSurrogate().predict(X)


def test_fixed_inputs_are_checked_not_learned():
    space = ParameterSpace((*SPACE.parameters, Parameter("m", "fixed", "kg", value=311.6)))
    X, y = data(30)
    X["m"] = 311.6
    gp = GPSurrogate().fit(X, y, space=space)
    assert gp.features_ == ["T", "F"] and gp.fixed_ == {"m": 311.6}
    with pytest.raises(ValueError, match=r"trained with it fixed at 311.6"):
        gp.predict(X.assign(m=300.0))


def test_loading_without_a_space_record_is_refused_against_a_space(tmp_path):
    X, y = data(20)
    folder = GPSurrogate().fit(X, y).save(tmp_path / "nospace")
    assert load(folder).space_ is None
    with pytest.raises(ValueError, match="trained without a parameter space"):
        load(folder, space=SPACE)


@functools.lru_cache(maxsize=1)
def small_gp():
    return GPSurrogate().fit(*data(12))


@settings(max_examples=25, deadline=None)
@given(value=st.sampled_from([float("nan"), float("inf"), -float("inf")]), row=st.integers(0, 3))
def test_any_non_finite_input_is_named(value, row):
    Xt, _ = data(4, seed=1)
    Xt.loc[row, "F"] = value
    with pytest.raises(ValueError, match=f"X column 'F' is {value} at row {row}"):
        small_gp().predict(Xt)


def test_a_surrogate_stands_in_for_the_model_in_generate():
    from uq.datasets import generate

    ds = generate(small_gp(), SPACE, 20, seed=3, chunk_size=8, progress=False)
    pd.testing.assert_frame_equal(ds.outputs, small_gp().predict(ds.inputs))


class TinyGP(GPSurrogate):
    """A user's own kind: found by load from the class tree, no registry."""

    kind = "tiny-gp"


def test_load_finds_a_kind_from_the_class_tree(tmp_path):
    X, y = data(20)
    folder = TinyGP().fit(X, y).save(tmp_path / "tiny")
    again = load(folder)
    assert type(again) is TinyGP and json.loads((folder / "metadata.json").read_text())["kind"] == "tiny-gp"
    pd.testing.assert_frame_equal(again.predict(X), TinyGP().fit(X, y).predict(X))
    meta = json.loads((folder / "metadata.json").read_text())
    meta["kind"] = "kriging"
    (folder / "metadata.json").write_text(json.dumps(meta))
    with pytest.raises(ValueError, match="integrity check failed"):  # an edited kind is caught by the hash
        load(folder)
    from surrogates.io import surrogate_class

    with pytest.raises(ValueError, match=r"unknown surrogate kind 'kriging'; known: \[.*'gp'.*'nn'"):
        surrogate_class("kriging")


def test_saving_never_leaves_a_half_written_folder(tmp_path, monkeypatch):
    X, y = data(20)
    gp = GPSurrogate().fit(X, y)
    folder = gp.save(tmp_path / "s")
    before = (folder / "gp.npz").read_bytes()

    def fail(self, folder):
        (folder / "gp.npz").write_bytes(b"half")
        raise OSError("disk full")

    monkeypatch.setattr(GPSurrogate, "save_weights", fail)
    with pytest.raises(PathError, match=r"cannot write it .disk full") as error:
        gp.save(folder, overwrite=True)
    assert isinstance(error.value.__cause__, OSError)  # the user's disk, said in one line, the cause kept
    assert (folder / "gp.npz").read_bytes() == before  # the old folder stands, whole
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s"]  # no temporary folder left
    with pytest.raises(PathError, match="disk full"):
        gp.save(tmp_path / "new")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s"]


def test_the_light_helpers_do_not_import_torch():
    import subprocess
    import sys

    # uq.datasets (also on Dask workers) uses the package's provenance helpers: importing them and
    # the package must not pull in torch (seconds of import); the GP and the ensemble do
    code = ("import sys; import surrogates, surrogates.provenance, uq.datasets; print('torch' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_a_gp_saved_by_the_scikit_learn_version_is_refused_clearly(tmp_path):
    X, y = data(20)
    folder = GPSurrogate().fit(X, y).save(tmp_path / "gp")
    # a folder of that version: its weights in gps.joblib and no integrity record in the metadata
    (folder / "gp.npz").rename(folder / "gps.joblib")
    meta = json.loads((folder / "metadata.json").read_text())
    del meta["integrity"]
    (folder / "metadata.json").write_text(json.dumps(meta))
    with pytest.raises(InputError, match=r"has no integrity record: it was written by an older version of twinrig"):
        load(folder)
    rewrite(folder, {**meta, "integrity": {"files": ["gps.joblib"]}})  # given a record, the weights are named
    with pytest.raises(InputError, match=r"holds gps.joblib \(scikit-learn GPs\), not gp.npz.*older version"):
        load(folder)


def test_duplicated_columns_and_points_outside_the_box(fitted):
    X, _ = data(4, seed=3)
    with pytest.raises(ValueError, match=r"X has the column\(s\) \['T'\] more than once"):  # AttributeError before
        fitted.predict(pd.concat([X, X[["T"]]], axis=1))
    far = X.assign(T=[50.0, 1000.0, 60.0, 70.0])
    # the box is the space's [30, 100] degC, so 1000 degC is extrapolation; the in-box rows pass silently
    with pytest.warns(UserWarning, match=r"1 of 4 points lie outside the training box, e.g. T = 1000 at row 1"):
        fitted.predict(far)


def test_integrity_of_weights_and_metadata(tmp_path):
    X, y = data(20)
    folder = GPSurrogate().fit(X, y, space=SPACE).save(tmp_path / "s")
    meta = json.loads((folder / "metadata.json").read_text())
    assert len(meta["integrity"]["sha256"]) == 64 and meta["integrity"]["files"] == ["gp.npz"]
    meta["input_low"] = [0.0, 0.0]  # an edited scaling changes every prediction silently
    (folder / "metadata.json").write_text(json.dumps(meta))
    with pytest.raises(ValueError, match=r"s: integrity check failed: metadata.json or the weights"):
        load(folder)


def test_the_ensemble_hyper_parameters_round_trip_through_save_and_load(tmp_path):
    X, y = data(24)
    Xt, _ = data(8, seed=5)
    training = TrainingSettings(max_epochs=6, batch_size=8, learning_rate=5e-3, weight_decay=1e-4, patience=4,
                                val_fraction=0.25)
    nn = EnsembleSurrogate(n_members=2, hidden=(8,), training=training, seed=3).fit(X, y, space=SPACE)
    folder = nn.save(tmp_path / "nn")
    meta = json.loads((folder / "metadata.json").read_text())
    assert meta["params"]["training"] == {"max_epochs": 6, "batch_size": 8, "learning_rate": 5e-3,
                                          "weight_decay": 1e-4, "patience": 4, "val_fraction": 0.25}
    again = load(folder)
    assert again.training == training and again.get_params()["seed"] == 3
    pd.testing.assert_frame_equal(nn.predict(Xt), again.predict(Xt), check_exact=True)
    # training settings saved flat beside the other hyper-parameters (an older layout) are refused
    meta["params"] = {**{k: v for k, v in meta["params"].items() if k != "training"}, **meta["params"]["training"]}
    meta["integrity"]["sha256"] = integrity_hash(meta, folder, meta["integrity"]["files"])
    (folder / "metadata.json").write_text(json.dumps(meta))
    with pytest.raises(InputError, match=rf"{folder}: its training settings are not the fields .* under "
                       r"params.training: it was written by an older version of twinrig"):
        load(folder)


def rewrite(folder, meta, weights=None):
    """Write ``meta`` (and the weight files ``weights``: name -> bytes) into a saved folder with a valid
    integrity record, as an older twinrig would have saved it."""
    for name, payload in (weights or {}).items():
        (folder / name).write_bytes(payload)
    files = sorted(meta["integrity"]["files"])
    meta["integrity"] = {"sha256": integrity_hash(meta, folder, files), "files": files}
    (folder / "metadata.json").write_text(json.dumps(meta))


def test_older_layouts_are_refused_naming_the_folder(fitted, tmp_path):
    folder = fitted.save(tmp_path / "s")
    meta = json.loads((folder / "metadata.json").read_text())
    old = {k: v for k, v in meta.items() if k != "configuration"}  # written before configurations were recorded
    rewrite(folder, old)
    with pytest.raises(InputError, match=rf"{folder}: metadata.json lacks the key\(s\) \['configuration'\]: it was "
                       "written by an older version of twinrig.*train it again") as error:
        load(folder)
    assert error.value.__cause__ is None or not isinstance(error.value.__cause__, KeyError)


def test_a_gp_saved_without_its_calibration_is_refused(tmp_path):
    X, y = data(20)
    folder = GPSurrogate().fit(X, y).save(tmp_path / "gp")
    with np.load(folder / "gp.npz") as w:
        arrays = {k: w[k] for k in w.files if k != "loo_abs_z"}
    np.savez(folder / "gp.npz", **arrays)
    rewrite(folder, json.loads((folder / "metadata.json").read_text()))
    with pytest.raises(InputError, match=r"gp.npz lacks the array\(s\) \['loo_abs_z'\].*older version"):
        load(folder)


def test_an_unexpected_error_while_loading_is_not_rewrapped(tmp_path, monkeypatch):
    X, y = data(20)
    folder = GPSurrogate().fit(X, y).save(tmp_path / "gp")

    def broken(self, folder, meta):
        raise ValueError("boom")

    monkeypatch.setattr(GPSurrogate, "load_weights", broken)
    with pytest.raises(ValueError, match=r"^boom$") as error:  # a bug shows as itself, with its traceback
        load(folder)
    assert not isinstance(error.value, InputError)


def test_an_ensemble_saved_one_network_per_member_is_refused(tmp_path):
    import io

    import torch

    X, y = data(20)
    folder = EnsembleSurrogate(n_members=2, hidden=(8,), training=TrainingSettings(max_epochs=3)).fit(X, y).save(
        tmp_path / "nn")
    buffer = io.BytesIO()
    torch.save([{"0.weight": torch.zeros(8, 2), "0.bias": torch.zeros(8)}] * 2, buffer)  # the per-member layout
    rewrite(folder, json.loads((folder / "metadata.json").read_text()), {"members.pt": buffer.getvalue()})
    with pytest.raises(InputError, match=r"members.pt holds one network per member.*older version of twinrig"):
        load(folder)
