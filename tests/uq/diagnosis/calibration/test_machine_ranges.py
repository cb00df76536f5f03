"""The reference's test matrices carried onto a configuration's own [ranges], and the hidden-effect study on
the damper test article through the command line."""
import json

import numpy as np
import pytest

from physics.support.model import SupportModel
from physics.support.reference import SAMPLING_RANGES
from studies.cli.main import main
from tests.paths import REPOSITORY
from uq.diagnosis.calibration.forward_support import design_grid, on_machine_ranges
from uq.diagnosis.calibration.verdicts import Verdict
from uq.diagnosis.synthetic import hidden_effect_matrix

ARTICLE = REPOSITORY / "docs" / "examples" / "damper-test-article.toml"


def test_the_reference_keeps_its_conditions_bit_for_bit(tmp_path):
    grid = hidden_effect_matrix()
    assert on_machine_ranges(grid, SupportModel.reference()) is grid
    partial = tmp_path / "cage.toml"
    partial.write_text("[cage]\nK_sc = 2.6e7\n")  # the reference's [ranges]: nothing to carry over
    assert on_machine_ranges(grid, SupportModel.from_toml(partial)).equals(grid)
    assert design_grid(SupportModel.reference()).equals(design_grid())


def test_the_conditions_span_the_machines_own_ranges():
    with pytest.warns(UserWarning, match="ASTM D341"):  # the article's ISO VG 2 oil
        article = SupportModel.from_toml(ARTICLE)
    grid = on_machine_ranges(design_grid(), article)
    ranges = dict(article.sampling_ranges)
    for name in ("temperature_C", "force_N", "frequency_Hz"):
        # the reference grid spans the reference range end to end, so the carried grid spans the machine's
        # (to rounding of the log map: 1e-12 relative)
        assert grid[name].min() == pytest.approx(ranges[name][0], rel=1e-12)
        assert grid[name].max() == pytest.approx(ranges[name][1], rel=1e-12)
    ref = design_grid()
    # forces and frequencies keep their ratios' order: the log map is monotone and keeps the grid's shape
    assert np.array_equal(np.argsort(grid.force_N.to_numpy(), kind="stable"),
                          np.argsort(ref.force_N.to_numpy(), kind="stable"))
    assert SAMPLING_RANGES["force_N"] == (500.0, 3200.0)


def test_hidden_effect_on_the_damper_test_article_finds_its_effect(tmp_path, capsys):
    assert main(["study", "hidden-effect", "-o", str(tmp_path / "he"), "--config", str(ARTICLE),
                 "--effect", "oring_support"]) == 0
    assert "ASTM D341" in capsys.readouterr().err  # the ISO VG 2 oil, said as a warning
    result = json.loads((tmp_path / "he" / "diagnosis.json").read_text())
    assert result["verdict"] == Verdict.EXPLAINED and result["selected"] == ["oring_support"]
    assert result["configuration"]["source"] == str(ARTICLE)
    summary = (tmp_path / "he" / "summary.md").read_text()
    # the kind of the best explanation in words, not the JSON's key ("Best supported explanation: effect")
    assert "**Best supported explanation** (a catalogue effect): the effect(s) oring_support" in summary
