"""The hidden-effect study: hide an effect in synthetic data, diagnose it, watch the error fall.

The demo a new user runs first (``twinrig study hidden-effect``): it makes measurements with an
effect hidden in the network model (1 % noise on K, 2 % on C, five repeats, the test matrix
of :func:`uq.diagnosis.synthetic.hidden_effect_matrix`), diagnoses them and shows the error
falling. ``effect`` also takes ``none`` (null data) and the two distortions outside the
catalogue of :data:`uq.diagnosis.synthetic.DISTORTIONS`: ``rising_damping`` (damping growing
with frequency) and ``force_squared`` (a stiffness offset growing as the square of the force).

``source="rig"`` makes the data with the virtual rig instead: the effect acts inside its
time-domain physics, the signals pass the sensor chain of [Flexible supports, Sec. 3] (five
tests per condition) and are identified as on the real rig, over
:func:`uq.diagnosis.synthetic.rig_test_matrix` (27 conditions below the rig's resonance); the
diagnosis then uses the rig's first-harmonic model as the baseline (``model="rig"``), since
the shaker force is not the support's force on the rig.

``model="drivetrain"`` (``twinrig study hidden-effect --model drivetrain``) hides a drivetrain
effect (:data:`DRIVETRAIN_DEMO` magnitudes, or ``none``) in the drivetrain's tracked modal
frequencies (0.2 % noise, two repeats at eight torques 2-100 N m,
:func:`uq.diagnosis.synthetic.drivetrain_measurements`) and diagnoses them.

``model`` (``--config FILE``) is the user's machine: a SupportModel (or a Rig for ``source="rig"``) or a
DrivetrainModel; the data are made with it and the effect, and it is the diagnosis' baseline, its
nuisance priors centred on its values. Without it, the reference. ``diagnosis.json`` carries the
configuration (``Configuration.to_dict()``, None for a model built in Python).
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from physics.effects import EffectValues, catalogue, find_effect
from physics.numerics.checks import InputError
from physics.numerics.files import atomic_path, atomic_write
from physics.rig import Rig
from physics.support.model import COEFFICIENT_COLUMNS
from studies.diagnosis_report import write_report
from uq.diagnosis import Diagnosis, diagnose
from uq.diagnosis.calibration.verdicts import Verdict
from uq.diagnosis.discrepancy.shapes import quantity
from uq.diagnosis.synthetic import (
    DISTORTIONS,
    demo_values,
    drivetrain_measurements,
    hidden_effect_measurements,
    rig_measurements,
)
from uq.diagnosis.targets import as_target

OUTPUTS = COEFFICIENT_COLUMNS
# clear drivetrain effects: tens of smallest detectable sizes on the study's eight torques
DRIVETRAIN_DEMO = {"clutch_lash": {"lash_torque_Nm": 20.0}, "housing_fixation": {"factor": 0.7},
                   "mesh_load_stiffening": {"knee_torque_Nm": 30.0}}
DRIVETRAIN_TORQUES = np.geomspace(2.0, 100.0, 8)


@dataclass(frozen=True)
class HiddenEffectResult:
    """The study's diagnosis, what was hidden ({name: {parameter: value}}), and whether it came out as expected."""

    diagnosis: Diagnosis
    hidden: dict
    as_expected: bool
    expected: str


def hidden_words(hidden: dict, effects=()) -> str:
    """What was hidden in words: ``"end_seals (seal_fraction = 0.003)"``, ``"oring_support (K_o = 3 MN/m, ...)"``.

    ``hidden`` maps effect names to their parameter values; a parameter of one of ``effects`` (the pool the
    effect came from) is given with its unit, SI-prefixed.
    """
    units = {(e.name, q.name): q.unit for e in effects for q in e.parameters}

    def value(name: str, key: str, v: float) -> str:
        unit = units.get((name, key), "-")
        return f"{v:.4g}" if unit == "-" else quantity(float(v), unit, 4)

    return "; ".join(f"{name} (" + ", ".join(f"{k} = {value(name, k, v)}" for k, v in values.items()) + ")"
                     for name, values in hidden.items())


def run_drivetrain(output, effect: str = "clutch_lash", seed: int = 0, candidates=None,
                   model=None) -> HiddenEffectResult:
    """The drivetrain's hidden-effect study: hide ``effect`` (or ``"none"``), diagnose, write the report
    (``model``: the DrivetrainModel, default the reference)."""
    pool = catalogue("drivetrain") if candidates is None else tuple(candidates)
    if effect == "none":
        hidden = ()
    else:
        try:
            chosen = find_effect(effect, pool)
        except InputError:
            raise InputError(f"effect {effect!r}: choose one of {sorted(e.name for e in pool)} or 'none'") from None
        values = DRIVETRAIN_DEMO.get(chosen.name, {q.name: q.neutral + 3 * q.typical for q in chosen.parameters})
        hidden = (EffectValues(chosen, values),)
    out = Path(output)
    out.mkdir(parents=True, exist_ok=True)
    df = drivetrain_measurements(hidden, torques=DRIVETRAIN_TORQUES, n_modes=6, repeats=2, seed=seed, model=model)
    csv = out / "measurements.csv"
    with atomic_path(csv) as tmp:
        df.to_csv(tmp, index=False)
    target = as_target("drivetrain" if model is None else model)
    d = diagnose(csv, model=target, candidates=pool)
    shown = {h.effect.name: dict(h.values) for h in hidden}
    truth = (f"{hidden_words(shown, pool) or 'nothing (null data)'} hidden in the drivetrain's modal frequencies "
             f"(0.2 % noise, two repeats at {len(DRIVETRAIN_TORQUES)} torques "
             f"{DRIVETRAIN_TORQUES[0]:g}-{DRIVETRAIN_TORQUES[-1]:g} N m, seed {seed})")
    write_report(d, out, title=f"Hidden-effect study, drivetrain: {effect} hidden", truth=truth, seed=seed,
                 inputs={"effect": effect, "model": "drivetrain"}, files=[csv],
                 configuration=target.provenance)
    atomic_write(out / "diagnosis.json", json.dumps({"hidden": shown or effect, "seed": seed, **d.to_dict()},
                                                    indent=2))
    if effect == "none":
        ok, expected = d.verdict is Verdict.ADEQUATE and not d.selected, "null data: expected adequate"
    else:
        ok, expected = bool(d.selected) and d.selected[0] == effect, f"expected {effect} selected first"
    return HiddenEffectResult(d, shown, ok, expected)


def run(output, effect: str = "end_seals", seed: int = 0, source: str = "network", candidates=None,
        progress: bool = True, model=None) -> HiddenEffectResult:
    """Make the data, diagnose them, write measurements.csv, the report and diagnosis.json into ``output``.

    ``candidates``: the effects to try and to hide from (default the support catalogue; a user's
    effects are added by composition). ``effect`` is one of their names, ``"none"`` or a key of
    :data:`uq.diagnosis.synthetic.DISTORTIONS`. ``model``: the machine (a SupportModel, or a Rig for
    ``source="rig"``; default the reference).
    """
    pool = catalogue("support") if candidates is None else tuple(candidates)
    if model is not None and (source == "rig") != isinstance(model, Rig):  # the rig on the support, or its support
        model = Rig(support=model) if source == "rig" else model.support
    distortion = DISTORTIONS.get(effect)
    if distortion is not None or effect == "none":
        hidden = ()
    else:
        try:
            chosen = find_effect(effect, pool)
        except InputError:
            raise InputError(f"effect {effect!r}: choose one of {sorted(e.name for e in pool)}, 'none' or "
                             f"{sorted(DISTORTIONS)}") from None
        hidden = (EffectValues(chosen, demo_values(chosen)),)
    out = Path(output)
    out.mkdir(parents=True, exist_ok=True)
    if source == "rig":
        df = rig_measurements(hidden, seed=seed, progress=progress, rig=model)
        if distortion is not None:  # applied to each test's identified values
            df[list(OUTPUTS)] = distortion(df, df[list(OUTPUTS)].to_numpy())
    else:
        df = hidden_effect_measurements(hidden, seed=seed, distortion=distortion, model=model)
    csv = out / "measurements.csv"
    with atomic_path(csv) as tmp:
        df.to_csv(tmp, index=False)
    target = as_target(("rig" if source == "rig" else "support") if model is None else model)
    d = diagnose(csv, model=target, candidates=pool)
    shown = {h.effect.name: dict(h.values) for h in hidden}
    what = (hidden_words(shown, pool) if shown else "nothing (null data)" if effect == "none"
            else f"{effect}, a distortion outside the catalogue")
    data = ("the virtual rig's identified K and C (time domain, sensor chain, five tests per condition)"
            if source == "rig" else "the network model's K and C (1 % noise on K, 2 % on C, five repeats)")
    truth = f"{what} hidden in {data}, seed {seed}"
    write_report(d, out, title=f"Hidden-effect study, support ({source} data): {effect} hidden", truth=truth,
                 seed=seed, inputs={"effect": effect, "source": source, "model": d.model}, files=[csv],
                 configuration=target.provenance)
    payload = {"hidden": shown or effect, "seed": seed, "source_data": source, **d.to_dict()}
    atomic_write(out / "diagnosis.json", json.dumps(payload, indent=2))
    if distortion is not None:
        expected = "outside the catalogue: expected incomplete or unexplained"
        ok = d.verdict in (Verdict.INCOMPLETE, Verdict.UNEXPLAINED)
    elif effect == "none":
        ok, expected = d.verdict is Verdict.ADEQUATE and not d.selected, "null data: expected adequate"
    else:
        ok, expected = set(shown) == set(d.selected), f"expected {effect} selected"
    return HiddenEffectResult(d, shown, ok, expected)
