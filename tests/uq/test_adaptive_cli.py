"""`twinrig dataset generate --adaptive` end to end: the dataset format, the history, an interruption."""
import json
import os

import numpy as np
import pytest

from physics.numerics.locks import holder
from physics.support.model import SupportModel
from studies.cli import surrogates as cli_surrogates
from studies.cli.main import main
from uq.datasets import load as load_dataset

# the support model over temperature and force at 40 Hz, the rest at nominal values (two inputs: a quick design)
SPACE_TOML = """
[parameters.temperature_C]
distribution = "uniform"
unit = "degC"
low = 30.0
high = 100.0
[parameters.force_N]
distribution = "uniform"
unit = "N"
low = 1200.0
high = 3200.0
[parameters.frequency_Hz]
distribution = "fixed"
value = 40.0
"""


@pytest.fixture()
def space_file(tmp_path):
    path = tmp_path / "space.toml"
    path.write_text(SPACE_TOML)
    return path


def test_adaptive_generate_writes_a_dataset_with_its_history(tmp_path, space_file, capsys):
    out = tmp_path / "adaptive.parquet"
    assert main(["dataset", "generate", "--adaptive", "--target-q2", "0.999", "--batch", "4", "--budget", "40",
                 "--space", str(space_file), "--seed", "3", "-o", str(out), "--no-progress"]) == 0
    ds = load_dataset(out)
    history = ds.metadata["adaptive"]["history"]
    assert ds.metadata["sampler"] == "adaptive-imse" and ds.metadata["seed"] == 3
    assert history["runs"][0] == 4 and history["runs"][-1] == len(ds) <= 40  # n_initial = max(4, 2 d) = 4
    assert ds.metadata["adaptive"]["stopped"] == "target" and history["q2_loo"][-1] >= 0.999
    assert "the target Q2 was reached" in capsys.readouterr().out
    # the same format as the plain path: every model output, the model's values at the points
    truth = SupportModel.reference().evaluate(ds.inputs)
    np.testing.assert_array_equal(ds.outputs["stiffness_N_per_m"], truth["stiffness_N_per_m"])
    assert list(ds.outputs.columns) == list(truth.columns) and ds.space.names == ["temperature_C", "force_N",
                                                                                  "frequency_Hz"]
    # and a surrogate trains on it as on any dataset
    assert main(["surrogate", "train", str(out), "-o", str(tmp_path / "gp")]) == 0


def test_an_interrupted_run_keeps_every_finished_batch(tmp_path, space_file, monkeypatch, capsys):
    class Interrupted(SupportModel):
        calls = 0

        def evaluate(self, points):
            type(self).calls += 1
            if type(self).calls == 3:  # the second batch after the initial design: Ctrl-C
                raise KeyboardInterrupt
            return super().evaluate(points)

    monkeypatch.setitem(cli_surrogates.MODELS, "support", Interrupted)  # the reference configuration
    out = tmp_path / "cut.parquet"
    code = main(["dataset", "generate", "--adaptive", "--target-q2", "0.99999", "--batch", "3", "--budget", "30",
                 "--space", str(space_file), "-o", str(out), "--no-progress"])
    assert code == 130
    assert "cut.parquet holds the 7 runs of the batches finished" in capsys.readouterr().err
    ds = load_dataset(out)  # the initial design (4) and the first batch (3), a usable dataset
    assert len(ds) == 7 and ds.metadata["adaptive"]["history"]["runs"] == [4, 7]
    # and the run goes on from there, into the same file
    assert main(["dataset", "generate", "--adaptive", "--target-q2", "0.99999", "--batch", "3", "--budget", "15",
                 "--space", str(space_file), "--resume-from", str(out), "-o", str(out), "--overwrite",
                 "--no-progress"]) == 0
    more = load_dataset(out)
    assert len(more) == 15 and more.metadata["adaptive"]["history"]["runs"] == [7, 10, 13, 15]
    assert more.metadata["adaptive"]["resumed_from"]["metadata"]["history"]["runs"] == [4, 7]
    np.testing.assert_array_equal(more.inputs.head(7), ds.inputs)  # the earlier points kept, in order


def test_resume_refuses_a_dataset_of_another_space(tmp_path, space_file, capsys):
    other = tmp_path / "plain.parquet"
    assert main(["dataset", "generate", "--n", "8", "-o", str(other), "--no-progress"]) == 0  # the default space
    assert main(["dataset", "generate", "--adaptive", "--space", str(space_file), "--resume-from", str(other),
                 "-o", str(tmp_path / "a.parquet"), "--no-progress"]) == 2
    assert "was not sampled over this space" in capsys.readouterr().err


def test_plain_generate_still_needs_n(tmp_path, capsys):
    assert main(["dataset", "generate", "-o", str(tmp_path / "x.parquet")]) == 2
    assert "give the number of points --n" in capsys.readouterr().err
    assert not (tmp_path / "x.parquet").exists()


def test_a_second_run_on_the_same_output_stops_on_its_lock(tmp_path, space_file, capsys):
    out = tmp_path / "d.parquet"
    (tmp_path / ".d.parquet.lock").write_text(json.dumps(holder(os.getppid())))  # a live process holds the output
    assert main(["dataset", "generate", "--adaptive", "--budget", "8", "--space", str(space_file), "-o", str(out),
                 "--no-progress"]) == 2
    assert f"another twinrig run (process {os.getppid()})" in capsys.readouterr().err
    assert not out.exists()


def strata(ds, n):
    """Per input, the 1/n-strata its points fall in (a Latin hypercube: each stratum once)."""
    low = np.array([ds.space[c].low for c in ("temperature_C", "force_N")])
    high = np.array([ds.space[c].high for c in ("temperature_C", "force_N")])
    u = (ds.inputs[["temperature_C", "force_N"]].to_numpy() - low) / (high - low)
    return [sorted(np.floor(u[:, j] * n).astype(int)) for j in range(2)]


def test_sampler_chooses_the_initial_design(tmp_path, space_file):
    n = 6  # not a power of two: a Sobol design of 6 does not fill the six 1/6-strata of each input
    for sampler in ("lhs", "sobol"):
        assert main(["dataset", "generate", "--adaptive", "--sampler", sampler, "--n", str(n), "--budget", str(n),
                     "--space", str(space_file), "--seed", "1", "-o", str(tmp_path / f"{sampler}.parquet"),
                     "--no-progress"]) == 0
    lhs, sobol = (load_dataset(tmp_path / f"{s}.parquet") for s in ("lhs", "sobol"))
    # exact: a Latin hypercube has one point in each of the n strata of every input
    assert strata(lhs, n) == [list(range(n))] * 2
    assert strata(sobol, n) != [list(range(n))] * 2  # the check tells the two samplers apart
    assert lhs.metadata["adaptive"]["initial_sampler"] == "lhs"
    assert sobol.metadata["adaptive"]["initial_sampler"] == "sobol"


def test_sampler_with_resume_is_refused(tmp_path, space_file, capsys):
    first = tmp_path / "first.parquet"
    assert main(["dataset", "generate", "--adaptive", "--budget", "4", "--space", str(space_file), "-o", str(first),
                 "--no-progress"]) == 0
    assert main(["dataset", "generate", "--adaptive", "--sampler", "lhs", "--space", str(space_file),
                 "--resume-from", str(first), "-o", str(tmp_path / "b.parquet"), "--no-progress"]) == 2
    assert "--sampler lhs draws the initial design, which --resume-from replaces" in capsys.readouterr().err
    assert not (tmp_path / "b.parquet").exists()
