"""``twinrig predict support`` and ``twinrig study paper-support``."""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pandas as pd

from physics.numerics.checks import InputError, OutsideValidity
from physics.numerics.files import atomic_write
from physics.numerics.frames import line_of, numeric_cells, read_csv_cells
from physics.support.ranges import POINT_RANGES
from studies.cli.common import declare_outputs
from studies.cli.configs import add_config, support_of


def register(commands, studies) -> None:
    predict = commands.add_parser("predict", help="evaluate a physics model at operating points")
    models = predict.add_subparsers(dest="model", metavar="MODEL")
    support = models.add_parser(
        "support",
        help="the coupled flexible support",
        description="Evaluate the support model at the points of a CSV (columns temperature_C, force_N, "
        "frequency_Hz, optional parameter columns) or at one point given by options.",
    )
    support.add_argument("points", nargs="?", type=Path, help="CSV of operating points")
    support.add_argument("--temperature", type=float, help="oil supply temperature [degC]")
    support.add_argument("--force", type=float, help="excitation force amplitude [N]")
    support.add_argument("--frequency", type=float, help="excitation frequency [Hz]")
    support.add_argument("-o", "--output", type=Path, help="output .csv or .json (default: print)")
    add_config(support)
    declare_outputs(support, output="file")
    support.set_defaults(func=predict_support)
    predict.set_defaults(func=lambda args: (predict.print_help(), 2)[1])

    paper = studies.add_parser("paper-support", help="Flexible supports, Figs. 12-18: the paper's figures beside "
                               "the model's")
    paper.add_argument("-o", "--output", type=Path, default=Path("out/paper-support"), help="output folder")
    declare_outputs(paper, output="folder")
    paper.set_defaults(func=study_paper_support)


def _read_points(args: argparse.Namespace) -> pd.DataFrame:
    one = [args.temperature, args.force, args.frequency]
    if args.points is not None:
        if any(v is not None for v in one):
            raise InputError("give either a points CSV or --temperature/--force/--frequency, not both")
        points = numeric_cells(read_csv_cells(args.points))  # errors name the file, the line and the column
        require_physical(points, args.points)
        return points
    if any(v is None for v in one):
        raise InputError("give a points CSV, or all of --temperature, --force and --frequency")
    return pd.DataFrame({"temperature_C": [args.temperature], "force_N": [args.force],
                         "frequency_Hz": [args.frequency]})


def require_physical(points: pd.DataFrame, source) -> None:
    """Refuse parameter values outside the support's physical ranges (:data:`physics.support.ranges.POINT_RANGES`),
    naming the file, the line and the column."""
    for column, rng in POINT_RANGES.items():
        if column in points.columns:
            values = points[column].to_numpy(dtype=float)
            bad = ~rng.contains(values)
            if bad.any():
                i = int(np.argmax(bad))
                raise InputError(f"{source}: {line_of(points, i)}, column {column!r}: {values[i]:g} is outside the "
                                f"physically sensible range {rng.describe()}{rng.unit_slip(values[i])}")


def predict_support(args: argparse.Namespace) -> int:
    model = support_of(args)
    points = _read_points(args)
    try:
        out = model.evaluate(points)
    except (InputError, OutsideValidity) as error:  # a bad value, or a point outside the model: said with its file
        raise InputError(f"{args.points or 'the point given'}: {error}") from error
    result = pd.concat([points.reset_index(drop=True), out.reset_index(drop=True)], axis=1)
    suffix = None if args.output is None else args.output.suffix.lower()
    if suffix is None:
        if len(result) == 1:  # one point: one line per quantity, not a table 20 columns wide
            print(result.T.rename(columns={result.index[0]: "value"}).to_string(float_format=lambda v: f"{v:.6g}"))
        else:
            print(result.to_string(index=False))
        return 0
    if suffix not in (".csv", ".json"):
        raise InputError(f"{args.output}: the output must end in .csv or .json")
    args.output.parent.mkdir(parents=True, exist_ok=True)
    if suffix == ".json":
        atomic_write(args.output, json.dumps(result.to_dict(orient="records"), indent=2) + "\n")
    else:
        atomic_write(args.output, result.to_csv(index=False))
    return 0


def study_paper_support(args: argparse.Namespace) -> int:
    from studies.paper_support import run

    table = run(args.output)
    shown = [c for c in ("model", "verdict", "model_b", "verdict_b", "model_c", "verdict_c") if c in table]
    print(table[["quantity", "unit", "paper", *shown]].to_string(index=False, float_format="{:.4g}".format, na_rep="-"))
    print("\nlevels: (a) the paper's network, (b) the rig's own dynamics, (c) (b) + the diagnosed effect")
    print("## Error ladder" + (Path(args.output) / "claims.md").read_text().split("## Error ladder", 1)[1])
    print(f"\nfigures and tables in {args.output}/")
    return 0
