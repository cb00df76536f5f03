"""The diagnosis report's figures, checked through matplotlib objects."""
import numpy as np
import pytest

from physics.effects import EffectValues
from studies import diagnosis_report as rep
from studies.figures import figure, legend_texts, problems
from tests.uq.diagnosis.generator import ViscousRing, noisy, support_conditions, support_truth
from uq.diagnosis import diagnose
from uq.diagnosis.discrepancy.rows import DiscrepancyRow, Shape
from uq.diagnosis.report.explain import NuisanceShift
from uq.diagnosis.screening.candidates import Rejected
from uq.diagnosis.synthetic import drivetrain_measurements


@pytest.fixture(scope="module")
def d():
    cond = support_conditions()
    truth = support_truth(cond, [EffectValues(ViscousRing(), {"C": 4e4})])
    return diagnose(noisy(cond, truth, 3, seed=2))


@pytest.fixture(scope="module")
def drive():
    """A drivetrain diagnosis: clutch lash hidden in four modes at five torques 2-100 N m, two candidates (fast)."""
    data = drivetrain_measurements({"clutch_lash": {"lash_torque_Nm": 20.0}}, torques=np.geomspace(2, 100, 5),
                                   n_modes=4, repeats=2, seed=0)
    return diagnose(data, model="drivetrain", candidates=["clutch_lash", "rotor_inertia"], n_boot=50)


def test_residual_axes_have_ticks_at_the_measured_levels(d):
    for name in ("temperature_C", "force_N"):
        ax = rep.plot_residuals(d, name)
        levels = np.unique(d.measurements.frame[name])
        assert np.allclose(ax.get_xticks(), levels)  # a tick at every measured level (<= 8 of them)
        assert all(t.get_text() for t in ax.get_xticklabels())  # and each one labelled
        assert "(" in ax.get_xlabel() and ax.get_ylabel() == "standardised residual (σ)"


def test_candidates_axis_is_delta_bic_with_the_threshold_where_it_is(d):
    ax = rep.plot_candidates(d)
    assert ax.get_xscale() == "symlog" and ax.get_xlabel().startswith("delta BIC")
    line = next(ln for ln in ax.lines if ln.get_linestyle() == "--")
    assert line.get_xdata()[0] == pytest.approx(d.threshold)  # at the threshold itself, not a transform of it
    widths = sorted(p.get_width() for p in ax.patches)
    assert widths == pytest.approx(sorted(r.delta_bic for r in d.ranking))  # bars are the raw delta BIC
    rejected = [n for n, (kind, _) in rep.candidate_status(d).items() if kind == "rejected"]
    marks = [t.get_text() for t in ax.texts if t.get_text().startswith("(") and len(t.get_text()) <= 4]
    assert marks == [f"({k + 1})" for k in range(len(rejected))]  # a number at each bar, the reason under the axes
    listed = [t.get_text() for t in ax.texts if t.get_text() not in marks]
    assert all(f") {n}: " in " ".join(listed) for n in rejected)
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels[:3] == ["selected", "beats the bar, not taken (reason below)", "below the bar"]
    assert labels[3] == f"null threshold {d.threshold:.1f}"
    assert problems(ax.figure) == []  # no note past the axes or across the threshold line


def test_ladder_puts_rmse_and_chi2_on_their_own_axes(d):
    ax, ax2 = rep.plot_ladder(d)
    assert legend_texts(ax) == ["stiffness", "damping"] and ax.get_ylabel() == "relative RMSE (%)"
    assert legend_texts(ax2) == ["chi²/ν", "chi²/ν = 1: the noise"] and ax2.get_yscale() == "log"
    assert ax2.lines[1].get_ydata()[0] == 1.0 and ax2.get_ylim()[0] < 1.0  # the noise line is on the chi2 axis
    assert ax.get_xticklabels()[0].get_text() == "baseline"
    assert problems(ax.figure) == []


def test_parity_has_units(d):
    ax = rep.plot_parity(d, "damping")
    assert ax.get_xlabel() == "predicted damping (kN s/m)" and ax.get_ylabel() == "measured damping (kN s/m)"
    assert "30-100 °C" in ax.get_title()  # the test matrix in the title
    # MN/m: a stiffness of about 3.5e7 N/m reads 35, no 1e7 offset on the axis (matplotlib adds one above 1e6)
    ax = rep.plot_parity(d, "stiffness")
    ax.figure.canvas.draw()  # the offset text exists only once the ticks are drawn
    assert ax.get_xlabel() == "predicted stiffness (MN/m)" and ax.xaxis.get_major_formatter().get_offset() == ""
    assert "measured = predicted" in [t.get_text() for t in ax.get_legend().get_texts()]


def test_discrepancy_plot_is_the_best_correction_against_its_input(d):
    _, ax = figure()
    rep.plot_discrepancy(d, ax)
    best = d.discrepancy[0]
    line = ax.lines[0]
    assert np.allclose(line.get_xdata(), best.shape.x) and np.allclose(line.get_ydata(), best.shape.y)
    assert ax.get_xlabel() == rep.LABELS[best.input]
    assert best.hook in ax.get_ylabel() and "(" in ax.get_ylabel()
    assert {"± one sigma", "no correction (the model)"} <= {t.get_text() for t in ax.get_legend().get_texts()}


def test_write_report_files(d, tmp_path):
    rep.write_report(d, tmp_path)
    names = {p.name for p in tmp_path.iterdir()}
    assert {"parity.png", "residuals_baseline.png", "candidates.png", "ladder.png", "discrepancy.png",
            "summary.md", "diagnosis.json"} <= names


def test_drivetrain_figures_read_cleanly(drive, tmp_path):
    ax = rep.plot_parity(drive)
    # modes from about 16 Hz to several hundred Hz: log axes, so the lowest mode is not crushed into the origin
    assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
    for plot in (rep.plot_residuals, rep.plot_discrepancy):
        _, ax = figure()
        plot(drive, "torque_Nm", ax) if plot is rep.plot_residuals else plot(drive, ax)
        ax.figure.canvas.draw()
        ticks = [t.get_text() for t in ax.get_xticklabels() if t.get_text()]
        # the measured torques 2, 5.32, 14.1, ... N m with three significant digits, not 4.37345
        assert ticks and all(len(t.replace(".", "").lstrip("0")) <= 3 for t in ticks), ticks
        assert problems(ax.figure) == []
    ax, ax2 = rep.plot_ladder(drive)
    assert len(ax.lines) == 1 and len(ax2.lines) == 2  # the RMSE and chi2 lines cannot coincide: two panels


def test_summary_says_each_thing_once_and_in_words(d):
    import dataclasses

    T = d.threshold
    shape = Shape(x=(2.0, 100.0), y=(0.00808, 165.0), y_std=(0.1, 0.1), unit="-")
    sane = Shape(x=(1200.0, 3200.0), y=(2.05, 1.45), y_std=(0.1, 0.1), unit="-")
    row = {"degree": 0, "chi2_per_dof": 1.0, "physical": True}
    nuisance = {"unit": "-", "prior": 1.0, "prior_sd": 0.05, "value": 0.995, "baseline_value": 1.0}
    e = dataclasses.replace(
        d, rejected=(Rejected(effect="wide", step=1, delta_bic=T + 50, reason="the CV error does not fall"),
                     Rejected(effect="rotor_inertia", step=1, delta_bic=-3.8, reason="below")),
        discrepancy=(DiscrepancyRow(hook="added_mass", explains=0.92, delta_bic=40.0, input="force_N", shape=sane,
                                    statement="the added mass is about 1.7 times the model's", **row),
                     DiscrepancyRow(hook="film_C", explains=0.80, delta_bic=105.6, input="force_N", shape=sane,
                                    statement="the film damping is about 1.73 times the model's", **row),
                     DiscrepancyRow(hook="mesh:0", explains=0.5, delta_bic=21.7, input="torque_Nm", shape=shape,
                                    statement="from x0.00808 to x165", **row)),
        nuisances=(NuisanceShift(**nuisance, name="bearing_scale", shift_sigma=-0.1, baseline_shift_sigma=2.4,
                                 resembles_effect="housing_fixation"),
                   NuisanceShift(**nuisance, name="mesh_scale", shift_sigma=3.1, baseline_shift_sigma=8.0,
                                 resembles_effect="rotor_inertia")))
    text = "\n".join(e.open_lines())
    # a candidate below the bar is not listed among those "that beat the null threshold"
    beat = text.split("were not taken:", 1)[1].split("\n\n", 2)[1]
    assert "wide" in beat and "rotor_inertia" not in beat and "not better than the baseline" in text
    # strongest evidence first: film_C (delta BIC 105.6) above added_mass (40, though 92 % of the excess)
    assert text.index("- film_C:") < text.index("- added_mass:")
    assert "x165" not in text and "no physical change of mesh:0" in text  # a factor over decades is said so
    assert "0.995 (prior" in text and "0.995 -" not in text  # no "-" unit after a pure number
    # said once, for the nuisance still off its prior in the final model
    assert text.count("may be absorbing") == 1 and "mesh_scale (+3.1 sigma, like rotor_inertia)" in text
    assert "In the baseline bearing_scale (+2.4 sigma) moved off" in text


def test_drivetrain_summary_is_markdown_with_p_values_in_words(drive):
    text = drive.summary()
    assert text.startswith("# Drivetrain diagnosis of") and "(Verdict: " in text
    assert "p = 0)" not in text and "p = 0," not in text
    misfits = [line for line in text.splitlines() if line.startswith("- the frequency of mode")]
    assert misfits and all("p < 0.001" in line or "p = " in line for line in misfits)
    assert "mode 0" not in text and "mode0" not in text  # modes counted from 1, as the figures count them


def test_the_json_lists_the_discrepancy_as_the_summary_does(d):
    # one order in the summary, the figure and the JSON: physical and significant corrections first, each group by
    # its evidence; the first of them is the one the report calls best supported
    out = d.to_dict()
    rows = {(r.hook, r.input): r for r in d.discrepancy}
    listed = [rows[(e["hook"], e["input"])] for e in out["discrepancy"]]
    keys = [(not (r.physical and r.significant), -r.delta_bic) for r in listed]
    assert len(listed) >= 2 and keys == sorted(keys)
    assert [e["hook"] for e in out["discrepancy_details"]] == [r.hook for r in listed]
    text = d.summary()
    shown = [r.hook for r in listed if r.significant and r.delta_bic > 0]
    assert [text.index(f"- {h}:") for h in shown] == sorted(text.index(f"- {h}:") for h in shown)


def test_one_chi2_per_model_version_and_ranges_of_the_data(d):
    import re

    text = d.summary()
    first = d.ladder[0]
    # every chi2/nu the summary states for the baseline or the final model is the ladder's, as the ladder table has it
    stated = {float(v) for v in re.findall(r"chi2/nu (?:= |falls from |rises from )?([\d.]+(?:e[-+]?\d+)?)", text)}
    assert float(f"{first.chi2_per_dof:.3g}") in stated
    assert "at that step" not in text  # the candidate row's own chi2/nu is not a second value
    # the misfit's range is the data's: the extreme condition means against the calibrated baseline
    meas = d.measurements
    m = len(meas.conditions)
    ybar = np.bincount(meas.condition, meas.y[:, 1], minlength=m) / np.bincount(meas.condition, minlength=m)
    rel = ybar / d.calibrations[()].prediction[:, 1] - 1.0
    words = d.describe_misfit("damping")
    assert f"over the {m} condition means" in words
    largest = max(abs(rel.min()), abs(rel.max()))
    assert f"{100 * largest:.0f} %" in words or f"{100 * largest:.1f} %" in words, (words, rel.min(), rel.max())


def test_no_second_residual_sheet_without_a_selected_effect(d, tmp_path):
    import dataclasses

    none = dataclasses.replace(d, selected=(), ladder=d.ladder[:1])
    rep.write_plots(none, tmp_path)
    assert (tmp_path / "residuals_baseline.png").is_file() and not (tmp_path / "residuals_final.png").exists()
    assert "residuals_final.png" not in rep.captions(none)


def test_the_ladder_leaves_room_for_its_legend(d):
    ax, ax2 = rep.plot_ladder(d)
    top = max(100 * v for r in d.ladder for v in r.rmse_rel.values())
    assert ax.get_ylim()[1] >= 1.4 * top  # the legend sits above the highest point
    assert ax2.get_ylim()[1] >= 3.0 * max(r.chi2_per_dof for r in d.ladder)  # no point on the log axis' frame


def test_a_nuisance_on_its_bound_is_said_to_sit_there(d):
    import dataclasses

    from physics.effects.base import Parameter

    gap = Parameter(name="bearing_gap_m", neutral=6e-6, bounds=(0.0, 2e-5), prior_sd=2e-6, unit="m")
    shift = NuisanceShift(name="bearing_gap_m", unit="m", prior=6e-6, prior_sd=2e-6, value=3.2e-22, shift_sigma=-3.0,
                          baseline_value=3.2e-22, baseline_shift_sigma=-3.0)
    text = "\n".join(dataclasses.replace(d, nuisances=(shift,), nuisance_parameters=(gap,)).open_lines())
    assert "- bearing_gap_m = 0 m (at its bound) (prior 6e-06 ± 2e-06 m, -3.0 sigma" in text and "3.2e-22" not in text
