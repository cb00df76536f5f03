"""Wall time to reach ST +- 0.01 on the support model: direct model against a GP surrogate.

    python benchmarks/bench_sobol.py [--n-train 512] [--target 0.01] [--max-n 131072] [--quick]

Both take the same path: Saltelli base sizes N = 256, 512, ... until the bootstrap half-width
(95 %) of every total index ST of K and C over the six inputs is below ``--target``; the wall
time counts every N tried. The direct model is evaluated at every Saltelli point (the
baseline); the GP is trained once on ``--n-train`` model runs (Sobol design), its time
including those runs and the fit. Prints both wall times, the model evaluations, the ratio,
and the largest |ST_GP - ST_direct| at the final N. Single-threaded BLAS (the GP's default).
"""
from __future__ import annotations

import argparse
import time

import numpy as np
import pandas as pd

from physics.support.model import SupportModel
from surrogates import GPSurrogate
from uq.datasets import generate
from uq.sobol import sobol_indices

KC = ["stiffness_N_per_m", "damping_Ns_per_m"]
CHUNK = 8192


def until_target(model, space, target: float, max_n: int, seed: int, outputs=None):
    """Double N from 256 until max ST_conf < target (or N > max_n): (result, wall s, evaluations, reached)."""
    start, evaluations, n = time.perf_counter(), 0, 256
    while True:
        result = sobol_indices(model, space, n=n, seed=seed, outputs=outputs, n_resamples=100)
        evaluations += result.n_evaluations
        half = float(result.ST_conf.max())
        print(f"    N = {n:6d}: max ST half-width {half:.4f}  ({time.perf_counter() - start:7.1f} s so far)")
        if half < target or 2 * n > max_n:
            return result, time.perf_counter() - start, evaluations, half < target
        n *= 2


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--n-train", type=int, default=512, help="model runs the GP is trained on")
    parser.add_argument("--target", type=float, default=0.01, help="half-width of every ST's interval")
    parser.add_argument("--max-n", type=int, default=131072, help="largest Saltelli base size tried")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--quick", action="store_true", help="target 0.03, 256 training runs")
    args = parser.parse_args()
    if args.quick:
        args.target, args.n_train = 0.03, 256
    model = SupportModel.reference()
    space = model.default_space()

    print(f"direct model (target ST +- {args.target}):")
    direct, t_direct, ev_direct, ok_direct = until_target(model, space, args.target, args.max_n, args.seed, KC)

    print(f"GP on {args.n_train} model runs:")
    start = time.perf_counter()
    train = generate(model, space, n=args.n_train, sampler="sobol", seed=args.seed + 1, progress=False)
    t_runs = time.perf_counter() - start
    gp = GPSurrogate().fit(train.inputs, train.outputs[KC], space=space)
    t_train = time.perf_counter() - start
    print(f"    training runs {t_runs:.2f} s, fit {t_train - t_runs:.1f} s")
    # in chunks: a (8192, runs) cross-covariance predicts 3x faster than one of (65536, runs)
    def gp_mean(X: np.ndarray) -> np.ndarray:
        chunks = [gp.predict(pd.DataFrame(x, columns=space.names))[KC].to_numpy() for x in np.array_split(
            X, max(1, len(X) // CHUNK))]
        return np.concatenate(chunks)

    through, t_gp, _, ok_gp = until_target(gp_mean, space, args.target, args.max_n, args.seed)
    t_gp += t_train

    diff = np.abs(through.ST - direct.ST).max() if through.n_base == direct.n_base else float("nan")
    print()
    print(f"{'':24s}{'direct':>12s}{'GP':>12s}")
    print(f"{'target reached':24s}{ok_direct!s:>12s}{ok_gp!s:>12s}")
    print(f"{'final base size N':24s}{direct.n_base:12d}{through.n_base:12d}")
    print(f"{'model evaluations':24s}{ev_direct:12d}{args.n_train:12d}")
    print(f"{'wall time [s]':24s}{t_direct:12.1f}{t_gp:12.1f}")
    print(f"speed-up (direct / GP wall time): {t_direct / t_gp:.1f}x; "
          f"model evaluations {ev_direct / args.n_train:.0f}x fewer")
    print(f"largest |ST_GP - ST_direct| at the final N: {diff:.4f}")
    # the GP's own cost (fit and predictions) against what the model runs it saves
    per_run = t_direct / ev_direct
    break_even = (t_gp - t_runs) / (ev_direct - args.n_train)
    print(f"model cost per evaluation {per_run * 1e6:.0f} us; the GP wins the wall time above "
          f"{break_even * 1e6:.0f} us per evaluation ({break_even / per_run:.1f}x this model's cost)")


if __name__ == "__main__":
    main()
