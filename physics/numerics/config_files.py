"""A user's configuration file merged over a reference configuration, strictly.

A configuration file holds any subset of the reference's keys (same tables, same types, same
lengths). :func:`load_config` reads it, refuses what cannot be meant (a key or table the reference
does not have, naming the nearest valid one; a wrong type; a wrong length; not TOML; a missing
file) with a one-line :class:`ConfigError` that names the file, the table, the key and the fix, and
returns the merged configuration with its provenance (:class:`~physics.numerics.configuration.Configuration`:
text, hash and the keys that took the reference value).

Physical ranges are not checked here: the models check their values where they are built, so a
configuration file and a constructor call are held to the same table.
"""
from __future__ import annotations

import difflib
import math
import tomllib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from physics.numerics.checks import InputError
from physics.numerics.configuration import Configuration
from physics.numerics.files import frozen, thawed


class ConfigError(InputError):
    """A configuration file is unreadable or holds a key, type or length the model cannot take."""


@dataclass(frozen=True)
class MergedConfig:
    """A configuration merged over its reference.

    Attributes
    ----------
    values : mapping
        Every table and key of the reference (and the optional keys the file gave), read only:
        tables as mapping proxies, arrays as tuples.
    configuration : Configuration
        The file's text, hash and the dotted keys taken from the reference.
    user : mapping
        The file's own tables and keys, as written (read only).
    """

    values: Mapping[str, Any]
    configuration: Configuration
    user: Mapping[str, Any]


def _kind(value: Any) -> str:
    if isinstance(value, bool):
        return "a boolean (true or false)"
    if isinstance(value, (int, float)):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, (list, tuple)):
        return "an array"
    if isinstance(value, Mapping):
        return "a table"
    return type(value).__name__


def _where(source: str, table: str, key: str) -> str:
    return f"{source}: [{table}] {key}" if table else f"{source}: {key}"


def _nearest(key: str, valid: Iterable[str]) -> str:
    match = difflib.get_close_matches(key, list(valid), n=1, cutoff=0.5)
    return f"did you mean {match[0]!r}? " if match else ""


def _check_value(value: Any, reference: Any, *, source: str, table: str, key: str, free_length: bool) -> None:
    """Refuse a value whose type (or, for a fixed-length array, length) differs from the reference's."""
    where = _where(source, table, key)
    if isinstance(reference, bool) or isinstance(value, bool):
        if not (isinstance(reference, bool) and isinstance(value, bool)):
            raise ConfigError(f"{where} = {value!r} is {_kind(value)}; give {_kind(reference)} like {reference!r}")
        return
    if isinstance(reference, (int, float)):
        if not isinstance(value, (int, float)):
            raise ConfigError(f"{where} = {value!r} is {_kind(value)}; give a number like {reference!r}")
        if isinstance(value, float) and not math.isfinite(value):
            raise ConfigError(f"{where} = {value!r} is not finite; give a finite number like {reference!r}")
        if isinstance(reference, int) and isinstance(value, float) and not value.is_integer():
            raise ConfigError(f"{where} = {value!r} must be a whole number like {reference!r}")
        return
    if isinstance(reference, str):
        if not isinstance(value, str):
            raise ConfigError(f"{where} = {value!r} is {_kind(value)}; give a string like {reference!r}")
        return
    if isinstance(reference, (list, tuple)):
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{where} = {value!r} is {_kind(value)}; give an array like {list(reference)!r}")
        if not free_length and len(value) != len(reference):
            raise ConfigError(f"{where} has {len(value)} entries; it takes {len(reference)} "
                              f"(like {list(reference)!r})")
        if not value:
            raise ConfigError(f"{where} is an empty array; give at least one entry")
        if reference:
            # every entry is held to the first reference entry (arrays of numbers, of pairs, of strings)
            for index, item in enumerate(value):
                _check_value(item, reference[0], source=source, table=table, key=f"{key}[{index}]",
                             free_length=free_length)
        return


def merge_over_reference(user: Mapping[str, Any], reference: Mapping[str, Any], *, source: str,
                         optional: Mapping[str, Any] | None = None,
                         free_length: frozenset[str] | set[str] = frozenset(),
                         _table: str = "") -> tuple[dict, list[str]]:
    """Merge ``user`` over ``reference``; return (merged plain dict, dotted keys taken from the reference).

    Parameters
    ----------
    user, reference : mapping
        Parsed TOML: tables are mappings.
    source : str
        The file's name, for messages.
    optional : mapping, optional
        Keys the file may give although the reference does not hold them (an alternative component's
        keys, such as a bearing's force-deflection table), in the same nesting, each with an example
        value that fixes its type. They are merged only where the file gives them.
    free_length : set of str
        Dotted keys whose arrays may have any length (curve tables); others keep the reference's length.
    """
    optional = optional or {}
    merged: dict[str, Any] = {}
    from_reference: list[str] = []
    valid = list(reference) + [k for k in optional if k not in reference]
    for key, value in user.items():
        if key not in reference and key not in optional:
            what = "table" if isinstance(value, Mapping) else "key"
            inside = f"[{_table}]" if _table else "the top level"
            raise ConfigError(f"{_where(source, _table, key)}: unknown {what} in {inside}; "
                              f"{_nearest(key, valid)}valid: {', '.join(valid)}")
    for key in valid:
        dotted = f"{_table}.{key}" if _table else key
        ref = reference[key] if key in reference else optional[key]
        if key not in user:
            if key in reference:
                merged[key] = thawed(ref)
                from_reference.extend(_leaves(ref, dotted))
            continue
        value = user[key]
        if isinstance(ref, Mapping):
            if not isinstance(value, Mapping):
                raise ConfigError(f"{_where(source, _table, key)} = {value!r} is {_kind(value)}; "
                                  f"{key!r} is a table: write [{dotted}] and its keys")
            sub_optional = optional.get(key, {}) if isinstance(optional.get(key, {}), Mapping) else {}
            sub, taken = merge_over_reference(
                value, ref if key in reference else {}, source=source, optional=sub_optional,
                free_length=free_length, _table=dotted)
            merged[key] = sub
            from_reference.extend(taken)
        else:
            if isinstance(value, Mapping):
                raise ConfigError(f"{_where(source, _table, key)} is a table; it is a value: "
                                  f"write {key} = {thawed(ref)!r} inside [{_table}]")
            _check_value(value, ref, source=source, table=_table, key=key, free_length=dotted in free_length)
            merged[key] = thawed(value)
    return merged, from_reference


def _leaves(value: Any, dotted: str) -> list[str]:
    if isinstance(value, Mapping):
        return [leaf for key, item in value.items() for leaf in _leaves(item, f"{dotted}.{key}")]
    return [dotted]


def read_config_text(path: str | Path) -> tuple[str, dict]:
    """The text of the TOML file at ``path`` and its parsed tables; :class:`ConfigError` naming the file."""
    path = Path(path)
    if not path.exists():
        raise ConfigError(f"{path}: no such configuration file; write one with `twinrig config init`")
    if path.is_dir():
        raise ConfigError(f"{path}: is a folder; give a TOML configuration file")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as error:
        raise ConfigError(f"{path}: not UTF-8 text ({error.reason} at byte {error.start}); "
                          "save the configuration as UTF-8 TOML") from None
    except OSError as error:
        raise ConfigError(f"{path}: cannot be read ({error.strerror})") from None
    try:
        return text, tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ConfigError(f"{path}: not valid TOML ({error}); see `twinrig config init` for the format") from None


def load_config(path: str | Path, reference: Mapping[str, Any], *, optional: Mapping[str, Any] | None = None,
                free_length: frozenset[str] | set[str] = frozenset()) -> MergedConfig:
    """Read the configuration file at ``path`` and merge it over ``reference`` (:func:`merge_over_reference`)."""
    text, user = read_config_text(path)
    merged, from_reference = merge_over_reference(user, reference, source=str(path), optional=optional,
                                                  free_length=free_length)
    return MergedConfig(values=frozen(merged), configuration=Configuration.of_text(str(path), text, from_reference),
                        user=frozen(user))


__all__ = ["ConfigError", "MergedConfig", "load_config", "merge_over_reference", "read_config_text"]
