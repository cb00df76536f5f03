import os
import stat
from pathlib import Path

import pytest

from physics.numerics.files import atomic_path, atomic_write, temporary_name


def test_atomic_write_text_and_bytes(tmp_path):
    target = tmp_path / "a.txt"
    atomic_write(target, "µm und °C")
    assert target.read_text(encoding="utf-8") == "µm und °C"
    atomic_write(target, b"\x00\x01")
    assert target.read_bytes() == b"\x00\x01"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt"]  # no temporary left behind


def test_interrupted_write_leaves_the_old_file(tmp_path):
    target = tmp_path / "keep.csv"
    target.write_text("old")
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        tmp.write_text("half")
        raise RuntimeError("interrupted")
    assert target.read_text() == "old" and not temporary_name(target).exists()


def test_files_get_ordinary_permissions(tmp_path):
    target = atomic_write(tmp_path / "p.txt", "x")
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(target.stat().st_mode) == 0o666 & ~umask  # not mkstemp's 0600


def test_read_toml_is_read_only(tmp_path):
    from physics.numerics.files import read_toml

    path = tmp_path / "c.toml"
    path.write_text('mass_kg = 311.6\n[cage]\nbars = [1, 2]\n')
    config = read_toml(path)
    assert config["mass_kg"] == 311.6 and config["cage"]["bars"] == (1, 2)
    with pytest.raises(TypeError):
        config["cage"]["bars"] = (3,)


def test_ownership_is_what_the_marker_records_with_hashes(tmp_path):
    import json

    from physics.numerics.files import MARKER, OutputError, check_output, foreign_entries, record, rerecord

    out = tmp_path / "run"
    (out / "figs").mkdir(parents=True)
    (out / "a.csv").write_text("1,2")
    (out / "figs" / "f.png").write_bytes(b"\x89PNG")
    record(out, "a test")
    marker = json.loads((out / MARKER).read_text())
    assert sorted(marker["files"]) == ["a.csv", "figs/f.png"] and marker["folders"] == ["figs"]
    assert foreign_entries(out) == [] and check_output(out, "folder", overwrite=True) == out
    (out / "a.csv").write_text("1,3")  # changed after twinrig recorded it
    assert foreign_entries(out) == ["a.csv"]
    rerecord(out, "a.csv")  # twinrig rewrote it itself (a surrogate's metadata.json): recorded again
    assert foreign_entries(out) == []
    (out / "figs" / "mine.txt").write_text("x")
    (out / "a.csv").write_text("1,4")
    rerecord(out, "a.csv")  # not where the folder holds anything else: nothing is recorded then
    assert "a.csv" in foreign_entries(out)
    (out / "a.csv").write_text("1,3")
    (out / "empty").mkdir()
    (out / "link").symlink_to(tmp_path)
    assert foreign_entries(out) == ["empty", "figs/mine.txt", "link"]
    with pytest.raises(OutputError, match=r"mine.txt"):
        check_output(out, "folder", overwrite=True)


def test_links_long_names_and_dotdot_are_refused_as_outputs(tmp_path, monkeypatch):
    from physics.numerics.files import OutputError, check_output

    (tmp_path / "real.csv").write_text("x")
    (tmp_path / "link.csv").symlink_to(tmp_path / "real.csv")
    with pytest.raises(OutputError, match="symbolic link"):
        check_output(tmp_path / "link.csv", "file", overwrite=True)
    with pytest.raises(OutputError, match="too long"):
        check_output(tmp_path / ("n" * 250), "file")  # fits the file system, its temporary name would not
    with pytest.raises(OutputError, match=r"ghost/.."):
        check_output(tmp_path / "ghost" / ".." / "x.csv", "file")
    (tmp_path / "sub").mkdir()
    monkeypatch.chdir(tmp_path / "sub")
    assert check_output(Path("..") / "new.csv", "file")  # a leading '..' of a relative path is a real folder
    assert not (tmp_path / "ghost").exists()
