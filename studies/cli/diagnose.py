"""``twinrig diagnose`` and ``twinrig study hidden-effect``.

    twinrig diagnose MEASUREMENTS.csv [--model support|rig|drivetrain] [--json OUT.json] [--report DIR]
    twinrig study hidden-effect -o DIR [--effect NAME] [--seed S] [--source network|rig]

The study is the demo a new user runs first: it makes measurements with an effect hidden in
the network model (1 % noise on K, 2 % on C, five repeats, the test matrix of
``uq.diagnosis.measurements.hidden_effect_matrix``), diagnoses them and shows the error falling.
``--effect`` also takes ``none`` (null data) and two effects outside the catalogue:
``rising_damping`` (damping growing with frequency) and ``force_squared`` (a stiffness offset
growing as the square of the force).

``--source rig`` makes the data with the virtual rig instead: the effect acts inside its
time-domain physics, the signals pass the seed-like sensor chain (five tests per condition)
and are identified as on the real rig, over ``uq.diagnosis.forward_rig.rig_test_matrix`` (27 conditions
below the rig's resonance); the diagnosis then uses the rig's first-harmonic model as the
baseline (``--model rig``), since the shaker force is not the support's force on the rig.
"""
from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

OUTSIDE = {
    "rising_damping": lambda cond, y: y * np.stack([np.ones(len(cond)), 1.0 + 0.15 * cond["frequency_Hz"] / 100.0], 1),
    "force_squared": lambda cond, y: y + np.stack([3e5 * (cond["force_N"] / 1000.0) ** 2, 0 * cond["force_N"]], 1),
}


def register(commands, studies) -> None:
    p = commands.add_parser("diagnose", help="compare the model with measurements and find the missing effect")
    p.add_argument("measurements", help="CSV of identified K and C (reference/measurements.md)")
    p.add_argument("--model", default="support", choices=["support", "rig", "drivetrain"],
                   help="baseline: the force-controlled network (support), the rig's first harmonic (rig: "
                        "force_N is the shaker force) or the drivetrain (modal CSV: torque_Nm, mode, frequency_Hz)")
    p.add_argument("--json", dest="json_out", help="write the diagnosis as JSON here")
    p.add_argument("--report", help="write plots and summary.md into this folder")
    p.set_defaults(func=run_diagnose)

    s = studies.add_parser("hidden-effect", help="hide an effect in synthetic data, diagnose it, watch the error fall")
    s.add_argument("-o", "--output", required=True, help="output folder")
    s.add_argument("--effect", default="end_seals",
                   help="a catalogue effect, 'none', 'rising_damping' or 'force_squared' (default end_seals)")
    s.add_argument("--seed", type=int, default=0)
    s.add_argument("--source", default="network", choices=["network", "rig"],
                   help="make the data with the network model (default) or the virtual rig (time domain + identification)")
    s.set_defaults(func=run_hidden_effect)


def _write_json(path: Path, payload: dict) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(payload, indent=2))
    os.replace(tmp, path)


def run_diagnose(args) -> int:
    from studies.diagnosis_report import summary_text, write_report
    from uq.diagnosis.selection import diagnose

    if args.model == "drivetrain":
        return _run_drivetrain(args)
    d = diagnose(args.measurements, model=args.model)
    if args.json_out:
        _write_json(Path(args.json_out), d.to_dict())
    if args.report:
        write_report(d, args.report)
    print(summary_text(d))
    return 0


def _run_drivetrain(args) -> int:
    """JSON and a plain-words summary of the drivetrain diagnosis (no report folder yet)."""
    from uq.diagnosis.drivetrain import diagnose_drivetrain, summary_drivetrain

    d = diagnose_drivetrain(args.measurements)
    if args.json_out:
        _write_json(Path(args.json_out), d)
    if args.report:
        out = Path(args.report)
        out.mkdir(parents=True, exist_ok=True)
        _write_json(out / "diagnosis.json", d)
        tmp = out / "summary.md.tmp"
        tmp.write_text(summary_drivetrain(d) + "\n")
        os.replace(tmp, out / "summary.md")
    print(summary_drivetrain(d))
    return 0


def run_hidden_effect(args) -> int:
    from physics.effects.base import REGISTRY
    from studies.diagnosis_report import summary_text, write_report
    from studies.cli.main import UserError
    from uq.diagnosis.calibration import DEMO_MAGNITUDES, hidden_effect_measurements
    from uq.diagnosis.selection import diagnose

    name = args.effect
    if name in OUTSIDE:
        hidden, distortion = {}, OUTSIDE[name]
    elif name == "none":
        hidden, distortion = {}, None
    elif name in REGISTRY:
        hidden = {name: DEMO_MAGNITUDES.get(name, {q.name: 3 * q.typical for q in REGISTRY[name].parameters})}
        distortion = None
    else:
        raise UserError(f"--effect {name!r}: choose one of {sorted(REGISTRY)}, 'none' or {sorted(OUTSIDE)}")
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    source = getattr(args, "source", "network")
    if source == "rig":
        from uq.diagnosis.forward_rig import rig_measurements

        df = rig_measurements(hidden, rng=args.seed, progress=True)
        if distortion is not None:  # applied to each test's identified values
            y = df[["stiffness_N_per_m", "damping_Ns_per_m"]].to_numpy()
            df[["stiffness_N_per_m", "damping_Ns_per_m"]] = distortion(df, y)
    else:
        df = hidden_effect_measurements(hidden, rng=args.seed, distortion=distortion)
    csv = out / "measurements.csv"
    tmp = csv.with_name(csv.name + ".tmp")
    df.to_csv(tmp, index=False)
    os.replace(tmp, csv)
    d = diagnose(csv, model="rig" if source == "rig" else "support")
    write_report(d, out)
    payload = {"hidden": hidden or name, "seed": args.seed, "source_data": source, **d.to_dict()}
    _write_json(out / "diagnosis.json", payload)
    if name in OUTSIDE:
        ok = d.verdict in ("incomplete", "unexplained")
        expected = "outside the catalogue: expected incomplete or unexplained"
    elif name == "none":
        ok, expected = d.verdict == "adequate" and not d.selected, "null data: expected adequate"
    else:
        ok, expected = set(hidden) == set(d.selected), f"expected {name} selected"
    print(f"hidden: {name} {hidden.get(name, '') if hidden else ''} -> verdict {d.verdict}, "
          f"selected {list(d.selected)} ({expected}: {'as expected' if ok else 'NOT as expected'})")
    print(summary_text(d))
    print(f"report in {out}")
    return 0
