"""``twinrig study multifidelity``: Sobol indices and Monte Carlo scatter of the rig-identified K and C
through a multi-fidelity surrogate of the rig chain (:mod:`studies.multifidelity`)."""
from __future__ import annotations

from pathlib import Path

from studies.cli.common import output_parser
from studies.cli.configs import add_config, rig_of


def register(commands, studies) -> None:
    study = output_parser(studies, "multifidelity",
                          "rig-identified K and C through a multi-fidelity surrogate: Sobol indices, MC scatter",
                          "output folder (default out/multifidelity)", required=False,
                          default=Path("out/multifidelity"))
    study.add_argument("--n-rig", type=int, default=16, help="rig runs (Sobol design) the surrogate is trained on")
    study.add_argument("--n-test", type=int, default=64, help="random held-out rig runs of the check")
    study.add_argument("--low-fidelity", choices=("rig-harmonic-balance", "support-network"),
                       default="rig-harmonic-balance",
                       help="the cheap model, evaluated directly (default rig-harmonic-balance; see the docs)")
    study.add_argument("--method", choices=("ar1", "nargp"), default="ar1",
                       help="AR(1) co-kriging or NARGP (benchmarks/bench_multifidelity.py compares them)")
    study.add_argument("--n-sobol", type=int, default=1024, help="Saltelli base sample size, a power of two")
    study.add_argument("--n-mc", type=int, default=5000, help="Monte Carlo samples per condition, at least 5")
    study.add_argument("--n-chain", type=int, default=20,
                       help="whole-chain rig runs per condition the scatter is checked against, at least 5")
    study.add_argument("--seed", type=int, default=0, help="seed of the designs, the samples and the sensor noise")
    study.add_argument("--no-progress", action="store_true", help="hide the rig's progress bars")
    add_config(study, "support and rig")
    study.set_defaults(func=study_multifidelity)


def study_multifidelity(args) -> int:
    from studies.multifidelity import run

    tables = run(args.output, n_rig=args.n_rig, n_test=args.n_test, low_fidelity=args.low_fidelity,
                 method=args.method, n_sobol=args.n_sobol, n_mc=args.n_mc, n_chain=args.n_chain, seed=args.seed,
                 progress=not args.no_progress, rig=rig_of(args))
    holdout = tables["holdout"]
    print("held-out rig runs (relative RMSE, Q2, coverage of the 95 % interval):")
    print(holdout[["model", "output", "rel_rmse", "q2", "coverage_95"]].to_string(index=False, float_format="%.3g"))
    indices = tables["indices"]
    print("\ntotal Sobol indices ST:")
    print(indices.pivot_table(index=["output", "input"], columns="method", values="ST").round(3).to_string())
    costs = tables["costs"].iloc[0]
    print(f"\n{costs['use']} used: {costs['n_evaluations']} evaluations, {costs['direct_s']:.3g} s through the rig "
          f"chain against {costs['surrogate_s']:.3g} s through the surrogate (break-even after "
          f"{costs['break_even']:.3g} evaluations)")
    print(f"\nfigures and tables in {args.output}/")
    return 0
