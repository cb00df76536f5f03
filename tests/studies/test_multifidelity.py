"""The multi-fidelity study at a tiny budget, `surrogate train --kind multifidelity`, the cost verdict,
and (slow) the multi-fidelity acceptance."""
import json
import math
import warnings

import numpy as np
import pandas as pd
import pytest

from studies.cli.main import main
from studies.figures import problems
from studies.multifidelity import MultiFidelitySettings, plot_holdout, run
from studies.multifidelity_runs import acceptance, fixed_step_rig, rig_space
from studies.surrogate_costs import break_even, verdict
from surrogates import load
from surrogates.multifidelity import MultiFidelitySurrogate
from uq.datasets import load as load_dataset
from uq.montecarlo import SEED_CONDITIONS


def tiny_run(out, **kwargs):
    # 6 training and 8 test rig runs in one batch; 32 Saltelli base points (the indices are not converged,
    # and the study warns so); the Monte Carlo at two of the paper's conditions
    settings = MultiFidelitySettings(n_rig=6, n_test=8, n_sobol=32, n_mc=40, **kwargs)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return run(out, settings, seed=0, conditions=SEED_CONDITIONS.iloc[[0, 6]], progress=False)


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("mf") / "study"
    return out, tiny_run(out, n_chain=0)


def test_the_rig_runs_of_a_surrogate_take_one_step_count_over_the_box():
    # the box's hot, high-force, soft-cage corners need 3 steps per sample, the rest 2 (physics/rig/simulation.py,
    # step_counts): a chain of its own choice would jump where the count steps, so the runs fix the largest
    from physics.rig import Rig

    assert fixed_step_rig(rig_space()).substeps == 3
    assert fixed_step_rig(rig_space(), Rig(substeps=5)).substeps == 5  # a rig that fixes its count keeps it


def test_the_study_writes_its_report_figures_and_tables(study):
    out, tables = study
    for name in ("report.html", "sobol.png", "scatter_clouds.png", "holdout.png", "holdout.csv", "indices.csv",
                 "scatter.csv", "costs.csv", "rig_runs.parquet", "rig_test_runs.parquet"):
        assert (out / name).is_file(), name
    report = json.loads((out / "report.json").read_text())
    assert "Surrogate used" in report["headline"] and "rig chain" in report["headline"]
    costs = tables["costs"].iloc[0]
    # 32 * 7 Saltelli points and 40 * 2 Monte Carlo samples through a surrogate of 6 rig runs:
    # the rig chain (>= 0.05 s a run) would take >= 15 s, the surrogate a few seconds
    assert costs["use"] == "surrogate" and costs["n_evaluations"] == 32 * 7 + 40 * 2
    assert costs["break_even"] < costs["n_evaluations"]


def test_six_rig_runs_through_the_harmonic_balance_beat_the_rig_only_gp(study):
    holdout = study[1]["holdout"].set_index(["model", "output"]).rel_rmse
    mf = holdout[next(m for m in holdout.index.levels[0] if m.startswith("multi-fidelity"))]
    gp = holdout["rig-only GP (6 rig runs)"]
    # measured: AR(1) on the harmonic balance misses the rig by ~1e-4 (K) and ~4e-4 (C) at 6 runs,
    # a rig-only GP by ~1e-2; 2e-3 leaves a factor 5 for other seeds and loads
    assert (mf < 2e-3).all() and (mf < gp / 3).all(), (mf, gp)
    low = holdout["harmonic balance alone"]
    assert (low < 3e-3).all()  # the harmonic balance matches the rig chain to a few 1e-4 (forward_rig.py)


@pytest.mark.slow
def test_the_scatter_through_the_surrogate_follows_the_whole_chain(tmp_path):
    scatter = tiny_run(tmp_path / "study", n_chain=5)["scatter"]
    # same samples: the surrogate's clean K, C differ from the rig's by ~1e-4 and the sensor errors
    # (gain, lag) are the same; the white noise differs (analytic against simulated), a small part
    # of the scatter: the means agree to 1e-3 and the stds to a few per cent (measured within 0.3 %)
    assert np.allclose(scatter.same_samples_mean_ratio, 1.0, atol=1e-3), scatter.same_samples_mean_ratio
    assert np.allclose(scatter.same_samples_std_ratio, 1.0, atol=0.05), scatter.same_samples_std_ratio
    # independent samples (40 against 5): the means differ by the chain's Monte Carlo error, std / sqrt(5);
    # four of those bound it at a 1e-4 false-alarm rate
    bound = 4 * scatter.chain_std / np.sqrt(5) / scatter.chain_mean
    assert ((scatter.mean_ratio - 1).abs() < bound).all(), (scatter.mean_ratio, bound)


def test_the_holdout_figure_reads(study):
    out, _ = study
    test = load_dataset(out / "rig_test_runs.parquet")
    fig = plot_holdout(test, {"model": test.outputs * 1.001}, "8 held-out rig runs, 30-100 °C, 40 Hz")
    assert problems(fig) == []


def test_cli_train_predict_validate_round_trip(study, tmp_path, capsys):
    out, _ = study
    mf_dir = tmp_path / "mf"
    assert main(["surrogate", "train", "--kind", "multifidelity", str(out / "rig_runs.parquet"), "-o", str(mf_dir),
                 "--no-progress"]) == 0
    test = load_dataset(out / "rig_test_runs.parquet")
    test.inputs.to_csv(tmp_path / "points.csv", index=False)
    assert main(["surrogate", "predict", str(mf_dir), str(tmp_path / "points.csv"), "-o",
                 str(tmp_path / "p.csv")]) == 0
    predicted = pd.read_csv(tmp_path / "p.csv")
    train = load_dataset(out / "rig_runs.parquet")
    direct = MultiFidelitySurrogate().fit(train.inputs, train.outputs, space=train.space).predict(test.inputs)
    # the CSV holds 17 significant digits: the same fit, so the same numbers to round-off
    np.testing.assert_allclose(predicted[direct.columns].to_numpy(), direct.to_numpy(), rtol=1e-12)
    assert load(mf_dir).kind == "multifidelity"
    capsys.readouterr()
    assert main(["surrogate", "validate", str(mf_dir), str(out / "rig_test_runs.parquet"), "--json",
                 "--no-progress", "--plot", str(tmp_path / "parity.png")]) == 0
    assert (tmp_path / "parity.png").stat().st_size > 10_000  # the parity and calibration panels
    metrics = json.loads(capsys.readouterr().out.split("\nwrote ")[0])
    # the study measured the same surrogate's Q2 above 0.9999 on these runs (relative RMSE ~1e-4)
    assert all(m["q2"] > 0.999 for m in metrics.values()), metrics


def test_break_even_closed_form():
    # N* = (n_train c_model + t_fit) / (c_model - c_pred) = (10 * 1 + 5) / (1 - 0) = 15
    assert break_even(10, 1.0, 5.0, 0.0) == pytest.approx(15.0, rel=1e-15)
    assert math.isinf(break_even(10, 1e-5, 1.0, 5e-5))  # a surrogate slower than the model never pays
    v = verdict("support network", 10_000, 1e-5, 500, 3.0, 5e-5)
    assert v.use == "direct model" and v.sentence().startswith("Direct model used") and "never pays" in v.sentence()
    v = verdict("rig chain", 10_000, 0.1, 16, 1.0, 1e-4)
    assert v.use == "surrogate" and v.surrogate_s == pytest.approx(16 * 0.1 + 1.0 + 1.0, rel=1e-12)
    with pytest.raises(ValueError, match="c_model = nan s must be a finite cost"):
        verdict("x", 1, float("nan"), 1, 0.0, 0.0)


@pytest.mark.slow
def test_acceptance_three_times_fewer_rig_runs_on_five_seeds():
    """AR(1) on the harmonic balance matches the rig-only GP's held-out RMSE of ln K
    and ln C at n_H = 16 ... 128 Sobol runs with at least 3x fewer rig runs, on each of 5 seeds
    (benchmarks/bench_multifidelity.py prints the whole table; ~5 min)."""
    result = acceptance(seeds=(0, 1, 2, 3, 4), n_pool=128, n_test=256,
                        variants=("rig-only GP", "AR(1), harmonic balance"))
    ratios = result["ratios"]
    assert ratios.seed.nunique() == 5 and len(ratios) == 5 * 4
    assert (ratios.ratio >= 3).all(), ratios


@pytest.mark.parametrize("field, value", [("n_rig", 2), ("n_test", 3), ("n_mc", 4), ("n_chain", 3), ("n_sobol", 48),
                                          ("low_fidelity", "finite elements"), ("method", "kriging")])
def test_settings_refuse_values_outside_their_range(field, value):
    from physics.numerics.checks import InputError

    with pytest.raises(InputError, match=field):
        MultiFidelitySettings(**{field: value})
