"""Benchmark: rig runs a multi-fidelity surrogate saves against a rig-only GP.

    nice python benchmarks/bench_multifidelity.py [--seeds 5] [--pool 128] [--test 256] [--quick]

Per seed a scrambled Sobol design of ``--pool`` clean rig runs over the rig box
(:func:`studies.multifidelity_runs.rig_space`; its first n runs are the design of size n); a fixed
test set of ``--test`` random rig runs. The rig-only GP at n_H = 16, 32, 64, 128 runs and each
multi-fidelity variant (AR(1) or NARGP, on the rig's harmonic balance or on the support network)
at n_H' = 3 ... 64 runs are scored by the held-out RMSE of ln K and ln C; the smallest n_H' whose
error is at most the rig-only GP's for both K and C matches it, and n_H / n_H' is the saving.
Goal: a ratio of at least 3 on every seed. The low fidelity's own evaluations are counted apart
(one per training run and per prediction; microseconds each). Also printed: the cost of a rig run,
of the low fidelities and of a prediction, measured in the same run.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # this checkout's packages first

from timing import best_rate

from studies.multifidelity_runs import VARIANTS, acceptance, make, rig_runs, rig_space
from surrogates.multifidelity import rig_harmonic_balance, support_network


def costs(n_points: int = 4096) -> pd.DataFrame:
    """Points per second of the low fidelities and of the surrogates' prediction with std."""
    space = rig_space()
    X = space.sample(n_points, sampler="random", seed=1)
    train, _ = rig_runs(space, 16, seed=0)
    rows = [{"what": "support network (low fidelity)", "points_per_s": best_rate(lambda: support_network(X), len(X))},
            {"what": "harmonic balance (low fidelity)", "points_per_s": best_rate(lambda: rig_harmonic_balance(X),
                                                                                   len(X))}]
    for name in VARIANTS:
        start = time.perf_counter()
        model = make(name).fit(train.inputs, train.outputs, space=space)
        fit = time.perf_counter() - start
        rate = best_rate(lambda model=model: model.predict(X, return_std=True), len(X))
        rows.append({"what": f"{name}, 16 runs: prediction with std", "points_per_s": rate, "fit_s": fit})
    return pd.DataFrame(rows)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--pool", type=int, default=128, help="Sobol rig runs per seed (the largest n_H)")
    parser.add_argument("--test", type=int, default=256, help="random held-out rig runs")
    parser.add_argument("--quick", action="store_true", help="2 seeds, pool 64, test 64, harmonic balance only")
    args = parser.parse_args(argv)
    variants = tuple(VARIANTS)
    if args.quick:
        args.seeds, args.pool, args.test = 2, 64, 64
        variants = ("rig-only GP", "AR(1), harmonic balance", "NARGP, harmonic balance")
    pd.set_option("display.width", 200)
    start = time.perf_counter()
    result = acceptance(seeds=tuple(range(args.seeds)), n_pool=args.pool, n_test=args.test, variants=variants)
    c = result["costs"].iloc[0]
    print(f"rig chain: {int(c.rig_runs)} clean runs in {c.rig_wall_s:.1f} s, {c.rig_s_per_run:.3f} s per run "
          f"(one batch; the machine is shared, times carry the load)\n")
    curves = result["curves"]
    table = curves.groupby(["variant", "rig_runs"], sort=False).agg(
        seeds=("seed", "nunique"), rmse_lnK_mean=("rmse_lnK", "mean"), rmse_lnK_max=("rmse_lnK", "max"),
        rmse_lnC_mean=("rmse_lnC", "mean"), rmse_lnC_max=("rmse_lnC", "max"), fit_s=("fit_s", "mean"))
    print("held-out RMSE of ln K and ln C (relative errors) over the seeds:")
    print(table.to_string(float_format="%.2e"))
    print("\nrig runs saved (n_H / smallest matching n_H'), per variant and rig-only size, over the seeds:")
    print(result["summary"].to_string(index=False, float_format="%.3g"))
    ratios = result["ratios"]
    per_seed = ratios.pivot_table(index=["variant", "rig_only_runs"], columns="seed", values="ratio", sort=False)
    print("\nratio per seed (NaN: not matched within n_H' <= pool / 2):")
    print(per_seed.to_string(float_format="%.3g"))
    best = ratios[ratios.variant == "AR(1), harmonic balance"]
    ok = bool(len(best)) and bool((best.ratio >= 3).all())
    print(f"\ngoal (ratio >= 3 on every seed and n_H, AR(1) on the harmonic balance): {'met' if ok else 'MISSED'}; "
          f"min ratio {best.ratio.min():.3g}")
    print("\ncosts measured in this run:")
    print(costs().to_string(index=False, float_format="%.4g"))
    print(f"\ntotal {time.perf_counter() - start:.0f} s")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
