"""Study: load-dependent modes and mode veering of the reduced e-bike drivetrain.

``run(output)`` (CLI: ``twinrig study veering -o DIR``)
1. checks the targets table of docs/drivetrain-model.md on the reference model and prints it;
2. tracks the modes over the load range (MAC, Hungarian), marks veerings and crossings, plots them;
3. samples stiffness parameters (bearing, mesh, freewheel, chain, housing), computes the veering of
   the followed pair directly, fits GP surrogates of the smooth (a, b, c) and of the tracked
   frequencies, and validates both on held-out parameter sets;
4. computes Sobol indices of the first torsional frequency with SALib.
Outputs go to the folder ``output`` (CSV, Parquet, PNG, summary.json), each written atomically
(``physics.numerics.files``, ``studies.figures.save``).
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
from SALib.analyze import sobol as sobol_analyze
from SALib.sample import sobol as sobol_sample

from physics.drivetrain import DrivetrainModel
from physics.drivetrain.modal import (
    detect_events,
    modal_analysis,
    track_modes,
    undamped_frequencies,
    veering_branches,
)
from physics.numerics.checks import InputError
from physics.numerics.files import atomic_path, atomic_write
from studies import html_report
from studies.figures import LABEL_OFFSETS, distinct_colours, figure, place_label, save
from studies.veering_report import CAPTIONS, configuration_name, headline, tracked_errors
from uq.sobol import bootstrap_seed
from uq.veering import (
    VEERING_RANGES,
    VeeringSurrogate,
    VeeringTarget,
    make_gp,
    sample_parameters,
    tracked_frequencies,
    validate,
    veering_dataset,
)

VEERING_PAIR = 4  # sorted modes 4 and 5 (about 1.2 kHz) veer inside the load range for all sampled sets
VEERING_T0 = 20.0  # the surrogates' reference torque [N m], near that veering (18.9 N m)


VALID_BAND_HZ = (0.0, 1.0e4)  # the reduced model's band: the seed's modes up to 10 kHz (docs/drivetrain-model.md)
EVENT_GRID_POINTS = 99  # the torque grid of the one event list (step 1 N m over 2-100 N m)


def event_grid(model: DrivetrainModel, n: int = EVENT_GRID_POINTS) -> np.ndarray:
    """The torque grid [N m] of the event list: the load range, inside the curves' valid torques."""
    low, high = model.torque_range
    v_low, v_high = model.valid_torque_range
    return np.linspace(max(low, v_low), min(high, v_high), n)


def veering_events(model: DrivetrainModel, grid: np.ndarray | None = None):
    """The one list of veerings, crossings and unresolved approaches over ``grid`` (default :func:`event_grid`):
    mass-weighted MAC, both modes inside :data:`VALID_BAND_HZ`. Returns (ModalResult, events)."""
    grid = event_grid(model) if grid is None else np.asarray(grid, float)
    res = modal_analysis(model, grid, damped=False)  # frequencies and shapes only
    lam = (2 * np.pi * res.frequency_Hz) ** 2
    return res, detect_events(grid, lam, res.shapes, M=model.layout.M, band_Hz=VALID_BAND_HZ)


def followed_veering(events, torque_range: tuple[float, float], margin: float = 0.1) -> tuple[int, float]:
    """The veering the surrogates follow: (lower 0-based sorted mode index, reference torque T0 [N m]).

    The veering with the widest gap among those at least ``margin`` of the load range inside either end (so
    that the sampled stiffness scales keep it inside the range); T0 its torque to the nearest 5 N m. On the
    reference drive unit this is :data:`VEERING_PAIR` at :data:`VEERING_T0`.
    """
    low, high = torque_range
    inner = [e for e in events if e.kind == "veering"
             and low + margin * (high - low) <= e.parameter <= high - margin * (high - low)]
    if not inner:
        raise InputError(f"no veering of modes below 10 kHz between {low + margin * (high - low):g} and "
                         f"{high - margin * (high - low):g} N m on this drive unit: nothing for the veering "
                         "surrogates to follow (widen load.torque_range)")
    best = max(inner, key=lambda e: e.gap_Hz)
    T0 = min(max(5.0 * round(best.parameter / 5.0), low), high)
    return best.mode - 1, float(T0)


def events_frame(events, f_max: float | None = None) -> pd.DataFrame:
    """The event list as a table: kind, 1-based sorted mode numbers, torque, gap [Hz], mean frequency."""
    rows = [{"kind": e.kind, "modes": f"{e.mode}/{e.mode + 1}", "lower_mode": e.mode, "torque_Nm": e.parameter,
             "frequency_Hz": e.frequency_Hz, "gap_Hz": e.gap_Hz, "gap_rad2_per_s2": e.gap} for e in events]
    frame = pd.DataFrame(rows, columns=["kind", "modes", "lower_mode", "torque_Nm", "frequency_Hz", "gap_Hz",
                                        "gap_rad2_per_s2"])
    if f_max is not None:
        frame["on_figure"] = frame["frequency_Hz"] <= f_max
    return frame


def targets_table(model: DrivetrainModel, torque_grid: np.ndarray | None = None, events=None) -> pd.DataFrame:
    """The targets of docs/drivetrain-model.md, measured on ``model``: what, target, value, met.

    ``events``: the event list of :func:`veering_events` on the same grid (computed when not given).
    """
    grid = event_grid(model) if torque_grid is None else np.asarray(torque_grid, float)
    res = modal_analysis(model, grid, damped=True)
    if events is None:
        events = detect_events(grid, (2 * np.pi * res.frequency_Hz) ** 2, res.shapes, M=model.layout.M,
                               band_Hz=VALID_BAND_HZ)
    f0 = res.frequency_Hz[:, 0]
    first = res.at(0)
    band = (first.frequency_Hz[0] >= 500) & (first.frequency_Hz[0] <= 1e4)
    labels = first.label[0][band]
    veerings = [e for e in events if e.kind == "veering"]
    others = ", ".join(f"{sum(e.kind == k for e in events)} {k}" for k in ("crossing", "unresolved"))
    rows = [
        (
            "first torsional mode at low torque [Hz]",
            "24 +- 1",
            f"{f0[0]:.2f} (zeta {first.damping_ratio[0, 0]:.4f})",
            abs(f0[0] - 24) <= 1,
        ),
        (
            "first torsional mode rises monotonically",
            "2 -> 100 N m",
            f"{f0[0]:.1f} -> {f0[-1]:.1f} Hz",
            bool(np.all(np.diff(f0) > 0)),
        ),
        (
            "... through 35 Hz and past 60 Hz",
            "yes",
            f"max {f0.max():.1f} Hz",
            bool(f0.min() < 35 < f0.max() and f0[-1] > 60),
        ),
        (
            "modes below 500 Hz (all load steps)",
            "1",
            ", ".join(map(str, sorted(set((res.frequency_Hz < 500).sum(1).tolist())))),
            bool(np.all((res.frequency_Hz < 500).sum(1) == 1)),
        ),
        ("modes 0.5-10 kHz at low torque", "20 to 35", f"{int(band.sum())}", 20 <= int(band.sum()) <= 35),
        (
            "... each labelled",
            "rigid/flexible/combined/damped",
            ", ".join(f"{k} {v}" for k, v in pd.Series(labels).value_counts().items()),
            bool(len(labels) == band.sum()),
        ),
        (
            "first mode shape",
            "rotor-shaft torsion",
            f"{first.dominant_body[0, 0]} {first.dominant_motion[0, 0]}",
            first.dominant_body[0, 0] == "rotor" and first.dominant_motion[0, 0] == "torsion",
        ),
        (
            "veering pairs in the load range (mass-weighted MAC, 0-10 kHz)",
            ">= 1",
            f"{len(veerings)} ({others})",
            len(veerings) >= 1,
        ),
    ]
    return pd.DataFrame(rows, columns=["what", "target", "value", "met"])


def plot_frequency_vs_torque(res, events, ax=None, f_max: float = VALID_BAND_HZ[1], M=None,
                             name: str = "reference drivetrain"):
    """Tracked frequencies against torque with their mode numbers; every event of the list marked
    (o veering, x crossing, triangle unresolved) with its modes and gap [Hz]; events above ``f_max``
    listed in the corner. ``M``: the mass matrix of the tracking's MAC; ``name``: the configuration, in the
    title."""
    ax = figure(figsize=(10, 7))[1] if ax is None else ax
    order = track_modes(res.shapes, M)
    f = np.take_along_axis(res.frequency_Hz, order, axis=1)
    T = res.torque_Nm
    keep = np.flatnonzero(f[0] <= f_max)
    palette = distinct_colours(int(keep.max()) + 1 if keep.size else 1)
    colours = lambda j: palette[j]  # noqa: E731
    for j in keep:
        ax.plot(T, f[:, j], lw=1, color=colours(j))
    ax.set_yscale("log")
    ax.set_ylim(top=f_max * 1.05)
    # mode numbers at the right end, spread so that close modes (7 and 8, 26-28) do not print on top of each other
    for j, y, c in zip(keep, *_spread(f[-1, keep], ax)):
        ax.annotate(str(j + 1), (T[-1], y), xytext=(3 + 9 * c, 0), textcoords="offset points", fontsize=6,
                    va="center", color=colours(j), annotation_clip=False)
    marker = {"veering": "o", "crossing": "x", "unresolved": "^"}
    off = [e for e in events if e.frequency_Hz > f_max]
    inside = [e for e in events if e.frequency_Hz <= f_max]
    ax.autoscale_view()  # the limits it is drawn with: the label boxes are measured where they will show
    renderer = ax.figure.canvas.get_renderer()
    taken = []  # drawn boxes: the markers first, then each label placed
    for e in inside:
        line, = ax.plot(e.parameter, e.frequency_Hz, marker[e.kind], mfc="none", color="k", ms=9)
        taken.append(line.get_window_extent(renderer))
    for e in inside:
        label = ax.annotate(f"{e.mode}/{e.mode + 1}: {e.gap_Hz:.1f} Hz", (e.parameter, e.frequency_Hz),
                            xytext=LABEL_OFFSETS[0], textcoords="offset points", fontsize=6,  # own background
                            bbox=dict(boxstyle="square,pad=0.1", facecolor="white", edgecolor="none", alpha=0.85))
        place_label(ax, label, taken, renderer)
    for kind, m in marker.items():  # legend entries with the counts of the one list
        ax.plot([], [], m, mfc="none", color="k", label=f"{kind} ({sum(e.kind == kind for e in events)})")
    if off:
        ax.text(0.01, 0.99, "above the plot:\n" + "\n".join(
            f"{e.kind} {e.mode}/{e.mode + 1} at {e.parameter:.1f} N m, {e.frequency_Hz:.0f} Hz, gap {e.gap_Hz:.1f} Hz"
            for e in off), transform=ax.transAxes, va="top", fontsize=6)
    ax.set_xlabel("output torque [N m]")
    ax.set_ylabel("undamped frequency [Hz]")
    ax.legend(loc="lower right", fontsize=8, title="events (label: sorted modes k/k+1: gap)",
              title_fontsize=8)
    ax.text(1.0, 1.0, f"right: mode number at {T[0]:g} N m, followed by MAC", transform=ax.transAxes,
            ha="right", va="bottom", fontsize=7)
    ax.set_title(f"{name}, chain clamped: tracked modes 1-{keep.size} (<= {f_max:g} Hz) over "
                 f"{T[0]:g}-{T[-1]:g} N m, {T.size} load steps", pad=14)
    return ax


def _spread(values: np.ndarray, ax, points: float = 6.5) -> tuple[np.ndarray, np.ndarray]:
    """Positions for labels of ``values`` on ``ax``'s log y axis, at least ``points`` (one label's height) apart:
    the labels go in two columns, alternately, and within a column a group of labels too close is spread
    about its mean. Returns (y, column) in the order of ``values``."""
    low, high = np.log10(ax.get_ylim())
    height = ax.figure.get_size_inches()[1] * 72.0 * ax.get_position().height
    step = points / height * (high - low)
    order = np.argsort(values)
    y = np.log10(np.asarray(values, float))
    out, column = np.empty_like(y), np.zeros(y.size, int)
    column[order] = np.arange(y.size) % 2
    for c in (0, 1):
        idx = order[column[order] == c]
        groups: list[list[int]] = []  # runs of labels, each centred on the mean of its values
        for k in idx:
            groups.append([k])
            while len(groups) > 1:
                first, last = groups[-2], groups[-1]
                top = np.mean(y[first]) + (len(first) - 1) / 2 * step
                bottom = np.mean(y[last]) - (len(last) - 1) / 2 * step
                if bottom - top >= step:
                    break
                groups[-2:] = [first + last]
        for g in groups:
            out[g] = np.mean(y[g]) + (np.arange(len(g)) - (len(g) - 1) / 2) * step
    return 10.0**out, column


def plot_veering_zoom(model: DrivetrainModel, row: pd.Series, pair: int, half_width: float = 8.0, ax=None,
                      listed: float | None = None):
    """The followed pair around its veering: sorted frequencies, the fitted two-mode model, a = b marked.

    ``row`` is one row of :func:`uq.veering.veering_dataset` (coefficients about its ``T0`` column); ``listed``:
    the torque of this veering in the event list (events.csv), said beside the fit's own so that the two
    estimates are not read as two numbers for one thing.
    """
    ax = figure(figsize=(6, 4))[1] if ax is None else ax
    low, high = model.torque_range
    t = np.linspace(max(low, row["torque_Nm"] - half_width), min(high, row["torque_Nm"] + half_width), 60)
    f = modal_analysis(model, t, damped=False).frequency_Hz[:, [pair, pair + 1]]
    ax.plot(t, f, "k", lw=2, label=["sorted modes (model)", None])
    a = row["A"] + row["a1"] * (t - row["T0"])
    b = row["B"] + row["b1"] * (t - row["T0"])
    lo, hi = veering_branches(t, a, b, row["c"])
    ax.plot(t, np.sqrt(np.c_[lo, hi]) / (2 * np.pi), "C1--", label=["two-mode fit", None])
    ax.plot(t, np.sqrt(np.c_[a, b]) / (2 * np.pi), "C0:", label=["a, b (uncoupled)", None])
    ax.axvline(row["fit_torque_Nm"], color="C3", lw=1, label=f"veering {row['fit_torque_Nm']:.1f} N m")
    ax.set_xlabel("output torque [N m]")
    ax.set_ylabel("frequency [Hz]")
    where = f" ({listed:.1f} N m on the event grid)" if listed is not None else ""
    ax.set_title(f"sorted modes {pair + 1}/{pair + 2}: veering at {row['fit_torque_Nm']:.1f} N m by the two-mode "
                 f"fit{where}", fontsize=10)
    ax.legend()
    return ax


def plot_veering_validation(table: pd.DataFrame, ax=None):
    """Surrogate against direct veering torque."""
    ax = figure(figsize=(5, 5))[1] if ax is None else ax
    ax.plot(table["torque_direct_Nm"], table["torque_predicted_Nm"], "o")
    lim = [table["torque_direct_Nm"].min(), table["torque_direct_Nm"].max()]
    ax.plot(lim, lim, "k--", lw=1)
    ax.set_xlabel("direct veering torque [N m]")
    ax.set_ylabel("surrogate veering torque [N m]")
    ax.set_title(f"veering torque: surrogate against the model, {len(table)} held-out parameter sets", fontsize=10)
    return ax


def _write(frame_or_text: pd.DataFrame | str, path: Path) -> None:
    """A table (CSV) or a text, written atomically."""
    text = frame_or_text.to_csv(index=False) if isinstance(frame_or_text, pd.DataFrame) else frame_or_text
    atomic_write(path, text)


def sobol_first_torsional(
    model: DrivetrainModel, n: int = 256, seed: int = 0, torque_Nm: float | None = None
) -> pd.DataFrame:
    """Sobol indices (SALib) of the first torsional frequency over the stiffness scales and,
    unless ``torque_Nm`` fixes it, the torque over the load range."""
    names = ["torque_Nm"] + list(VEERING_RANGES)
    t_bounds = list(model.torque_range) if torque_Nm is None else [torque_Nm, torque_Nm * (1 + 1e-9)]
    problem = {
        "num_vars": len(names),
        "names": names,
        "bounds": [t_bounds] + [list(v) for v in VEERING_RANGES.values()],
    }
    X = sobol_sample.sample(problem, n, calc_second_order=False, seed=seed)
    y = np.concatenate(
        [
            undamped_frequencies(
                model, chunk[:, 0], **{k: chunk[:, j + 1] for j, k in enumerate(VEERING_RANGES)}
            )[0][:, 0]
            for chunk in np.array_split(X, max(1, len(X) // 256))
        ]
    )
    S = sobol_analyze.analyze(problem, y, calc_second_order=False, seed=bootstrap_seed(seed))
    frame = pd.DataFrame(
        {"name": names, "S1": S["S1"], "S1_conf": S["S1_conf"], "ST": S["ST"], "ST_conf": S["ST_conf"]}
    )
    return frame if torque_Nm is None else frame.iloc[1:].reset_index(drop=True)


def run(output: str | Path, n_train: int = 64, n_test: int = 16, n_sobol: int = 256, seed: int = 0,
        progress: bool = True, model: DrivetrainModel | None = None) -> dict:
    """Run the study into the folder ``output``; returns the summary dictionary (also written to ``summary.json``).

    ``model``: the drivetrain to study (default the reference; ``DrivetrainModel.from_toml(path)`` for a user's
    drive unit). Its configuration (source, hash, text, keys taken from the reference) goes into ``summary.json``
    and the report. The targets of docs/drivetrain-model.md are the reference design's: on another configuration
    they are shown for comparison, and ``targets_met`` is None.
    """
    out = Path(output)
    out.mkdir(parents=True, exist_ok=True)
    model = model or DrivetrainModel.reference()
    configuration = model.configuration.to_dict() if model.configuration else None
    is_reference = model == DrivetrainModel.reference()
    low, high = model.torque_range

    res, events = veering_events(model)  # the one event list of every output below
    targets = targets_table(model, res.torque_Nm, events)
    print("targets of docs/drivetrain-model.md on the reference model:" if is_reference else
          f"targets of docs/drivetrain-model.md (the reference design's), on {_named(model)}:")
    print(targets.to_string(index=False))
    _write(targets, out / "targets.csv")
    table_events = events_frame(events, f_max=VALID_BAND_HZ[1])
    print(f"\nveering events over {res.torque_Nm[0]:g}-{res.torque_Nm[-1]:g} N m ({res.torque_Nm.size} steps, "
          "mass-weighted MAC, 0-10 kHz):")
    print(table_events.drop(columns="gap_rad2_per_s2").to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    _write(table_events, out / "events.csv")
    save(plot_frequency_vs_torque(res, events, M=model.layout.M, name=configuration_name(model)).figure,
         out / "frequency_vs_torque.png")

    pair, T0 = followed_veering(events, (low, high))
    target = VeeringTarget(pair=pair, torque_grid=np.linspace(low, high, 50), T0=T0)
    train = sample_parameters(n_train, seed=seed)
    test = sample_parameters(n_test, seed=seed + 1, method="lhs")
    direct_train = veering_dataset(model, train, target, progress)
    direct_test = veering_dataset(model, test, target, progress)
    dataset = pd.concat([train, direct_train], axis=1)
    _write(dataset, out / "veering_train.csv")
    with atomic_path(out / "veering_train.parquet") as tmp:
        dataset.to_parquet(tmp)
    reference = veering_dataset(model, pd.DataFrame({k: [1.0] for k in VEERING_RANGES}), target, False).iloc[0]
    listed = max((e for e in events if e.kind == "veering" and e.mode == pair + 1), key=lambda e: e.gap_Hz)
    zoom = plot_veering_zoom(model, pd.concat([reference, pd.Series({"T0": target.T0})]), pair,
                             listed=listed.parameter)
    save(zoom.figure, out / "veering_pair.png")
    found = direct_test["torque_Nm"].notna()
    sur = VeeringSurrogate(T0=target.T0, seed=seed).fit(train, direct_train)
    table = validate(sur.predict(test[found]), direct_test[found], (low, high))
    _write(pd.concat([test[found], table], axis=1), out / "veering_validation.csv")
    save(plot_veering_validation(table).figure, out / "veering_validation.png")

    # track on one fine grid (tracking depends on the grid), train on every 7th torque, test in between
    fine = np.linspace(low, high, 50)
    ftrain = tracked_frequencies(model, train, fine, progress=progress)
    ftrain = ftrain[np.isin(ftrain["torque_Nm"], fine[::7])]
    ftest = tracked_frequencies(model, test, fine, progress=progress)
    ftest = ftest[np.isin(ftest["torque_Nm"], fine[3::7])]
    inputs = list(VEERING_RANGES) + ["torque_Nm"]
    fcols = [c for c in ftrain.columns if c.endswith("_Hz")]
    gp = make_gp(seed).fit(ftrain[inputs], ftrain[fcols])
    fpred = gp.predict(ftest[inputs])
    fpred = fpred[0] if isinstance(fpred, tuple) else fpred
    f_err = (fpred.to_numpy() / ftest[fcols].to_numpy() - 1)
    sobol = sobol_first_torsional(model, n=n_sobol, seed=seed)
    sobol_low = sobol_first_torsional(model, n=n_sobol, seed=seed, torque_Nm=low)
    _write(sobol.assign(torque="load range"), out / "sobol_first_torsional.csv")
    _write(sobol_low.assign(torque=f"{low:g} N m"), out / "sobol_first_torsional_low_torque.csv")

    summary = {
        "targets_met": bool(targets["met"].all()) if is_reference else None,
        "targets_met_by_this_configuration": bool(targets["met"].all()),
        "veering_pair": [pair + 1, pair + 2],  # sorted modes, numbered from 1 as in events.csv and the figures
        "veerings_found": int(sum(e.kind == "veering" for e in events)),
        "crossings_found": int(sum(e.kind == "crossing" for e in events)),
        "unresolved_found": int(sum(e.kind == "unresolved" for e in events)),
        "events": json.loads(table_events.to_json(orient="records")),
        "train_sets_with_veering": int(direct_train["torque_Nm"].notna().sum()), "n_train": n_train,
        "train_sets_left_out_not_two_mode": sur.n_excluded_,
        "test_sets_with_veering": int(found.sum()), "n_test": n_test,
        "veering_torque_max_error_of_range": float(table["torque_error_of_range"].max()),
        "veering_gap_max_relative_error": float(table["gap_relative_error"].max()),
        "tracked_frequency_max_relative_error": {c: float(np.abs(f_err[:, j]).max()) for j, c in enumerate(fcols)},
        "sobol_first_torsional_ST": dict(zip(sobol["name"], sobol["ST"].round(4).tolist())),
        "sobol_first_torsional_ST_low_torque": dict(zip(sobol_low["name"], sobol_low["ST"].round(4).tolist())),
        "configuration": configuration,
    }
    print("\nveering surrogate on held-out sets: max torque error "
          f"{100 * summary['veering_torque_max_error_of_range']:.2f} % of the load range (goal 5 %), "
          f"max gap error {100 * summary['veering_gap_max_relative_error']:.2f} % (goal 10 %)")
    print("tracked-frequency surrogate, max relative error on held-out sets (no goal stated):")
    print(tracked_errors(summary["tracked_frequency_max_relative_error"]).to_string(index=False))
    print("Sobol indices of the first torsional frequency over the load range:")
    print(sobol.to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    print(f"... at {low:g} N m:")
    print(sobol_low.to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    _write(json.dumps(summary, indent=2), out / "summary.json")
    said = headline(summary, targets, configuration_name(model), is_reference)
    html_report.write(out, f"Drivetrain: load-dependent modes and veering of the {configuration_name(model)}",
                      said.text, status=said.status, warnings=said.warnings,
                      contents=html_report.Contents(captions=CAPTIONS),
                      run=html_report.RunBlock(inputs=dict(n_train=n_train, n_test=n_test, n_sobol=n_sobol,
                                                           configuration=model.configuration_label()),
                                               seed=seed, configuration=model.configuration))
    return summary


def _named(model: DrivetrainModel) -> str:
    conf = model.configuration
    return f"the configuration {conf.source}" if conf and not conf.is_reference else "this configuration"

