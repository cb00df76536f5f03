"""Benchmark: the drivetrain's modal analysis as users call it, against its own eigen-solves, and the veering study.

    python benchmarks/bench_drivetrain.py [--steps 200] [--threads 1] [--study]

Prints load steps per second, each with the load average at the time of its run, for

* the default ``DrivetrainModel.modal`` (exact state-space damping by the fast block of
  :mod:`physics.drivetrain.damping`), batched and called once per load step;
* the modal projection (``damped=False``, not exact: the damping is not proportional), the undamped
  sweep :func:`physics.drivetrain.modal.undamped_frequencies` (what the veering study calls) and the
  full state-space eigenproblem, batched;
* one load step at a time inside ``threadpool_limits`` (what a per-call BLAS limit costs: the
  modal analysis keeps one controller instead, :mod:`physics.drivetrain.threads`);
* the baseline of the same run: the eigen-solves alone that the default call cannot avoid, the
  stacked ``numpy.linalg.eigh`` of the standard-form K and the ``numpy.linalg.eig`` of the damping's
  exact block (2 b x 2 b), timed on the same matrices; the ratio default / eigen-solves says how
  much of the call is arithmetic it needs (1 = nothing else), and does not depend on the machine's
  speed as the rates do;
* with ``--study``: ``study veering`` with the defaults (wall and CPU seconds).

Goals: the default >= 300 load steps/s batched and >= 100/s one at a time; the veering study
<= 45 s on 2 cores. Timings on a shared machine are noisy: each figure is the best of 3 and is printed
with the load average (1 min) when it was taken; compare the ratios within one run.
"""
from __future__ import annotations

import argparse
import os
import tempfile
import time

import numpy as np
from threadpoolctl import threadpool_limits
from timing import best_rate

from physics.drivetrain import DrivetrainModel
from physics.drivetrain.damping import exact_block_size
from physics.drivetrain.modal import undamped_frequencies, undamped_modes


def load() -> str:
    return f"load {os.getloadavg()[0]:5.2f}"


def eigen_baseline(model: DrivetrainModel, T: np.ndarray) -> float:
    """Load steps/s of the default call's unavoidable eigen-solves on its own matrices: eigh of the
    standard-form L^-1 K L^-T, eig of the damping's exact state-space block (2 b x 2 b)."""
    asm = model.assemble(T)
    Linv = model.inverse_mass_factor
    Kt = Linv @ asm.K @ Linv.T
    Kt = 0.5 * (Kt + np.swapaxes(Kt, -1, -2))
    lam, phi = undamped_modes(asm.K, asm.M, Linv)
    b = exact_block_size(np.sqrt(lam) / (2 * np.pi))
    Cm = np.swapaxes(phi, 1, 2) @ asm.C @ phi
    A = np.zeros((T.size, 2 * b, 2 * b))  # the state matrix of block_eigenvalues
    A[:, :b, b:] = np.eye(b)
    A[:, b:, :b] = -lam[:, None, :b] * np.eye(b)
    A[:, b:, b:] = -0.5 * (Cm + np.swapaxes(Cm, 1, 2))[:, :b, :b]

    def solves():
        np.linalg.eigh(Kt)
        np.linalg.eig(A)

    return best_rate(solves, T.size)


def limited(model: DrivetrainModel, torque: float):
    """One load step inside ``threadpool_limits`` (which looks the BLAS libraries up at each entry)."""
    with threadpool_limits(limits=1, user_api="blas"):
        return model.modal(torque)


def study_seconds() -> tuple[float, float]:
    """(wall, CPU) seconds of ``study veering`` with the defaults, into a temporary folder."""
    from studies import veering

    with tempfile.TemporaryDirectory() as folder:
        wall, cpu = time.perf_counter(), time.process_time()
        veering.run(os.path.join(folder, "veering"), progress=False)
        return time.perf_counter() - wall, time.process_time() - cpu


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--threads", type=int, default=1, help="BLAS threads (default 1)")
    parser.add_argument("--study", action="store_true", help="also time study veering with the defaults")
    args = parser.parse_args(argv)
    model = DrivetrainModel.reference()
    low, high = model.torque_range
    T = np.linspace(low, high, args.steps)
    print(f"reference drivetrain, {model.n_dof} DOF, {args.steps} load steps, {args.threads} BLAS thread(s); "
          f"{load()} at start")
    with threadpool_limits(args.threads):
        model.modal(T[:2])  # warm the caches (reduction, springs, mass factor, rate constants)
        rows = []
        for name, call, n in (
            ("default modal(), batched", lambda: model.modal(T), T.size),
            ("default modal(), one load step at a time", lambda: [model.modal(t) for t in T[:40]], 40),
            ("  the same, each in threadpool_limits", lambda: [limited(model, t) for t in T[:40]], 40),
            ("modal projection, batched (inexact)", lambda: model.modal(T, damped=False), T.size),
            ("undamped_frequencies, batched (sweeps)", lambda: undamped_frequencies(model, T), T.size),
            ("full state-space, batched", lambda: model.modal(T[:40], damped="state-space"), 40),
            ("baseline: the eigen-solves alone, batched", lambda: None, 0),
        ):
            rate = eigen_baseline(model, T) if n == 0 else best_rate(call, n)
            rows.append((name, rate, load()))
    print("\n                                                      load steps/s")
    for name, rate, when in rows:
        print(f"  {name:<50s} {rate:10.1f}   {when}")
    default, single, limited_single, _, sweep, state_space, eigen = (r[1] for r in rows)
    print(f"  default / eigen-solves alone: {default / eigen:.2f}; one at a time / eigen-solves: {single / eigen:.2f}; "
          f"default / full state-space: {default / state_space:.2f}x; sweep / eigen-solves: {sweep / eigen:.2f}; "
          f"one at a time, kept BLAS controller / threadpool_limits per call: {single / limited_single:.2f}x")
    print(f"  goals: batched >= 300/s {'met' if default >= 300 else 'NOT met'}, "
          f"one at a time >= 100/s {'met' if single >= 100 else 'NOT met'}")
    if args.study:
        before = load()
        wall, cpu = study_seconds()
        print(f"\nstudy veering, defaults: {wall:.1f} s wall, {cpu:.1f} s CPU of this process "
              f"({before} before, {load()} after; goal <= 45 s on 2 cores: {'met' if wall <= 45 else 'NOT met'})")


if __name__ == "__main__":
    main()
