"""``twinrig dataset ...`` and ``twinrig surrogate ...``: sample models, train, predict, validate.

    twinrig dataset generate --model support --n 500 --sampler sobol --seed 0 -o ds.parquet
    twinrig surrogate train --kind gp ds.parquet -o gp_dir [--outputs stiffness_N_per_m ...]
    twinrig surrogate train --kind multifidelity rig_runs.parquet -o mf_dir [--low-fidelity ...] [--method ...]
    twinrig surrogate predict gp_dir points.csv -o predictions.csv
    twinrig surrogate validate gp_dir test.parquet [--plot calibration.png] [--save]
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from physics.numerics.checks import InputError
from physics.support.model import COEFFICIENT_COLUMNS
from studies.cli.adaptive import add_adaptive_options, generate_adaptive
from studies.cli.common import add_output, declare_outputs
from studies.cli.configs import add_config, support_of
from studies.cli.progress import Steps

DEFAULT_OUTPUTS = COEFFICIENT_COLUMNS
KIND_WORDS = {"gp": "GP", "nn": "NN ensemble", "multifidelity": "multi-fidelity surrogate"}


def _support_model():
    from physics.support.model import SupportModel

    return SupportModel.reference()


# model name -> factory of the reference model (other issues add theirs here)
MODELS = {"support": _support_model}


def register(commands, studies) -> None:
    dataset = commands.add_parser("dataset", help="sampled datasets of a model")
    dataset_commands = dataset.add_subparsers(dest="dataset_command", metavar="ACTION")
    dataset.set_defaults(func=lambda args: _usage(dataset))
    gen = dataset_commands.add_parser("generate", help="sample a model over its space and save a Parquet dataset")
    gen.add_argument("--model", choices=sorted(MODELS), default="support", help="the model to sample")
    gen.add_argument("--n", type=int, help="number of points, at least 1 (with --adaptive: of the initial design)")
    gen.add_argument("--sampler", choices=("sobol", "lhs", "random"), default="sobol",
                     help="scrambled Sobol, Latin hypercube or plain random")
    gen.add_argument("--seed", type=int, default=0, help="seed of the sampler")
    gen.add_argument("--space", type=Path, help="TOML parameter space (default: the model's default space)")
    gen.add_argument("--scheduler", help="dask.distributed scheduler address tcp://host:port (default: in-process)")
    gen.add_argument("--chunk-size", type=int, default=1000, help="points per chunk (default 1000)")
    gen.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    add_config(gen)
    add_adaptive_options(gen)
    add_output(gen, "Parquet file to write")
    gen.set_defaults(func=_generate)

    surrogate = commands.add_parser("surrogate", help="train, apply and validate surrogates")
    surrogate_commands = surrogate.add_subparsers(dest="surrogate_command", metavar="ACTION")
    surrogate.set_defaults(func=lambda args: _usage(surrogate))
    train = surrogate_commands.add_parser("train", help="fit a GP or NN-ensemble surrogate on a dataset")
    train.add_argument("dataset", type=Path, help="Parquet dataset of `twinrig dataset generate`")
    train.add_argument("--kind", choices=("gp", "nn", "multifidelity"), default="gp",
                       help="gp: Gaussian process (up to a few thousand points); nn: neural-network ensemble; "
                            "multifidelity: a cheap model evaluated directly plus a GP of what it misses, for "
                            "rig-chain datasets (e.g. rig_runs.parquet of `twinrig study multifidelity`)")
    train.add_argument("--low-fidelity", choices=("rig-harmonic-balance", "support-network"),
                       default="rig-harmonic-balance",
                       help="multifidelity: the cheap model (default rig-harmonic-balance; docs/surrogate-costs.md)")
    train.add_argument("--method", choices=("ar1", "nargp"), default="ar1",
                       help="multifidelity: AR(1) co-kriging (y_H = a + rho y_L + delta) or NARGP (GP on [x, y_L])")
    train.add_argument("--outputs", nargs="+", help=f"outputs to learn (default: {' '.join(DEFAULT_OUTPUTS)})")
    train.add_argument("--kernel", choices=("matern", "rbf"), default="matern",
                       help="GP kernel (matern: nu = 7/2; rbf: the squared exponential; their calibration "
                            "on the support network is in docs/surrogate-costs.md)")
    train.add_argument("--seed", type=int, default=0, help="seed of the optimiser restarts / network weights")
    train.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    add_config(train)
    add_output(train, "folder to write the surrogate to", kind="surrogate")
    train.set_defaults(func=_train)

    predict = surrogate_commands.add_parser("predict", help="predict mean and std at the points of a CSV file")
    predict.add_argument("surrogate", type=Path, help="folder of `twinrig surrogate train`")
    predict.add_argument("points", type=Path, help="CSV with one column per input; a missing input is set to "
                         "the centre of the surrogate's training box (said on stderr)")
    add_output(predict, "CSV: inputs, means, <output>_std")
    add_config(predict)
    predict.set_defaults(func=_predict)

    validate = surrogate_commands.add_parser("validate", help="Q2, errors and coverage on a held-out dataset")
    validate.add_argument("surrogate", type=Path, help="folder of `twinrig surrogate train`")
    validate.add_argument("dataset", type=Path, help="held-out Parquet dataset (same space as the training one)")
    validate.add_argument("--plot", type=Path, help="write the parity and calibration plots (PNG)")
    validate.add_argument("--save", action="store_true", help="store the metrics in the surrogate's metadata.json")
    validate.add_argument("--json", action="store_true", help="print the metrics as JSON")
    validate.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    add_config(validate)
    declare_outputs(validate, plot="file")
    validate.set_defaults(func=_validate)


def _usage(parser: argparse.ArgumentParser) -> int:
    parser.print_help()
    return 2


def _generate(args) -> int:
    from uq.datasets import DatasetFile, generate
    from uq.space import ParameterSpace

    model = support_of(args) if args.model == "support" and args.config is not None else MODELS[args.model]()
    space = ParameterSpace.from_toml(args.space) if args.space else model.default_space()
    if args.adaptive:
        return generate_adaptive(args, model, space, DEFAULT_OUTPUTS)
    if args.n is None:
        raise InputError("give the number of points --n (or --adaptive to grow the design to a target Q2)")
    dataset = generate(
        model,
        space,
        args.n,
        sampler=args.sampler,
        seed=args.seed,
        scheduler=args.scheduler,
        chunk_size=args.chunk_size,
        progress=not args.no_progress,
        save=DatasetFile(path=args.output, overwrite=args.overwrite),
    )
    print(f"wrote {args.output}: {len(dataset)} points, {dataset.inputs.shape[1]} inputs, "
          f"{dataset.outputs.shape[1]} outputs")
    return 0


def _train(args) -> int:
    from surrogates import EnsembleSurrogate, GPSurrogate
    from uq.datasets import load as load_dataset

    fit = f"fit the {KIND_WORDS[args.kind]}"
    with Steps("surrogate train", {"read the dataset": 1, fit: 20, "save": 1}, not args.no_progress) as step:
        step("read the dataset")
        dataset = load_dataset(args.dataset)
        default = [c for c in DEFAULT_OUTPUTS if c in dataset.outputs.columns] or list(dataset.outputs.columns)
        outputs = list(args.outputs or default)
        unknown = [c for c in outputs if c not in dataset.outputs.columns]
        if unknown:
            raise InputError(f"the dataset has no outputs {unknown}; it has {list(dataset.outputs.columns)}")
        step(fit)
        if args.kind == "gp":
            surrogate = GPSurrogate(kernel=args.kernel, random_state=args.seed)
        elif args.kind == "multifidelity":
            from surrogates.multifidelity import MultiFidelitySurrogate

            record = training_configuration(dataset, args)  # the low fidelity runs the runs' machine
            surrogate = MultiFidelitySurrogate(low_fidelity=args.low_fidelity, method=args.method,
                                               kernel=args.kernel, random_state=args.seed,
                                               rig_config=None if record is None else record["text"])
        else:
            surrogate = EnsembleSurrogate(seed=args.seed)
        surrogate.fit(dataset.inputs, dataset.outputs[outputs], space=dataset.space)
        surrogate.configuration_ = training_configuration(dataset, args)
        step("save")
        surrogate.save(args.output, overwrite=args.overwrite)
    print(f"wrote {args.output}: {args.kind} surrogate of {outputs} on {len(dataset)} points")
    return 0


def _predict(args) -> int:
    from physics.numerics.files import atomic_write
    from physics.numerics.frames import numeric_cells, read_csv_cells
    from surrogates import load

    surrogate = load(args.surrogate)
    require_same_configuration(surrogate, args)
    points = numeric_cells(read_csv_cells(args.points))  # errors name the file, the line and the column
    points.attrs.clear()
    points = with_nominal_inputs(points, surrogate)
    try:
        mean, std = surrogate.predict(points, return_std=True)
    except InputError as error:
        raise InputError(f"{args.points}: {error}") from error
    out = pd.concat([points, mean, std.add_suffix("_std")], axis=1)
    atomic_write(args.output, out.to_csv(index=False))
    print(f"wrote {args.output}: {len(out)} predictions of {list(mean.columns)}")
    return 0


def _validate(args) -> int:
    from surrogates import load
    from surrogates.validation import validate
    from uq.datasets import load as load_dataset

    with Steps("surrogate validate", {"read": 1, "predict and score": 5}, not args.no_progress) as step:
        step("read")
        dataset = load_dataset(args.dataset)
        # data of another machine first (its space differs too, but that says less)
        require_same_configuration(load(args.surrogate), args, dataset_configuration(dataset), str(args.dataset))
        surrogate = load(args.surrogate, space=dataset.space)
        step("predict and score")
        result = validate(surrogate, dataset.inputs, dataset.outputs)
    if args.json:
        print(json.dumps(result.to_dict(), indent=1))
    else:
        print(metrics_text(result.metrics, dataset.outputs))
    if args.save:
        surrogate.set_validation({"dataset": str(args.dataset), "metrics": result.to_dict()}, path=args.surrogate)
    if args.plot:
        from studies.figures import save
        from studies.surrogate_figures import validation_figure
        from surrogates.validation import interval

        names = list(result.metrics.index)
        mean = surrogate.predict(dataset.inputs)
        lower, upper = interval(surrogate, dataset.inputs, 0.95)
        kind = {"gp": "GP", "nn": "NN-ensemble", "multifidelity": "multi-fidelity"}.get(surrogate.kind, surrogate.kind)
        title = (f"{kind} surrogate '{args.surrogate.name}' ({surrogate.n_train_} training points) "
                 f"on {len(dataset)} held-out points of {args.dataset.name}")
        figure = validation_figure(result, dataset.outputs[names], mean[names], lower[names], upper[names], title)
        save(figure, args.plot)
        print(f"wrote {args.plot}")
    return 0


def dataset_configuration(dataset) -> dict | None:
    """The configuration record (source, sha256, text, from_reference) of the model a dataset sampled, or None."""
    config = (dataset.metadata.get("model") or {}).get("config") or {}
    record = config.get("configuration")
    return record if isinstance(record, dict) and "sha256" in record else None


def resolved_values(record: dict | None = None, path=None) -> dict:
    """The resolved support configuration (every key, the file's merged over the reference) of a configuration
    record (None: the reference) or of the file at ``path``: what two runs must share to be on one machine,
    however each file is written (left empty, the full template, a comment added)."""
    from physics.numerics.files import thawed
    from physics.support.config import read_support_config, read_support_text

    if path is not None:
        return thawed(read_support_config(path).values)
    text = "" if record is None else record.get("text")
    if text is None:  # a record without its text: only its hash can be compared
        return {"sha256": record["sha256"]}
    return thawed(read_support_text(text, str(record.get("source") if record else "the reference")).values)


def _short(record: dict | None) -> str:
    return "the reference" if record is None else f"{record['sha256'][:12]} ({record.get('source')})"


def training_configuration(dataset, args) -> dict | None:
    """The configuration a surrogate is trained on: its dataset's (None: the reference). A ``--config`` must
    resolve to the very values the dataset was sampled on (the reference where it records none)."""
    record = dataset_configuration(dataset)
    if getattr(args, "config", None) is None:
        return record
    if resolved_values(path=args.config) != resolved_values(record):
        raise InputError(f"{args.config}: this configuration is not the one dataset {args.dataset} was generated on "
                         f"({_short(record)}): data of another machine; train on a dataset of this machine "
                         "(`dataset generate --config`) or leave --config out")
    return record


def require_same_configuration(surrogate, args, other: dict | None = None, what: str | None = None) -> None:
    """Refuse a ``--config`` (or the configuration of the dataset ``what``) other than the one the surrogate was
    trained on: their resolved values are compared (:func:`resolved_values`), not the files' text; a record of
    None is the reference configuration."""
    own = getattr(surrogate, "configuration_", None)
    if own is not None:
        print(f"surrogate trained on configuration {own.get('source')} (sha256 {own['sha256'][:12]})", file=sys.stderr)
    if getattr(args, "config", None) is not None:
        theirs, what, shown = resolved_values(path=args.config), str(args.config), "this configuration"
    elif what is None:
        return
    else:
        theirs, shown = resolved_values(other), f"configuration {_short(other)}"
    if theirs != resolved_values(own):
        raise InputError(f"{what}: {shown} is not the one the surrogate {args.surrogate} was trained on "
                         f"({_short(own)}): data of another machine; use that machine's surrogate or train one on it")


def with_nominal_inputs(points: pd.DataFrame, surrogate) -> pd.DataFrame:
    """``points`` with the surrogate's parameter inputs it lacks (clearance, cage, gap, ...; not the operating
    point) set to the centre of the surrogate's own training box (for the reference's clearance, cage and gap
    that is their nominal value), saying so on stderr; a missing operating point is left for the surrogate to
    refuse."""
    from physics.support.model import POINT_COLUMNS

    inputs = list(surrogate.input_names_)
    missing = [name for name in inputs if name not in points.columns and name not in POINT_COLUMNS]
    if not missing:
        return points
    centre = 0.5 * (np.asarray(surrogate.input_low_, dtype=float) + np.asarray(surrogate.input_high_, dtype=float))
    filled = {name: float(centre[inputs.index(name)]) for name in missing}
    print("inputs not in the points file, set to the centre of the surrogate's training box: "
          + ", ".join(f"{k} = {v:.4g}" for k, v in filled.items()), file=sys.stderr)
    return points.assign(**filled)


def _gaussian_coverage(m: pd.Series) -> str:
    """The plain Gaussian intervals' coverage, where the surrogate states calibrated ones."""
    gaussian = (m.get("coverage_68_gaussian", m.coverage_68), m.get("coverage_95_gaussian", m.coverage_95))
    if np.allclose(gaussian, (m.coverage_68, m.coverage_95)):
        return ""
    return f" (calibrated; the Gaussian mean +- 1 / 1.96 std: {gaussian[0]:.1%} / {gaussian[1]:.1%})"


def _coverage_warning(m: pd.Series) -> str:
    """A warning where the 95 % intervals cover clearly fewer held-out points than 95 % (two binomial sigmas)."""
    n = max(int(m.n), 1)
    low = 0.95 - 2.0 * np.sqrt(0.95 * 0.05 / n)
    if m.coverage_95 >= low:
        return ""
    return (f"\n  WARNING: the 95 % intervals cover only {100 * m.coverage_95:.1f} % of the {n} held-out points "
            f"(at least {100 * low:.1f} % expected): the stated uncertainty is too narrow here" +
            (", calibration included" if "coverage_95_gaussian" in m and m.coverage_95_gaussian != m.coverage_95
             else ""))


def metrics_text(metrics: pd.DataFrame, outputs: pd.DataFrame) -> str:
    """The validation metrics per output in words, errors in the output's unit and relative to its mean."""
    from studies.figures import label

    lines = []
    for name, m in metrics.iterrows():
        try:
            unit = label(name).rsplit("(", 1)[1].rstrip(")")
        except ValueError:
            unit = ""
        mean = float(np.mean(np.abs(outputs[name])))
        lines.append(f"{name} ({int(m.n)} held-out points):\n"
                     f"  Q2 = {m.q2:.4f}   Q2 latent = {m.q2_latent:.4f}\n"
                     f"  RMSE = {m.rmse:.4g} {unit} ({m.rmse / mean:.2%} of the mean |y|), "
                     f"max |error| = {m.max_abs_error:.4g} {unit}, max relative error = {m.max_rel_error:.2%}\n"
                     f"  coverage of the central 68 % / 95 % intervals: {m.coverage_68:.1%} / {m.coverage_95:.1%}"
                     + _gaussian_coverage(m) + _coverage_warning(m))
    lines.append("Q2 = 1 - SSE / SST of the predictions; Q2 latent: the same in the space the surrogate fits "
                 "(ln y for a log-transformed output), the score of its Gaussian.")
    return "\n".join(lines)
