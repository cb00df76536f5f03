"""Surrogate costs on the support model's six-input space (K and C, the default outputs).

    python benchmarks/bench_surrogates.py [--sizes 500 1000 2000] [--nn-n 2000] [--quick]

Prints the GP fit time per training size (with its ratio to the smallest size and to the
n^3 scaling), prediction throughput (mean and std) of the GP and of the NN ensemble against the
physics model's own throughput measured in the same run (the baseline), and the ensemble's
fit time. Single-threaded BLAS/torch (the defaults of the surrogates).
"""
from __future__ import annotations

import argparse
import time

from physics.support.model import SupportModel
from surrogates import EnsembleSurrogate, GPSurrogate
from surrogates.validation import validate
from uq.datasets import generate

KC = ["stiffness_N_per_m", "damping_Ns_per_m"]


def timed(function, *args, **kwargs):
    start = time.perf_counter()
    out = function(*args, **kwargs)
    return out, time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--sizes", type=int, nargs="+", default=[500, 1000, 2000])
    parser.add_argument("--nn-n", type=int, default=2000)
    parser.add_argument("--n-predict", type=int, default=20000)
    parser.add_argument("--quick", action="store_true", help="sizes 100 200, NN on 300 points")
    args = parser.parse_args()
    if args.quick:
        args.sizes, args.nn_n, args.n_predict = [100, 200], 300, 2000
    model = SupportModel.reference()
    space = model.default_space()
    test = generate(model, space, args.n_predict, sampler="random", seed=2026, progress=False)
    _, t_model = timed(model.evaluate, test.inputs)
    model_rate = len(test) / t_model
    print(f"baseline: physics model evaluate {model_rate:,.0f} points/s ({len(test)} points)")

    print("\nGP (Matern 5/2 ARD + white noise, one GP per output, 0 restarts, hyper-parameters on <= 1000 points)")
    print(f"{'n':>6} {'fit s':>8} {'x n0':>6} {'(n/n0)^3':>9} {'predict pts/s':>14} {'x model':>8} "
          f"{'Q2 K':>9} {'Q2 lnC':>9} {'cov95 K':>8}")
    first = None
    for n in args.sizes:
        train = generate(model, space, n, sampler="sobol", seed=0, progress=False)
        gp, t_fit = timed(GPSurrogate().fit, train.inputs, train.outputs[KC], space=space)
        _, t_pred = timed(gp.predict, test.inputs, return_std=True)
        metrics = validate(gp, test.inputs, test.outputs).metrics
        first = first or (n, t_fit)
        rate = len(test) / t_pred
        print(
            f"{n:>6} {t_fit:>8.2f} {t_fit / first[1]:>6.1f} {(n / first[0]) ** 3:>9.1f} {rate:>14,.0f} "
            f"{rate / model_rate:>8.2f} {metrics.loc[KC[0], 'q2']:>9.6f} {metrics.loc[KC[1], 'q2_latent']:>9.6f} "
            f"{metrics.loc[KC[0], 'coverage_95']:>8.3f}"
        )

    print(f"\nNN deep ensemble (5 members, 64x64 SiLU, early stopping) on {args.nn_n} points")
    train = generate(model, space, args.nn_n, sampler="sobol", seed=0, progress=False)
    nn, t_fit = timed(EnsembleSurrogate().fit, train.inputs, train.outputs[KC], space=space)
    _, t_pred = timed(nn.predict, test.inputs, return_std=True)
    metrics = validate(nn, test.inputs, test.outputs).metrics
    epochs = sum(nn.epochs_)
    print(f"fit {t_fit:.1f} s ({epochs} member-epochs, {1e3 * t_fit / epochs:.1f} ms each); "
          f"predict {len(test) / t_pred:,.0f} points/s = {len(test) / t_pred / model_rate:.2f} x model")
    print(f"Q2 K {metrics.loc[KC[0], 'q2']:.6f}, Q2 ln C {metrics.loc[KC[1], 'q2_latent']:.6f}, "
          f"coverage 95 % K {metrics.loc[KC[0], 'coverage_95']:.3f} C {metrics.loc[KC[1], 'coverage_95']:.3f}")


if __name__ == "__main__":
    main()
