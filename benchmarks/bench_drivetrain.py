"""Benchmark: modal analysis of the reference drivetrain per load step, and batched eigen-solves.

    python benchmarks/bench_drivetrain.py [--steps 200] [--threads 1]

Prints load steps per second for
* the default ``modal()`` (exact state-space damping by the fast block of
  :mod:`physics.drivetrain.damping`), batched and called once per load step,
* side by side: the modal projection (not exact: the damping is not proportional) and the full
  state-space eigenproblem (the former default, the baseline of the damping), batched,
and, side by side, for the eigen-solve alone: numpy.linalg.eigh on the stacked (n, dof, dof)
standard-form batch against a loop of scipy.linalg.eigh(K, M) calls. Goals: the
default >= 200 load steps/s batched and >= 50/s one at a time.
"""
from __future__ import annotations

import argparse

import numpy as np
import scipy.linalg as sla
from threadpoolctl import threadpool_limits
from timing import best_rate

from physics.drivetrain import DrivetrainModel
from physics.drivetrain.modal import modal_analysis


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--threads", type=int, default=1, help="BLAS threads (default 1)")
    args = parser.parse_args(argv)
    model = DrivetrainModel.reference()
    low, high = model.torque_range
    T = np.linspace(low, high, args.steps)
    with threadpool_limits(args.threads):
        modal_analysis(model, T[:2], damped=False)  # warm the caches (reduction, springs)
        rows = [
            ("default modal(), batched", best_rate(lambda: modal_analysis(model, T), T.size)),
            ("default modal(), one load step at a time",
             best_rate(lambda: [modal_analysis(model, t) for t in T[:40]], 40)),
            ("modal projection, batched (inexact)", best_rate(lambda: modal_analysis(model, T, damped=False), T.size)),
            ("full state-space, batched (former default)",
             best_rate(lambda: modal_analysis(model, T[:40], damped="state-space"), 40, 1)),
        ]
        asm = model.assemble(T)
        L = np.linalg.cholesky(asm.M)
        Linv = sla.solve_triangular(L, np.eye(model.n_dof), lower=True)
        Kt = Linv @ asm.K @ Linv.T
        eig = [
            ("numpy.linalg.eigh on the stacked batch", best_rate(lambda: np.linalg.eigh(Kt), T.size)),
            ("loop of scipy.linalg.eigh(K_t) (standard form)", best_rate(lambda: [sla.eigh(k) for k in Kt], T.size)),
            (
                "loop of scipy.linalg.eigh(K, M) (generalised, baseline)",
                best_rate(lambda: [sla.eigh(k, asm.M) for k in asm.K], T.size),
            ),
        ]
    print(f"reference drivetrain, {model.n_dof} DOF, {args.steps} load steps, {args.threads} BLAS thread(s)")
    print("\nmodal analysis                                       load steps/s")
    for name, rate in rows:
        print(f"  {name:<50s} {rate:10.1f}")
    print(
        f"  default / full state-space: {rows[0][1] / rows[3][1]:.2f}x; default / projection: "
        f"{rows[0][1] / rows[2][1]:.2f}x; batched / loop: {rows[0][1] / rows[1][1]:.2f}x\n"
        f"  goals: batched >= 200/s {'met' if rows[0][1] >= 200 else 'NOT met'}, "
        f"single >= 50/s {'met' if rows[1][1] >= 50 else 'NOT met'}"
    )
    print("\neigen-solve alone                                    solves/s")
    for name, rate in eig:
        print(f"  {name:<55s} {rate:10.1f}")
    print(f"  batched numpy / scipy generalised loop: {eig[0][1] / eig[2][1]:.2f}x")


if __name__ == "__main__":
    main()
