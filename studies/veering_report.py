"""The veering study's words: its headline (as strong as its evidence), its captions, the configuration's name
and the tracked-frequency surrogate's errors as a table (:mod:`studies.veering` writes them)."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from physics.drivetrain import DrivetrainModel

CAPTIONS = {
    "frequency_vs_torque.png": "The tracked undamped frequencies against the output torque, with every veering "
                               "and crossing of the event list marked.",
    "veering_pair.png": "The followed pair of sorted modes around its veering: the model's frequencies beside the "
                        "two-mode fit.",
    "veering_validation.png": "The veering torque of the surrogate against the model's, on the held-out parameter "
                              "sets.",
}
TRACKED_GOOD = 0.10  # a tracked-frequency surrogate erring more than this somewhere is said as a warning


@dataclass(frozen=True)
class Headline:
    """The page's first sentence, its status and the warnings said under it."""

    text: str
    status: str
    warnings: tuple[str, ...] = ()


def plural(n: int, word: str) -> str:
    """``"1 crossing"``, ``"7 veerings"``."""
    return f"{n} {word}{'' if n == 1 else 's'}"


def tracked_errors(errors: dict) -> pd.DataFrame:
    """The tracked-frequency surrogate's max relative error per mode (numbered from 1), in %."""
    return pd.DataFrame({"mode": [int(k.removeprefix("f").removesuffix("_Hz")) + 1 for k in errors],
                         "max relative error (%)": [round(100 * v, 2) for v in errors.values()]})


def headline(summary: dict, targets: pd.DataFrame, name: str, is_reference: bool) -> Headline:
    """What the run shows, as strong as its evidence: the targets of docs/drivetrain-model.md met (each has a
    stated goal and pass), the two surrogate goals (veering torque 5 % of the load range, gap 10 %) met or not,
    the events of the one list; the tracked-frequency surrogate has no goal, so its largest error is said as a
    number (and as a warning beyond :data:`TRACKED_GOOD`), never as met."""
    met, n = int(targets["met"].sum()), len(targets)
    whose = "targets" if is_reference else "of the reference design's targets (shown for comparison)"
    torque, gap = summary["veering_torque_max_error_of_range"], summary["veering_gap_max_relative_error"]
    goals = (torque <= 0.05) + (gap <= 0.10)
    tracked = tracked_errors(summary["tracked_frequency_max_relative_error"])
    worst = tracked.iloc[int(np.argmax(tracked["max relative error (%)"]))] if len(tracked) else None
    events = ", ".join(plural(summary[f"{k}s_found"], k) for k in ("veering", "crossing"))
    text = (f"{name}: {met} of {n} {whose} met; {events} and {summary['unresolved_found']} unresolved over the load "
            f"range; "
            f"veering surrogate {goals} of 2 goals met (torque error {100 * torque:.1f} % of the range, goal 5 %; "
            f"gap error {100 * gap:.1f} %, goal 10 %)")
    warnings = []
    if worst is not None:
        text += (f"; tracked-frequency surrogate up to {worst['max relative error (%)']:.0f} % off "
                 f"(mode {int(worst['mode'])}, no goal stated)")
        bad = tracked[tracked["max relative error (%)"] > 100 * TRACKED_GOOD]
        if len(bad):
            warnings.append("The tracked-frequency surrogate errs by more than "
                            f"{100 * TRACKED_GOOD:.0f} % on held-out sets for "
                            + ", ".join(f"mode {int(m)} ({e:.0f} %)" for m, e in zip(bad["mode"],
                                                                                   bad["max relative error (%)"]))
                            + ": do not use its predictions there.")
    good = met == n and goals == 2 and not warnings
    return Headline(text, "ok" if good else "warning", tuple(warnings))


def configuration_name(model: DrivetrainModel) -> str:
    """The configuration in a title: "reference drivetrain", the file's name, or "drivetrain built in Python"."""
    conf = model.configuration
    if conf is None:
        return "reference drivetrain" if model == DrivetrainModel.reference() else "drivetrain built in Python"
    return "reference drivetrain" if conf.is_reference else f"drivetrain of {Path(conf.source).name}"
