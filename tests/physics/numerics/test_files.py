import os
import stat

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
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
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
