"""Throughput of the support network: the public call, the solver alone, and a per-point Python loop.

    python benchmarks/bench_support.py [--n 100000] [--loop 300] [--repeats 5]

Prints operating points per second on one thread (numpy's and torch's pools limited to 1 by
threadpoolctl) for ``n`` random points of the default space (six columns, the bearing gap,
clearance and cage stiffness varying per point) through the public call
``SupportModel.reference().evaluate(df)`` and through the solver alone
(``physics.support.network.solve`` on the same arrays), side by side with their ratio; then the
same with fixed bearing geometry (three columns), and a loop that calls the model one point at a
time (on ``loop`` points, the rate extrapolates). Goals: the public call on the default space
>= 5e5 points/s on one core, 1e6 points/s with fixed geometry, and the public call
within 10 % of the solver alone.
"""
from __future__ import annotations

import argparse

import numpy as np
import pandas as pd
from threadpoolctl import threadpool_limits
from timing import best_rate

from physics.support import network
from physics.support.model import DEFAULT_RANGES, SupportModel


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=100_000)
    parser.add_argument("--loop", type=int, default=300)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args(argv)
    rng = np.random.default_rng(0)
    points = pd.DataFrame({name: rng.uniform(*DEFAULT_RANGES[name], args.n) for name in DEFAULT_RANGES})
    fixed = points[["temperature_C", "force_N", "frequency_Hz"]]
    model = SupportModel.reference()
    model.evaluate(points.iloc[:10])  # build the bearing tables once (cached per geometry)
    arrays = {k: points[k].to_numpy() for k in points.columns}
    fixed_arrays = {k: arrays[k] for k in fixed.columns}
    with threadpool_limits(limits=1):
        public = best_rate(lambda: model.evaluate(points), args.n, args.repeats)
        solver = best_rate(lambda: network.solve(model, **arrays), args.n, args.repeats)
        public_fixed = best_rate(lambda: model.evaluate(fixed), args.n, args.repeats)
        solver_fixed = best_rate(lambda: network.solve(model, **fixed_arrays), args.n, args.repeats)
        few = fixed.iloc[: args.loop]
        loop = best_rate(lambda: [network.solve(model, *row) for row in few.itertuples(index=False)], args.loop,
                         repeats=1)
    print(f"points: {args.n} random points of the default space, one thread, best of {args.repeats}")
    print(f"default space, public evaluate(df)  : {public:12,.0f} points/s   (goal 5e5)")
    print(f"default space, solver alone          : {solver:12,.0f} points/s   (public / solver {public / solver:.2f})")
    print(f"fixed geometry, public evaluate(df) : {public_fixed:12,.0f} points/s   (goal 1e6)")
    print(f"fixed geometry, solver alone         : {solver_fixed:12,.0f} points/s   "
          f"(public / solver {public_fixed / solver_fixed:.2f})")
    print(f"per-point Python loop                : {loop:12,.0f} points/s   ({args.loop} points)")
    print(f"ratio batched / loop                 : {public_fixed / loop:12,.0f} x")


if __name__ == "__main__":
    main()
