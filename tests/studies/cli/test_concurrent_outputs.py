"""One run at a time on one output, and nothing deleted that the run did not write: a second run on the same
``-o`` stops naming the first (two real processes), a run writes into a private sibling swapped in at the end,
and what appears in the folder meanwhile (a user's file, a hook's) is kept and left unrecorded. Inputs that are
not regular files (FIFO, socket, device) are refused before anything reads them. The CLI cases go through
``main()``."""
import hashlib
import json
import os
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from physics.numerics.checks import PathError
from physics.numerics.files import MARKER, regular_file
from physics.numerics.locks import hold, lock_name, take
from studies.cli import rig
from studies.cli.main import main
from tests.helpers import fails_cleanly, simulate, tree
from tests.paths import REPOSITORY


def intact(folder: Path) -> dict:
    """The finished marker of ``folder``, after checking every file it records still has its hash."""
    marker = json.loads((folder / MARKER).read_text())
    assert marker["state"] == "finished", marker
    for name, digest in marker["files"].items():
        assert hashlib.sha256((folder / name).read_bytes()).hexdigest() == digest, name
    return marker


def test_a_second_process_on_the_same_output_is_refused_naming_the_first(conditions, tmp_path, capsys):
    out = tmp_path / "sim"
    # the first run: a real process whose simulation waits until the test has tried the second one
    gate = tmp_path / "go"
    script = (f"import sys, time, pathlib; sys.path.insert(0, {str(REPOSITORY)!r})\n"
              "from studies.cli import rig\n"
              "from studies.cli.main import main\n"
              "real = rig._simulate\n"
              "def slow(args):\n"
              f"    while not pathlib.Path({str(gate)!r}).exists(): time.sleep(0.05)\n"
              "    return real(args)\n"
              "rig._simulate = slow\n"
              f"sys.exit(main({simulate(conditions, out)!r}))\n")
    first = subprocess.Popen([sys.executable, "-c", script], cwd=tmp_path, stderr=subprocess.PIPE)
    try:
        for _ in range(600):
            if lock_name(out).exists():
                break
            time.sleep(0.05)
        holder = json.loads(lock_name(out).read_text())
        assert holder["pid"] == first.pid and holder["host"] == socket.gethostname() and holder["command"]
        err = fails_cleanly(capsys, simulate(conditions, out), out, "another twinrig run", f"process {first.pid}")
        fails_cleanly(capsys, simulate(conditions, out, "--overwrite"), "another twinrig run")
        assert "Traceback" not in err
    finally:
        gate.write_text("go")
        _, first_err = first.communicate(timeout=300)
    assert first.returncode == 0, first_err.decode()
    marker = intact(out)
    assert marker["process"]["pid"] == first.pid and not lock_name(out).exists()
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []  # no sibling, no lock left


def test_a_file_added_during_a_run_is_kept_unrecorded_and_never_deleted(conditions, tmp_path, capsys,
                                                                          monkeypatch):
    out = tmp_path / "sim"
    assert main(simulate(conditions, out)) == 0
    real = rig._simulate

    def user_adds_a_file(args):
        assert Path(args.output) != out and not (Path(args.output) / "notes.txt").exists()  # the private sibling
        (out / "notes.txt").write_text("a user's notes")  # the user writes into the folder they see
        (out / "figs").mkdir()
        (out / "figs" / "mine.png").write_bytes(b"png")
        return real(args)

    monkeypatch.setattr(rig, "_simulate", user_adds_a_file)
    assert main(simulate(conditions, out, "--overwrite")) == 0
    assert (out / "notes.txt").read_text() == "a user's notes" and (out / "figs" / "mine.png").read_bytes() == b"png"
    marker = intact(out)
    assert "notes.txt" not in marker["files"] and "figs" not in marker["folders"]  # only what the run wrote
    monkeypatch.undo()
    before = tree(tmp_path)
    fails_cleanly(capsys, simulate(conditions, out, "--overwrite"), "notes.txt")  # refused, not deleted
    assert tree(tmp_path) == before


def test_a_file_where_the_run_writes_keeps_the_new_output_beside(conditions, tmp_path, capsys, monkeypatch):
    out = tmp_path / "sim"
    real = rig._simulate

    def user_takes_the_name(args):
        out.mkdir()
        (out / "test_000_r1.csv").write_text("the user's own table")  # the very name the run writes
        return real(args)

    monkeypatch.setattr(rig, "_simulate", user_takes_the_name)
    fails_cleanly(capsys, simulate(conditions, out), "test_000_r1.csv", "nothing there was replaced")
    assert (out / "test_000_r1.csv").read_text() == "the user's own table"
    kept = tmp_path / f"sim.twinrig-{os.getpid()}"
    assert (kept / "test_000_r1.csv").stat().st_size > 100 and json.loads((kept / MARKER).read_text())


def test_what_a_run_prints_names_the_output_not_its_sibling(conditions, tmp_path, capsys):
    out = tmp_path / "sim"
    assert main(simulate(conditions, out)) == 0
    printed = capsys.readouterr()
    assert f"to {out}" in printed.out and ".tmp-" not in printed.out + printed.err


def test_a_lock_is_held_once_by_its_own_process_and_released_by_its_taker(tmp_path):
    path = tmp_path / "d.parquet"
    assert take(path) is True
    with hold(path):  # the dataset's own lock inside a run that took it: no refusal, and kept afterwards
        pass
    assert lock_name(path).exists()
    from physics.numerics.locks import release
    release(path)
    assert not lock_name(path).exists()
    with hold(path):
        assert json.loads(lock_name(path).read_text())["pid"] == os.getpid()
    assert not lock_name(path).exists()


# -- inputs that are not regular files ---------------------------------------------------------------------
def _fifo(tmp_path: Path) -> Path:
    os.mkfifo(tmp_path / "x.toml")
    return tmp_path / "x.toml"


def _socket(tmp_path: Path) -> Path:
    server = socket.socket(socket.AF_UNIX)
    server.bind(str(tmp_path / "x.toml"))
    return tmp_path / "x.toml"


NOT_FILES = {"FIFO": _fifo, "socket": _socket, "device": lambda tmp_path: Path("/dev/zero")}
COMMANDS = {
    "config check": lambda p: ["config", "check", p],
    "predict support --config": lambda p: ["predict", "support", "--config", p, "--temperature", "30", "--force",
                                           "1200", "--frequency", "40"],
    "diagnose": lambda p: ["diagnose", p, "--no-progress"],
    "--effects": lambda p: ["diagnose", "m.csv", "--effects", p, "--no-progress"],
    "predict support POINTS": lambda p: ["predict", "support", p],
}


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="POSIX FIFOs")
@pytest.mark.parametrize("kind", NOT_FILES)
@pytest.mark.parametrize("command", COMMANDS)
def test_an_input_that_is_not_a_regular_file_is_refused_at_once(kind, command, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    path = NOT_FILES[kind](tmp_path)
    start = time.monotonic()
    fails_cleanly(capsys, COMMANDS[command](path), path, kind, "not a regular file")
    assert time.monotonic() - start < 30  # refused before any read: a FIFO read would block for ever


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="POSIX FIFOs")
def test_the_readers_refuse_a_fifo_with_a_path_error_naming_it(tmp_path):
    from physics.numerics.config_files import ConfigError, read_config_text
    from physics.numerics.files import read_toml
    from uq.diagnosis.measurements.support import read_measurements

    fifo = _fifo(tmp_path)
    with pytest.raises(PathError, match="FIFO") as caught:
        read_measurements(fifo)
    assert caught.value.path == fifo
    with pytest.raises(PathError, match="FIFO"):
        read_toml(fifo)
    with pytest.raises(ConfigError, match="FIFO"):
        read_config_text(fifo)
    with pytest.raises(PathError, match="a folder"):
        regular_file(tmp_path)


def test_a_missing_measurement_file_stays_a_path_error_with_its_cause(tmp_path):
    from uq.diagnosis.measurements.support import read_measurements

    (tmp_path / "locked.csv").write_text("a,b\n")
    os.chmod(tmp_path / "locked.csv", 0)
    try:
        if os.access(tmp_path / "locked.csv", os.R_OK):
            pytest.skip("running as a user who reads any file")
        with pytest.raises(PathError) as caught:
            read_measurements(tmp_path / "locked.csv")
        assert caught.value.path == tmp_path / "locked.csv" and isinstance(caught.value.__cause__, PermissionError)
    finally:
        os.chmod(tmp_path / "locked.csv", 0o644)
    with pytest.raises(PathError) as caught:
        read_measurements(tmp_path / "missing.csv")
    assert caught.value.path == tmp_path / "missing.csv"


def test_a_thread_may_add_to_the_output_while_the_run_writes(conditions, tmp_path, capsys):
    """The same rule with a real concurrent writer (a thread of another program in this process)."""
    out = tmp_path / "sim"
    assert main(simulate(conditions, out)) == 0

    stage = tmp_path / f".sim.tmp-{os.getpid()}"

    def add():  # once the run writes into its sibling (before, the folder is checked again and it would refuse)
        for _ in range(30000):
            if (stage / MARKER).exists():
                (out / "added.txt").write_text("mine")
                return
            time.sleep(0.001)
    adder = threading.Thread(target=add)
    adder.start()
    assert main(simulate(conditions, out, "--overwrite")) == 0
    adder.join()
    assert (out / "added.txt").read_text() == "mine"
    intact(out)
