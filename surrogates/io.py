"""Loading a saved surrogate: the class is found from the saved ``kind`` in the class tree.

:meth:`surrogates.base.Surrogate.save` writes a folder with ``metadata.json`` (format version,
``kind``, hyper-parameters, scalings) and the weights. :func:`load` reads ``kind`` and looks it
up among the subclasses of :class:`~surrogates.base.Surrogate` (no registry: a user's own kind
is found once its class is imported). The package's own kinds are imported one module at a
time until the kind turns up, so loading a GP does not import torch.
"""
from __future__ import annotations

import json
from importlib import import_module
from pathlib import Path

from surrogates.base import FORMAT_VERSION, METADATA, Surrogate, check_integrity
from surrogates.provenance import jsonable

# the package's implementations, cheapest import first (the ensemble imports torch)
IMPLEMENTATIONS = ("surrogates.gp", "surrogates.cage_gp", "surrogates.multifidelity", "surrogates.ensemble")


def surrogate_class(kind: str) -> type[Surrogate]:
    """The :class:`Surrogate` subclass that declares ``kind`` (importing the package's kinds as needed)."""
    kinds = Surrogate.kinds()
    for module in IMPLEMENTATIONS:
        if kind in kinds:
            break
        import_module(module)
        kinds = Surrogate.kinds()
    if kind not in kinds:
        raise ValueError(f"unknown surrogate kind {kind!r}; known: {sorted(kinds)}")
    return kinds[kind]


def load(path: str | Path, space=None) -> Surrogate:
    """Load a saved surrogate (GP, ensemble or any other kind, from its ``kind``) without retraining.

    Parameters
    ----------
    path : folder written by ``save``
    space : ParameterSpace, optional
        If given, the surrogate must have been trained on exactly this space.
    """
    folder = Path(path)
    meta_file = folder / METADATA
    if not folder.is_dir():
        raise FileNotFoundError(f"{folder} is not a saved surrogate (no such folder)")
    if not meta_file.is_file():
        raise FileNotFoundError(f"{folder} is not a saved surrogate (no {METADATA})")
    try:
        meta = json.loads(meta_file.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ValueError(f"{meta_file}: not valid JSON ({error})") from None
    if not isinstance(meta, dict):
        raise ValueError(f"{meta_file}: expected a JSON object, got {type(meta).__name__}")
    if meta.get("format_version") != FORMAT_VERSION:
        raise ValueError(
            f"{folder} has surrogate format version {meta.get('format_version')!r}; this twinrig reads "
            f"version {FORMAT_VERSION}: retrain it with this version"
        )
    check_integrity(meta, folder)  # before any weight file is unpickled
    try:
        cls = surrogate_class(meta.get("kind"))
    except ValueError as error:
        raise ValueError(f"{folder}: {error}") from None
    if space is not None:
        _require_space(folder, meta["space"], jsonable(space.to_dict()))
    try:
        return cls.from_saved(meta, folder)
    except (KeyError, TypeError, ValueError, EOFError, OSError) as error:
        raise ValueError(f"{folder}: cannot rebuild the {meta.get('kind')!r} surrogate ({type(error).__name__}: "
                         f"{error})") from None


def _require_space(folder: Path, trained: dict | None, wanted: dict) -> None:
    """Raise unless the surrogate in ``folder`` was trained on the space ``wanted`` (plain data)."""
    if trained == wanted:
        return
    if trained is None:
        detail = "it was trained without a parameter space"
    else:
        have, want = trained["parameters"], wanted["parameters"]
        differ = sorted(n for n in set(have) | set(want) if have.get(n) != want.get(n))
        detail = (f"the parameters {differ} differ (trained: {[have.get(n) for n in differ]}, "
                  f"given: {[want.get(n) for n in differ]})")
    raise ValueError(f"surrogate {folder} was trained on another parameter space: {detail}")
