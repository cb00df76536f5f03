"""Throughput of the support network: batched evaluation against a per-point Python loop.

    python benchmarks/bench_support.py [--n 100000] [--loop 300]

Prints operating points per second for ``n`` random points of the default space (fixed bearing
geometry, then the bearing gap varying per point) and for a loop that calls the same model one
point at a time (on ``loop`` of the points, the rate extrapolates), and their ratio. Goals:
1e6 points/s with fixed bearing geometry, 1e5 points/s with the gap varying, on one core.
Pin one core with OMP_NUM_THREADS=1 (numpy's element-wise kernels use one anyway).
"""
from __future__ import annotations

import argparse

import numpy as np
import pandas as pd
from timing import best_rate  # noqa: E402  (benchmarks/timing.py)

from physics.support import network
from physics.support.model import DEFAULT_RANGES, SupportModel


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=100_000)
    parser.add_argument("--loop", type=int, default=300)
    args = parser.parse_args(argv)
    rng = np.random.default_rng(0)
    points = pd.DataFrame({name: rng.uniform(*DEFAULT_RANGES[name], args.n) for name in DEFAULT_RANGES})
    fixed = points[["temperature_C", "force_N", "frequency_Hz"]]
    model = SupportModel.reference()
    model.evaluate(points.iloc[:10])  # build the bearing tables once (cached per geometry)

    batch_fixed = best_rate(lambda: model.evaluate(fixed), args.n)
    batch_gap = best_rate(lambda: model.evaluate(points), args.n)
    few = fixed.iloc[: args.loop]
    loop = best_rate(lambda: [network.solve(model, *row) for row in few.itertuples(index=False)], args.loop, repeats=1)
    print(f"points: {args.n} random points of the default space")
    print(f"batched, fixed bearing geometry : {batch_fixed:12,.0f} points/s   (goal 1e6)")
    print(f"batched, gap varying per point  : {batch_gap:12,.0f} points/s   (goal 1e5)")
    print(f"per-point Python loop           : {loop:12,.0f} points/s   ({args.loop} points)")
    print(f"ratio batched / loop            : {batch_fixed / loop:12,.0f} x")


if __name__ == "__main__":
    main()
