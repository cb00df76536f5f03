"""The Bearing protocol every bearing kind satisfies, and the table of kinds a configuration file picks from."""
from dataclasses import dataclass

import numpy as np
import pytest

from physics.support import config
from physics.support.bearing import FourPointContactBearing
from physics.support.bearing_kinds import (
    Bearing,
    ElasticBearing,
    NoBearing,
    RadialBallBearing,
    TableBearing,
    bearing_gap,
    is_rigid,
)
from physics.support.model import SupportModel
from physics.support.reference import BEARING

TABLE = TableBearing(deflection_m=(1e-6, 5e-6, 2e-5), force_N=(100.0, 1500.0, 9000.0))


@pytest.mark.parametrize("bearing, gap, rigid", [
    (FourPointContactBearing(), BEARING["gap"], False), (RadialBallBearing(), BEARING["gap"], False),
    (TABLE, None, False), (NoBearing(), None, True)])
def test_every_kind_is_a_bearing_with_its_gap_and_rigidity(bearing, gap, rigid):
    assert isinstance(bearing, Bearing)
    assert isinstance(bearing, ElasticBearing) is not rigid  # no bearing has no force in the plane
    assert bearing_gap(bearing) == gap and is_rigid(bearing) is rigid
    delta, k = bearing.deflection(np.array([1000.0]))
    force, _ = bearing.orbit_force(delta)
    # the protocol's two directions invert each other (rigid: deflection 0, force 0, stiffness infinite)
    assert np.allclose(force, 0.0 if rigid else 1000.0, rtol=1e-6), force  # rtol: the tables' inversion
    assert np.isinf(k).all() if rigid else (k > 0).all()


def test_the_table_names_every_type_and_its_class():
    assert set(config.BEARING_KINDS) == {"four-point", "radial", "table", "none"}
    assert {n: k.bearing for n, k in config.BEARING_KINDS.items()} == {
        "four-point": FourPointContactBearing, "radial": RadialBallBearing, "table": TableBearing, "none": NoBearing}
    assert [n for n, k in config.BEARING_KINDS.items() if k.has_gap] == ["four-point", "radial"]
    assert config.BEARING_KEYS["none"] == () and "alpha0_deg" not in config.BEARING_KEYS["radial"]


@dataclass(frozen=True)
class EightBalls(RadialBallBearing):
    """A kind of a test: a radial bearing with eight balls unless told otherwise."""

    Z: int = 8


def test_a_new_kind_is_one_class_and_one_table_entry(monkeypatch):
    keys = config.BEARING_KINDS["radial"].keys
    monkeypatch.setitem(config.BEARING_KINDS, "eight-balls", config.BearingKind(EightBalls, keys))
    merged = config.read_support_text('[bearing]\ntype = "eight-balls"\nZ = 8.0\n', "machine.toml")
    model = config.support_from_config(merged, SupportModel)
    assert type(model.bearing) is EightBalls and model.bearing.Z == 8 and isinstance(model.bearing.Z, int)
    same = RadialBallBearing(Z=8)
    force = np.array([500.0, 3000.0])
    np.testing.assert_array_equal(model.bearing.deflection(force)[0], same.deflection(force)[0])  # the same code
    with pytest.raises(ValueError, match="does not apply to type = 'eight-balls'"):
        config.support_from_config(config.read_support_text(
            '[bearing]\ntype = "eight-balls"\nalpha0_deg = 0.0\n', "machine.toml"), SupportModel)
