"""Property-based tests of runs beside each other and of inputs no reader must block on, beside
:mod:`tests.studies.cli.test_fuzz_hostile`:

- concurrent runs: any writer whose output another live process holds (its lock, as a real process writes
  it) stops naming that process and leaves the folder byte for byte; a file that appears in the output
  folder while a run writes is kept, whatever its name and place, and left unrecorded;
- inputs that are not regular files (a FIFO, a socket, a device, a folder where a file is read) given to
  any command that reads a file: refused at once with one line naming the path;
- ``report.json`` fields of every JSON type: ``twinrig report`` indexes the run or refuses in one line naming
  report.json, never follows a figure out of the run folder, never indexes a run without ``report.html``.
(Hooks returning every Python, numpy and pandas numeric type: :mod:`tests.physics.effects.test_hook_returns`.)
"""
import contextlib
import json
import os
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from physics.numerics.files import MARKER
from physics.numerics.locks import lock_name, process_start
from studies.cli import rig
from studies.cli.main import main
from tests.helpers import WRITERS, filled_args, run_clean_failure, tree

FUZZ = settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
NAMES = st.text(st.characters(codec="utf-8", categories=("L", "N")), min_size=1, max_size=8)


@pytest.fixture(scope="module")
def other_process():
    """A live process of this host that is not this one (what a second twinrig run looks like from here)."""
    process = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(600)"])
    for _ in range(100):
        if process_start(process.pid) is not None:
            break
        time.sleep(0.02)
    yield process
    process.kill()
    process.wait()


@FUZZ
@given(writer=st.sampled_from(WRITERS), overwrite=st.booleans(), exists=st.booleans())
def test_an_output_another_live_run_holds_is_refused_naming_it(capsys, assets, other_process, writer, overwrite,
                                                                 exists):
    argv, kind = writer
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        out = work / ("out.csv" if kind == "file" else "out")
        if exists:
            (out.mkdir() if kind == "folder" else out.write_text("x"))
        lock_name(out).write_text(json.dumps({"pid": other_process.pid, "host": socket.gethostname(),
                                              "start": process_start(other_process.pid), "command": "twinrig x"}))
        if exists and not overwrite and kind == "file":
            return  # refused for the existing file first (its own rule, tested elsewhere)
        err = run_clean_failure(capsys, filled_args(argv, assets, o=out) + (["--overwrite"] if overwrite else []), work)
        assert ("another twinrig run" in err and str(other_process.pid) in err) or "exists" in err, err


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(name=NAMES, nested=st.booleans(), when=st.sampled_from(["during", "hook"]))
def test_a_file_that_appears_during_a_run_is_kept_and_unrecorded(capsys, assets, monkeypatch, name, nested, when):
    real = rig._simulate
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        out = work / "sim"
        argv = ["rig", "simulate", str(assets / "c.csv"), "-o", str(out), "--duration", "0.05", "--settle", "0.01",
                "--quiet"]
        assert main(argv) == 0
        target = out / "figs" / name if nested else out / name

        def appears(args):
            if when == "hook":  # what a user's code run by the command writes, under the path it was given
                result = real(args)
                target.parent.mkdir(parents=True, exist_ok=True)
                target.write_text("not twinrig's")
                return result
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_text("not twinrig's")
            return real(args)

        monkeypatch.setattr(rig, "_simulate", appears)
        code = main(argv + ["--overwrite"])
        monkeypatch.undo()
        err = capsys.readouterr().err
        assert target.read_text() == "not twinrig's", err
        if code == 0:
            marker = json.loads((out / MARKER).read_text())
            assert str(target.relative_to(out)) not in marker["files"] and marker["state"] == "finished"
        else:  # its name is one the run writes: the new output kept beside, nothing replaced
            assert code == 2 and "nothing there was replaced" in err, err
        before = tree(work)
        run_clean_failure(capsys, argv + ["--overwrite"], work)  # never deleted by a later run either
        assert tree(work) == before


def _fifo(work: Path) -> Path:
    os.mkfifo(work / "x.csv")
    return work / "x.csv"


def _socket(work: Path) -> Path:
    server = socket.socket(socket.AF_UNIX)
    server.bind(str(work / "x.csv"))
    return work / "x.csv"


def _folder(work: Path) -> Path:
    (work / "x.csv").mkdir()
    return work / "x.csv"


NOT_FILES = {"FIFO": _fifo, "socket": _socket, "device": lambda work: Path("/dev/zero"), "folder": _folder}
READERS = [
    ["config", "check", "{x}"],
    ["predict", "support", "--config", "{x}", "--temperature", "30", "--force", "1200", "--frequency", "40"],
    ["predict", "support", "{x}", "-o", "{work}/pred.csv"],
    ["diagnose", "{x}", "--no-progress"],
    ["diagnose", "{m}", "--config", "{x}", "--no-progress"],
    ["diagnose", "{m}", "--effects", "{x}", "--no-progress"],
    ["rig", "simulate", "{x}", "-o", "{work}/out"],
    ["rig", "simulate", "{c}", "--config", "{x}", "-o", "{work}/out"],
    ["surrogate", "train", "{x}", "-o", "{work}/out"],
    ["surrogate", "predict", "{gp}", "{x}", "-o", "{work}/pred.csv"],
    ["dataset", "generate", "--n", "8", "--config", "{x}", "-o", "{work}/d.parquet"],
]


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="POSIX FIFOs")
@FUZZ
@given(kind=st.sampled_from(sorted(NOT_FILES)), argv=st.sampled_from(READERS))
def test_an_input_that_is_not_a_regular_file_is_refused_at_once(capsys, assets, kind, argv):
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        path = NOT_FILES[kind](work)
        start = time.monotonic()
        line = run_clean_failure(capsys, filled_args(argv, assets, x=path, work=work), work, path)
        assert time.monotonic() - start < 60, line  # a FIFO read would block for ever
        assert kind in line or "folder" in line or "directory" in line.lower(), line


JSON = st.recursive(st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False) | st.text(max_size=12),
                    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=5), inner, max_size=3),
                    max_leaves=6)
FIELDS = ["figures", "title", "headline", "status", "truth", "created", "seed", "warnings", "input_files"]


@pytest.fixture(scope="module")
def report_run(assets, tmp_path_factory):
    """A finished run folder written by the command line: report.json, report.html, figures, the marker."""
    folder = tmp_path_factory.mktemp("report") / "diagnosis"
    assert main(["diagnose", str(assets / "m.csv"), "--only", "interface_compliance", "--no-progress", "-o",
                 str(folder)]) == 0
    assert json.loads((folder / "report.json").read_text())["figures"]
    return folder


@FUZZ
@given(field=st.sampled_from(FIELDS), value=JSON | st.sampled_from(["/etc/passwd", "../secret.txt", ["../x.png"],
                                                                      ["/etc/passwd"], ["link.png"]]))
def test_report_takes_or_refuses_any_report_json_field_and_never_leaves_the_run(capsys, report_run, field, value):
    import shutil

    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        run = work / "run"
        shutil.copytree(report_run, run, symlinks=True)
        (work / "secret.txt").write_text("secret")
        (run / "link.png").symlink_to(work / "secret.txt")
        meta = json.loads((run / "report.json").read_text())
        meta[field] = value
        (run / "report.json").write_text(json.dumps(meta))
        code = main(["report", str(run), "-o", str(work / "index.html")])
        err = capsys.readouterr().err
        assert "Traceback" not in err and code in (0, 2), err
        if code == 2:
            assert err.strip().split("\n")[-1].startswith("twinrig: error: ") and "report.json" in err, err
            return
        page = (work / "index.html").read_text()
        assert "secret" not in page.replace("secret.txt", "")  # no content from outside the run
        if field == "figures":
            assert isinstance(value, list) and all(isinstance(f, str) for f in value)
            assert not any(f.startswith("/") or ".." in f or f == "link.png" for f in value), value


def test_a_run_without_report_html_is_not_indexed(capsys, report_run, tmp_path):
    import shutil

    run = tmp_path / "run"
    shutil.copytree(report_run, run)
    (run / "report.html").unlink()
    run_clean_failure(capsys, ["report", str(run), "-o", str(tmp_path / "index.html")], tmp_path, "report.html")


def test_a_thread_writing_beside_a_lock_sees_the_lock_whole(tmp_path):
    """A lock is never seen empty: what another run reads is the holder's record, whole."""
    from physics.numerics.locks import live_holder, release, take

    out = tmp_path / "o"
    seen = []

    def read():
        for _ in range(2000):
            if lock_name(out).exists():
                with contextlib.suppress(FileNotFoundError):
                    seen.append(lock_name(out).read_text())
    reader = threading.Thread(target=read)
    reader.start()
    for _ in range(50):
        take(out)
        assert live_holder(lock_name(out))["pid"] == os.getpid()
        release(out)
    reader.join()
    assert all(json.loads(text)["pid"] == os.getpid() for text in seen)
