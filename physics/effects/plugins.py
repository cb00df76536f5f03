"""A user's effects, loaded from a Python file, an importable module or the installed packages' entry points.

What a file or module offers (docs/user-effects.md, :func:`effects_of`): its ``EFFECTS`` sequence if
it has one, else every effect instance at its top level and every effect class defined in it. The
installed packages offer theirs through the entry-point group :data:`ENTRY_POINT_GROUP`.
:func:`user_effects` gathers both for one kind of model; the command line and a Python user call
the same function, so a Python user need not import the command line::

    from physics.effects import catalogue
    from physics.effects.plugins import user_effects
    from uq.diagnosis.targets import as_target

    target = as_target("support")
    pool = catalogue("support") + user_effects(["my_effects.py"], accepts=target.accepts, kind=target.kind)

A broken source is an :class:`~physics.numerics.checks.InputError` that names the source and, for a
file, the line that failed. Nothing is registered globally: the effects are returned.
"""
from __future__ import annotations

import importlib
import importlib.metadata
import importlib.util
import sys
import traceback
from collections.abc import Callable, Iterable
from pathlib import Path
from types import ModuleType

from physics.effects.base import BaseEffect, Effect
from physics.effects.drivetrain import DrivetrainEffect
from physics.numerics.checks import InputError

ENTRY_POINT_GROUP = "twinrig.effects"
"""The entry-point group through which installed packages offer effects."""


def user_effects(sources: Iterable[str] = (), accepts: Callable[[object], bool] | None = None,
                 kind: str = "", entry_points: bool = True) -> tuple:
    """The effects of the entry-point group (``entry_points``) and of each source, those that ``accepts`` takes.

    ``sources``: Python files (``*.py``) or dotted names of importable modules; ``accepts``: whether an
    effect fits the model (e.g. a diagnosis target's ``accepts``; None: every effect); ``kind``: the
    model's name for the messages. A source that offers no accepted effect is refused; an entry point's
    effects that do not fit are left out (a package may offer effects for several kinds of model).
    """
    def fits(effect) -> bool:
        return accepts is None or accepts(effect)

    found = []
    if entry_points:
        found += [e for e in entry_point_effects() if fits(e)]
    for source in sources:
        effects = [e for e in effects_of(load_source(source), f"effects {source}") if fits(e)]
        if not effects:
            model = f"the {kind} model" if kind else "this model"
            raise InputError(f"effects {source}: no effect for {model} in it (docs/user-effects.md)")
        found += effects
    return tuple(found)


def entry_point_effects() -> list:
    """Every effect the installed packages offer through :data:`ENTRY_POINT_GROUP`, in their order."""
    found = []
    for ep in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP):
        try:
            obj = ep.load()
        except Exception as error:  # a broken plug-in is the user's to fix: name it
            raise InputError(f"entry point {ep.name!r} of {ENTRY_POINT_GROUP!r} ({ep.value}) fails to load: "
                             f"{error}") from None
        found += effects_of(obj, f"entry point {ep.name!r}")
    return found


def load_source(source: str) -> ModuleType:
    """A module from a Python file (``*.py`` or an existing path) or an importable dotted name."""
    path = Path(source)
    if source.endswith(".py") or path.exists():
        return _load_file(source, path)
    try:
        return importlib.import_module(source)
    except ModuleNotFoundError as error:
        if error.name and source.startswith(error.name):
            raise InputError(f"effects {source}: neither a Python file nor an importable module ({error})") from None
        raise InputError(f"effects {source}: importing it fails: {error}") from None
    except Exception as error:  # noqa: BLE001 - the user's module
        raise InputError(f"effects {source}: importing it fails: {_failure(error, None)}") from None


def _load_file(source: str, path: Path) -> ModuleType:
    if path.is_dir():
        raise InputError(f"effects {source}: is a folder; give a Python file (*.py) or an importable module")
    if not path.is_file():
        raise InputError(f"effects {source}: no such file")
    name = f"twinrig_user_effects.{path.stem}"
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise InputError(f"effects {source}: not a Python file (give a *.py file)")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # dataclasses resolve their module while the file runs
    try:
        spec.loader.exec_module(module)
    except BaseException as error:  # noqa: BLE001 - the user's file: any failure is named with its place
        sys.modules.pop(name, None)
        if isinstance(error, KeyboardInterrupt):
            raise
        raise InputError(f"effects {source}: {_failure(error, path)}") from None
    return module


def _failure(error: BaseException, path: Path | None) -> str:
    """What went wrong in a user's effects file, with the file and line."""
    if isinstance(error, SyntaxError):
        return f"{error.filename or path}, line {error.lineno}: {type(error).__name__}: {error.msg}"
    frames = traceback.extract_tb(error.__traceback__)
    mine = [f for f in frames if path is None or Path(f.filename).resolve() == path.resolve()] or frames
    where = f"{mine[-1].filename}, line {mine[-1].lineno}: " if mine else ""
    return f"{where}{type(error).__name__}: {error}"


def effects_of(obj: object, origin: str) -> list:
    """The effects an object offers (docs/user-effects.md); ``origin`` names it in the messages.

    A module: its ``EFFECTS`` sequence if it has one, else every effect instance at its top level
    and every effect class defined in it (instantiated without arguments); a sequence: its
    items; a class: an instance; an instance: itself.
    """
    if isinstance(obj, ModuleType):
        if hasattr(obj, "EFFECTS"):
            items = list(obj.EFFECTS)
        else:
            items = [v for v in vars(obj).values() if is_effect(v) or (
                isinstance(v, type) and issubclass(v, (BaseEffect, DrivetrainEffect)) and v.__module__ == obj.__name__)]
    elif isinstance(obj, (list, tuple)):
        items = list(obj)
    else:
        items = [obj]
    out: list = []
    for item in items:
        try:
            effect = item() if isinstance(item, type) else item
        except Exception as error:  # noqa: BLE001 - the user's class
            raise InputError(f"{origin}: making {item.__name__}() fails: {_failure(error, None)}") from None
        if not is_effect(effect):
            raise InputError(f"{origin}: {item!r} is not an effect (a BaseEffect or DrivetrainEffect, or an object "
                             "with a name, parameters and the hooks of physics.effects.Effect)")
        if not any(e == effect for e in out):
            out.append(effect)
    return out


def is_effect(obj: object) -> bool:
    """True for an effect instance: a support effect (the :class:`Effect` protocol) or a drivetrain effect."""
    return isinstance(obj, (Effect, DrivetrainEffect)) and not isinstance(obj, type)


__all__ = ["ENTRY_POINT_GROUP", "effects_of", "entry_point_effects", "is_effect", "load_source", "user_effects"]
