"""What the reports claim: headlines only as strong as their evidence, the warnings of a run on the page, units
and words, captions, and the report checks of :func:`studies.figures.problems` (cheap: no diagnosis is run)."""
import json
import warnings
from types import SimpleNamespace

import matplotlib

matplotlib.use("Agg")
import numpy as np
import pandas as pd
import pytest

from physics.effects import catalogue
from studies import html_report
from studies.figures import figure, problems, save
from uq.diagnosis.discrepancy.rows import DiscrepancyRow, Shape, significant
from uq.diagnosis.discrepancy.shapes import quantity, statement
from uq.diagnosis.report.explain import best_explanation
from uq.diagnosis.report.headline import Evidence, headline
from uq.diagnosis.report.words import change_words, sigma_words, value_words

# the damper article with fluid_inertia: an adequate baseline, an effect that moves the error by 5 %
ADEQUATE = dict(baseline_chi2_nu=1.10, baseline_consistent=True, structured=False, final_chi2_nu=1.04,
                final_consistent=True, errors={"stiffness": (0.0103, 0.00976), "damping": (0.0204, 0.0204)})
# end seals hidden: chi2/nu 40 -> 1.04, K 3.5 % -> 1.0 %, C 16 % -> 2.0 %
MISFIT = dict(baseline_chi2_nu=40.0, baseline_consistent=False, structured=True, final_chi2_nu=1.04,
              final_consistent=True, errors={"stiffness": (0.035, 0.010), "damping": (0.16, 0.020)})


def test_explained_only_when_the_baseline_misfits_the_effect_passed_and_the_error_fell():
    weak = headline("explained", Evidence(**ADEQUATE, selected=("fluid_inertia",), identifiability=6.8e-5))
    assert not weak.text.startswith("Explained") and weak.status == "warning"
    assert "already agrees" in weak.text and "1.1" in weak.text and "leans on the priors" in weak.text
    assert "falls from 1.03 % to 0.976 %" in weak.text and "stays at 2.04 %" in weak.text  # the ladder's numbers
    strong = headline("explained", Evidence(**MISFIT, selected=("end_seals",), identifiability=0.6))
    assert strong.text.startswith("Explained by end_seals") and strong.status == "ok"
    assert "falls from 3.5 % to 1.0 %" in strong.text and "falls from 40 to 1.04" in strong.text
    # selected and the chi2 falls, but no output's error falls by 10 %: not "explained"
    flat = dict(MISFIT, errors={"stiffness": (0.035, 0.034), "damping": (0.16, 0.155)})
    assert not headline("explained", Evidence(**flat, selected=("x",))).text.startswith("Explained")
    assert headline("adequate", Evidence(**ADEQUATE)).text.startswith("Nothing is missing")


def test_without_an_effect_the_headline_names_the_best_supported_explanation():
    said = headline("unexplained", Evidence(**MISFIT, explanation_kind="discrepancy",
                                            explanation="the film damping falls from x1.36 at 25 °C to x1.04"))
    assert "x1.36 at 25 °C" in said.text and "a correction at a hook" in said.text and said.status == "warning"
    mismatch = headline("mismatch", Evidence(**MISFIT, check="The data look like another configuration"))
    assert mismatch.text.startswith("The data look like another configuration") and "Explained" not in mismatch.text


def test_a_band_that_holds_zero_is_no_significant_discrepancy():
    x = np.linspace(30.0, 100.0, 5)
    # the null run's parallel damping: 5.1 N s/m with a one-sigma band of -7 to +17 N s/m
    assert not significant(np.full(5, 5.1), np.full(5, 12.2), additive=True)
    assert significant(np.full(5, 40.0), np.full(5, 12.2), additive=True)
    assert not significant(np.full(5, 1.02), np.full(5, 0.05), additive=False)  # a factor: its null is 1
    words = statement("a damping in parallel with the film", "temperature_C", x, np.full(5, 5.1), np.full(5, 12.2),
                      True, "N s/m")
    assert words.startswith("no significant damping in parallel with the film") and "is missing (" in words
    loose = DiscrepancyRow(hook="parallel_C", input="temperature_C", statement=words, explains=0.02, delta_bic=30.0,
                           degree=0, chi2_per_dof=1.0, physical=True,
                           shape=Shape(x=tuple(x), y=(5.1,) * 5, y_std=(12.2,) * 5, unit="N s/m"))
    assert not loose.significant
    said = best_explanation((), "unexplained", 0.0, [loose], [], threshold=6.0)
    assert said.best == "none"  # its delta BIC beats the threshold, but its band holds zero


def test_values_carry_units_bounds_and_no_negative_zero():
    pool = {e.name: e for e in catalogue("support")}
    softening = pool["cage_softening"].parameters[0]
    assert value_words(3.266e-22, softening) == "0 1/K (at its bound)"  # a numerical zero on the bound
    assert value_words(1.5e-4, softening) == "0.00015 1/K"
    assert value_words(8e5, pool["oring_support"].parameters[0]) == "800 kN/m"
    assert value_words(0.003, pool["end_seals"].parameters[0]) == "0.003"  # a fraction: a pure number
    assert sigma_words(-0.04) == "0.0 sigma" and sigma_words(2.34) == "+2.3 sigma"
    assert change_words(0.0101, 0.0101) == "stays at 1.01 %" and "from 1.0 % to 1.0 %" not in change_words(0.0103,
                                                                                                           0.00976)
    assert quantity(0.7, "N s/m") == "0.7 N s/m" and quantity(1234.0, "N s/m") == "1.2 kN s/m"


def test_every_warning_of_the_run_is_in_report_json_and_on_the_page(tmp_path):
    with html_report.recording_warnings():
        warnings.warn("1 cSt is below ASTM D341's stated range", UserWarning, stacklevel=1)
        page = html_report.write(tmp_path, "A run", "a headline", warnings=["the study's own warning"])
    meta = json.loads((tmp_path / "report.json").read_text())
    assert meta["warnings"] == ["the study's own warning", "1 cSt is below ASTM D341's stated range"]
    assert "1 cSt is below ASTM D341&#x27;s stated range" in page.read_text()
    html_report.write(tmp_path, "A later run", "a headline")  # outside the block: nothing recorded is carried on
    assert json.loads((tmp_path / "report.json").read_text())["warnings"] == []


def test_captions_are_sentences_and_the_reference_lists_no_keys(tmp_path):
    fig, ax = figure()
    ax.plot([1, 2], [1, 4])
    ax.set(xlabel="force (N)", ylabel="stiffness (N/m)", title="stiffness against force, 30 °C")
    save(fig, tmp_path / "a.png")
    reference = SimpleNamespace(to_dict=lambda: {"source": "reference", "sha256": "ab" * 32, "text": "",
                                                 "from_reference": ["sfd.R", "sfd.L"]})
    html_report.write(tmp_path, "A run", "a headline", contents=html_report.Contents(captions={}),
                      run=html_report.RunBlock(configuration=reference))
    meta = json.loads((tmp_path / "report.json").read_text())
    assert meta["captions"] == {"a.png": "Stiffness against force, 30 °C."}  # the figure's title, as a sentence
    page = (tmp_path / "report.html").read_text()
    assert "keys from the reference" not in page and "sfd.R" not in page
    assert problems(tmp_path) == []


def test_report_problems_finds_twins_file_name_captions_and_bare_parameters(tmp_path):
    for name in ("residuals_baseline.png", "residuals_final.png"):
        fig, ax = figure()
        ax.plot([1, 2], [3, 4])
        fig.savefig(tmp_path / name)  # no title stored: the caption falls back to the name in words
    (tmp_path / "summary.md").write_text("- clearance_m = 0.0001395, mass_kg = 311.6 kg\n")
    html_report.write(tmp_path, "A run", "a headline")
    found = problems(tmp_path)
    assert any("show the same pixels" in f for f in found)
    assert any("clearance_m = 0.0001395 has no unit" in f for f in found)
    assert not any("mass_kg" in f for f in found)
    meta = json.loads((tmp_path / "report.json").read_text())
    meta["captions"]["residuals_final.png"] = "residuals_final.png"
    (tmp_path / "report.json").write_text(json.dumps(meta))
    assert any("is not a sentence" in f for f in problems(tmp_path))


def test_veering_headline_counts_only_stated_goals_and_names_the_configuration():
    from studies.veering_report import configuration_name
    from studies.veering_report import headline as veering_headline

    targets = pd.DataFrame({"what": ["a", "b"], "target": ["24 +- 1", ">= 1"], "value": ["22.9", "9"],
                            "met": [False, True]})
    summary = {"veerings_found": 7, "crossings_found": 1, "unresolved_found": 0,
               "veering_torque_max_error_of_range": 0.012, "veering_gap_max_relative_error": 0.04,
               "tracked_frequency_max_relative_error": {"f0_Hz": 0.7641, "f1_Hz": 0.12, "f2_Hz": 0.02}}
    said = veering_headline(summary, targets, "drivetrain of drive-unit-variant.toml", is_reference=False)
    assert said.text.startswith("drivetrain of drive-unit-variant.toml: 1 of 2 of the reference design's targets")
    assert "7 veerings, 1 crossing and 0 unresolved" in said.text and "2 of 2 goals met" in said.text
    assert "up to 76 % off (mode 1, no goal stated)" in said.text and "0.7641" not in said.text
    assert said.status == "warning" and "mode 1 (76 %), mode 2 (12 %)" in said.warnings[0]
    from physics.drivetrain import DrivetrainModel

    assert configuration_name(DrivetrainModel.reference()) == "reference drivetrain"


def test_veering_curves_have_distinct_colours():
    from studies.figures import distinct_colours

    colours = distinct_colours(29)
    assert len({tuple(np.round(c, 3)) for c in colours}) == 29
    assert np.abs(np.diff(colours[:, :3], axis=0)).sum(axis=1).min() > 0.2  # neighbours far apart


def _case(torque, rows):
    crossings = pd.DataFrame(rows, columns=["mode", "order", "signal", "resolved", "deviation",
                                            "quasi_static_deviation", "speed_rpm", "measured_rpm", "frequency_Hz"])
    return SimpleNamespace(torque_Nm=torque, crossings=crossings.assign(torque_Nm=torque))


def test_runup_headline_counts_distinct_crossings_and_names_the_missing_first_mode():
    from studies.runup import headline as runup_headline

    low = _case(5.0, [(2, 12.0, "P5:axial", True, -0.0008, 0.0056, 4874, 4901, 975.0),
                      (0, 2.0, "P5:axial", False, np.nan, np.nan, 1000, np.nan, 40.0)])
    high = _case(80.0, [(0, 2.0, s, True, -0.0033, 0.097, 1817, 1994, 60.6) for s in ("P5:axial", "torque")]
                 + [(0, 1.0, "P5:axial", True, 0.0001, 0.070, 3634, 3889, 60.6)])
    resolved = pd.concat([c.crossings for c in (low, high)]).query("resolved")
    summary = {"resolved_crossings_within_2_percent": True,
               "max_abs_deviation_from_campbell": float(resolved.quasi_static_deviation.abs().max())}
    text, status = runup_headline([low, high], summary)
    assert text.startswith("3 distinct resonance crossings resolved (1 at 5 N m, 2 at 80 N m; 4 detections on 2 ")
    assert "up to 9.7 %" in text and "first torsional mode resolved at 5 N m" in text and status == "warning"


def test_runup_campbell_has_a_log_frequency_axis():
    from studies.runup import RunupConfig, plot_campbell

    f = np.arange(0.0, 4000.0, 25.0)
    n = np.linspace(100.0, 5000.0, 40)
    cb = SimpleNamespace(frequency_Hz=f, speed_rpm=n, power_dB=np.random.default_rng(0).normal(size=(f.size, n.size)))
    orders = SimpleNamespace(orders=pd.DataFrame({"order": [1.0, 2.0]}))
    case = SimpleNamespace(campbell=cb, torque_Nm=5.0, runup=orders,
                           modes=pd.DataFrame({"frequency_Hz": [23.0, 780.0]}),
                           crossings=_case(5.0, [(0, 1.0, "P5:axial", True, 0.0, 0.05, 1380, 1400, 23.0)]).crossings)
    ax = plot_campbell(case, RunupConfig.quick(), figure()[1])
    assert ax.get_yscale() == "log" and ax.get_ylim()[0] == pytest.approx(12.5)  # half the 25 Hz resolution
    assert "resolved run-up peak (1)" in [t.get_text() for t in ax.get_legend().get_texts()]
