"""The verdicts of a diagnosis, one enum: what the ladder decides (:func:`uq.diagnosis.ladder.verdict.decide_verdict`)
and what the reports say. A :class:`Verdict` is a ``str`` (its value), so the JSON and the words carry the
plain name."""
from __future__ import annotations

from enum import StrEnum


class Verdict(StrEnum):
    """adequate: the calibrated baseline agrees with the data; explained: the selected effects make it agree;
    incomplete: they help, but misfit or structure remains; unexplained: the baseline misfits and no effect earns
    its place; ambiguous: tied candidates explain the data equally well; mismatch: the data do not look like this
    configuration (another machine, a unit slip), so no effect is named."""

    ADEQUATE = "adequate"
    EXPLAINED = "explained"
    INCOMPLETE = "incomplete"
    UNEXPLAINED = "unexplained"
    AMBIGUOUS = "ambiguous"
    MISMATCH = "mismatch"
