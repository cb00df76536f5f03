"""Tests of studies.cage_fe and its CLI: geometry sampling, cached FE runs, the command."""
import numpy as np
import pandas as pd
import pytest

from physics.support.cage.fe import MeshSpec
from studies.cage_fe import GEOMETRY_RANGES, decomposition, fe_runs, sample_geometries, switches
from studies.cli.main import build_parser, main
from surrogates.cage_gp import CAGE_INPUTS, CAGE_OUTPUT


def test_sample_geometries_in_box():
    X = sample_geometries(40, seed=1)
    assert list(X.columns) == list(CAGE_INPUTS) and len(X) == 40
    for name, (lo, hi) in GEOMETRY_RANGES.items():
        assert X[name].between(lo, hi).all()
    assert (X["n_bars"] == np.rint(X["n_bars"])).all()  # bar counts are integers
    pd.testing.assert_frame_equal(X, sample_geometries(40, seed=1))  # the seed makes it reproducible


def test_fe_runs_resume_from_cache(tmp_path):
    # an interrupted run keeps its rows and computes only the missing ones
    X = sample_geometries(2, seed=3)
    path = tmp_path / "runs.csv"
    first = fe_runs(X.iloc[:1], path, MeshSpec(level=0.5), progress=False)
    both = fe_runs(X, path, MeshSpec(level=0.5), progress=False)
    assert len(both) == 2
    assert both[CAGE_OUTPUT].iloc[0] == first[CAGE_OUTPUT].iloc[0]  # cached row reused as is
    assert both["seconds"].iloc[0] == first["seconds"].iloc[0]
    assert (both[CAGE_OUTPUT] > 0).all()
    with pytest.raises(ValueError, match="other geometries"):
        fe_runs(sample_geometries(2, seed=4), path, MeshSpec(level=0.5), progress=False)


def test_decomposition_adds_up():
    # the compliance shares add to the elastic FE compliance over the EB cage's
    table = switches(spec=MeshSpec(level=0.5), progress=False)
    d = decomposition(table)
    c = table.set_index("model")["added_compliance_vs_eb"]
    assert d["shear"] + d["three_d"] + d["rings_and_bar_ends"] == pytest.approx(c["elastic (full model)"], abs=1e-12)
    assert d["rings_and_bar_ends"] > 0.1  # elastic rings soften the cage by more than 10 %
    assert d["ring_under_bar_ends"] + d["ring_between_bars"] == pytest.approx(d["rings_and_bar_ends"], abs=1e-12)


def test_cli_registered_and_rejects_bad_counts(tmp_path, capsys):
    args = build_parser().parse_args(["study", "cage-fe", "-o", str(tmp_path), "--n-train", "3"])
    assert args.n_train == 3 and str(args.output) == str(tmp_path)
    assert str(build_parser().parse_args(["study", "cage-fe", "--output", "d"]).output) == "d"
    with pytest.raises(SystemExit):  # the old spelling --out is gone, and no abbreviation stands in for it
        build_parser().parse_args(["study", "cage-fe", "--out", "b"])
    assert main(["study", "cage-fe", "-o", str(tmp_path), "--n-train", "3"]) == 2
    assert "n-train" in capsys.readouterr().err
