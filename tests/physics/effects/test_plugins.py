"""User effects loaded by the library (physics.effects.plugins), without the command line."""
import importlib.metadata

import pytest

from physics.effects import DRIVETRAIN_EFFECTS, DrivetrainEffect, catalogue, plugins
from physics.numerics.checks import InputError
from tests.paths import REPOSITORY

EXAMPLE = REPOSITORY / "docs" / "examples" / "my_effects.py"


def support_only(effect) -> bool:
    return not isinstance(effect, DrivetrainEffect)


def test_a_file_gives_its_effects_filtered_by_the_model(monkeypatch):
    monkeypatch.setattr(importlib.metadata, "entry_points", lambda group: [])
    assert [e.name for e in plugins.user_effects([str(EXAMPLE)], accepts=support_only)] == ["warm_housing"]
    with pytest.raises(InputError, match=r"effects .*my_effects.py: no effect for the drivetrain model in it"):
        plugins.user_effects([str(EXAMPLE)], accepts=lambda e: isinstance(e, DrivetrainEffect), kind="drivetrain")


def test_a_sequence_a_class_and_an_instance_offer_themselves():
    effect = catalogue("support")[0]
    assert plugins.effects_of(effect, "x") == [effect]
    assert plugins.effects_of([effect, effect], "x") == [effect]  # a repeat is one effect
    assert plugins.effects_of(type(DRIVETRAIN_EFFECTS[0]), "x") == [type(DRIVETRAIN_EFFECTS[0])()]
    with pytest.raises(InputError, match="x: 3 is not an effect"):
        plugins.effects_of([3], "x")


def test_entry_points_are_loaded_and_a_broken_one_is_named(monkeypatch):
    good = importlib.metadata.EntryPoint(name="fx", value="physics.effects.support:SUPPORT_EFFECTS",
                                         group=plugins.ENTRY_POINT_GROUP)
    monkeypatch.setattr(importlib.metadata, "entry_points", lambda group: [good])
    assert [e.name for e in plugins.entry_point_effects()] == [e.name for e in catalogue("support")]
    assert plugins.user_effects(accepts=lambda e: isinstance(e, DrivetrainEffect)) == ()  # none fit: left out
    assert plugins.user_effects(entry_points=False) == ()
    bad = importlib.metadata.EntryPoint(name="bad", value="no_such_package_x:E", group=plugins.ENTRY_POINT_GROUP)
    monkeypatch.setattr(importlib.metadata, "entry_points", lambda group: [bad])
    with pytest.raises(InputError, match=r"entry point 'bad' of 'twinrig.effects'"):
        plugins.user_effects()


def test_bad_sources_are_clean_errors(tmp_path):
    (tmp_path / "broken.py").write_text("x = 1\nraise RuntimeError('my bug')\n")
    for source, needle in ((str(tmp_path / "missing.py"), "no such file"), (str(tmp_path), "is a folder"),
                           ("no_such_module_x", "neither a Python file nor an importable module"),
                           (str(tmp_path / "broken.py"), "broken.py, line 2: RuntimeError: my bug")):
        with pytest.raises(InputError, match=needle):
            plugins.load_source(source)
