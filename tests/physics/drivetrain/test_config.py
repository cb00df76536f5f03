"""Drivetrain configurations: partial files merged over the reference, one table of physical ranges for the
loader and the constructor, the model as a cache key, and the commented template."""
from functools import lru_cache

import numpy as np
import pytest

from physics.drivetrain import DrivetrainModel
from physics.drivetrain.ranges import KEYS, REFERENCE, drivetrain_template, leaves, range_of
from physics.numerics.checks import InputError

REFERENCE_MODEL = DrivetrainModel.reference()


def write(tmp_path, text, name="my.toml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_partial_file_takes_the_rest_from_the_reference(tmp_path):
    path = write(tmp_path, "[chainring]\nradius = 0.0889\n")
    model = DrivetrainModel.from_toml(path)
    assert model.config["chainring"]["radius"] == 0.0889
    assert model.config["gears"] == REFERENCE_MODEL.config["gears"]
    assert "chainring.radius" not in model.configuration.from_reference
    assert "gears.z" in model.configuration.from_reference
    assert model.configuration.source == str(path) and model.configuration.text.startswith("[chainring]")
    # a larger chainring lowers the chain tension at a torque: the first mode moves (a few Hz at 20 N m)
    f_user = model.modal(20.0).frequency_Hz[0]
    f_ref = REFERENCE_MODEL.modal(20.0).frequency_Hz[0]
    assert abs(f_user - f_ref) > 0.1


def test_an_empty_file_is_the_reference(tmp_path):
    model = DrivetrainModel.from_toml(write(tmp_path, "# nothing changed\n"))
    assert model == REFERENCE_MODEL and hash(model) == hash(REFERENCE_MODEL)
    assert len(model.configuration.from_reference) == len(leaves(REFERENCE))
    # same values, same modes: bit for bit (the same arithmetic on the same numbers)
    np.testing.assert_array_equal(model.modal(2.0).frequency_Hz, REFERENCE_MODEL.modal(2.0).frequency_Hz)


def test_the_reference_records_where_it_came_from():
    conf = REFERENCE_MODEL.configuration
    assert conf.is_reference and len(conf.sha256) == 64 and "[chainring]" in conf.text


def test_the_model_is_a_cache_key_by_content(tmp_path):
    softer = DrivetrainModel.from_toml(write(tmp_path, "[housing]\nk_rotation = [1.5e5, 1.5e5, 1.5e5]\n"))
    same = DrivetrainModel.from_toml(write(tmp_path, "[housing] # same values, other text\n"
                                           "k_rotation = [150000.0, 150000.0, 150000.0]\n", "other.toml"))
    assert softer == same and hash(softer) == hash(same)
    assert softer.configuration.sha256 != same.configuration.sha256  # the texts differ, the machines do not
    assert softer != REFERENCE_MODEL and softer.config_sha256 != REFERENCE_MODEL.config_sha256
    assert REFERENCE_MODEL.with_(bearing_scale=1.1) != REFERENCE_MODEL
    calls = []

    @lru_cache(maxsize=4)
    def first_mode(model):
        calls.append(model)
        return float(model.modal(2.0).frequency_Hz[0])

    first_mode(softer), first_mode(same), first_mode(REFERENCE_MODEL)
    assert len(calls) == 2
    assert len({softer, same, REFERENCE_MODEL}) == 2


def test_a_model_pickles_by_its_values(tmp_path):
    import pickle

    model = DrivetrainModel.from_toml(write(tmp_path, "[chainring]\nradius = 0.0889\n")).with_(mesh_scale=1.1)
    model.layout  # the cached matrices are not pickled; the copy rebuilds them
    copy = pickle.loads(pickle.dumps(model))
    assert copy == model and hash(copy) == hash(model) and copy.configuration == model.configuration
    np.testing.assert_array_equal(copy.modal(20.0).frequency_Hz, model.modal(20.0).frequency_Hz)


def test_python_construction_is_held_to_the_same_table():
    plain = {table: dict(body) for table, body in REFERENCE.items()}
    plain["chainring"] = dict(REFERENCE["chainring"], radius=-0.0769)
    with pytest.raises(InputError, match=r"chainring.radius = -0.0769 m .* outside \[0.02, 0.25\] m"):
        DrivetrainModel(config=plain)
    with pytest.raises(InputError, match="gears.z.* missing.*from_toml"):
        DrivetrainModel(config={k: v for k, v in REFERENCE.items() if k != "gears"})
    with pytest.raises(InputError, match="did you mean 'radius'"):
        DrivetrainModel(config={**REFERENCE, "chainring": {**REFERENCE["chainring"], "radus": 0.07}})
    # a plain dict of the reference's values is the reference model, and read only afterwards
    model = DrivetrainModel(config={table: dict(body) for table, body in REFERENCE.items()})
    assert model == REFERENCE_MODEL and model.configuration is None
    with pytest.raises(TypeError):
        model.config["chainring"]["radius"] = 0.1


def test_tolerances_come_from_the_file_and_default_to_the_reference(tmp_path):
    from physics.drivetrain.loads import SCALES

    assert tuple(REFERENCE_MODEL.tolerances) == SCALES and set(REFERENCE_MODEL.tolerances.values()) == {0.05}
    model = DrivetrainModel.from_toml(write(tmp_path, "[tolerances]\nchain_scale = 0.2\n"))
    assert model.tolerances["chain_scale"] == 0.2 and model.tolerances["mesh_scale"] == 0.05


def test_a_new_config_drops_the_file_provenance(tmp_path):
    model = DrivetrainModel.from_toml(write(tmp_path, "[chainring]\nradius = 0.0889\n"))
    assert model.with_(mesh_scale=1.2).configuration is model.configuration
    assert model.with_(config=REFERENCE).configuration is None


# one line naming the file, the key and the fix, for each way a file can be wrong
MALFORMED = {
    "misspelt key": ("[chainring]\nradus = 0.0889\n", r"\[chainring\] radus.*did you mean 'radius'"),
    "unknown table": ("[chainrng]\nradius = 0.0889\n", r"chainrng: unknown table.*did you mean 'chainring'"),
    "unknown shaft": ("[shafts.input]\nd = 0.012\n", r"\[shafts\] input: unknown table.*valid: rotor"),
    "wrong type": ("[material]\nE = \"steel\"\n", r"\[material\] E = 'steel' is a string; give a number"),
    "wrong length": ("[gears]\nz = [12, 60, 14]\n", r"\[gears\] z has 3 entries; it takes 4"),
    "length in mm": ("[chainring]\nradius = 76.9\n", r"chainring.radius = 76.9 m .*unit slip.* is 0.0769"),
    "module in mm": ("[gears]\nmodule = [0.6, 0.6, 1.0, 1.0]\n", r"gears.module\[0\] = 0.6 m .*in m is 0.0006"),
    "diameter in mm": ("[shafts.rotor]\nd = 12.0\n", r"shafts.rotor.d = 12 m .*12 mm in m is 0.012"),
    "ball in mm": ("[bearings.output]\nD_w = 3.969\n", r"bearings.output.D_w = 3.969 m .*in m is 0.003969"),
    "mass in g": ("[chainring]\nmass = 250.0\n", r"chainring.mass = 250 kg .*250 g in kg is 0.25"),
    "negative radius": ("[chainring]\nradius = -0.0769\n", r"chainring.radius = -0.0769 m .*outside \[0.02"),
    "negative stiffness": ("[housing]\nk_translation = [2.0e8, -2.0e8, 2.0e8]\n",
                           r"housing.k_translation\[1\] = -2e\+08 N/m .*outside"),
    "NaN": ("[damping]\nshaft = nan\n", r"\[damping\] shaft = nan is not finite"),
    "curve not monotone": ("[chain]\ntension = [5.0, 20.0, 10.0]\nstiffness = [2.6e5, 4.3e5, 6.6e5]\n",
                           r"chain.tension = .* is not increasing \(20 then 10\); list"),
    "curve falls": ("[freewheel]\ntorque = [0.5, 50.0, 150.0]\nstiffness = [1150.0, 30000.0, 20000.0]\n",
                    r"freewheel.stiffness falls from 30000 to 20000"),
    "curve lengths differ": ("[freewheel]\ntorque = [0.5, 2.0, 150.0]\n",
                             r"freewheel.torque has 3 points and freewheel.stiffness 9"),
    "bore above shaft": ("[shafts.output]\nd_inner = 0.04\n", r"shafts.output.d_inner = 0.04 m is not below"),
    "nodes out of order": ("[shafts.rotor]\nx = [0.0, 0.075, 0.045, 0.088]\n", r"shafts.rotor.x = .*increasing"),
    "same bearing node": ("[shafts.rotor]\nbearings = [2, 2]\n", r"shafts.rotor.bearings = \[2, 2\]: give the two"),
    "balls do not fit": ("[bearings.rotor]\nZ = 20\n", r"bearings.rotor: Z = 20 balls .* do not fit"),
    "load beyond curves": ("[load]\ntorque_range = [2.0, 200.0]\n", r"load.torque_range = \[2, 200\] N m reaches"),
    "not TOML": ("[chainring\nradius = 0.07\n", r"not valid TOML"),
    "negative tolerance": ("[tolerances]\nchain_scale = -0.1\n",
                           r"tolerances.chain_scale = -0.1 - .*outside \[1e-06, 1\]"),
    "whole number": ("[bearings.rotor]\nZ = 8.5\n", r"\[bearings.rotor\] Z = 8.5 must be a whole number"),
}


@pytest.mark.parametrize("case", list(MALFORMED))
def test_malformed_file_is_refused_in_one_line(case, tmp_path):
    text, pattern = MALFORMED[case]
    path = write(tmp_path, text)
    with pytest.raises(ValueError) as error:
        DrivetrainModel.from_toml(path)
    message = str(error.value)
    assert "\n" not in message and message.startswith(f"{path}: "), message
    assert __import__("re").search(pattern, message), message


def test_a_missing_file_is_named(tmp_path):
    with pytest.raises(ValueError, match=r"no such configuration file"):
        DrivetrainModel.from_toml(tmp_path / "nope.toml")


def test_every_numeric_key_has_a_range_that_holds_the_reference():
    for dotted, value in leaves(REFERENCE):
        rng = range_of(dotted)
        if isinstance(value, bool):
            continue
        assert rng is not None, dotted
        assert rng.contains(value).all(), (dotted, value, rng.describe())
    assert len({key.range.name for key in KEYS}) == len(KEYS)


def test_template_reads_back_as_the_reference(tmp_path):
    text = drivetrain_template()
    model = DrivetrainModel.from_toml(write(tmp_path, text, "template.toml"))
    assert model == REFERENCE_MODEL and model.configuration.from_reference == ()
    # every key carries its unit, range and source on the line above it
    lines = text.splitlines()
    for j, line in enumerate(lines):
        if " = " in line and not line.startswith(("#", "[")):
            assert lines[j - 1].startswith("# ") and "valid" in lines[j - 1], line
    assert "# chainring pitch radius [m], valid [0.02, 0.25]; 38 teeth" in text
