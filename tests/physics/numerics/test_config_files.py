"""The strict merge of a configuration file over its reference, and the physical-range checks."""
import math

import pytest

from physics.numerics.checks import InputError
from physics.numerics.config_files import ConfigError, load_config
from physics.numerics.ranges import PhysicalRange, check

REFERENCE = {"sfd": {"R": 0.1, "L": 0.02, "flavour": "pi"}, "bearing": {"Z": 22, "pair": [1.0, 2.0]},
             "freewheel": {"torque": [1.0, 2.0, 3.0]}}


def write(tmp_path, text):
    path = tmp_path / "my.toml"
    path.write_text(text, encoding="utf-8")
    return path


def test_a_partial_file_takes_the_reference_for_what_it_leaves_out(tmp_path):
    merged = load_config(write(tmp_path, "[sfd]\nR = 0.0635\n"), REFERENCE, free_length={"freewheel.torque"})
    assert merged.values["sfd"]["R"] == 0.0635
    assert merged.values["sfd"]["L"] == 0.02
    assert set(merged.configuration.from_reference) == {"sfd.L", "sfd.flavour", "bearing.Z", "bearing.pair",
                                                        "freewheel.torque"}
    assert len(merged.configuration.sha256) == 64


@pytest.mark.parametrize("text, words", [
    ("[sfd]\nRR = 0.1\n", ["my.toml", "[sfd] RR", "unknown key", "'R'"]),
    ("[sdf]\nR = 0.1\n", ["my.toml", "sdf", "unknown table", "'sfd'"]),
    ("[sfd]\nR = 'big'\n", ["[sfd] R", "a string", "a number"]),
    ("[bearing]\nZ = 22.5\n", ["[bearing] Z", "whole number"]),
    ("[bearing]\npair = [1.0]\n", ["[bearing] pair", "1 entries", "takes 2"]),
    ("[sfd]\nR = nan\n", ["[sfd] R", "not finite"]),
    ("[sfd]\nR = true\n", ["[sfd] R", "boolean"]),
    ("sfd = 3\n", ["sfd", "a table"]),
    ("[sfd\nR = 1\n", ["my.toml", "not valid TOML"]),
])
def test_malformed_files_are_refused_naming_file_table_and_key(tmp_path, text, words):
    with pytest.raises(ConfigError) as error:
        load_config(write(tmp_path, text), REFERENCE, free_length={"freewheel.torque"})
    message = str(error.value)
    assert "\n" not in message
    for word in words:
        assert word in message


def test_a_curve_table_may_have_any_length_but_not_be_empty(tmp_path):
    merged = load_config(write(tmp_path, "[freewheel]\ntorque = [1.0, 2.0]\n"), REFERENCE,
                         free_length={"freewheel.torque"})
    assert merged.values["freewheel"]["torque"] == (1.0, 2.0)
    with pytest.raises(ConfigError, match="empty"):
        load_config(write(tmp_path, "[freewheel]\ntorque = []\n"), REFERENCE, free_length={"freewheel.torque"})


def test_a_missing_file_and_a_folder_are_refused(tmp_path):
    with pytest.raises(ConfigError, match="no such configuration file"):
        load_config(tmp_path / "ghost.toml", REFERENCE)
    with pytest.raises(ConfigError, match="is a folder"):
        load_config(tmp_path, REFERENCE)


CLEARANCE = PhysicalRange("sfd.c", "radial clearance", "m", 1e-5, 5e-3, low_open=True)


def test_a_length_given_in_millimetres_is_named_as_a_unit_slip():
    with pytest.raises(InputError) as error:
        check(CLEARANCE, 0.25, where="my.toml: ")
    message = str(error.value)
    assert message.startswith("my.toml: sfd.c = 0.25 m")
    assert "250 mm" in message and "0.00025" in message


def test_values_inside_the_range_pass_and_nan_is_refused():
    assert check(CLEARANCE, 0.25e-3) == pytest.approx(0.25e-3, rel=0)
    with pytest.raises(InputError, match="not finite"):
        check(CLEARANCE, math.nan)
    with pytest.raises(InputError, match="not a number"):
        check(CLEARANCE, "abc")
