"""What every record of the diagnosis keeps: frozen, built by keyword, one ``to_dict()`` with the JSON contract's
keys that survives a JSON round trip."""
from __future__ import annotations

import dataclasses
import json

import pytest


def check_record(record, keys) -> dict:
    """``record.to_dict()`` has exactly ``keys`` (in order), is plain JSON, and the record is frozen and
    keyword-only; returns the dict."""
    out = record.to_dict()
    assert list(out) == list(keys)
    assert json.loads(json.dumps(out)) == out  # plain data: a JSON round trip gives it back
    first = dataclasses.fields(record)[0].name
    with pytest.raises(dataclasses.FrozenInstanceError):
        setattr(record, first, getattr(record, first))
    with pytest.raises(TypeError):
        type(record)(*(getattr(record, f.name) for f in dataclasses.fields(record)))  # positional: refused
    assert type(record)(**{f.name: getattr(record, f.name) for f in dataclasses.fields(record)}) == record
    return out
