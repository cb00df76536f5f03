"""What twinrig owns is what it recorded, with content hashes, when it wrote it; nothing else is touched.

Each case runs the command line through ``main()`` and checks the folder afterwards byte for byte
(:func:`tests.studies.cli.test_reliability.tree`).
"""
import hashlib
import json
import os
from pathlib import Path

import pandas as pd
import pytest

from physics.numerics.checks import PathError
from physics.numerics.files import MARKER
from studies.cli.main import main
from tests.helpers import fails_cleanly, simulate, tree
from tests.studies.cli.reliability_data import measurements, raw_test

ROWS = ["30,1200,40,2e7,9000", "80,1200,40,1.5e7,7000"]




def forge(folder: Path, files) -> None:
    body = {"written_by": "twinrig", "what": "forged", "state": "finished", "files": files}
    (folder / MARKER).write_text(json.dumps(body))


def test_a_marker_listing_a_users_file_does_not_make_it_twinrigs(trained, tmp_path, capsys):
    out = tmp_path / "gp"
    out.mkdir()
    (out / "thesis.docx").write_text("two years")
    forge(out, {"thesis.docx": "0" * 64})  # listed, but not with its hash
    before = tree(tmp_path)
    fails_cleanly(capsys, ["surrogate", "train", trained / "ds.parquet", "-o", out, "--overwrite"], "thesis.docx")
    forge(out, ["thesis.docx"])  # the old form, without hashes: nothing can be shown to be twinrig's
    fails_cleanly(capsys, ["surrogate", "train", trained / "ds.parquet", "-o", out, "--overwrite"], "thesis.docx")
    forge(out, {})
    fails_cleanly(capsys, ["surrogate", "train", trained / "ds.parquet", "-o", out, "--overwrite"], "thesis.docx")
    forge(out, {"thesis.docx": "0" * 64})
    assert tree(tmp_path) == before


def test_an_empty_marker_beside_a_users_files_protects_them(tmp_path, capsys):
    m = measurements(tmp_path / "m.csv", ROWS)
    out = tmp_path / "rep"
    out.mkdir()
    (out / "summary.md").write_text("my notes")
    (out / "data.csv").write_text("secret")
    forge(out, {})
    before = tree(tmp_path)
    fails_cleanly(capsys, ["diagnose", m, "-o", out, "--overwrite"], "summary.md")
    assert tree(tmp_path) == before


def test_a_twinrig_folder_with_a_file_added_or_changed_is_not_replaced(conditions, tmp_path, capsys):
    out = tmp_path / "raw"
    assert main(simulate(conditions, out)) == 0
    marker = json.loads((out / MARKER).read_text())
    assert marker["state"] == "finished" and marker["files"]
    for name, digest in marker["files"].items():  # every file recorded with its SHA-256
        assert hashlib.sha256((out / name).read_bytes()).hexdigest() == digest
    assert main(simulate(conditions, out, "--overwrite")) == 0  # its own output: replaced
    (out / "mine.txt").write_text("added by hand")
    fails_cleanly(capsys, simulate(conditions, out, "--overwrite"), "mine.txt")
    (out / "mine.txt").unlink()
    changed = next(iter(json.loads((out / MARKER).read_text())["files"]))
    (out / changed).write_text("edited by hand")
    fails_cleanly(capsys, simulate(conditions, out, "--overwrite"), changed)
    assert (out / changed).read_text() == "edited by hand"


def test_an_interrupted_run_leaves_its_folder_marked_unfinished(conditions, tmp_path, capsys):
    out = tmp_path / "raw"
    assert main(simulate(conditions, out)) == 0
    marker = json.loads((out / MARKER).read_text())
    marker.update(state="running", files={})  # what a killed run leaves: marked as being written, nothing recorded
    (out / MARKER).write_text(json.dumps(marker))
    err = fails_cleanly(capsys, simulate(conditions, out, "--overwrite"), out)
    assert "unfinished" in err


def test_an_output_that_is_an_input_is_refused_up_front(tmp_path, capsys):
    m = measurements(tmp_path / "m.csv", ROWS)
    link = tmp_path / "link.json"
    link.symlink_to(m)
    before = tree(tmp_path)
    fails_cleanly(capsys, ["diagnose", m, "--json", m, "--overwrite"], "also an input")
    fails_cleanly(capsys, ["diagnose", m, "--json", link, "--overwrite"], link)
    fails_cleanly(capsys, ["diagnose", m, "-o", tmp_path, "--overwrite"], "holds the input")
    assert tree(tmp_path) == before


def test_two_outputs_in_one_place_are_refused(tmp_path, capsys):
    m = measurements(tmp_path / "m.csv", ROWS)
    out = tmp_path / "same"
    before = tree(tmp_path)
    fails_cleanly(capsys, ["diagnose", m, "--json", out, "-o", out], "same place")
    assert tree(tmp_path) == before


def test_identify_into_its_raw_folder_skips_its_tables_and_replaces_nothing_there(tmp_path, capsys, monkeypatch):
    raw_test(tmp_path / "raw")
    monkeypatch.chdir(tmp_path)  # relative names too
    assert main(["identify", "raw", "-o", "raw/ident.csv"]) == 0
    assert main(["identify", "raw", "-o", "raw/again.csv"]) == 0  # the first table is not read as a raw test
    assert "skipped ident.csv" in capsys.readouterr().err
    assert len(pd.read_csv(tmp_path / "raw" / "again.csv")) == 1
    assert main(["identify", "raw", "-o", "raw/ident.csv", "--overwrite"]) == 0  # its own table, on request


def test_report_replaces_a_file_only_with_overwrite(conditions, tmp_path, capsys):
    run = tmp_path / "run"
    assert main(simulate(conditions, run)) == 0
    notes = tmp_path / "notes.txt"
    notes.write_text("mine")
    index = tmp_path / "index.html"
    index.write_text("my own index")
    before = tree(tmp_path)
    fails_cleanly(capsys, ["report", run, "-o", notes], notes, "--overwrite")
    fails_cleanly(capsys, ["report", run], index, "--overwrite")  # the default output, checked as well
    fails_cleanly(capsys, ["report", run, "-o", run / "test_000_r1.json"], "--overwrite")
    assert tree(tmp_path) == before


def test_a_symlinked_output_is_refused_before_any_work(trained, tmp_path, capsys):
    real = tmp_path / "real"
    assert main(["surrogate", "train", str(trained / "ds.parquet"), "-o", str(real)]) == 0
    link = tmp_path / "LINK"
    link.symlink_to(real, target_is_directory=True)
    before = tree(tmp_path)
    fails_cleanly(capsys, ["surrogate", "train", trained / "ds.parquet", "-o", link, "--overwrite"], "symbolic link")
    assert tree(tmp_path) == before and link.is_symlink()


def test_a_users_chunks_folder_or_link_is_left_alone(tmp_path, capsys):
    out = tmp_path / "mydata.parquet"
    chunks = tmp_path / "mydata.parquet.chunks"
    chunks.mkdir()
    (chunks / "results.csv").write_text("mine")
    argv = ["dataset", "generate", "--n", "8", "--no-progress", "-o", out]
    before = tree(tmp_path)
    fails_cleanly(capsys, argv, chunks)
    assert tree(tmp_path) == before
    (chunks / "results.csv").unlink()
    chunks.rmdir()
    target = tmp_path / "elsewhere"
    target.mkdir()
    chunks.symlink_to(target, target_is_directory=True)
    fails_cleanly(capsys, argv, "symbolic link")
    assert not any(target.iterdir())


def test_a_failed_generate_leaves_no_chunk_folder(tmp_path):
    from uq.datasets import DatasetFile, generate
    from uq.space import ParameterSpace

    def broken(X):
        raise ValueError("the model fails on its first chunk")

    space = ParameterSpace.uniform({"x": (0.0, 1.0)})
    with pytest.raises(ValueError, match="first chunk"):
        generate(broken, space, 8, save=DatasetFile(path=tmp_path / "d.parquet"), progress=False)
    assert list(tmp_path.iterdir()) == []  # neither d.parquet.chunks/manifest.json nor a lock


def test_a_lock_of_an_unrelated_live_process_does_not_block(tmp_path, capsys):
    out = tmp_path / "d.parquet"
    (tmp_path / ".d.parquet.lock").write_text(str(os.getppid()))  # only an id: not a twinrig lock
    assert main(["dataset", "generate", "--n", "8", "--no-progress", "-o", str(out)]) == 0
    (tmp_path / ".d.parquet.lock").write_text(json.dumps(
        {"pid": os.getppid(), "host": os.uname().nodename, "start": "1", "command": "an old run"}))
    assert main(["dataset", "generate", "--n", "8", "--no-progress", "-o", str(out), "--overwrite"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.parquet"]


@pytest.mark.parametrize("name, pattern", [("x" * 250 + ".json", "bytes is too long"), ("ghost/../x.json", "ghost/..")])
def test_output_names_the_file_system_cannot_take_are_refused_first(tmp_path, capsys, name, pattern):
    m = measurements(tmp_path / "m.csv", ROWS)
    before = tree(tmp_path)
    fails_cleanly(capsys, ["diagnose", m, "--json", tmp_path / name], pattern)
    assert tree(tmp_path) == before  # no empty ghost/ left


def test_overwriting_a_surrogate_removes_what_a_killed_save_left(trained, tmp_path, capsys):
    out = tmp_path / "gp"
    assert main(["surrogate", "train", str(trained / "ds.parquet"), "-o", str(out)]) == 0
    dead = 2**22 + 1  # above Linux's largest pid_max: no such process
    left = tmp_path / f".gp.tmp-{dead}"
    import shutil

    shutil.copytree(out, left)  # a whole temporary twinrig recorded, of a run that was killed before the rename
    user = tmp_path / f".gp.old.tmp-{dead}"
    user.mkdir()
    (user / "mine.txt").write_text("not twinrig's")
    assert main(["surrogate", "train", str(trained / "ds.parquet"), "-o", str(out), "--overwrite"]) == 0
    assert not left.exists() and (user / "mine.txt").read_text() == "not twinrig's"


def test_a_run_that_fails_midway_is_marked_incomplete_not_finished(conditions, tmp_path, capsys, monkeypatch):
    import errno

    from studies.cli import rig

    def half_then_disk_full(args):
        (Path(args.output) / "t0.csv").write_text("half")
        # what atomic_write raises when the disk is full: the user's problem, one line naming the file
        raise PathError(f"{args.output}/t1.csv", "cannot write it (No space left on device)") from OSError(
            errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(rig, "_simulate", half_then_disk_full)
    out = tmp_path / "raw"
    err = fails_cleanly(capsys, simulate(conditions, out), "No space left", "t1.csv")
    marker = json.loads((out / MARKER).read_text())
    assert marker["state"] == "incomplete" and list(marker["files"]) == ["t0.csv"], err
    monkeypatch.undo()
    fails_cleanly(capsys, simulate(conditions, out), "--overwrite")  # twinrig's, so it is replaced on request
    assert main(simulate(conditions, out, "--overwrite")) == 0
    assert json.loads((out / MARKER).read_text())["state"] == "finished" and not (out / "t0.csv").exists()


def test_a_surrogate_replacing_another_twinrig_folder_is_decided_before_training(conditions, trained, tmp_path, capsys,
                                                                                   monkeypatch):
    from surrogates import GPSurrogate

    out = tmp_path / "raw"
    assert main(simulate(conditions, out)) == 0
    (out / "mine.txt").write_text("x")

    def no_training(*args, **kwargs):
        raise AssertionError("the output should have been refused before any training")

    monkeypatch.setattr(GPSurrogate, "fit", no_training)
    fails_cleanly(capsys, ["surrogate", "train", trained / "ds.parquet", "-o", out, "--overwrite"], "mine.txt")


def test_an_overwrite_that_fails_before_writing_keeps_the_earlier_output(conditions, tmp_path, capsys):
    out = tmp_path / "raw"
    assert main(simulate(conditions, out)) == 0
    before = tree(out)
    bad = tmp_path / "bad.csv"
    bad.write_text("temperature_C,force_N,frequency_Hz\n30,1200,-40\n")  # refused inside the command
    fails_cleanly(capsys, simulate(bad, out, "--overwrite"), "frequency")
    assert tree(out) == before  # put back as it was, marker and all
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.csv", "c.csv", "raw"]  # nothing set aside is left


def test_a_validated_surrogate_stays_twinrigs(trained, tmp_path, capsys):
    out = tmp_path / "gp"
    assert main(["surrogate", "train", str(trained / "ds.parquet"), "-o", str(out)]) == 0
    assert main(["surrogate", "validate", str(out), str(trained / "ds.parquet")]) == 0  # rewrites its metadata.json
    assert main(["surrogate", "train", str(trained / "ds.parquet"), "-o", str(out), "--overwrite"]) == 0
