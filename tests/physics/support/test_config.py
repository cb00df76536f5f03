"""The support's configuration file: partial files over the reference, strict refusals with the fix, and
the constructors held to the same table of physical ranges."""
import warnings

import numpy as np
import pandas as pd
import pytest

from physics.numerics.checks import InputError
from physics.numerics.config_files import ConfigError
from physics.rig.model import Rig
from physics.support.bearing import FourPointContactBearing
from physics.support.bearing_kinds import NoBearing, RadialBallBearing, TableBearing
from physics.support.cage import SquirrelCage
from physics.support.model import SupportModel
from physics.support.sfd import SqueezeFilmDamper
from tests.helpers import MALFORMED_SUPPORT

POINTS = pd.DataFrame({"temperature_C": [30.0, 80.0], "force_N": [1200.0, 2500.0], "frequency_Hz": [40.0, 120.0]})


def write(tmp_path, text, name="my.toml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_an_empty_file_is_the_reference_and_says_every_key_came_from_it(tmp_path):
    model = SupportModel.from_toml(write(tmp_path, ""))
    assert model == SupportModel.reference()
    pd.testing.assert_frame_equal(model.evaluate(POINTS), SupportModel.reference().evaluate(POINTS))  # exactly
    taken = set(model.configuration.from_reference)
    assert {"sfd.c", "bearing.gap", "cage.K_sc", "rig.mass_kg", "tolerances.mass_kg"} <= taken
    assert len(model.configuration.sha256) == 64


def test_a_partial_file_changes_only_its_keys(tmp_path):
    path = write(tmp_path, "[cage]\nK_sc = 2.5e7\n[tolerances]\nmass_kg = 1.5\n[rig]\njournal_mass_kg = 3.0\n")
    model = SupportModel.from_toml(path)
    assert model == SupportModel.reference().with_(cage=SquirrelCage(K_sc=2.5e7), tolerances=model.tolerances)
    assert model.tolerances.mass_kg == 1.5
    assert "cage.K_sc" not in model.configuration.from_reference and "sfd.c" in model.configuration.from_reference
    assert model.configuration.source == str(path)
    rig = Rig.from_toml(path)
    assert rig.support == model and rig.journal_mass == 3.0
    # the sampled cage range follows the configuration's own stiffness (relative factors 0.8 .. 1.2)
    space = model.default_space()
    cage = next(p for p in space.parameters if p.name == "cage_stiffness_N_per_m")
    assert (cage.low, cage.high) == pytest.approx((0.8 * 2.5e7, 1.2 * 2.5e7), rel=1e-12)


def test_each_bearing_type_is_built_and_a_gapless_one_has_no_gap(tmp_path):
    radial = SupportModel.from_toml(write(tmp_path, '[bearing]\ntype = "radial"\nZ = 12\ngap = 4e-6\n'))
    assert isinstance(radial.bearing, RadialBallBearing) and radial.bearing.gap == 4e-6
    assert "bearing.alpha0_deg" not in radial.configuration.from_reference
    table = SupportModel.from_toml(write(tmp_path, '[bearing]\ntype = "table"\ndeflection_m = [1e-5, 2e-5, 4e-5]\n'
                                                   'force_N = [500.0, 1500.0, 4000.0]\n'))
    assert isinstance(table.bearing, TableBearing) and getattr(table.bearing, "gap", None) is None
    none = SupportModel.from_toml(write(tmp_path, '[bearing]\ntype = "none"\n'))
    assert isinstance(none.bearing, NoBearing) and getattr(none.bearing, "gap", None) is None
    assert "bearing_gap_m" not in [p.name for p in none.default_space().parameters]
    assert not any(k.startswith("bearing.") and k != "bearing.hertz" and k != "bearing.type"
                   for k in none.configuration.from_reference if k not in ("bearing.hertz",))


def test_a_viscosity_table_of_any_length_and_a_light_oil_with_a_warning(tmp_path):
    with pytest.warns(UserWarning, match="ASTM D341"):
        model = SupportModel.from_toml(write(tmp_path, "[lubricant]\nviscosity_points = [[40.0, 2.2], [100.0, 1.0]]\n"))
    assert model.lubricant.kinematic_viscosity(40.0) * 1e6 == pytest.approx(2.2, rel=1e-12)  # two points: exact
    text = "[lubricant]\nviscosity_points = [[20.0, 90.0], [40.0, 32.0], [70.0, 12.0], [100.0, 5.4]]\n"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        oil = SupportModel.from_toml(write(tmp_path, text)).lubricant
    # a least-squares Walther line through four VG32-like points: each within 10 % (refused beyond)
    assert oil.kinematic_viscosity(np.array([20.0, 40.0, 70.0, 100.0])) * 1e6 == pytest.approx([90, 32, 12, 5.4],
                                                                                                rel=0.1)




@pytest.mark.parametrize("text, words", MALFORMED_SUPPORT)
def test_a_malformed_configuration_is_refused_in_one_line_naming_file_key_and_fix(tmp_path, text, words):
    with pytest.raises(ValueError) as error:
        SupportModel.from_toml(write(tmp_path, text))
    assert isinstance(error.value, ConfigError)
    message = str(error.value)
    assert "\n" not in message and message.startswith(str(tmp_path / "my.toml"))
    for word in words:
        assert word in message, message


def test_a_missing_file_and_a_folder_are_refused(tmp_path):
    with pytest.raises(ConfigError, match="no such configuration file"):
        SupportModel.from_toml(tmp_path / "ghost.toml")
    with pytest.raises(ConfigError, match="is a folder"):
        Rig.from_toml(tmp_path)


@pytest.mark.parametrize("build, words", [
    (lambda: SqueezeFilmDamper(c=0.25), ["sfd.c = 0.25 m", "250 mm", "0.00025"]),
    (lambda: SqueezeFilmDamper(L=25.4), ["sfd.L = 25.4 m", "0.0254"]),
    (lambda: SqueezeFilmDamper(R=np.nan), ["sfd.R", "not finite"]),
    (lambda: SupportModel(sfd=SqueezeFilmDamper(R=0.2018)), ["sfd.R", "diameter", "0.1009"]),
    (lambda: FourPointContactBearing(D_w=19.05), ["bearing.D_w", "0.01905"]),
    (lambda: RadialBallBearing(alpha0_deg=10.0), ["contact angle 0"]),
    (lambda: TableBearing(deflection_m=(2e-5, 1e-5), force_N=(100.0, 200.0)), ["not strictly increasing"]),
    (lambda: SquirrelCage(K_sc=0.0), ["cage.K_sc"]),
    (lambda: SupportModel(mass=45000.0), ["rig.mass_kg", "45"]),
])
def test_the_constructors_hold_python_users_to_the_same_ranges(build, words):
    with pytest.raises(InputError) as error:
        build()
    for word in words:
        assert word in str(error.value)
