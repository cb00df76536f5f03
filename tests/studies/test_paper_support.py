"""The paper-support study's levels (a) and (b): claims, verdicts and the error ladder (level (c): the CLI test)."""
import numpy as np
import pytest

from physics.rig import Rig
from physics.support.model import SupportModel
from studies.paper_support import claims, ladder
from studies.paper_support_levels import network_level, paper_measurements, rig_level


@pytest.fixture(scope="module")
def levels():
    return {"a": network_level(SupportModel.reference()), "b": rig_level(Rig())}


def test_rig_level_carries_the_amplified_support_load(levels):
    b = levels["b"].force.set_index("force_N")
    # the rig's harmonic balance loads the balls with 3464 / 4753 / 5928 N at
    # 1200 / 2200 / 3200 N shaker force and runs the journal at eps 0.69 / 0.76 / 0.81 (the same solver: 1e-3)
    np.testing.assert_allclose(b.loc[[1200.0, 2200.0, 3200.0], "support_force_N"], [3464, 4753, 5928], rtol=1e-3)
    np.testing.assert_allclose(b.loc[[1200.0, 2200.0, 3200.0], "eccentricity_ratio"], [0.685, 0.764, 0.806],
                               atol=2e-3)


def test_claims_have_a_verdict_per_level_and_the_ladder_falls_from_a_to_b(levels):
    table = claims(levels).set_index("quantity")
    assert {"model", "verdict", "model_b", "verdict_b"} <= set(table.columns)
    # (a) keeps the reference configuration's figures (docs/support-model.md, 0.2 points)
    assert table.loc["SFD stiffness change 30 -> 100 degC", "model"] == pytest.approx(-88.6, abs=0.2)
    assert table.loc["damping change 30 -> 100 degC", "model"] == pytest.approx(-89.1, abs=0.2)
    # (b): at the rig's orbit the damping falls about 55 % (paper -51 %): within the 10-point verdict
    assert table.loc["damping change 30 -> 100 degC", "model_b"] == pytest.approx(-54.9, abs=0.5)
    assert table.loc["damping change 30 -> 100 degC", "verdict_b"] == "agrees"
    steps = ladder(levels)
    # the level of the damping: 80 % low in (a), about 53 % low in (b) (the gap the paper puts on its seals)
    assert steps.error_30C_pct.iloc[0] == pytest.approx(-80.1, abs=0.5)
    assert steps.error_30C_pct.iloc[1] == pytest.approx(-52.6, abs=0.5)
    assert not steps.meets_acceptance.any()


def test_paper_measurements_are_the_papers_two_damping_numbers(levels):
    meas = paper_measurements(levels["b"])
    assert list(meas.damping_Ns_per_m) == [4.9e4, 2.4e4]  # [Flexible supports, Sec. 4.2]
    assert list(meas.temperature_C) == [30.0, 100.0]


@pytest.fixture(scope="module")
def three_levels(levels):
    from studies.paper_support_levels import diagnosed_level

    c, _ = diagnosed_level(levels["b"])
    return {**levels, "c": c}


def test_every_figure_reads_cleanly(three_levels):
    from studies.figures import close_lines, problems
    from studies.paper_support import figures, plot_ladder

    drawn = figures(three_levels)
    drawn["error_ladder"] = plot_ladder(ladder(three_levels)).figure
    for name, fig in drawn.items():
        # no overlapping tick labels (the ladder's long level names), no note out of its axes
        assert problems(fig) == [], name
        for ax in fig.axes:  # curves on top of each other are said under the axes
            notes = " ".join(t.get_text().replace("\n", " ") for t in ax.texts)
            assert all(a in notes and b in notes for a, b in close_lines(ax)), (name, close_lines(ax))
    fig12 = drawn["fig12_stiffness_vs_temperature"].axes[0]
    assert close_lines(fig12) and "On top of each other" in fig12.texts[0].get_text()  # (b) and (c)
    # Fig. 16 shows level (c) beside (b)
    labels = [line.get_label() for ax in drawn["fig16_component_stiffness_vs_force"].axes for line in ax.lines]
    assert {"(c) bearing secant", "(c) SFD film", "(b) bearing secant"} <= set(labels)
    # Fig. 18: the legend sits below the axes, so it covers none of the filled partition
    ax18 = drawn["fig18_displacement_partition"].axes[0]
    renderer = ax18.figure.canvas.get_renderer()
    assert ax18.get_legend().get_window_extent(renderer).y1 < ax18.get_window_extent(renderer).y0
    import matplotlib.pyplot as plt

    for fig in drawn.values():
        plt.close(fig)


def test_run_without_level_c_writes_a_whole_report(tmp_path):
    import json

    from studies.paper_support import run

    table = run(tmp_path, diagnose_level_c=False)
    assert "verdict_c" not in table and "paper" in table and "seed" not in table  # the paper's value: "paper"
    assert "the paper gives no number" in set(table.verdict)
    page = (tmp_path / "report.html").read_text()
    body = page[page.index("<body>"):]
    assert "<table>" in body and "|---" not in body and "**" not in body  # claims.md as HTML
    assert "<caption>claims.csv" not in body  # the claims are shown once, from claims.md
    meta = json.loads((tmp_path / "report.json").read_text())
    assert meta["headline"].startswith("Damping at 30 °C (1200 N, 40 Hz):") and "at level (b)" in meta["headline"]
    assert meta["seed"] == "none: no random draw" and meta["inputs"]["levels"] == "(a), (b)"


def test_the_documents_levels_table_is_the_run(three_levels):
    # docs/support-model.md's three-levels table is written from the levels (python -m studies.paper_support_docs
    # docs/support-model.md); the run here must give the very same text, digit for digit
    from studies.paper_support_docs import document_block, levels_block
    from tests.paths import REPOSITORY

    document = (REPOSITORY / "docs" / "support-model.md").read_text(encoding="utf-8")
    assert document_block(document) == levels_block(three_levels)


def test_the_headline_names_the_key_number_and_counts_the_table(levels):
    from studies.paper_support import headline

    table = claims(levels)
    text, status = headline(table, levels)
    row = table.set_index("quantity").loc["damping at 30 degC (test)"]
    # level (b): 23.2 kN s/m at the rig's orbit against the paper's 49 kN s/m (-53 %), the level said in words
    assert text.startswith(f"Damping at 30 °C (1200 N, 40 Hz): {row['model_b'] / 1e3:.3g} kN s/m at level (b) (")
    assert "the paper's 49 kN s/m (-53 %)" in text and status == "warning"
    numbered = table[table["verdict_b"] != "the paper gives no number"]
    agree = int((numbered["verdict_b"] == "agrees").sum())
    assert f"Of the {len(numbered)} claims of the paper with a number, {agree} agree" in text


def test_the_claims_table_states_each_tolerance(levels):
    from studies.paper_support import _markdown, ladder

    table = claims(levels)
    text = _markdown(table, ladder(levels), [])
    head = text.splitlines()[0]
    assert "| tolerance |" in head
    rows = {line.split(" | ")[0].lstrip("| "): line for line in text.splitlines()[2:12]}
    assert "| ±20 % |" in rows["damping at 30 degC (test)"]  # the acceptance of the damping
    assert "| ±10 points |" in rows["damping change 30 -> 100 degC"]  # a change judged in points
    assert "| - |" in rows["total stiffness change 30 -> 100 degC"]  # the paper gives no number


def test_fig13_legend_in_the_axis_unit(levels):
    from studies.paper_support import figures

    ax = figures(levels)["fig13_damping_vs_temperature"].axes[0]
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "paper's test (49 and 24 kN s/m)" in legend and ax.get_ylabel().endswith("(kN s/m)")
