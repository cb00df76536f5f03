"""``twinrig study sobol-support`` (and the other UQ studies)."""
from __future__ import annotations

from pathlib import Path

from physics.numerics.checks import InputError
from studies.cli.common import output_parser
from studies.cli.configs import add_config, rig_of, support_of
from studies.cli.rig import add_conditions, conditions_of


def register(commands, studies) -> None:
    sobol = output_parser(studies, "sobol-support", "Sobol indices of K, C and f_n: model, GP and NN side by side",
                          "output folder (default out/sobol-support)", required=False,
                          default=Path("out/sobol-support"))
    sobol.add_argument("--n", type=int, default=8192,
                       help="Saltelli base sample size, a power of two, at least 128 (the convergence starts there)")
    sobol.add_argument("--n-gp", type=int, default=512, help="model runs the GP is trained on")
    sobol.add_argument("--n-nn", type=int, default=2000, help="model runs the NN ensemble is trained on")
    sobol.add_argument("--no-nn", action="store_true", help="leave the NN ensemble out (its fit takes minutes)")
    sobol.add_argument("--seed", type=int, default=0, help="seed of the samples and the surrogates")
    add_config(sobol)
    sobol.set_defaults(func=study_sobol_support)

    scatter = output_parser(studies, "scatter", "Monte Carlo scatter of identified K and C at the paper's conditions",
                            "output folder (default out/scatter)", required=False, default=Path("out/scatter"))
    scatter.add_argument("--n-chain", type=int, default=200, help="whole-chain rig runs per condition, at least 5")
    scatter.add_argument("--n-train", type=int, default=16,
                         help="clean rig runs per condition the GP is trained on, at least 5")
    scatter.add_argument("--n-surrogate", type=int, default=20000, help="surrogate samples per condition, at least 5")
    scatter.add_argument("--seed", type=int, default=0, help="seed of the samples and the sensor noise")
    add_config(scatter, "support and rig")
    add_conditions(scatter)
    scatter.set_defaults(func=study_scatter)


def study_sobol_support(args) -> int:
    from studies.sobol_support import run

    indices = run(args.output, n=args.n, n_gp=args.n_gp, n_nn=args.n_nn, nn=not args.no_nn, seed=args.seed,
                  model=support_of(args))
    table = indices.pivot_table(index=["output", "input"], columns="method", values="ST")
    print("total Sobol indices ST:")
    print(table.round(3).to_string())
    evaluations = indices.groupby("method").model_evaluations.first()
    print("\nmodel evaluations per method:")
    print(evaluations.to_string())
    print(f"\nfigures and tables in {args.output}/")
    return 0


def study_scatter(args) -> int:
    from studies.scatter import run
    from uq.montecarlo import SEED_CONDITIONS

    for name in ("n_chain", "n_train", "n_surrogate"):
        if getattr(args, name) < 5:
            raise InputError(f"--{name.replace('_', '-')} = {getattr(args, name)}: give at least 5")
    tables = run(args.output, n_chain=args.n_chain, n_train=args.n_train, n_surrogate=args.n_surrogate, seed=args.seed,
                 rig=rig_of(args), conditions=conditions_of(args, SEED_CONDITIONS))
    comparison = tables["comparison"]
    print("standard deviation of the identified K and C, surrogate against whole chain:")
    print(comparison[["temperature_C", "force_N", "output", "chain_mean", "chain_std", "surrogate_std",
                      "std_ratio", "same_samples_std_ratio"]].to_string(index=False, float_format="%.4g"))
    dominance = tables["dominance"]
    top = dominance[dominance.method == "surrogate"]
    top = top.loc[top.groupby(["condition", "output"]).share.idxmax()]
    print("\ndominant input (first-order variance share, surrogate):")
    print(top[["temperature_C", "force_N", "output", "input", "share"]].to_string(index=False, float_format="%.3f"))
    print(f"\nfigures and tables in {args.output}/")
    return 0
