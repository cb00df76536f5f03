"""One figure style and one way to save a figure, for every study and report.

Matplotlib is imported here and in the plotting modules of ``studies`` only. ``save`` writes
atomically (a killed run never leaves a truncated PNG) at one resolution, with a tight box,
and closes the figure so long studies do not accumulate open figures.

The words on a figure come from here too, so that every study writes them alike:

- :func:`label` turns a column name into an axis label with its unit in parentheses
  (``"temperature_C"`` -> ``"temperature (°C)"``, ``"clearance_m"`` with ``scale=1e6`` ->
  ``"clearance (µm)"``);
- :func:`signal_label` turns an internal signal name into words (``"P5:axial"`` ->
  ``"axial acceleration at P5"``, ``"bearing:output:3:y RMS [N]"`` ->
  ``"output-shaft bearing 3, y force, RMS (N)"``);
- :func:`condition` writes an operating condition for a title (``"30 °C, 1200 N, 40 Hz"``);
- :func:`problems` lists what a reader would miss on a figure (an axis without a label or a
  unit, a figure without a title, an ASCII unit such as ``um`` or ``degC``) and what a reader
  could not read (tick labels that overlap, a note that runs out of its axes or across a line
  drawn in them); tests call it.
"""
from __future__ import annotations

import itertools
import re
from pathlib import Path

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt
import matplotlib.transforms
import numpy as np

from physics.numerics.files import atomic_path

DPI = 120
# rc settings read when the figure and its axes are created (what ``figure`` can fix); text
# sizes of titles, labels and legends are read later, when they are drawn, and stay matplotlib's
STYLE = {
    "figure.figsize": (6.4, 4.4),
    "axes.grid": True,
    "grid.alpha": 0.3,
}

# quantity names and SI units of the column suffixes used across the project
QUANTITIES = {
    "temperature_C": ("temperature", "°C"),
    "force_N": ("force", "N"),
    "frequency_Hz": ("frequency", "Hz"),
    "stiffness_N_per_m": ("stiffness K", "N/m"),
    "damping_Ns_per_m": ("damping C", "N s/m"),
    "natural_frequency_Hz": ("natural frequency", "Hz"),
    "clearance_m": ("clearance c", "m"),
    "cage_stiffness_N_per_m": ("cage stiffness K_sc", "N/m"),
    "bearing_gap_m": ("bearing gap", "m"),
    "eccentricity_ratio": ("eccentricity ratio ε", "-"),
    "torque_Nm": ("output torque", "N m"),
    "size_m": ("element size", "m"),
    "time_s": ("time", "s"),
    "disp_m": ("displacement", "m"),
}
# units of the other column suffixes (longest first)
SUFFIXES = {"_Ns_per_m": "N s/m", "_N_per_m": "N/m", "_Nm": "N m", "_Hz": "Hz", "_C": "°C", "_N": "N",
            "_m": "m", "_s": "s"}
# prefixes of the scale factors that :func:`label` writes
PREFIXES = {1e6: "µ", 1e3: "m", 1.0: "", 1e-3: "k", 1e-6: "M", 1e-9: "G"}
SHAFTS = {"rotor": "rotor", "output": "output-shaft", "intermediate": "intermediate-shaft", "crank": "crank"}
AXES = {"axial": "axial", "y": "y", "z": "z"}
SENSOR = re.compile(r"^(P\d+):(axial|y|z)$")
BEARING = re.compile(r"^bearing:(\w+):(\d+):(axial|y|z)$")
ASCII_UNITS = re.compile(r"(?<![A-Za-z])(um|degC|deg C|temperature C|force N)(?![A-Za-z])")


def figure(nrows: int = 1, ncols: int = 1, **kwargs):
    """``plt.subplots`` in the project's style: returns (fig, ax or axes)."""
    with plt.rc_context(STYLE):
        return plt.subplots(nrows, ncols, **kwargs)


def save(fig, path: str | Path) -> Path:
    """Save ``fig`` to ``path`` (format from its suffix) atomically at :data:`DPI`; close it."""
    path = Path(path)
    fmt = path.suffix.lstrip(".").lower() or "png"
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format=fmt, dpi=DPI, bbox_inches="tight")
    plt.close(fig)
    return path


# -- words --------------------------------------------------------------------------------------
def unit(base: str, scale: float = 1.0) -> str:
    """The unit of a value in ``base`` units multiplied by ``scale`` (``unit("m", 1e6)`` -> ``"µm"``)."""
    if scale not in PREFIXES:
        raise ValueError(f"scale = {scale!r}: use one of {sorted(PREFIXES)}")
    prefix = PREFIXES[scale]
    if not prefix or base in ("-", "°C"):
        return base
    return prefix + base


def label(name: str, scale: float = 1.0, what: str | None = None) -> str:
    """Axis label of the column ``name`` (values multiplied by ``scale``): ``"force (N)"``.

    ``what`` replaces the quantity's words. A name outside :data:`QUANTITIES` keeps its words
    with the underscores replaced and its unit from the suffix (:data:`SUFFIXES`), or it raises.
    """
    for key, (words, base) in QUANTITIES.items():
        if name == key or name.endswith("_" + key):
            words = what or (name[: -len(key) - 1].replace("_", " ") + " " + words if name != key else words)
            return f"{words} ({unit(base, scale)})"
    for suffix, base in SUFFIXES.items():
        if name.endswith(suffix):
            return f"{what or name[: -len(suffix)].replace('_', ' ')} ({unit(base, scale)})"
    raise ValueError(f"label: no unit known for the column {name!r}; known {sorted(QUANTITIES)}")


def signal_label(name: str) -> str:
    """Words for an internal signal name of the drivetrain run-up (see module docstring)."""
    text, _, rest = name.partition(" ")
    extra = ""
    if rest:  # e.g. "RMS [N]" -> ", RMS (N)"
        extra = ", " + re.sub(r"\[([^\]]*)\]", r"(\1)", rest)
    if m := SENSOR.match(text):
        point, axis = m.groups()
        words = f"axial acceleration at {point}" if axis == "axial" else f"acceleration at {point}, {axis}"
    elif m := BEARING.match(text):
        shaft, node, axis = m.groups()
        words = f"{SHAFTS.get(shaft, shaft)} bearing {node}, {AXES[axis]} force"
    elif text == "freewheel_torque":
        words = "freewheel torque"
    else:
        words = text.replace("_", " ")
    return words + extra


def signal_unit(name: str) -> str:
    """The unit of a run-up signal: accelerations at the sensor points, bearing forces, the freewheel torque."""
    if SENSOR.match(name):
        return "m/s²"
    if BEARING.match(name):
        return "N"
    if name == "freewheel_torque":
        return "N m"
    raise ValueError(f"signal {name!r}: no unit known (a sensor P2/P3/P5:axial|y|z, bearing:SHAFT:NODE:AXIS "
                     "or freewheel_torque)")


def condition(temperature_C=None, force_N=None, frequency_Hz=None, torque_Nm=None) -> str:
    """The operating condition as a title writes it: ``"30 °C, 1200 N, 40 Hz"`` (what is given)."""
    parts = [f"{v:g} {u}" for v, u in ((temperature_C, "°C"), (force_N, "N"), (frequency_Hz, "Hz"),
                                       (torque_Nm, "N m")) if v is not None]
    return ", ".join(parts)


# -- checks ---------------------------------------------------------------------------------------
UNIT_IN_LABEL = re.compile(r"\(([^()]*)\)\s*$|\[([^\]]*)\]\s*$")


def problems(fig) -> list[str]:
    """What a reader misses on ``fig``: an empty axes, an axis without a label or a unit in
    parentheses or brackets at its end (``(-)`` for a pure number), a figure without any title,
    ASCII units; an empty list if none."""
    found = []
    titles = [fig.get_suptitle() if hasattr(fig, "get_suptitle") else ""]
    for i, ax in enumerate(a for a in fig.axes if a.get_visible() and a.get_label() != "<colorbar>"):
        titles.append(ax.get_title())
        has_data = ax.lines or ax.collections or ax.patches or ax.images
        if not has_data and not ax.texts:
            found.append(f"axes {i}: nothing drawn and no note")
        for which, text in (("x", ax.get_xlabel()), ("y", ax.get_ylabel())):
            # a shared axis is labelled once (the bottom row or the left column, or the twin's host)
            labelled = (any(s.get_xlabel() for s in ax.get_shared_x_axes().get_siblings(ax)) if which == "x" else
                        any(s.get_ylabel() for s in ax.get_shared_y_axes().get_siblings(ax)))
            categorical = _categorical(ax, which)  # named categories: no unit needed
            if not labelled and has_data and not categorical:
                found.append(f"axes {i}: no {which} label")
            elif text and not categorical and not UNIT_IN_LABEL.search(text):
                found.append(f"axes {i}: {which} label {text!r} has no unit in parentheses")
    if not any(titles):
        found.append("no title")
    for text in fig.findobj(matplotlib.text.Text):
        if ASCII_UNITS.search(text.get_text()):
            found.append(f"ASCII unit in {text.get_text()!r}")
    return found + layout_problems(fig)


PIXELS = 1.0  # overlaps and overhangs of at most this many pixels are rounding, not a defect


def layout_problems(fig) -> list[str]:
    """What cannot be read on the drawn ``fig``: tick labels of one axis that overlap each other, texts
    (notes, annotations) of an axes that overlap each other, a text that starts inside the axes' frame
    and runs past it, or one that a line of the axes crosses (unless it has its own opaque background)."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    found = []
    for i, ax in enumerate(a for a in fig.axes if a.get_visible() and a.get_label() != "<colorbar>"):
        for which, axis in (("x", ax.xaxis), ("y", ax.yaxis)):
            boxes = [(t.get_text(), t.get_window_extent(renderer)) for t in axis.get_ticklabels()
                     if t.get_visible() and t.get_text()]
            for (a, box_a), (b, box_b) in itertools.pairwise(boxes):
                if _overlap(box_a, box_b):
                    found.append(f"axes {i}: {which} tick labels {a!r} and {b!r} overlap")
        frame = ax.get_window_extent(renderer)
        lines = [line for line in ax.lines if line.get_visible() and line.get_linestyle() not in ("None", "", " ")]
        texts = [t for t in ax.texts if t.get_visible() and t.get_text().strip()]
        boxes = [t.get_window_extent(renderer) for t in texts]
        for k, (a, box_a) in enumerate(zip(texts, boxes)):
            for b, box_b in zip(texts[k + 1:], boxes[k + 1:]):
                if _overlap(box_a, box_b):
                    found.append(f"axes {i}: texts {a.get_text()!r} and {b.get_text()!r} overlap")
        for text, box in zip(texts, boxes):
            inside = (box.x0 >= frame.x0 - PIXELS and box.x1 <= frame.x1 + PIXELS and box.y0 >= frame.y0 - PIXELS
                      and box.y1 <= frame.y1 + PIXELS)
            if not inside and _overlap(box, frame):  # a note set wholly beside the axes is placed there
                found.append(f"axes {i}: text {text.get_text()!r} runs past the axes")
            inner = matplotlib.transforms.Bbox.from_extents(box.x0 + PIXELS, box.y0 + PIXELS, box.x1 - PIXELS,
                                                            box.y1 - PIXELS)
            patch = text.get_bbox_patch()
            if patch is not None and patch.get_facecolor()[3] >= 0.7:  # a text on its own background hides lines
                continue
            for line in lines:
                path = line.get_transform().transform_path(line.get_path())
                if path.intersects_bbox(inner, filled=False):
                    found.append(f"axes {i}: the line {line.get_label()!r} crosses the text {text.get_text()!r}")
    return found


def _overlap(a, b) -> bool:
    return min(a.x1, b.x1) - max(a.x0, b.x0) > PIXELS and min(a.y1, b.y1) - max(a.y0, b.y0) > PIXELS


def close_lines(ax, fraction: float = 0.02) -> list[tuple[str, str]]:
    """Pairs of labelled lines of ``ax`` on the same x values that lie within ``fraction`` of the y range of
    each other everywhere: a reader sees one curve where there are two (a figure must say so)."""
    lines = [line for line in ax.lines if not line.get_label().startswith("_") and len(line.get_xdata()) > 1]
    low, high = ax.get_ylim()
    pairs = []
    for k, a in enumerate(lines):
        for b in lines[k + 1:]:
            xa, xb = np.asarray(a.get_xdata(), float), np.asarray(b.get_xdata(), float)
            if xa.shape == xb.shape and np.allclose(xa, xb):
                gap = np.abs(np.asarray(a.get_ydata(), float) - np.asarray(b.get_ydata(), float))
                if np.all(gap <= fraction * abs(high - low)):
                    pairs.append((a.get_label(), b.get_label()))
    return pairs


def _categorical(ax, which: str) -> bool:
    """An axis of named categories (tick labels that are words, not numbers) needs no unit."""
    ticks = ax.get_xticklabels() if which == "x" else ax.get_yticklabels()
    return any(t.get_text() and not re.fullmatch(r"[-−\d.,e+ ]+", t.get_text()) for t in ticks)


def legend_texts(ax) -> list[str]:
    """The entries of ``ax``'s legend (empty if it has none)."""
    legend = ax.get_legend()
    return [] if legend is None else [t.get_text() for t in legend.get_texts()]
