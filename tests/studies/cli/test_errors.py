"""The error boundary of the command line: the user's input is refused in one line with exit code 2;
anything else is a bug in twinrig, shown with its traceback and exit code 70."""
import json

import pytest

from physics.numerics.checks import InputError, PathError
from physics.numerics.files import MARKER
from physics.support.model import SupportModel
from studies.cli.main import BUG, USAGE, main

ONE_POINT = ["predict", "support", "--temperature", "30", "--force", "1200", "--frequency", "40"]


def refused(capsys, argv) -> str:
    """Run ``argv``; assert exit 2 and one line ``twinrig: error: ...`` with no traceback; return the line."""
    assert main([str(a) for a in argv]) == USAGE
    err = capsys.readouterr().err
    lines = err.strip().split("\n")
    assert len(lines) == 1 and lines[0].startswith("twinrig: error: ") and "Traceback" not in err, err
    return lines[0]


def reported_as_bug(capsys, argv) -> str:
    """Run ``argv``; assert exit 70, the traceback and the line asking to report the bug; return stderr."""
    assert main([str(a) for a in argv]) == BUG
    err = capsys.readouterr().err
    assert err.startswith("Traceback (most recent call last):"), err
    last = err.strip().split("\n")[-1]
    assert last.startswith("twinrig: this is a bug in twinrig") and "twinrig: error:" not in err, err
    assert "report it" in last and "the version (" in last and "the command line (twinrig " in last, last
    return err


def test_a_value_error_inside_twinrig_is_a_bug_with_its_traceback(capsys, monkeypatch):
    def broken(self, points):
        raise ValueError("boom")

    monkeypatch.setattr(SupportModel, "evaluate", broken)
    err = reported_as_bug(capsys, ONE_POINT)
    assert "ValueError: boom" in err and "in broken" in err  # where it was raised, not a rewrapped message
    assert "twinrig predict support --temperature 30" in err


@pytest.mark.parametrize("error", [KeyError("temperature"), TypeError("unsupported operand"), OSError("lost")])
def test_other_unexpected_exceptions_are_bugs_too(capsys, monkeypatch, error):
    def broken(self, points):
        raise error

    monkeypatch.setattr(SupportModel, "evaluate", broken)
    assert type(error).__name__ in reported_as_bug(capsys, ONE_POINT)


def test_the_users_input_is_still_one_line_and_exit_2(capsys, tmp_path):
    line = refused(capsys, ["predict", "support", "--temperature", "30", "--force", "1200", "--frequency", "-40"])
    assert "frequency" in line
    assert "no such file" in refused(capsys, ["predict", "support", tmp_path / "missing.csv"])
    assert "is a folder" in refused(capsys, ["predict", "support", tmp_path])


def test_an_os_error_on_the_users_path_is_the_users_to_fix(capsys, tmp_path, monkeypatch):
    import errno

    from physics.numerics import files

    def disk_full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(files.os, "fsync", disk_full)
    out = tmp_path / "k.csv"
    line = refused(capsys, [*ONE_POINT, "-o", out])
    assert line == f"twinrig: error: {out}: cannot write it (No space left on device)"
    assert not out.exists() and not list(tmp_path.iterdir())  # no half-written file, no temporary one


def test_a_path_error_names_the_path_and_keeps_the_cause():
    cause = FileNotFoundError(2, "No such file or directory")
    error = PathError("a/b.csv", "cannot read it (No such file or directory)")
    error.__cause__ = cause
    assert isinstance(error, InputError) and isinstance(error, ValueError) and error.path == "a/b.csv"
    assert str(error) == "a/b.csv: cannot read it (No such file or directory)"


def test_too_large_a_request_is_a_one_line_refusal(capsys, monkeypatch):
    def too_large(self, points):
        raise MemoryError()

    monkeypatch.setattr(SupportModel, "evaluate", too_large)
    assert "not enough memory for this run; ask for a smaller one" in refused(capsys, ONE_POINT)


def test_a_bug_leaves_the_output_folder_marked_incomplete_or_gone(capsys, tmp_path, monkeypatch):
    from studies.cli import uq

    def broken(args):
        (args.output / "half.csv").write_text("x")
        raise ZeroDivisionError("division by zero")

    monkeypatch.setattr(uq, "study_scatter", broken)
    out = tmp_path / "scatter"
    assert "ZeroDivisionError" in reported_as_bug(capsys, ["study", "scatter", "-o", out])
    assert json.loads((out / MARKER).read_text())["state"] == "incomplete"
    out2 = tmp_path / "nothing"

    def broken_early(args):
        raise ZeroDivisionError("division by zero")

    monkeypatch.setattr(uq, "study_scatter", broken_early)
    reported_as_bug(capsys, ["study", "scatter", "-o", out2])
    assert not out2.exists()  # nothing written: no trace left


def test_a_closed_pipe_is_neither_a_bug_nor_an_error(capsys, monkeypatch):
    def closed(self, points):
        raise BrokenPipeError(32, "Broken pipe")

    monkeypatch.setattr(SupportModel, "evaluate", closed)
    assert main(ONE_POINT) == 141  # as a shell reports a process ended by SIGPIPE (`twinrig ... | head`)
    assert capsys.readouterr().err == ""
