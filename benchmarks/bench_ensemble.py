"""Training the 5-member NN ensemble as one batch against training one member.

    python benchmarks/bench_ensemble.py [--n 2000] [--epochs 60] [--quick]

Baseline, measured in the same run: one member alone, the plain torch way the ensemble used to
train each member (an ``nn.Sequential`` MLP 6-64-64-2 with SiLU, ``torch.optim.Adam``, mini-batches
of 64, the same epochs and data). Against it: ``EnsembleSurrogate(n_members=5)`` fitted with the
same epochs (early stopping off: patience > epochs, so both run every epoch), which includes the
validation passes and the calibration. Acceptance: the 5-member fit takes at most 2x the one member.
``--threads`` torch threads for both (default 1); timings on a shared machine are noisy, best of ``--repeats``
(the member and the ensemble alternate). Each precision of ``--dtypes`` times both in that precision.
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import torch

from physics.support.model import SupportModel
from surrogates import EnsembleSurrogate
from surrogates.ensemble import TrainingSettings
from surrogates.validation import validate
from uq.datasets import generate

KC = ["stiffness_N_per_m", "damping_Ns_per_m"]


def one_member(x: torch.Tensor, t: torch.Tensor, epochs: int, batch_size: int = 64, seed: int = 0) -> float:
    """Seconds to train one MLP for ``epochs`` epochs (the per-member loop of the former ensemble),
    in the precision of ``x``."""
    generator = torch.Generator().manual_seed(seed)
    net = torch.nn.Sequential(torch.nn.Linear(x.shape[1], 64), torch.nn.SiLU(), torch.nn.Linear(64, 64),
                              torch.nn.SiLU(), torch.nn.Linear(64, t.shape[1])).to(x.dtype)
    optimiser = torch.optim.Adam(net.parameters(), lr=3e-3)
    start = time.perf_counter()
    for _ in range(epochs):
        for batch in torch.randperm(len(x), generator=generator).split(batch_size):
            optimiser.zero_grad()
            torch.mean((net(x[batch]) - t[batch]) ** 2).backward()
            optimiser.step()
        with torch.no_grad():  # the validation pass each epoch, as the ensemble does
            torch.mean((net(x[:400]) - t[:400]) ** 2)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--n", type=int, default=2000)
    parser.add_argument("--epochs", type=int, default=60)
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--threads", type=int, default=1, help="torch threads of both (default 1)")
    parser.add_argument("--dtypes", nargs="+", choices=("float32", "float64"), default=["float32", "float64"],
                        help="precisions, each for both the member and the ensemble (default: both)")
    parser.add_argument("--quick", action="store_true", help="400 points, 10 epochs")
    args = parser.parse_args()
    if args.quick:
        args.n, args.epochs = 400, 10
    torch.set_num_threads(args.threads)
    model = SupportModel.reference()
    space = model.default_space()
    train = generate(model, space, args.n, sampler="sobol", seed=0, progress=False)
    test = generate(model, space, 2000, sampler="random", seed=2026, progress=False)
    latent = np.log(train.outputs[KC].to_numpy())
    x64 = torch.as_tensor(2 * np.random.default_rng(0).uniform(size=(int(0.8 * args.n), 6)) - 1)
    t64 = torch.as_tensor(((latent - latent.mean(0)) / latent.std(0))[: len(x64)])
    print(f"{args.n} points, {args.epochs} epochs, {args.threads} torch thread(s), best of {args.repeats}")
    for dtype in args.dtypes:
        x, t = x64.to(getattr(torch, dtype)), t64.to(getattr(torch, dtype))
        t_one, t_five = np.inf, np.inf
        for repeat in range(args.repeats):  # interleaved, so that a change of load hits both
            t_one = min(t_one, one_member(x, t, args.epochs, seed=repeat))
            start = time.perf_counter()
            training = TrainingSettings(max_epochs=args.epochs, patience=args.epochs + 1)
            nn = EnsembleSurrogate(n_members=5, training=training, n_threads=args.threads, dtype=dtype)
            nn.fit(train.inputs, train.outputs[KC], space=space)
            t_five = min(t_five, time.perf_counter() - start)
        metrics = validate(nn, test.inputs, test.outputs).metrics
        print(f"{dtype}: one member (plain torch loop) {t_one:6.2f} s, 5-member ensemble (one batch) {t_five:6.2f} s, "
              f"ratio {t_five / t_one:.2f} (acceptance <= 2; a loop over 5 members: ~{5 * t_one:.1f} s)")
        print(f"{dtype}: ensemble Q2 K {metrics.loc[KC[0], 'q2']:.5f}, Q2 ln C {metrics.loc[KC[1], 'q2_latent']:.5f}, "
              f"coverage 95 % K {metrics.loc[KC[0], 'coverage_95']:.3f}, C {metrics.loc[KC[1], 'coverage_95']:.3f}")
    print("load average", Path("/proc/loadavg").read_text().split()[:3])


if __name__ == "__main__":
    main()
