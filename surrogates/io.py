"""Loading a saved surrogate: the class is found from the saved ``kind`` in the class tree.

:meth:`surrogates.base.Surrogate.save` writes a folder with ``metadata.json`` (format version,
``kind``, hyper-parameters, scalings) and the weights. :func:`load` reads ``kind`` and looks it
up among the subclasses of :class:`~surrogates.base.Surrogate` (no registry: a user's own kind
is found once its class is imported). The package's own kinds are imported one module at a
time until the kind turns up, so loading a GP does not import the ensemble's module (both
import torch: the GP's linear algebra is batched torch).
"""
from __future__ import annotations

import json
from importlib import import_module
from pathlib import Path

from physics.numerics.checks import InputError, PathError
from physics.numerics.files import user_path
from surrogates.base import FORMAT_VERSION, METADATA, Surrogate, check_integrity, require_saved
from surrogates.provenance import jsonable

# the package's implementations, in the order they are tried (each imports torch)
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
        raise InputError(f"unknown surrogate kind {kind!r}; known: {sorted(kinds)}")
    return kinds[kind]


def load(path: str | Path, space=None) -> Surrogate:
    """Load a saved surrogate (GP, ensemble or any other kind, from its ``kind``) without retraining.

    A folder that is not a saved surrogate, metadata that is not valid, an unknown kind, another format
    version or an older layout raise :class:`~physics.numerics.checks.InputError` naming the folder (the
    cause chained); an unreadable file a :class:`~physics.numerics.checks.PathError`.

    Parameters
    ----------
    path : folder written by ``save``
    space : ParameterSpace, optional
        If given, the surrogate must have been trained on exactly this space.
    """
    folder = Path(path)
    meta_file = folder / METADATA
    if not folder.is_dir():
        raise PathError(folder, "not a saved surrogate (no such folder)")
    if not meta_file.is_file():
        raise PathError(folder, f"not a saved surrogate (no {METADATA})")
    try:
        with user_path(meta_file):
            text = meta_file.read_bytes()
        meta = json.loads(text.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as error:
        raise InputError(f"{meta_file}: not valid JSON ({error})") from error
    if not isinstance(meta, dict):
        raise InputError(f"{meta_file}: expected a JSON object, got {type(meta).__name__}")
    if meta.get("format_version") != FORMAT_VERSION:
        raise InputError(
            f"{folder} has surrogate format version {meta.get('format_version')!r}; this twinrig reads "
            f"version {FORMAT_VERSION}: retrain it with this version"
        )
    with user_path(folder, "cannot read the saved surrogate"):
        check_integrity(meta, folder)  # before any weight file is unpickled
    try:
        cls = surrogate_class(meta.get("kind"))
    except InputError as error:
        raise InputError(f"{folder}: {error}") from error
    require_saved(meta, folder, ("space",))
    if space is not None:
        _require_space(folder, meta["space"], jsonable(space.to_dict()))
    # the files are those save() wrote (the integrity hash holds): what fails past here is a bug, and it shows
    with user_path(folder, "cannot read the saved surrogate"):
        return cls.from_saved(meta, folder)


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
    raise InputError(f"surrogate {folder} was trained on another parameter space: {detail}")
