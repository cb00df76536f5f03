"""The words on the figures: units, readable names, the condition in the title, the legend entries.

Checked through matplotlib's objects (labels, titles, legend texts), not by pixels. Each figure is
drawn from small made-up tables of the shape the study writes, so no model runs here.
"""
import types

import numpy as np
import pandas as pd
import pytest

from studies import cage_fe, rig_vs_model, scatter, sobol_support
from studies.figures import (
    close_lines,
    condition,
    figure,
    label,
    legend_texts,
    problems,
    signal_label,
    signal_unit,
    unit,
)


def test_labels_carry_si_units_with_prefixes():
    assert label("temperature_C") == "temperature (°C)"
    assert label("force_N") == "force (N)"
    assert label("clearance_m", 1e6) == "clearance c (µm)"
    assert label("model_stiffness_N_per_m", 1e-6) == "model stiffness K (MN/m)"
    assert label("damping_Ns_per_m", 1e-3) == "damping C (kN s/m)"
    assert label("K_N_per_m", 1e-6, "FE stiffness K_sc") == "FE stiffness K_sc (MN/m)"
    assert unit("°C", 1e3) == "°C"  # a temperature takes no prefix
    with pytest.raises(ValueError, match="no unit known for the column 'ratio'"):
        label("ratio")
    with pytest.raises(ValueError, match="scale = 7"):
        unit("m", 7)


def test_signal_names_in_words():
    assert signal_label("P5:axial") == "axial acceleration at P5"
    assert signal_label("P2:y") == "acceleration at P2, y"
    assert signal_label("bearing:output:3:y RMS [N]") == "output-shaft bearing 3, y force, RMS (N)"
    assert signal_label("freewheel_torque") == "freewheel torque"
    assert [signal_unit(s) for s in ("P5:z", "bearing:rotor:2:y", "freewheel_torque")] == ["m/s²", "N", "N m"]
    assert condition(30.0, 1200.0, 40.0) == "30 °C, 1200 N, 40 Hz"
    assert condition(torque_Nm=5.0) == "5 N m"


def test_problems_names_what_a_reader_misses():
    fig, ax = figure()
    ax.plot([1, 2], [3, 4])
    ax.set_xlabel("temperature C")
    assert problems(fig) == ["axes 0: x label 'temperature C' has no unit in parentheses", "axes 0: no y label",
                             "no title", "ASCII unit in 'temperature C'"]
    ax.set_xlabel("temperature (°C)")
    ax.set_ylabel("displacement (µm)")
    ax.set_title("at 1200 N")
    assert problems(fig) == []



def test_problems_finds_what_a_reader_cannot_read():
    def clean():
        fig, ax = figure(figsize=(4, 3))
        ax.plot([0, 1, 2], [0, 1, 0], label="data")
        ax.set(xlabel="force (N)", ylabel="stiffness (N/m)", title="t")
        return fig, ax

    fig, ax = clean()
    assert problems(fig) == []
    # long category names side by side: the tick labels run into each other
    ax.set_xticks([0, 1, 2], ["(a) paper's network", "(b) rig's own dynamics", "(c) rig, nuisances only"])
    assert any("x tick labels" in p and "overlap" in p for p in problems(fig))
    fig, ax = clean()
    ax.annotate("not taken: a correction explains the data far better", (1.8, 0.5), xytext=(4, 0),
                textcoords="offset points")
    assert any("runs past the axes" in p for p in problems(fig))
    fig, ax = clean()
    ax.axvline(1.0, label="threshold")
    ax.text(0.6, 0.3, "a note on the line")
    assert any("'threshold' crosses the text 'a note on the line'" in p for p in problems(fig))
    fig, ax = clean()
    ax.text(0.6, 0.3, "a note on the line", bbox=dict(facecolor="white", alpha=0.9))  # on its own background
    ax.axvline(1.0, label="threshold")
    assert problems(fig) == []
    ax.text(0.62, 0.3, "27")  # mode numbers printed on top of each other
    assert any("texts 'a note on the line' and '27' overlap" in p for p in problems(fig))
    fig, ax = clean()
    ax.text(0.0, -0.4, "a note set below the axes", transform=ax.transAxes)  # wholly outside: placed there
    assert problems(fig) == []

def test_cage_convergence_explains_a_missing_order():
    table = pd.DataFrame({"mesh": ["uniform family"] * 3 + ["default"], "level": [1, 1.5, 2, np.nan],
                          "size_m": [4e-3, 2.7e-3, 2e-3, 3e-3], "K_N_per_m": [3.0e7, 2.9e7, 2.95e7, 2.92e7]})
    estimate = cage_fe.richardson_or_none(table.size_m[:3], table.K_N_per_m[:3])
    assert estimate is None  # non-monotone: 3.0, 2.9, 2.95
    table["relative_error"] = np.nan
    ax = cage_fe.plot_convergence(table, estimate)
    assert problems(ax.figure) == []
    assert ax.get_ylabel() == "FE stiffness K_sc (MN/m)" and ax.get_xlabel() == "element size (mm)"
    assert "no observed order" in ax.get_title()
    assert any("does not converge monotonically" in t.get_text() for t in ax.texts)
    np.testing.assert_allclose(ax.lines[0].get_ydata(), [30.0, 29.0, 29.5])  # MN/m, drawn: not empty axes
    assert legend_texts(ax) == ["uniform family", "default mesh"]
    # monotone levels: the relative error, the order in the title
    table["K_N_per_m"] = [3.0e7, 2.9e7, 2.86e7, 2.88e7]
    estimate = cage_fe.richardson_or_none(table.size_m[:3], table.K_N_per_m[:3])
    table["relative_error"] = table.K_N_per_m / estimate.extrapolated - 1
    ax = cage_fe.plot_convergence(table, estimate)
    assert problems(ax.figure) == [] and f"p = {estimate.order:.2f}" in ax.get_title()
    # monotone but too close (ratio 1.08): Richardson's order iteration diverges to NaN; no estimate either
    # (levels 0.5, 0.6, 0.7 of the reference cage, measured)
    assert cage_fe.richardson_or_none([8.069e-3, 4.619e-3, 4.288e-3], [3.6327e7, 3.3349e7, 3.2643e7]) is None


def test_cage_parity_in_mn_per_m_and_the_q2_warning():
    true = np.array([2.1e7, 3.4e7, 5.0e7])
    ax = cage_fe.plot_parity(true, true * 1.02, q2_test=0.97)
    assert problems(ax.figure) == []
    assert ax.get_xlabel() == "FE stiffness K_sc (MN/m)" and "Q2 = 0.970" in ax.get_title()
    np.testing.assert_allclose(ax.lines[0].get_xdata(), [21.0, 34.0, 50.0])  # no 1e7 offset: MN/m
    assert legend_texts(ax) == ["held-out geometries (n = 3)", "GP = FE"]
    assert cage_fe.q2_warning(0.95, 60, 20) is None
    assert "Q2 = -0.150 on 20 held-out FE runs" in cage_fe.q2_warning(-0.15, 8, 20)


def test_scatter_convergence_maps_colours_to_conditions():
    conditions = pd.DataFrame({"condition": [0, 1], "temperature_C": [30.0, 80.0], "force_N": [1200.0, 1200.0]})
    rows = [{"method": m, "condition": c, "output": o, "n": n, "mean": 1.0 + 0.1 / n, "std": 0.1 * (1 + 1 / n)}
            for m, ns in (("surrogate", (8, 64, 512)), ("whole-chain", (6,))) for c in (0, 1)
            for o in scatter.OUTPUTS for n in ns]
    reference = pd.concat([conditions.assign(output=o, mean=1.0, std=0.1) for o in scatter.OUTPUTS])
    axes = scatter.plot_convergence(pd.DataFrame(rows), reference)
    fig = axes[0, 0].figure
    assert problems(fig) == []
    entries = [t.get_text() for t in fig.legends[0].get_texts()]
    assert entries == ["30 °C, 1200 N", "80 °C, 1200 N", "surrogate", "whole-chain", "±10 % of the reference std"]
    # the whole chain's single point (n = 6) is drawn with a marker, so it shows
    chain = [line for line in axes[1, 0].lines if line.get_linestyle() == "--"]
    assert len(chain) == 2 and all(line.get_marker() == "o" for line in chain)
    assert axes[1, 0].get_ylabel() == "std of K / reference (-)"


def test_scatter_clouds_title_each_condition():
    values = np.random.default_rng(0).normal([2.5e7, 1.2e4], [1e6, 5e2], size=(2, 50, 2))
    cond = pd.DataFrame({"temperature_C": [30.0, 100.0], "force_N": [1200.0, 1200.0], "frequency_Hz": [40.0, 40.0]})
    s = types.SimpleNamespace(values=values, conditions=cond, method="whole-chain", n=50)
    axes = scatter.plot_clouds([s])
    assert problems(axes[0].figure) == []
    assert [ax.get_title() for ax in axes[:2]] == ["30 °C, 1200 N, 40 Hz", "100 °C, 1200 N, 40 Hz"]
    assert axes[0].get_xlabel() == "identified K (MN/m)" and legend_texts(axes[0]) == ["whole-chain (n=50)"]


def test_damping_slices_are_bars_with_intervals():
    slices = pd.DataFrame([{"input": i, "ST": st, "ST_conf": 0.05, "temperature_C": T}
                           for T in (30.0, 100.0) for i, st in (("force_N", 0.3), ("clearance_m", 0.5))])
    ax = sobol_support.plot_slices(slices)
    assert problems(ax.figure) == []
    assert len(ax.patches) == 4  # bars, no lines joining categories: the only lines are the error-bar caps
    assert all(line.get_linestyle() == "None" for line in ax.lines)
    assert [t.get_text() for t in ax.get_xticklabels()] == ["F", "c"]
    assert legend_texts(ax) == ["30 °C", "100 °C"] and ax.get_xlabel().startswith("input")
    bars = [c for c in ax.containers if hasattr(c, "errorbar")]
    assert len(bars) == 2 and len(bars[0].errorbar.lines[2][0].get_segments()) == 2  # an interval on each bar


def test_sobol_indices_title_names_the_output():
    frame = pd.DataFrame([{"method": "direct", "output": "damping_Ns_per_m", "input": i, "S1": 0.2, "ST": 0.3,
                           "ST_conf": 0.02} for i in ("temperature_C", "force_N")])
    ax = sobol_support.plot_indices(frame, "damping_Ns_per_m")
    assert problems(ax.figure) == [] and "damping C" in ax.get_title()
    assert legend_texts(ax) == ["ST direct (bars: bootstrap 95 %)"]  # the error bars are named
    frame["ST_draw_std"] = 0.01
    ax = sobol_support.plot_indices(frame, "damping_Ns_per_m")
    assert legend_texts(ax) == ["ST direct (bars: bootstrap 95 % and 2 std over surrogate draws, in quadrature)"]


def test_rig_signals_say_which_trace_is_which():
    t = np.arange(0, 0.2, 1e-4)
    record = types.SimpleNamespace(time_s=t, sample_rate_Hz=1e4,
                                   force_N=1200 * np.sin(2 * np.pi * 40 * t)[None, :, None],
                                   disp_m=1e-4 * np.sin(2 * np.pi * 40 * t - 0.3)[None, :, None])
    cond = pd.DataFrame({"temperature_C": [30.0], "force_N": [1200.0], "frequency_Hz": [40.0]})
    ax = rig_vs_model.plot_signals(record, 0, conditions=cond)
    assert problems(ax.figure) == []
    assert legend_texts(ax) == ["shaker force, x (left axis)", "shaft displacement, x (right axis)"]
    assert ax.get_title() == "virtual rig signals, 30 °C, 1200 N, 40 Hz"
    twin = next(a for a in ax.figure.axes if a is not ax)
    assert twin.get_ylabel() == "displacement (µm)" and twin.lines[0].get_ydata().max() == pytest.approx(100, rel=1e-3)


def test_rig_against_model_names_the_fixed_condition():
    table = pd.DataFrame({"temperature_C": [30.0, 60.0], "force_N": 1200.0, "frequency_Hz": 40.0,
                          **{f"{w}_stiffness_N_per_m": [2.0e7, 1.9e7] for w in ("model", "hb", "rig")},
                          "rig_stiffness_sigma": [1e5, 1e5]})
    ax = rig_vs_model.plot_against(table, "temperature_C", "stiffness")
    assert problems(ax.figure) == []
    assert ax.get_xlabel() == "temperature (°C)" and ax.get_ylabel() == "stiffness K (MN/m)"
    assert ax.get_title() == "stiffness, at 1200 N, 40 Hz"
    assert len(legend_texts(ax)) == 3


def test_sobol_convergence_labels_and_inputs():
    frame = pd.DataFrame([{"output": "stiffness_N_per_m", "input": i, "n_evaluations": n, "ST": st, "ST_conf": 0.01}
                          for i, st in (("force_N", 0.55), ("temperature_C", 0.13)) for n in (1024, 4096)])
    ax = sobol_support.plot_convergence(frame, "stiffness_N_per_m")
    assert problems(ax.figure) == [] and "stiffness K" in ax.get_title()
    assert legend_texts(ax) == ["F", "T"] and ax.get_xlabel() == "model evaluations (-)"


def test_sweep_waterfall_in_micrometres():
    wf = types.SimpleNamespace(frequency_Hz=np.linspace(0, 400, 41), time_s=np.linspace(0, 30, 31),
                               amplitude_m=np.full((1, 31, 41), 1e-5), excitation_Hz=np.linspace(20, 320, 31)[None])
    ax = rig_vs_model.plot_waterfall(wf)
    colorbar = next(a for a in ax.figure.axes if a is not ax)
    assert ax.get_xlabel() == "frequency (Hz)" and ax.get_ylabel() == "time (s)"
    assert colorbar.get_ylabel() == "log10 of the amplitude in µm (-)"
    assert ax.collections[0].get_array().max() == pytest.approx(1.0)  # log10(10 µm)


def test_close_lines_names_curves_a_reader_sees_as_one():
    _fig, ax = figure()
    x = np.linspace(0, 1, 11)
    ax.plot(x, x, label="a")
    ax.plot(x, x + 0.005, label="b")  # 0.5 % of the y range apart everywhere
    ax.plot(x, 1 - x, label="c")
    assert close_lines(ax) == [("a", "b")]
