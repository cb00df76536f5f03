"""`twinrig dataset generate` and `twinrig surrogate train|predict|validate` end to end."""
import json

import numpy as np
import pandas as pd
import pytest

from studies.cli.main import main
from uq.datasets import load as load_dataset


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    folder = tmp_path_factory.mktemp("cli")
    assert main(["dataset", "generate", "--model", "support", "--n", "120", "--sampler", "sobol", "--seed", "0",
                 "-o", str(folder / "train.parquet"), "--no-progress", "--chunk-size", "50"]) == 0
    assert main(["dataset", "generate", "--n", "200", "--sampler", "random", "--seed", "7",
                 "-o", str(folder / "test.parquet"), "--no-progress"]) == 0
    assert main(["surrogate", "train", "--kind", "gp", str(folder / "train.parquet"), "-o", str(folder / "gp")]) == 0
    return folder


def test_generate_writes_a_dataset_with_its_metadata(workdir):
    ds = load_dataset(workdir / "train.parquet")
    assert len(ds) == 120 and ds.metadata["seed"] == 0 and ds.metadata["chunk_size"] == 50
    assert ds.space.names[:3] == ["temperature_C", "force_N", "frequency_Hz"]


def test_predict_writes_means_and_stds(workdir, capsys):
    points = load_dataset(workdir / "test.parquet").inputs.head(7)
    points.to_csv(workdir / "points.csv", index=False)
    assert main(["surrogate", "predict", str(workdir / "gp"), str(workdir / "points.csv"),
                 "-o", str(workdir / "out.csv")]) == 0
    out = pd.read_csv(workdir / "out.csv")
    assert len(out) == 7 and {"stiffness_N_per_m", "damping_Ns_per_m_std"} <= set(out.columns)
    truth = load_dataset(workdir / "test.parquet").outputs.head(7)
    # 120-point GP in 6-D: K within 10 % (measured max 6 % near a corner) and within 5 predicted stds
    # (that corner point: 4.4 stds with the default Matern 7/2, 3.9 with Matern 5/2)
    error = np.abs(out["stiffness_N_per_m"] - truth["stiffness_N_per_m"])
    np.testing.assert_array_less(error, 0.10 * truth["stiffness_N_per_m"])
    np.testing.assert_array_less(error, 5 * out["stiffness_N_per_m_std"])


def test_validate_prints_saves_and_plots(workdir, capsys):
    code = main(["surrogate", "validate", str(workdir / "gp"), str(workdir / "test.parquet"), "--json", "--save",
                 "--plot", str(workdir / "cal.png")])
    assert code == 0
    printed = json.loads(capsys.readouterr().out.split("wrote")[0])
    assert printed["stiffness_N_per_m"]["q2"] > 0.99  # measured 0.997 with 120 training points
    meta = json.loads((workdir / "gp" / "metadata.json").read_text())
    stored = meta["validation"]["metrics"]["damping_Ns_per_m"]
    assert stored["coverage_95"] == printed["damping_Ns_per_m"]["coverage_95"]
    assert (workdir / "cal.png").stat().st_size > 1000


def test_user_errors_exit_2_with_a_message(workdir, capsys):
    assert main(["surrogate", "train", str(workdir / "train.parquet"), "-o", str(workdir / "x"),
                 "--outputs", "nope"]) == 2
    assert "no outputs ['nope']" in capsys.readouterr().err
    pd.DataFrame({"temperature_C": [50.0]}).to_csv(workdir / "bad.csv", index=False)
    assert main(["surrogate", "predict", str(workdir / "gp"), str(workdir / "bad.csv"),
                 "-o", str(workdir / "o.csv")]) == 2
    assert "missing ['force_N'" in capsys.readouterr().err
    assert main(["surrogate", "predict", str(workdir / "nowhere"), str(workdir / "bad.csv"),
                 "-o", str(workdir / "o.csv")]) == 2


def test_validate_in_words_and_predict_fills_nominal_inputs(workdir, capsys):
    assert main(["surrogate", "validate", str(workdir / "gp"), str(workdir / "test.parquet"), "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "stiffness_N_per_m (200 held-out points)" in out and "Q2 latent" in out
    assert " N/m (" in out and " N s/m (" in out  # RMSE in the output's unit, then relative to the mean
    pd.DataFrame({"temperature_C": [30.0], "force_N": [1200.0], "frequency_Hz": [40.0]}).to_csv(
        workdir / "three.csv", index=False)
    assert main(["surrogate", "predict", str(workdir / "gp"), str(workdir / "three.csv"),
                 "-o", str(workdir / "three_out.csv")]) == 0
    assert "set to the centre of the surrogate's training box: clearance_m = 0.00015" in capsys.readouterr().err
    row = pd.read_csv(workdir / "three_out.csv").iloc[0]
    # the reference point of support-reference.csv (K = 1.8952e7 N/m): the 120-point GP within 5 %
    assert row.cage_stiffness_N_per_m == pytest.approx(2.27e7) and row.stiffness_N_per_m == pytest.approx(1.8952e7,
                                                                                                       rel=0.05)


def test_the_validation_figure_has_parity_and_calibration(workdir):
    from studies.surrogate_figures import name_and_unit, validation_figure
    from surrogates import load
    from surrogates.validation import interval, validate

    assert name_and_unit("stiffness_N_per_m") == ("stiffness", "N/m")
    assert name_and_unit("damping_Ns_per_m") == ("damping", "N s/m")
    assert name_and_unit("cage_stiffness_N_per_m") == ("cage stiffness", "N/m")
    test = load_dataset(workdir / "test.parquet")
    gp = load(workdir / "gp")
    result = validate(gp, test.inputs, test.outputs)
    names = list(result.metrics.index)
    mean = gp.predict(test.inputs)
    lower, upper = interval(gp, test.inputs, 0.95)
    fig = validation_figure(result, test.outputs[names], mean[names], lower[names], upper[names], "gp on 200 points")
    parity, _, calibration = fig.axes
    assert parity.get_xlabel() == "true stiffness (MN/m)" and parity.get_ylabel() == "predicted stiffness (MN/m)"
    assert "Q² = " in parity.get_title() and "coverage 68 %" in parity.get_title()
    assert [t.get_text() for t in parity.get_legend().get_texts()] == ["predicted = true", "prediction ± 95 % interval"]
    assert calibration.get_ylabel().startswith("observed coverage") and fig.get_suptitle() == "gp on 200 points"
    # the error bars span the 95 % interval the GP states, exp(m +- z s) of ln K (in MN/m), with z its
    # leave-one-out calibrated multiplier (200 training points: calibrated, not the Gaussian's 1.96)
    segments = parity.collections[0].get_segments()
    m, s = gp.predict_latent(test.inputs)
    z = gp.interval_multipliers(0.95)[gp.output_names_.index("stiffness_N_per_m")]
    assert abs(z - 1.959963984540054) > 1e-3
    np.testing.assert_allclose([seg[0][1] for seg in segments], np.exp(m - z * s)["stiffness_N_per_m"] / 1e6,
                               rtol=1e-9)
    np.testing.assert_allclose([seg[1][1] for seg in segments], np.exp(m + z * s)["stiffness_N_per_m"] / 1e6,
                               rtol=1e-9)
    # and the share of true values inside those bars is the reported coverage_95
    inside = (test.outputs[names] >= lower[names]) & (test.outputs[names] <= upper[names])
    np.testing.assert_allclose(inside.mean().to_numpy(), result.metrics["coverage_95"].to_numpy(), atol=1e-12)


def test_validate_warns_where_the_95_interval_covers_too_few():
    from studies.cli.surrogates import metrics_text

    outputs = pd.DataFrame({"damping_Ns_per_m": [1e4, 2e4]})

    def text(coverage_95, gaussian_95):
        m = pd.DataFrame({"n": [64], "q2": [0.99], "q2_latent": [0.99], "rmse": [100.0], "max_abs_error": [300.0],
                          "max_rel_error": [0.02], "coverage_68": [0.6], "coverage_95": [coverage_95],
                          "coverage_68_gaussian": [0.5], "coverage_95_gaussian": [gaussian_95]},
                         index=["damping_Ns_per_m"])
        return metrics_text(m, outputs)

    # 71.9 % of 64 points inside the calibrated 95 % intervals: far below 95 % (two binomial sigmas: 89.6 %)
    low = text(0.719, 0.60)
    assert "(calibrated;" in low and "WARNING: the 95 % intervals cover only 71.9 % of the 64 held-out points" in low
    assert "calibration included" in low
    assert "WARNING" not in text(0.94, 0.90)  # within two binomial sigmas of 95 %
