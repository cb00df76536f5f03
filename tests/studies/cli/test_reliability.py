"""No data loss, no traceback, no silent nonsense; the CLI cases through studies.cli.main.

Each failing command must exit with code 2 and one ``twinrig: error:`` line naming the file (and the
line and column where there is one), leave no traceback, and leave the folder as it was.
"""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from physics.numerics.files import MARKER
from physics.numerics.locks import holder
from studies.cli.main import main
from tests.helpers import fails_cleanly, tree
from tests.paths import REPOSITORY
from tests.studies.cli.reliability_data import measurements, raw_test, sweep


# -- data loss -------------------------------------------------------------------------------------------------
def test_surrogate_train_never_deletes_a_users_folder(trained, tmp_path, capsys):
    user = tmp_path / "results"
    user.mkdir()
    (user / "thesis.tex").write_text("two years of work")
    fails_cleanly(capsys, ["surrogate", "train", trained / "ds.parquet", "-o", user], user, "thesis.tex")
    fails_cleanly(capsys, ["surrogate", "train", trained / "ds.parquet", "-o", user, "--overwrite"], user)
    assert (user / "thesis.tex").read_text() == "two years of work"
    assert sorted(p.name for p in user.iterdir()) == ["thesis.tex"]  # nothing added, nothing hidden
    afile = tmp_path / "notes.txt"
    afile.write_text("mine")
    fails_cleanly(capsys, ["surrogate", "train", trained / "ds.parquet", "-o", afile], afile)
    assert afile.read_text() == "mine" and sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt", "results"]


def test_overwrite_replaces_only_twinrigs_own_surrogate_folder(trained, tmp_path, capsys):
    out = tmp_path / "gp"
    assert main(["surrogate", "train", str(trained / "ds.parquet"), "-o", str(out)]) == 0
    assert sorted(json.loads((out / MARKER).read_text())["files"]) == ["gp.npz", "metadata.json"]
    fails_cleanly(capsys, ["surrogate", "train", trained / "ds.parquet", "-o", out], out, "--overwrite")
    assert main(["surrogate", "train", str(trained / "ds.parquet"), "-o", str(out), "--overwrite"]) == 0
    (out / "my-notes.md").write_text("added by hand")
    fails_cleanly(capsys, ["surrogate", "train", trained / "ds.parquet", "-o", out, "--overwrite"], "my-notes.md")
    assert (out / "my-notes.md").read_text() == "added by hand"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["gp"]  # no .old or .tmp folder left


@pytest.mark.parametrize("argv, kind", [
    (["predict", "support", "--temperature", "30", "--force", "1200", "--frequency", "40", "-o", "{out}/p.csv"],
     "file"),
    (["diagnose", "{m}", "--json", "{out}/d.json"], "file"),
    (["modal", "drivetrain", "--torque", "20", "-o", "{out}/m.csv"], "file"),
    (["study", "paper-support", "-o", "{out}"], "folder"),
    (["rig", "simulate", "{m}", "-o", "{out}"], "folder"),
    (["diagnose", "{m}", "-o", "{out}"], "folder"),
])
def test_writers_refuse_a_users_file_or_folder(tmp_path, capsys, argv, kind):
    m = measurements(tmp_path / "m.csv", ["30,1200,40,2e7,9000"])
    out = tmp_path / "out"
    out.mkdir()
    (out / "mine.txt").write_text("mine")
    if kind == "file":
        target = Path(argv[-1].format(out=out))
        target.write_text("mine too")
    before = tree(tmp_path)
    fails_cleanly(capsys, [a.format(out=out, m=m) for a in argv], out)
    assert tree(tmp_path) == before


def test_study_folders_are_reused_only_with_overwrite(tmp_path, capsys):
    out = tmp_path / "r"
    conditions = tmp_path / "c.csv"
    conditions.write_text("temperature_C,force_N,frequency_Hz\n30,1200,40\n")
    args = ["rig", "simulate", str(conditions), "-o", str(out), "--duration", "0.05", "--settle", "0.01", "--quiet"]
    assert main(args) == 0 and (out / MARKER).exists()
    fails_cleanly(capsys, args, out, "--overwrite")
    assert main(args + ["--overwrite"]) == 0


# -- output paths checked before the work ----------------------------------------------------------------------
def test_output_paths_are_checked_before_the_work(tmp_path, capsys):
    afile = tmp_path / "afile"
    afile.write_text("x")
    m = measurements(tmp_path / "m.csv", ["30,1200,40,2e7,9000"])
    before = tree(tmp_path)
    fails_cleanly(capsys, ["diagnose", m, "--json", afile / "d.json"], afile)  # a parent that is a file
    fails_cleanly(capsys, ["diagnose", m, "-o", afile], afile)  # the report folder onto an existing file
    fails_cleanly(capsys, ["predict", "support", "--temperature", "30", "--force", "1200", "--frequency", "40",
                           "-o", afile / "x.csv"], afile)
    fails_cleanly(capsys, ["identify", tmp_path, "-o", tmp_path], tmp_path)  # -o an existing folder
    fails_cleanly(capsys, ["dataset", "generate", "--n", "8", "-o", afile / "d.parquet"], afile)
    fails_cleanly(capsys, ["study", "sobol-support", "-o", afile], afile)
    assert tree(tmp_path) == before


def test_a_folder_that_cannot_be_written_is_refused_up_front(capsys):
    fails_cleanly(capsys, ["dataset", "generate", "--n", "8", "-o", "/sys/x.parquet"], "/sys", "cannot write")


def test_a_missing_output_folder_is_made_and_removed_again_on_failure(tmp_path, capsys):
    bad = measurements(tmp_path / "bad.csv", ["30,1200,40,2e7,abc"])
    fails_cleanly(capsys, ["diagnose", bad, "--json", tmp_path / "new" / "sub" / "d.json",
                           "-o", tmp_path / "rep"], "bad.csv", "row 2", "damping_Ns_per_m")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.csv"]


def test_generate_stops_on_a_live_lock_and_takes_a_stale_one(tmp_path, capsys):
    out = tmp_path / "d.parquet"
    lock = tmp_path / ".d.parquet.lock"
    lock.write_text(json.dumps(holder(os.getppid())))  # a live process holds the output
    argv = ["dataset", "generate", "--n", "16", "--no-progress", "-o", out]
    fails_cleanly(capsys, argv, out, f"another twinrig run (process {os.getppid()})")
    assert sorted(p.name for p in tmp_path.iterdir()) == [lock.name]  # nothing written, the lock not taken
    lock.write_text(str(2**22 + 1))  # above Linux's largest pid_max: no such process, a stale lock
    assert main([str(a) for a in argv]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.parquet"]


@pytest.mark.slow
def test_the_loser_of_two_concurrent_generates_fails_cleanly(tmp_path):
    """Two `dataset generate` on one output at once: one writes the file, the other stops on the lock."""
    out = tmp_path / "d.parquet"
    argv = [sys.executable, "-m", "studies.cli", "dataset", "generate", "--n", "256", "--chunk-size", "16",
            "--no-progress", "-o", str(out)]
    env = {**os.environ, "PYTHONPATH": str(REPOSITORY)}
    runs = [subprocess.Popen(argv, env=env, stderr=subprocess.PIPE, text=True) for _ in range(2)]
    codes, errs = zip(*[(r.wait(timeout=300), r.stderr.read()) for r in runs])
    assert sorted(codes) == [0, 2], errs
    loser = errs[codes.index(2)]
    assert "Traceback" not in loser and str(out) in loser and ("another twinrig run" in loser or "exists" in loser)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.parquet"]  # no lock, no chunk folder left


def test_a_dataset_larger_than_memory_is_refused(tmp_path, capsys):
    err = fails_cleanly(capsys, ["dataset", "generate", "--n", "1000000000", "-o", tmp_path / "d.parquet"], "GiB")
    assert "n = 1000000000" in err and list(tmp_path.iterdir()) == []


# -- crashes that were tracebacks --------------------------------------------------------------------------------
def test_diagnose_a_frequency_sweep_at_one_temperature_and_force(tmp_path, capsys):
    """5 x 5 rows, one temperature, one force: grouped_cv had no fold (ZeroDivisionError); now leave one
    condition out."""
    out = tmp_path / "d.json"
    assert main(["diagnose", str(sweep(tmp_path / "m.csv")), "--json", str(out)]) == 0
    d = json.loads(out.read_text())
    assert d["verdict"] == "adequate"  # null data (no effect hidden), seed 0


def test_diagnose_a_single_row_warns_instead_of_crashing(tmp_path, capsys):
    """One row: grouped_cv had no fold (ZeroDivisionError); now no cross-validation, and a warning."""
    m = measurements(tmp_path / "one.csv", ["50,1200,40,2.0e7,9000"])
    assert main(["diagnose", str(m), "--json", str(tmp_path / "d.json")]) == 0
    err = capsys.readouterr().err
    assert "twinrig: warning: " in err and "one.csv: a single condition (1 row)" in err
    assert json.loads((tmp_path / "d.json").read_text())["verdict"]


def test_cv_folds_fall_back_to_one_condition_out():
    from uq.diagnosis.measurements.support import validate_measurements
    from uq.diagnosis.screening.steps import cv_folds

    rows = pd.DataFrame({"temperature_C": 50.0, "force_N": 1200.0, "frequency_Hz": [20, 20, 40, 40, 80.0],
                         "stiffness_N_per_m": [2e7, 2.02e7, 2.1e7, 2.08e7, 2.3e7],
                         "damping_Ns_per_m": [5e3, 5.1e3, 5.2e3, 5.1e3, 5.5e3]})
    folds = cv_folds(validate_measurements(rows))
    assert [f.sum() for f in folds] == [2, 2, 1]  # three conditions, each left out once
    one = validate_measurements(rows.iloc[:1])
    assert cv_folds(one) == []  # a single condition: no cross-validation (grouped_cv gives NaN)


@pytest.mark.parametrize("rows, pattern", [
    (["30,1200,40,1e300,9000"], "line 2|row 2"),  # K = 1e300: outside (0, 1e10] N/m
    (["30,1200,40,2e7,9000"] * 2 + ["30,1200,40,2e7,9000"], "identical"),  # zero pure error (was SVD failure)
    (["30,1200,40,2.00e7,9000", "30,1200,40,2.02e7,9100", "30,1200,40,1.98e7,8900", "30,1200,40,6e7,9000"],
     "robust sigmas"),  # one repeat 3x off the others
])
def test_diagnose_refuses_degenerate_or_absurd_data(tmp_path, capsys, rows, pattern):
    import re

    m = measurements(tmp_path / "m.csv", rows)
    err = fails_cleanly(capsys, ["diagnose", m], "m.csv")
    assert re.search(pattern, err), err


def test_input_that_is_a_folder_or_not_text(tmp_path, capsys, trained):
    (tmp_path / "bin.csv").write_bytes(b"temperature_C\n\xff\xfe\n")
    fails_cleanly(capsys, ["diagnose", tmp_path], tmp_path, "folder")
    fails_cleanly(capsys, ["diagnose", tmp_path / "bin.csv"], "bin.csv", "line 2", "UTF-8")
    fails_cleanly(capsys, ["predict", "support", tmp_path], tmp_path)
    fails_cleanly(capsys, ["surrogate", "predict", trained / "gp", tmp_path, "-o", tmp_path / "p.csv"], tmp_path)
    fails_cleanly(capsys, ["surrogate", "train", tmp_path, "-o", tmp_path / "s"], tmp_path)


def test_a_damaged_surrogate_folder_is_refused_before_unpickling(trained, tmp_path, capsys):
    points = tmp_path / "p.csv"
    points.write_text("temperature_C,force_N\n50,1200\n")
    for damage in ("weights", "kind", "bounds", "names"):
        gp = tmp_path / damage
        gp.mkdir()
        for f in (trained / "gp").iterdir():
            (gp / f.name).write_bytes(f.read_bytes())
        meta = json.loads((gp / "metadata.json").read_text())
        if damage == "weights":
            (gp / "gp.npz").write_bytes(b"garbage")
        else:
            meta.update({"kind": {"kind": "nn"}, "bounds": {"input_high": [1e9, 1e9]},
                         "names": {"output_names": meta["output_names"][::-1]}}[damage])
            (gp / "metadata.json").write_text(json.dumps(meta))
        fails_cleanly(capsys, ["surrogate", "predict", gp, points, "-o", tmp_path / "o.csv"], gp, "integrity")
    assert not (tmp_path / "o.csv").exists()


# -- silent wrong results --------------------------------------------------------------------------------------
@pytest.mark.parametrize("kwargs, pattern", [
    (dict(force_scale=0.0), "'force_x_N' is constant"),  # zero force (K was m w^2 = 2.17e7 before)
    (dict(disp_scale=0.0), "'disp_x_m' is constant"),  # zero displacement (K = inf, C = -inf before)
    (dict(meta={"frequency_Hz": 41.0}), r"40 Hz, more than \+-0.5 Hz off"),  # sidecar 1 Hz off the signal
    (dict(meta={"phase_lag_rad": 100.0}), r"phase_lag_rad = 100.0 is outside the valid range \[-pi, pi\]"),
])
def test_identify_refuses_what_it_cannot_identify(tmp_path, capsys, kwargs, pattern):
    import re

    raw_test(tmp_path / "raw", **kwargs)
    err = fails_cleanly(capsys, ["identify", tmp_path / "raw", "-o", tmp_path / "k.csv"], "t.")
    assert re.search(pattern, err), err
    assert not (tmp_path / "k.csv").exists()


def test_identify_refuses_a_constant_force_and_dead_y_channels(tmp_path):
    from physics.rig.identification import identify
    from physics.rig.raw_files import RawFileError, read_test
    from tests.studies.cli.reliability_data import FS, MASS

    csv = raw_test(tmp_path)
    test = read_test(csv)
    with pytest.raises(ValueError, match="force channel x has no component at the excitation"):
        identify(np.full_like(test.force_N, 1200.0), test.disp_m, FS, 40.0, MASS)  # a constant force
    frame = pd.read_csv(csv)
    frame[["force_y_N", "disp_y_m"]] = 0.0  # all-zero y channels wrote empty cells before
    frame.to_csv(csv, index=False)
    with pytest.raises(RawFileError, match="'force_y_N' is constant"):
        read_test(csv)


def test_identify_refuses_a_file_cut_mid_number(tmp_path, capsys):
    csv = raw_test(tmp_path / "raw")
    text = csv.read_text()
    last = text.rstrip("\n").rsplit("\n", 1)[1]
    cut = last[: last.rindex("e")]  # the last displacement loses its exponent: -7.9e-06 -> -7.9
    csv.write_text(text.rstrip("\n").rsplit("\n", 1)[0] + "\n" + cut)
    err = fails_cleanly(capsys, ["identify", tmp_path / "raw", "-o", tmp_path / "k.csv"], "t.csv", "disp_y_m")
    n = len(text.rstrip("\n").split("\n"))
    assert f"line {n}" in err  # the last line of the file


def test_rig_simulate_refuses_frequencies_above_nyquist(tmp_path, capsys):
    conditions = tmp_path / "c.csv"
    conditions.write_text("temperature_C,force_N,frequency_Hz\n30,1200,40\n\n30,1200,3000\n")
    fails_cleanly(capsys, ["rig", "simulate", conditions, "-o", tmp_path / "raw"], "c.csv", "line 4",
                  "Nyquist frequency 2560 Hz")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.csv"]


@pytest.mark.parametrize("row, pattern", [
    ("30,1200,40,1", r"line 3, column 'clearance_m': 1 is outside the physically sensible range"),
    ("30,1200,40,true", r"line 3, column 'clearance_m': 'true' is a boolean"),
    ("30,1200,40", r"line 3: 3 cells, but the header has 4"),
])
def test_predict_support_names_file_line_and_column(tmp_path, capsys, row, pattern):
    import re

    points = tmp_path / "p.csv"
    points.write_text(f"temperature_C,force_N,frequency_Hz,clearance_m\n\n{row}\n")  # a blank line 2 counts
    err = fails_cleanly(capsys, ["predict", "support", points], "p.csv")
    assert re.search(pattern, err), err


def test_surrogate_predict_warns_outside_the_training_box(trained, tmp_path, capsys):
    points = tmp_path / "p.csv"
    points.write_text("temperature_C,force_N\n50,1200\n1000,-3000\n")
    assert main(["surrogate", "predict", str(trained / "gp"), str(points), "-o", str(tmp_path / "o.csv")]) == 0
    err = capsys.readouterr().err
    # the box is the space's [30, 100] degC: 1000 degC is far outside it
    assert "twinrig: warning: 1 of 2 points lie outside the training box" in err and "temperature_C = 1000" in err


def test_diagnose_warns_about_duplicated_rows(tmp_path, capsys):
    rows = ["30,1200,40,2.00e7,9000", "30,1200,40,2.02e7,9100", "80,1200,40,1.5e7,7000", "80,1200,40,1.52e7,7100"]
    from uq.diagnosis.measurements.support import read_measurements

    with pytest.warns(UserWarning, match=r"4 of 8 rows repeat an earlier row exactly \(the first: row 6\)"):
        read_measurements(measurements(tmp_path / "m.csv", rows + rows))
