"""``twinrig study cage-fe``: the squirrel-cage FE study (see :mod:`studies.cage_fe`)."""
from __future__ import annotations

import sys

from physics.numerics.checks import InputError
from studies.cli.common import output_parser


def register(commands, studies) -> None:
    parser = output_parser(studies, "cage-fe",
                           "squirrel-cage FE: mesh convergence, beam-formula corrections, GP surrogate",
                           "output folder")
    parser.add_argument("--n-train", type=int, default=60,
                        help="FE runs to train the GP, at least 5; below about 40 its Q2 falls under 0.9 (default 60)")
    parser.add_argument("--n-test", type=int, default=20, help="held-out FE runs, at least 2 (default 20)")
    parser.add_argument("--levels", type=float, nargs=3, default=(1.0, 1.5, 2.0),
                        help="three mesh levels of the convergence study, coarse to fine (default 1 1.5 2)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the sampled geometries and of the GP")
    parser.set_defaults(func=_run)


def _run(args) -> int:
    from studies.cage_fe import run

    if args.n_train < 5 or args.n_test < 2:
        raise InputError(f"--n-train must be >= 5 and --n-test >= 2, got {args.n_train}, {args.n_test}")
    summary = run(args.output, n_train=args.n_train, n_test=args.n_test, levels=tuple(args.levels),
                  seed=args.seed)
    shares = ", ".join(f"{k} {v:+.1%}" for k, v in summary["compliance_shares"].items())
    print(f"K_sc of the reference cage: FE {summary['fe_N_per_m']:.4g} N/m (Richardson estimate "
          f"{summary['fe_richardson_N_per_m']:.4g}, observed order {summary['richardson_order']:.2f}), "
          f"[Flexible supports, Eq. 5] {summary['seed_eq5_N_per_m']:.4g} N/m")
    print(f"compliance added to the Euler-Bernoulli cage: {shares}")
    print(f"cage GP: Q2 = {summary['surrogate_q2_test']:.3f} on {summary['n_test']} held-out FE runs "
          f"(trained on {summary['n_train']})")
    for warning in summary["warnings"]:
        print(f"warning: {warning}", file=sys.stderr)
    print(f"all numbers in {args.output / 'summary.json'}; report.html beside it")
    return 0
