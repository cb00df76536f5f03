"""The drivetrain veering study: targets table, plots, and (slow) the whole run."""
import json

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from physics.drivetrain import DrivetrainModel  # noqa: E402
from physics.drivetrain.modal import detect_events, modal_analysis  # noqa: E402
from studies.veering import plot_frequency_vs_torque, run, sobol_first_torsional, targets_table  # noqa: E402

MODEL = DrivetrainModel.reference()


def test_targets_table_all_met():
    table = targets_table(MODEL, np.linspace(2.0, 100.0, 30))
    assert len(table) == 8
    assert table["met"].all(), table.to_string()


def test_plot_marks_events():
    grid = np.linspace(2.0, 100.0, 30)
    res = modal_analysis(MODEL, grid, damped=False)
    events = detect_events(grid, (2 * np.pi * res.frequency_Hz) ** 2, res.shapes)
    ax = plot_frequency_vs_torque(res, events)
    assert len(ax.lines) > len([e for e in events if e.kind == "veering"])  # mode lines plus markers
    assert ax.get_xlabel() == "output torque [N m]"


def test_sobol_low_torque_freewheel_and_chain_dominate():
    S = sobol_first_torsional(MODEL, n=64, seed=1, torque_Nm=2.0).set_index("name")
    # at 2 N m k_out is freewheel (+ clutch) in series with the chain: they carry the variance
    assert S.loc[["freewheel_scale", "chain_scale"], "ST"].sum() > 0.9
    assert S.loc[["bearing_scale", "mesh_scale", "housing_scale"], "ST"].max() < 0.05


@pytest.mark.slow
def test_full_study(tmp_path):
    summary = run(tmp_path, n_train=64, n_test=16, n_sobol=64, progress=False)
    assert summary["targets_met"]
    assert summary["veering_torque_max_error_of_range"] < 0.05
    assert summary["veering_gap_max_relative_error"] < 0.10
    for name in (
        "targets.csv",
        "frequency_vs_torque.png",
        "veering_validation.csv",
        "summary.json",
        "sobol_first_torsional.csv",
    ):
        assert (tmp_path / name).exists()
    assert json.loads((tmp_path / "summary.json").read_text())["veerings_found"] >= 1
