"""uq.datasets: chunked generation, Parquet with metadata, resuming, Dask equality, bad input."""

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from physics.numerics.checks import InputError, PathError
from physics.support.model import SupportModel
from uq.datasets import Dataset, DatasetFile, generate, load
from uq.space import ParameterSpace

MODEL = SupportModel.reference()
SPACE = MODEL.default_space()


class CountingModel:
    """The support model, counting evaluate() calls and optionally failing after some chunks."""

    name = "counting-support"

    def __init__(self, fail_after=None):
        self.calls = 0
        self.fail_after = fail_after

    def evaluate(self, points):
        self.calls += 1
        if self.fail_after is not None and self.calls > self.fail_after:
            raise KeyboardInterrupt("simulated interruption")
        return MODEL.evaluate(points)


def test_support_dataset_matches_direct_evaluation_and_round_trips(tmp_path):
    path = tmp_path / "ds.parquet"
    ds = generate(MODEL, SPACE, 300, sampler="sobol", seed=4, chunk_size=64, progress=False,
                  save=DatasetFile(path=path))
    assert list(ds.inputs.columns) == SPACE.names and len(ds) == 300
    # chunking must not change anything: one direct batch call gives the same numbers
    direct = MODEL.evaluate(SPACE.sample(300, "sobol", seed=4))
    pd.testing.assert_frame_equal(ds.outputs, direct, check_exact=False, rtol=1e-12)
    back = load(path)
    pd.testing.assert_frame_equal(back.inputs, ds.inputs)
    pd.testing.assert_frame_equal(back.outputs, ds.outputs)
    meta = back.metadata
    assert back.space == SPACE
    assert meta["seed"] == 4 and meta["sampler"] == "sobol" and meta["n"] == 300
    assert meta["model"]["name"] == "support" and meta["model"]["config"]["mass"] == 311.6
    assert meta["code_version"] and meta["format_version"] == 1
    assert not (tmp_path / "ds.parquet.chunks").exists()  # the sidecar goes once the file is in place
    assert back.hash() == ds.hash()


def test_callable_model_gets_the_space_columns_in_order():
    space = ParameterSpace.uniform({"x1": (-np.pi, np.pi), "x2": (0.0, 1.0)})
    ds = generate(lambda X: np.column_stack([X[:, 0] + 10 * X[:, 1], X[:, 1]]), space, 33, chunk_size=10,
                  progress=False)
    np.testing.assert_allclose(ds.outputs["y0"], ds.inputs["x1"] + 10 * ds.inputs["x2"], rtol=1e-15)
    named = generate(lambda X: X[:, 0], space, 8, progress=False, output_names=["f"])
    assert list(named.outputs.columns) == ["f"]


def test_interrupted_run_resumes_computing_only_missing_chunks(tmp_path):
    path = tmp_path / "ds.parquet"
    file = DatasetFile(path=path)
    previous = generate(MODEL, SPACE, 50, seed=9, progress=False, save=file)  # an older file at the same path
    flaky = CountingModel(fail_after=4)
    with pytest.raises(KeyboardInterrupt):
        generate(flaky, SPACE, 1000, seed=1, chunk_size=100, progress=False, save=file)
    chunks = sorted((tmp_path / "ds.parquet.chunks").glob("chunk-*.parquet"))
    assert len(chunks) == 4
    # the interruption left the older dataset intact and readable, not a half-written one
    pd.testing.assert_frame_equal(load(path).outputs, previous.outputs)
    rerun = CountingModel()
    ds = generate(rerun, SPACE, 1000, seed=1, chunk_size=100, progress=False, save=file)
    assert rerun.calls == 6  # 10 chunks, 4 already done
    uninterrupted = generate(MODEL, SPACE, 1000, seed=1, chunk_size=100, progress=False)
    pd.testing.assert_frame_equal(ds.outputs, uninterrupted.outputs)
    pd.testing.assert_frame_equal(load(path).outputs, uninterrupted.outputs)


def test_sidecar_of_another_run_is_refused(tmp_path):
    file = DatasetFile(path=tmp_path / "ds.parquet")
    with pytest.raises(KeyboardInterrupt):
        generate(CountingModel(fail_after=1), SPACE, 300, seed=1, chunk_size=100, progress=False, save=file)
    with pytest.raises(ValueError, match=r"another run \(it differs in \['seed'\]\)"):
        generate(CountingModel(), SPACE, 300, seed=2, chunk_size=100, progress=False, save=file)


def test_model_returning_nan_is_refused():
    space = ParameterSpace.uniform({"x": (0.0, 1.0)})
    with pytest.raises(ValueError, match=r"model output 'y' is nan at 1 points, first at \{'x'"):
        generate(lambda X: np.where(X[:, 0] == X[:, 0].max(), np.nan, X[:, 0]), space, 16, progress=False)


def test_bad_arguments_and_files(tmp_path):
    with pytest.raises(ValueError, match="chunk_size"):
        generate(MODEL, SPACE, 10, chunk_size=0, progress=False)
    with pytest.raises(ValueError, match="scheduler"):
        generate(MODEL, SPACE, 10, scheduler=3, progress=False)
    with pytest.raises(ValueError, match="ParameterSpace"):
        generate(MODEL, {"x": (0, 1)}, 10, progress=False)
    with pytest.raises(InputError, match="overwrite"):
        DatasetFile(path=tmp_path / "ds.parquet", overwrite="yes")
    with pytest.raises(InputError, match="path"):
        DatasetFile(path="")
    with pytest.raises(PathError, match=r"missing.parquet: no such dataset file"):
        load(tmp_path / "missing.parquet")
    plain = tmp_path / "plain.parquet"
    pd.DataFrame({"a": [1.0]}).to_parquet(plain)
    with pytest.raises(ValueError, match="not a twinrig dataset"):
        load(plain)
    with pytest.raises(ValueError, match="both inputs and outputs"):
        Dataset(pd.DataFrame({"a": [1.0]}), pd.DataFrame({"a": [2.0]}))


def test_dask_local_cluster_gives_the_in_process_dataset():
    distributed = pytest.importorskip("distributed")
    local = generate(MODEL, SPACE, 600, seed=3, chunk_size=100, progress=False)
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster, distributed.Client(cluster) as client:
        assert len(client.scheduler_info()["workers"]) == 2
        remote = generate(MODEL, SPACE, 600, seed=3, chunk_size=100, scheduler=client, progress=False)
        by_address = generate(MODEL, SPACE, 200, seed=5, chunk_size=50, scheduler=cluster.scheduler_address,
                              progress=False)
    # same code on the same points: bit-for-bit the same numbers
    pd.testing.assert_frame_equal(remote.inputs, local.inputs, check_exact=True)
    pd.testing.assert_frame_equal(remote.outputs, local.outputs, check_exact=True)
    pd.testing.assert_frame_equal(by_address.outputs, generate(MODEL, SPACE, 200, seed=5, progress=False).outputs)


@settings(max_examples=30, deadline=None)
@given(n=st.one_of(st.integers(max_value=0), st.floats(allow_nan=True), st.text(max_size=3), st.none()))
def test_generate_refuses_a_bad_number_of_points(n):
    with pytest.raises(ValueError, match="must be a positive integer"):
        generate(MODEL, SPACE, n, progress=False)
