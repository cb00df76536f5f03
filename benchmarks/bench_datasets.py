"""Dataset throughput: in-process against a dask.distributed LocalCluster, side by side.

    python benchmarks/bench_datasets.py [--n 40000] [--chunk-size 2000] [--workers 2]

The baseline is the in-process run; the cluster run uses ``--workers`` worker processes with
one thread each (its start-up time is reported apart). Both produce the same dataset (checked).
"""
from __future__ import annotations

import argparse
import time

import pandas as pd

from physics.support.model import SupportModel
from uq.datasets import generate


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--n", type=int, default=40000)
    parser.add_argument("--chunk-size", type=int, default=2000)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    from distributed import Client, LocalCluster

    model = SupportModel.reference()
    space = model.default_space()
    generate(model, space, 200, progress=False)  # warm-up (imports, first-call caches)
    start = time.perf_counter()
    local = generate(model, space, args.n, chunk_size=args.chunk_size, progress=False)
    t_local = time.perf_counter() - start

    start = time.perf_counter()
    cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True, dashboard_address=None)
    with cluster, Client(cluster) as client:
        t_start = time.perf_counter() - start
        generate(model, space, 200, scheduler=client, progress=False)  # warm the workers
        start = time.perf_counter()
        remote = generate(model, space, args.n, chunk_size=args.chunk_size, scheduler=client, progress=False)
        t_remote = time.perf_counter() - start
    pd.testing.assert_frame_equal(local.outputs, remote.outputs, check_exact=True)

    print(f"{args.n} support-model points in chunks of {args.chunk_size} (outputs identical: yes)")
    print(f"{'run':<28} {'seconds':>8} {'points/s':>10} {'ratio':>6}")
    print(f"{'in-process (baseline)':<28} {t_local:>8.2f} {args.n / t_local:>10,.0f} {1.0:>6.2f}")
    label = f"LocalCluster {args.workers}x1 thread"
    print(f"{label:<28} {t_remote:>8.2f} {args.n / t_remote:>10,.0f} {t_local / t_remote:>6.2f}")
    print(f"cluster start-up {t_start:.1f} s (not counted above)")


if __name__ == "__main__":
    main()
