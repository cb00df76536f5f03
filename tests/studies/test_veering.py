"""The drivetrain veering study: targets table, plots, and (slow) the whole run."""
import json

import matplotlib

matplotlib.use("Agg")
import numpy as np
import pandas as pd
import pytest

from physics.drivetrain import DrivetrainModel
from physics.drivetrain.modal import detect_events
from studies.veering import (
    VALID_BAND_HZ,
    events_frame,
    plot_frequency_vs_torque,
    run,
    sobol_first_torsional,
    targets_table,
    veering_events,
)

MODEL = DrivetrainModel.reference()


@pytest.fixture(scope="module")
def listed():
    return veering_events(MODEL)


def test_targets_table_all_met(listed):
    res, events = listed
    table = targets_table(MODEL, res.torque_Nm, events)
    assert len(table) == 8
    assert table["met"].all(), table.to_string()


def test_one_event_list_in_table_csv_and_figure(listed):
    """The targets row, events.csv and the figure's legend count the same veerings (one list)."""
    res, events = listed
    n_veer = sum(e.kind == "veering" for e in events)
    # reference, 99 steps over 2-100 N m, mass-weighted MAC, 0-10 kHz: 7 veerings, no crossing
    assert n_veer == 7 and len(events) == 7
    table = targets_table(MODEL, res.torque_Nm, events)
    assert table["value"].iloc[-1].startswith(f"{n_veer} (")
    frame = events_frame(events, f_max=4000.0)
    assert (frame["kind"] == "veering").sum() == n_veer and frame["gap_Hz"].gt(0).all()
    ax = plot_frequency_vs_torque(res, events, f_max=4000.0, M=MODEL.layout.M)
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert f"veering ({n_veer})" in legend
    shown = [line for line in ax.lines if line.get_marker() == "o"]
    assert len(shown) == frame["on_figure"].sum() + 1  # the markers on the plot plus the legend's empty handle
    assert ax.get_xlabel() == "output torque [N m]"
    # every event is inside the valid band and the load range, with a gap above the grid's resolution
    assert all(0 < e.frequency_Hz <= VALID_BAND_HZ[1] and 2.0 <= e.parameter <= 100.0 for e in events)


def test_mass_weighting_changes_the_verdict_of_two_pairs(listed):
    """The plain MAC over metres, radians and modal amplitudes calls two in-band pairs veerings
    (modes 11/12 near 2 kHz, 26/27 near 8 kHz) whose mass-weighted shapes do not exchange."""
    res, _ = listed
    lam = (2 * np.pi * res.frequency_Hz) ** 2
    plain = detect_events(res.torque_Nm, lam, res.shapes, band_Hz=VALID_BAND_HZ)
    weighted = detect_events(res.torque_Nm, lam, res.shapes, M=MODEL.layout.M, band_Hz=VALID_BAND_HZ)

    def pairs(ev):
        return {e.mode for e in ev if e.kind == "veering"}

    assert pairs(plain) - pairs(weighted) == {11, 26}


def test_sobol_low_torque_freewheel_and_chain_dominate():
    S = sobol_first_torsional(MODEL, n=64, seed=1, torque_Nm=2.0).set_index("name")
    # at 2 N m k_out is freewheel (+ clutch) in series with the chain: they carry the variance
    assert S.loc[["freewheel_scale", "chain_scale"], "ST"].sum() > 0.9
    assert S.loc[["bearing_scale", "mesh_scale", "housing_scale"], "ST"].max() < 0.05


def test_sobol_confidence_intervals_follow_the_seed():
    """The bootstrap half-widths are part of the stated result: the same seed gives the same ones
    (exactly: one seeded generator), another seed other ones."""
    first, again = (sobol_first_torsional(MODEL, n=16, seed=0, torque_Nm=2.0) for _ in range(2))
    other = sobol_first_torsional(MODEL, n=16, seed=1, torque_Nm=2.0)
    assert first[["S1_conf", "ST_conf"]].equals(again[["S1_conf", "ST_conf"]])
    assert not first["ST_conf"].equals(other["ST_conf"])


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
    summary_file = json.loads((tmp_path / "summary.json").read_text())
    assert summary_file["veerings_found"] >= 1
    events = pd.read_csv(tmp_path / "events.csv")
    targets = pd.read_csv(tmp_path / "targets.csv")
    # one list: events.csv, summary.json and the targets row count the same veerings
    assert (events["kind"] == "veering").sum() == summary_file["veerings_found"]
    assert targets["value"].iloc[-1].startswith(f"{summary_file['veerings_found']} (")


def test_figures_read_cleanly(listed):
    from studies.figures import problems
    from studies.veering import plot_veering_validation

    res, events = listed
    ax = plot_frequency_vs_torque(res, events, M=MODEL.layout.M)
    # 29 mode numbers at the right edge, none printed on another; event labels readable over the curves
    assert problems(ax.figure) == []
    numbers = [t for t in ax.texts if t.get_text().isdigit()]
    assert len(numbers) == 29
    table = pd.DataFrame({"torque_direct_Nm": [12.0, 18.0, 24.0], "torque_predicted_Nm": [13.0, 18.5, 25.0]})
    assert problems(plot_veering_validation(table).figure) == []  # a title, units
