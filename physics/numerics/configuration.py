"""Provenance of a model's configuration: which file it came from, its text and hash, and which keys
took the reference value because the file left them out.

Every model built from a configuration file carries one :class:`Configuration`; datasets,
surrogates, reports and diagnoses record :meth:`Configuration.to_dict` so that a result can be
traced to the machine it describes. A model built in Python without a file carries none
(``None``): it is described by its fields alone.
"""
from __future__ import annotations

import hashlib
from collections.abc import Iterable
from dataclasses import dataclass


def text_hash(text: str) -> str:
    """SHA-256 of ``text`` encoded as UTF-8, as 64 hex digits."""
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


@dataclass(frozen=True)
class Configuration:
    """Where a model's configuration came from.

    Attributes
    ----------
    source : str
        The file's path as given, or ``"reference"`` for the embedded reference configuration.
    text : str
        The file's text, exactly as read.
    sha256 : str
        SHA-256 of ``text`` (64 hex digits).
    from_reference : tuple of str
        Dotted keys (``"sfd.R"``, ``"bearings.rotor.Z"``) the file left out, which took the
        reference value.
    """

    source: str
    text: str
    sha256: str
    from_reference: tuple[str, ...] = ()

    @classmethod
    def of_text(cls, source: str, text: str, from_reference: Iterable[str] = ()) -> Configuration:
        """The record of ``text`` read from ``source``, with its hash."""
        return cls(source=str(source), text=text, sha256=text_hash(text), from_reference=tuple(from_reference))

    @property
    def is_reference(self) -> bool:
        """True when every key took the reference value (the reference itself, or an empty file)."""
        return self.source == "reference"

    def summary(self) -> dict:
        """The file, its hash and how many keys took the reference value: a report's inputs."""
        return {"configuration": self.source, "configuration_sha256": self.sha256,
                "keys_from_reference": len(self.from_reference)}

    def to_dict(self) -> dict:
        """Plain data for JSON metadata: source, sha256, text, from_reference (a list)."""
        return {"source": self.source, "sha256": self.sha256, "text": self.text,
                "from_reference": list(self.from_reference)}


def summary_of(configuration: Configuration | None) -> dict:
    """:meth:`Configuration.summary`, or nothing for a model built in Python (the reference)."""
    return {} if configuration is None else configuration.summary()


__all__ = ["Configuration", "summary_of", "text_hash"]
