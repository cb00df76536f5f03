"""A matrix for the judgement "another machine, or a missing effect?": nulls from machines that differ from the
reference by realistic amounts in 2-4 parameters (diagnosed against the reference), large real effects on the
right configuration, the damping-only case, and the slips engineers make.

    PYTHONPATH=$PWD python -m tests.uq.diagnosis.foreign [substring]

prints one line per case: the verdict, the configuration check's status, what was selected and the top hook.
"""
from __future__ import annotations

import sys
import time
import tomllib
from dataclasses import dataclass, field, replace

import numpy as np
import pandas as pd

from physics.drivetrain import DrivetrainModel
from physics.drivetrain.model import REFERENCE_TOML
from physics.effects import BaseEffect, EffectValues, Parameter
from physics.numerics.files import frozen
from physics.rig import Rig, harmonic_balance
from physics.support import SupportModel, network
from physics.support.bearing_kinds import RadialBallBearing
from physics.support.cage import SquirrelCage
from physics.support.lubricant import Lubricant
from tests.uq.diagnosis.generator import (
    FilmFactors,
    GroupRate,
    ViscousRing,
    drivetrain_frame,
    drivetrain_frequencies,
    noisy,
    rig_conditions,
    support_conditions,
    support_truth,
)
from uq.diagnosis.synthetic import drivetrain_measurements

REF = SupportModel.reference()
VG46 = Lubricant.from_two_points(40.0, 46.0, 100.0, 6.8)  # ISO VG 46: 46 cSt at 40 degC, 6.8 cSt at 100 degC
VG68 = Lubricant.from_two_points(40.0, 68.0, 100.0, 8.7)


def support(c=1.0, cage=1.0, mass=1.0, oil=None, bearing=None) -> SupportModel:
    """The reference support with its clearance, cage and mass times factors, another oil or bearing."""
    return REF.with_(sfd=replace(REF.sfd, c=REF.sfd.c * c), cage=SquirrelCage(K_sc=REF.cage.K_sc * cage),
                     mass=REF.mass * mass, lubricant=oil or REF.lubricant, bearing=bearing or REF.bearing)


def drivetrain(**changes) -> DrivetrainModel:
    """The reference drive unit with ``changes``: {"section.key": value}."""
    config = tomllib.loads(REFERENCE_TOML.read_text(encoding="utf-8"))
    for key, value in changes.items():
        section, name = key.rsplit(".", 1)
        node = config
        for part in section.split("."):
            node = node[part]
        node[name] = value
    return DrivetrainModel(config=frozen(config))


def support_data(model: SupportModel, effects=(), rig: bool = False, seed: int = 0, repeats: int = 3):
    """(K, C) of ``model`` (the network, or the rig's first harmonic identified with the model's own mass) over
    the generator's conditions, with 1 % / 2 % noise."""
    cond = rig_conditions() if rig else support_conditions()
    c = {k: cond[k].to_numpy(float) for k in ("temperature_C", "force_N", "frequency_Hz")}
    if rig:
        hb = harmonic_balance(Rig(support=model).with_(effects=tuple(effects)), c)
        omega = 2 * np.pi * c["frequency_Hz"]
        Z = c["force_N"] / hb.shaft_phasor
        truth = np.stack([Z.real + model.mass * omega**2, Z.imag / omega], axis=1)
    else:
        s = network.solve(model.with_(effects=tuple(effects)), c["temperature_C"], c["force_N"], c["frequency_Hz"])
        truth = np.stack([s.stiffness_N_per_m, s.damping_Ns_per_m], axis=1)
    return noisy(cond, truth, repeats, seed=seed)


def drive_data(model: DrivetrainModel, seed: int = 0):
    return drivetrain_measurements({}, torques=np.geomspace(2.0, 100.0, 8), repeats=2, seed=seed, model=model)


# -- hidden effects written here (not the catalogue's classes) ------------------------------------------------
@dataclass(frozen=True)
class BearingFactor(BaseEffect):
    """The bearing's stiffness times a factor: a bearing softer than its table."""

    name: str = "gen_bearing_factor"
    parameters: tuple = (Parameter("f", 1.0, (0.1, 10.0), 0.1),)

    def bearing_stiffness(self, p, K_b, T_s):
        return K_b * p["f"]

    def series_compliance(self, p, T_s):
        return 0.0


@dataclass(frozen=True)
class LinearClearance(BaseEffect):
    """The clearance growing linearly with the film temperature: c (1 + g (T_f - 30 degC) / 70 K)."""

    name: str = "gen_linear_clearance"
    parameters: tuple = (Parameter("g", 0.0, (0.0, 1.0), 0.05),)

    def clearance(self, p, c, T_f):
        return c * (1.0 + p["g"] * (T_f - 30.0) / 70.0)


def falling_damping_factor(T) -> np.ndarray:
    """x1.3 at 25 degC falling linearly to x1.0 at 80 degC, x1.0 above."""
    return 1.0 + 0.3 * np.clip((80.0 - np.asarray(T, float)) / 55.0, 0.0, None)


def damping_only_data(seed: int = 0) -> pd.DataFrame:
    """The reference support whose damping is x1.3 at 25 degC, falling to x1.0 at 80 degC, its stiffness exact."""
    cond = support_conditions()
    truth = support_truth(cond)
    factor = falling_damping_factor(cond["temperature_C"].to_numpy())
    truth = truth * np.stack([np.ones(len(cond)), factor], axis=1)
    return noisy(cond, truth, 3, seed=seed)


_ev = EffectValues


@dataclass(frozen=True)
class Foreign:
    """A null from another machine: ``model`` the kind diagnosed against the reference, ``make(seed)``."""

    model: str
    make: object = field(repr=False)


@dataclass(frozen=True)
class Large:
    """A large real effect on the right configuration: ``effects`` (catalogue names) or ``hooks`` to be named."""

    model: str
    make: object = field(repr=False)
    effects: tuple = ()
    hooks: tuple = ()


FOREIGN = {
    "support: cage x1.3, mass x0.5": Foreign("support", lambda s: support_data(support(cage=1.3, mass=0.5), seed=s)),
    "support: clearance x0.75, VG 46": Foreign("support", lambda s: support_data(support(c=0.75, oil=VG46), seed=s)),
    "support: clearance x1.3, cage x0.8, mass x0.6": Foreign("support", lambda s: support_data(
        support(c=1.3, cage=0.8, mass=0.6), seed=s)),
    "support: radial bearing, cage x1.2": Foreign("support", lambda s: support_data(support(
        cage=1.2, bearing=RadialBallBearing(Z=18, D_w=19.05e-3, d_m=160e-3, gap=10e-6)), seed=s)),
    "support: VG 68, cage x0.75, clearance x1.2": Foreign("support", lambda s: support_data(
        support(c=1.2, cage=0.75, oil=VG68), seed=s)),
    "rig: clearance x1.25, cage x0.8": Foreign("rig", lambda s: support_data(support(c=1.25, cage=0.8), rig=True,
                                                                             seed=s)),
    "rig: VG 46, cage x1.4": Foreign("rig", lambda s: support_data(support(cage=1.4, oil=VG46), rig=True, seed=s)),
    "drivetrain: gear teeth 13/58, chainring 44 teeth": Foreign("drivetrain", lambda s: drive_data(drivetrain(
        **{"gears.z": [13, 58, 14, 70], "chainring.radius": 0.0889}), seed=s)),
    "drivetrain: chainring 44 teeth, housing x0.5": Foreign("drivetrain", lambda s: drive_data(drivetrain(
        **{"chainring.radius": 0.0889, "housing.k_translation": [1e8] * 3, "housing.k_rotation": [1.5e5] * 3}),
        seed=s)),
    "drivetrain: rotor x0.7, sleeve 40 mm, gear 16/70": Foreign("drivetrain", lambda s: drive_data(drivetrain(
        **{"rotor_stack.mass": 0.21, "rotor_stack.J_polar": 4.9e-5, "shafts.output.d": 40e-3,
           "gears.z": [12, 60, 16, 70]}), seed=s)),
    "drivetrain: output bearing 12 balls, chainring 34 teeth, gear 14/60": Foreign("drivetrain", lambda s: drive_data(
        drivetrain(**{"bearings.output.Z": 12, "chainring.radius": 0.0688, "gears.z": [14, 60, 14, 70]}), seed=s)),
}


def _drive(effect=None, **kw):
    def make(seed):
        torques = np.geomspace(2.0, 100.0, 8)
        return drivetrain_frame(drivetrain_frequencies(torques, 6, effect, **kw), torques, 2, 0.002, seed)
    return make


LARGE = {
    "drivetrain: housing x0.35 (bolts loose)": Large("drivetrain", _drive(GroupRate("housing", a=0.35)),
                                                     ("housing_fixation",), ("rate:housing",)),
    "drivetrain: freewheel seating late T/(T+8)": Large("drivetrain", _drive(GroupRate("freewheel", columns=(0,),
                                                                                       T0=8.0)),
                                                        ("clutch_lash",), ("rate:freewheel",)),
    "drivetrain: chain x0.6": Large("drivetrain", _drive(GroupRate("chain", a=0.6)), (), ("rate:chain",)),
    "support: O-ring with 4x the film damping": Large("support", lambda s: support_data(
        REF, [_ev(ViscousRing(), {"C": 4e4})], seed=s), ("oring_support",), ("parallel_C",)),
    "support: seals x2": Large("support", lambda s: support_data(REF, [_ev(FilmFactors(), {"cf": 2.0})], seed=s),
                               ("end_seals", "full_film"), ("film_C",)),
    "support: bearing 30 % softer than its table": Large("support", lambda s: support_data(
        REF, [_ev(BearingFactor(), {"f": 0.7})], seed=s), ("interface_compliance",), ("bearing_stiffness",)),
    "support: clearance growing 15 % over the range": Large("support", lambda s: support_data(
        REF, [_ev(LinearClearance(), {"g": 0.15})], seed=s), ("thermal_clearance",), ("clearance",)),
    "support: seals kf 1.4, cf 2": Large("support", lambda s: support_data(
        REF, [_ev(FilmFactors(), {"kf": 1.4, "cf": 2.0})], seed=s), ("end_seals",), ("film_C", "film_K")),
    "rig: O-ring with 4x the film damping": Large("rig", lambda s: support_data(
        REF, [_ev(ViscousRing(), {"C": 4e4})], rig=True, seed=s), ("oring_support",), ("parallel_C",)),
    "rig: seals x2": Large("rig", lambda s: support_data(REF, [_ev(FilmFactors(), {"cf": 2.0})], rig=True, seed=s),
                           ("end_seals", "full_film"), ("film_C",)),
}


def names_an_effect(out: dict) -> bool:
    """The diagnosis names an effect as the explanation."""
    return out["explanation"].get("best") == "effect"


def foreign_ok(out: dict) -> bool:
    """A foreign null: ``mismatch``, or ``ambiguous`` with another configuration in play; no effect named."""
    check = out["configuration_check"]
    in_play = "another configuration" in check.get("in_play", [])
    return (out["verdict"] == "mismatch" or (out["verdict"] == "ambiguous" and in_play)) and not names_an_effect(out)


def large_ok(case: Large, out: dict) -> bool:
    """A large real effect: not ``mismatch``, and its effect selected or its hook on top of the discrepancy."""
    hooks = [d["hook"] for d in out["discrepancy"][:1] + out["discrepancy_final"][:1]]
    named = bool(set(out["selected"]) & set(case.effects)) or any(h.startswith(case.hooks) for h in hooks)
    return out["verdict"] != "mismatch" and named


def line(name: str, out: dict, ok: bool, seconds: float) -> str:
    hook = out["discrepancy"][0]["hook"] if out["discrepancy"] else None
    check = out["configuration_check"]
    rungs = ", ".join(f"{r['chi2_per_dof']:.3g} (p {r['plausibility']['tail_p']:.1g})" for r in out["ladder"])
    reach = check.get("reach_chi2_per_dof")
    return (f"| {name} | {'ok' if ok else 'WRONG'} | {out['verdict']} | {check['status']} | {out['selected']} | "
            f"{hook} | nominal {check['nominal_chi2_per_dof']:.3g}; rungs {rungs}; reach "
            f"{'-' if reach is None else format(reach, '.3g')} | {seconds:.0f} s |")


def run(pattern: str = "", seed: int = 0) -> None:
    from uq.diagnosis import diagnose

    for name, case in {**FOREIGN, **LARGE}.items():
        if pattern not in name:
            continue
        t = time.perf_counter()
        out = diagnose(case.make(seed), model=case.model).to_dict()
        ok = foreign_ok(out) if isinstance(case, Foreign) else large_ok(case, out)
        print(line(name, out, ok, time.perf_counter() - t), flush=True)


if __name__ == "__main__":
    run(sys.argv[1] if len(sys.argv) > 1 else "")
