"""``twinrig dataset generate --adaptive``: a dataset grown in batches until a GP's Q2 reaches a target.

    twinrig dataset generate --adaptive --target-q2 0.999 --batch 8 --budget 200 -o ds.parquet

The file has the format of the plain ``dataset generate`` (:class:`uq.datasets.Dataset`), with
``sampler = "adaptive-imse"`` and the settings and history (runs, leave-one-out Q2 per batch)
under ``adaptive`` in its metadata. It is rewritten (atomically) after every batch, so an
interrupted run leaves a usable dataset of every batch finished, and ``--resume-from`` goes on
from it. ``--n`` is the size of the initial design (default ``max(4, 2 d)``), drawn by ``--sampler``
(default scrambled Sobol); ``--resume-from`` takes its place, and refuses a ``--sampler`` other than
the default, which it would not use.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from physics.numerics.checks import InputError


def add_adaptive_options(parser: argparse.ArgumentParser) -> None:
    """The adaptive options of ``dataset generate``."""
    group = parser.add_argument_group("adaptive design (--adaptive)")
    group.add_argument("--adaptive", action="store_true",
                       help="grow the design in batches where a GP's integrated variance falls most (IMSE), until "
                            "its leave-one-out Q2 reaches --target-q2 or --budget runs are spent; --n and --sampler "
                            "are then the initial design's")
    group.add_argument("--target-q2", type=float, default=0.999,
                       help="stop when the smallest leave-one-out Q2 of the learnt outputs reaches it")
    group.add_argument("--batch", type=int, default=8, help="points per batch")
    group.add_argument("--patience", type=int, default=2,
                       help="fits in a row whose leave-one-out Q2 must reach the target before the run stops")
    group.add_argument("--budget", type=int, default=200, help="most model runs, the initial design included")
    group.add_argument("--outputs", nargs="+",
                       help="outputs the GP learns and the stopping rule watches (default: the stiffness and "
                            "damping where the model has them, else all)")
    group.add_argument("--kernel", choices=("matern", "rbf"), default="matern", help="kernel of the design's GP")
    group.add_argument("--resume-from", type=Path, metavar="DATASET",
                       help="go on from the points and outputs of this dataset (an interrupted adaptive run, or any "
                            "dataset of the same space) instead of an initial design; they count towards --budget. "
                            "To write back to the same file, add --overwrite")
    parser.set_defaults(rewritable_inputs=("resume_from",))  # read whole first, then the output replaces it


def generate_adaptive(args, model, space, default_outputs: tuple[str, ...]) -> int:
    """Run the adaptive design of ``args`` and write it to ``args.output`` after every batch; the GP
    learns ``args.outputs``, else those of ``default_outputs`` the model has, else all its outputs."""
    from surrogates.provenance import code_version
    from uq.adaptive import AdaptiveSettings, adaptive_design
    from uq.datasets import output_lock
    from uq.protocols import ModelCall

    def outputs(names: list[str]) -> list[str]:
        preferred = [c for c in default_outputs if c in names]
        return list(args.outputs or preferred or [c for c in names if c != "iterations"])
    if args.resume_from and args.sampler != "sobol":
        raise InputError(f"--sampler {args.sampler} draws the initial design, which --resume-from replaces by the "
                         f"points of {args.resume_from}: give one of the two")
    description, version = ModelCall(model).describe(), code_version()
    written = {"runs": 0}
    initial = resumed(args.resume_from, space) if args.resume_from else None

    def save(result) -> None:
        dataset = result.dataset(description, version)
        if initial is not None:
            dataset.metadata["adaptive"]["resumed_from"] = {"path": str(args.resume_from),
                                                            "metadata": initial.metadata.get("adaptive")}
        dataset.save(args.output)
        written["runs"] = len(result.inputs)

    settings = AdaptiveSettings(target_q2=args.target_q2, batch=args.batch, budget=args.budget, n_initial=args.n,
                                kernel=args.kernel, patience=args.patience, chunk_size=args.chunk_size,
                                sampler=args.sampler)
    try:
        with output_lock(args.output):  # a second run on the same file stops before it writes
            result = adaptive_design(model, space, settings, seed=args.seed, outputs=outputs, scheduler=args.scheduler,
                                     initial=initial, progress=not args.no_progress, on_batch=save)
    except KeyboardInterrupt:
        if written["runs"]:
            print(f"interrupted: {args.output} holds the {written['runs']} runs of the batches finished "
                  "(a complete dataset)", file=sys.stderr)
        raise
    last, learnt = result.history.iloc[-1], list(result.surrogate.output_names_)
    reason = "the target Q2 was reached" if result.stopped == "target" else "the budget was spent"
    print(f"wrote {args.output}: {len(result.inputs)} points ({reason}: leave-one-out Q2 {last['q2_loo']:.6f} "
          f"of {learnt}, target {args.target_q2}), {result.inputs.shape[1]} inputs, "
          f"{result.outputs.shape[1]} outputs")
    return 0


def resumed(path: Path, space):
    """The dataset at ``path``, refused unless it was sampled over ``space``."""
    from uq.datasets import load

    dataset = load(path)
    if dataset.space is None or dataset.space.to_dict() != space.to_dict():
        raise InputError(f"{path} was not sampled over this space (--space or the model's default); "
                         "resume only a dataset of the same space")
    return dataset
