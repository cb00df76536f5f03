"""Helpers and cases the tests share: one module, so that no test module imports from another.

- the command line's outcome checks: :func:`tree` (what a failed command must leave alone),
  :func:`fails_cleanly` and :func:`run_clean_failure` (exit code 2, one error line, no traceback);
- the command line's inputs: :data:`CSV_COMMANDS` (a valid file per command that reads one) and
  :data:`WRITERS` (every command's output and its kind);
- the configuration files' refusals, checked by the library and by the command line alike:
  :data:`MALFORMED_SUPPORT`, :data:`MALFORMED_DRIVETRAIN`;
- a user's effect whose one hook returns what a function makes of its input (:func:`effect_returning`), and the
  support evaluated with it at :data:`POINTS` (:func:`evaluate`);
- the command lines of the fuzzers: :func:`simulate` (a short rig run), :func:`filled_args` (a command's
  placeholders filled with the shared assets).
"""
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from physics.effects import BaseEffect, EffectValues, Parameter
from physics.support.model import SupportModel


# -- the command line's outcome ---------------------------------------------------------------------------------
def tree(folder: Path) -> dict:
    """Every path under ``folder`` with its size and content hash: what a failed command must leave alone."""
    return {str(p.relative_to(folder)): (p.stat().st_size, hash(p.read_bytes()) if p.is_file() else None)
            for p in sorted(folder.rglob("*"))}


def fails_cleanly(capsys, argv, *names) -> str:
    """Run ``twinrig argv``; assert exit code 2, one error line naming ``names``, no traceback."""
    from studies.cli.main import main

    assert main([str(a) for a in argv]) == 2
    err = capsys.readouterr().err
    lines = err.strip().split("\n")
    assert "Traceback" not in err and lines[-1].startswith("twinrig: error: "), err
    assert all(line.startswith(("twinrig: error: ", "twinrig: warning: ")) for line in lines), err
    for name in names:
        assert str(name) in err, (name, err)
    return err


def run_clean_failure(capsys, argv, work: Path, *names) -> str:
    """Run ``twinrig argv``; assert exit code 2, a last error line naming ``names``, no traceback, and ``work``
    left as it was."""
    from studies.cli.main import main

    before = tree(work)
    code = main([str(a) for a in argv])
    err = capsys.readouterr().err
    lines = err.strip().split("\n")
    assert code == 2, (argv, err)
    assert "Traceback" not in err and lines[-1].startswith("twinrig: error: "), err
    for name in names:
        assert str(name) in lines[-1], (name, err)
    assert tree(work) == before, (argv, err)  # nothing created, removed or half-written
    return lines[-1]


# -- the command line's inputs ----------------------------------------------------------------------------------
# file name -> (header, rows, argv template); {in} is the input, {out} the output folder
CSV_COMMANDS = {
    "points.csv": ("temperature_C,force_N,frequency_Hz", ["30,1200,40", "80,2200,160"],
                   ["predict", "support", "{in}", "-o", "{out}/p.csv"]),
    "conditions.csv": ("temperature_C,force_N,frequency_Hz", ["30,1200,40", "60,500,80"],
                       ["rig", "simulate", "{in}", "-o", "{out}/raw", "--duration", "0.05", "--quiet"]),
    "measured.csv": ("temperature_C,force_N,frequency_Hz,stiffness_N_per_m,damping_Ns_per_m",
                     ["30,1200,40,2e7,9000", "80,1200,40,1.5e7,7000"], ["diagnose", "{in}", "--json", "{out}/d.json"]),
    "modal.csv": ("torque_Nm,mode,frequency_Hz", ["20,0,310", "20,1,620"],
                  ["diagnose", "{in}", "--model", "drivetrain", "--json", "{out}/d.json"]),
    "gp-points.csv": ("temperature_C,force_N", ["50,1200", "60,2000"],
                      ["surrogate", "predict", "{gp}", "{in}", "-o", "{out}/p.csv"]),
}
# the commands' outputs and what kind they are; {m} a valid measurement file, {c} valid conditions
WRITERS = [
    (["predict", "support", "--temperature", "30", "--force", "1200", "--frequency", "40", "-o", "{o}"], "file"),
    (["diagnose", "{m}", "--json", "{o}"], "file"),
    (["diagnose", "{m}", "-o", "{o}"], "folder"),
    (["modal", "drivetrain", "--torque", "20", "-o", "{o}"], "file"),
    (["identify", "{raw}", "-o", "{o}"], "file"),
    (["rig", "simulate", "{c}", "-o", "{o}"], "folder"),
    (["rig", "sweep", "-o", "{o}"], "folder"),
    (["dataset", "generate", "--n", "8", "-o", "{o}"], "file"),
    (["surrogate", "train", "{ds}", "-o", "{o}"], "folder"),
    (["surrogate", "predict", "{gp}", "{p}", "-o", "{o}"], "file"),
    (["surrogate", "validate", "{gp}", "{ds}", "--plot", "{o}"], "file"),
    *[(["study", name, "-o", "{o}"], "folder") for name in ("paper-support", "sobol-support", "scatter", "cage-fe",
                                                            "veering", "runup", "hidden-effect", "rig-vs-model")],
]


# -- configuration files that are refused -----------------------------------------------------------------------
# (file text, words the one-line refusal must hold: the key and the fix)
MALFORMED_SUPPORT = [
    ("[sfd]\ncc = 1e-4\n", ["[sfd] cc", "did you mean 'c'"]),
    ("[sdf]\nc = 1e-4\n", ["sdf", "unknown table", "'sfd'"]),
    ('[sfd]\nc = "0.15 mm"\n', ["[sfd] c", "a string", "give a number"]),
    ("[ranges]\nforce_N = [500.0]\n", ["[ranges] force_N", "takes 2"]),
    ("[lubricant]\nviscosity_points = [[40.0, 32.0]]\n", ["viscosity_points", "at least two"]),
    ("[lubricant]\nviscosity_points = [[40.0, 32.0, 1.0], [100.0, 5.4]]\n", ["viscosity_points[0]", "pair"]),
    ("[sfd]\nc = 0.25\n", ["sfd.c = 0.25 m", "unit slip", "0.00025"]),
    ("[sfd]\nR = 63.5\n", ["sfd.R = 63.5 m", "unit slip", "0.0635"]),
    ("[sfd]\nL = 25.4\n", ["sfd.L = 25.4 m", "unit slip", "0.0254"]),
    ("[bearing]\nD_w = 19.05\n", ["bearing.D_w = 19.05 m", "0.01905"]),
    ("[bearing]\nd_m = 160.0\n", ["bearing.d_m = 160 m", "0.16"]),
    ("[bearing]\ngap = 6.0\n", ["bearing.gap = 6 m", "6e-06"]),
    ("[rig]\nmass_kg = 45000.0\n", ["rig.mass_kg = 45000 kg", "unit slip", "45"]),
    ("[cage]\nK_sc = 5000.0\n", ["cage.K_sc = 5000 N/m", "N/mm", "5e+06"]),
    ("[sfd]\nR = 0.2018\n", ["sfd.R = 0.2018 m", "diameter", "0.1009"]),
    ("[cage]\nK_sc = -5e6\n", ["cage.K_sc = -5e+06", "outside"]),
    ("[sfd]\nc = nan\n", ["[sfd] c", "not finite"]),
    ("[sfd]\nc = true\n", ["[sfd] c", "boolean"]),
    ("[sfd\nc = 1\n", ["not valid TOML"]),
    ('[bearing]\ntype = "table"\ndeflection_m = [1e-5, 2e-5, 3e-5]\nforce_N = [100.0, 50.0, 200.0]\n',
     ["bearing.force_N", "not strictly increasing", "rising order"]),
    ('[bearing]\ntype = "table"\ndeflection_m = [1e-5, 2e-5]\n', ["type = 'table' needs force_N"]),
    ('[bearing]\ntype = "radial"\nalpha0_deg = 15.0\n', ["[bearing] alpha0_deg", "does not apply", "'radial'"]),
    ('[bearing]\ntype = "roller"\n', ["type = 'roller'", "choose one of"]),
    ("[bearing]\nD_w = 0.1\n", ["bearing.D_w = 0.1 m", "half the pitch diameter"]),
    ("[lubricant]\nviscosity_points = [[40.0, 5.4], [100.0, 32.0]]\n", ["viscosity_points", "must fall"]),
    ("[sfd]\nL = 0.15\n", ["sfd.L = 0.15 m", "L/D"]),
    ("[sfd]\nc = 4e-3\n", ["sfd.c = 0.004 m", "of the journal radius", "loose fit"]),
    ("[tolerances]\nclearance_rel = -0.1\n", ["tolerances.clearance_rel = -0.1", "outside"]),
    ("[ranges]\ntemperature_C = [30.0, 200.0]\n", ["[ranges] temperature_C", "oil's range"]),
    ("[ranges]\nforce_N = [800.0, 100.0]\n", ["[ranges] force_N", "low < high"]),
    ("[ranges]\nclearance_m = [0.2e-3, 0.3e-3]\n", ["[ranges] clearance_m", "relative to sfd.c", "not absolute"]),
    ("[rig]\njournal_mass_kg = 0.0\n", ["rig.journal_mass_kg = 0 kg", "outside"]),
]

# one line naming the file, the key and the fix, for each way a file can be wrong
MALFORMED_DRIVETRAIN = {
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


# -- a user's effect -------------------------------------------------------------------------------------------
POINTS = pd.DataFrame({"temperature_C": [30.0, 80.0], "force_N": [1200.0, 2000.0], "frequency_Hz": [40.0, 80.0]})


def effect_returning(make, hook="bearing_stiffness"):
    @dataclass(frozen=True)
    class Bad(BaseEffect):
        name: str = "bad"
        parameters: tuple = (Parameter("a", neutral=0.0, bounds=(0.0, 1.0), prior_sd=0.5),)

    def method(self, p, value, *rest):
        return make(value)

    setattr(Bad, hook, method)
    Bad.hooks = (hook,)
    return Bad()


def evaluate(effect):
    return SupportModel.reference().with_(effects=(EffectValues(effect, {"a": 0.5}),)).evaluate(POINTS)


# -- the fuzzers' command lines ---------------------------------------------------------------------------------
def simulate(conditions: Path, out: Path, *extra) -> list[str]:
    """A short ``rig simulate`` of ``conditions`` into ``out``."""
    return ["rig", "simulate", str(conditions), "-o", str(out), "--duration", "0.05", "--settle", "0.01", "--quiet",
            *map(str, extra)]


def filled_args(argv, assets, **paths):
    """``argv`` with its placeholders ({m}, {c}, {raw}, {ds}, {gp}, {p} and those of ``paths``) filled."""
    defaults = dict(m=assets / "m.csv", c=assets / "c.csv", raw=assets / "raw", ds=assets / "ds.parquet",
                    gp=assets / "gp", p=assets / "p.csv")
    return [a.format(**(defaults | paths)) for a in argv]
