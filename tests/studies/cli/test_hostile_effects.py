"""User effects that are broken: the command line names the file, the line, the effect and the hook, writes
no JSON with NaN in it and leaves no folder behind."""
import json

import pytest

from tests.helpers import fails_cleanly, tree
from tests.studies.cli.reliability_data import measurements

ROWS = ["30,1200,40,2e7,9000", "80,1200,40,1.5e7,7000", "30,2400,80,2.1e7,8000", "80,2400,80,1.6e7,6500"]
HEADER = """from dataclasses import dataclass
import numpy as np
from physics.effects import BaseEffect, Parameter


@dataclass(frozen=True)
class Mine(BaseEffect):
    name: str = "mine"
    parameters: tuple = (Parameter("a", neutral=0.0, bounds=(0.0, 1.0), prior_sd=0.5),)

    def bearing_stiffness(self, p, K_b, T_s):
"""
BODIES = {
    "nan": ("        return K_b * np.nan\n", ["mine", "bearing_stiffness", "non-finite"]),
    "shape": ("        return np.ones(3)\n", ["mine", "bearing_stiffness", "shape"]),
    "raises": ("        raise RuntimeError('my bug')\n", ["mine", "bearing_stiffness", "my bug", "e.py, line 12"]),
}


@pytest.mark.parametrize("kind", sorted(BODIES))
def test_a_broken_hook_stops_diagnose_naming_it(tmp_path, capsys, kind):
    body, words = BODIES[kind]
    (tmp_path / "e.py").write_text(HEADER + body)
    m = measurements(tmp_path / "m.csv", ROWS)
    before = tree(tmp_path)
    fails_cleanly(capsys, ["diagnose", m, "--effects", tmp_path / "e.py", "--only", "mine", "--json",
                           tmp_path / "d.json", "-o", tmp_path / "rep"], *words)
    assert tree(tmp_path) == before  # no JSON, no report folder


@pytest.mark.parametrize("text, words", [
    ("def broken(:\n", ["e.py", "line 1", "SyntaxError"]),
    ("x = 1\nraise ImportError('needs my package')\n", ["e.py", "line 2", "needs my package"]),
    (HEADER.replace("(0.0, 1.0)", "(0.0, 0.0)") + "        return K_b\n", ["e.py", "low < high"]),
])
def test_an_effects_file_that_fails_to_load_is_named_with_its_line(tmp_path, capsys, text, words):
    (tmp_path / "e.py").write_text(text)
    m = measurements(tmp_path / "m.csv", ROWS)
    before = tree(tmp_path)
    fails_cleanly(capsys, ["diagnose", m, "--effects", tmp_path / "e.py"], *words)
    fails_cleanly(capsys, ["study", "hidden-effect", "-o", tmp_path / "out", "--effects", tmp_path / "e.py"], *words)
    assert tree(tmp_path) == before  # hidden-effect leaves no folder holding only the marker


def test_effects_naming_a_folder_says_so(tmp_path, capsys):
    (tmp_path / "effects").mkdir()
    m = measurements(tmp_path / "m.csv", ROWS)
    fails_cleanly(capsys, ["diagnose", m, "--effects", tmp_path / "effects"], "is a folder")


def test_json_is_strict(tmp_path):
    from physics.numerics.files import atomic_write, strict_dumps

    text = strict_dumps({"a": float("nan"), "b": [1.0, float("inf")], "c": "NaN stays text"})
    assert json.loads(text, parse_constant=lambda c: pytest.fail(f"token {c}")) == {
        "a": None, "b": [1.0, None], "c": "NaN stays text"}
    atomic_write(tmp_path / "x.json", json.dumps({"v": float("-inf")}))  # the safety net of every .json written
    assert json.loads((tmp_path / "x.json").read_text(), parse_constant=lambda c: pytest.fail(c)) == {"v": None}
