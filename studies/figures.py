"""One figure style and one way to save a figure, for every study and report.

Matplotlib is imported here and in the plotting modules of ``studies`` only. ``save`` writes
atomically (a killed run never leaves a truncated PNG) at one resolution, with a tight box,
and closes the figure so long studies do not accumulate open figures.
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402

from physics.numerics.files import atomic_path  # noqa: E402

DPI = 120
# rc settings read when the figure and its axes are created (what ``figure`` can fix); text
# sizes of titles, labels and legends are read later, when they are drawn, and stay matplotlib's
STYLE = {
    "figure.figsize": (6.4, 4.4),
    "axes.grid": True,
    "grid.alpha": 0.3,
}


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
