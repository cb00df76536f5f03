"""Benchmark: rig-seconds simulated per wall-second, batch of 256 conditions at the 5120 Hz output.

    python benchmarks/bench_rig.py [--batch 256] [--duration 0.05]

Throughput = batch x simulated seconds (start-up included) / wall seconds. The baseline is the same
integrator run one condition at a time (a Python loop over conditions), timed in the same run
on a few conditions. Goal: 10 rig-seconds per wall-second or more.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # this checkout's packages first

from physics.rig import Rig, harmonic_balance, simulate


def conditions(n: int, rng: np.random.Generator) -> dict:
    """Seed-range conditions: 30-100 degC, 500-3200 N, 20-320 Hz.

    Kept: those whose journal orbit stays below eps 0.9 and whose bearing orbit exceeds the balls'
    contact onset by half (below, at about 150 Hz and up, the orbit is inside the 6 um gap: the
    shaft floats or grazes a few balls, a rattling the first harmonic does not describe).
    """
    rig = Rig()
    out = {"temperature_C": [], "force_N": [], "frequency_Hz": []}
    while len(out["force_N"]) < n:
        c = dict(temperature_C=rng.uniform(30, 100, 4 * n), force_N=rng.uniform(500, 3200, 4 * n),
                 frequency_Hz=rng.uniform(20, 320, 4 * n))
        hb = harmonic_balance(rig, c)
        onset = rig.support.bearing.contact_onset()
        keep = (hb.converged & (np.abs(hb.journal_phasor) / rig.support.sfd.c < 0.9)
                & (np.abs(hb.shaft_phasor - hb.journal_phasor) > 1.5 * onset))
        for k in out:
            out[k].extend(c[k][keep].tolist())
    return {k: np.array(v[:n]) for k, v in out.items()}


def run(rig: Rig, cond: dict, duration: float) -> tuple[float, float]:
    """Throughput (rig-seconds per wall-second, start-up and set-up included) and the wall time."""
    t0 = time.perf_counter()
    record = simulate(rig, cond, duration)
    wall = time.perf_counter() - t0
    n = cond["force_N"].size
    return n * (duration + rig.settle_s) / wall, wall, record.substeps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch", type=int, default=256)
    parser.add_argument("--duration", type=float, default=0.05, help="recorded seconds (default 0.05)")
    parser.add_argument("--baseline", type=int, default=3, help="conditions run one at a time for the baseline")
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    cond = conditions(args.batch, rng)
    for label, rig in (("nonlinear rig (Hertz balls, pi film, thermal)", Rig(settle_s=0.01)),
                       ("linear laws (constant K_b, K_sfd, C_sfd)", Rig(bearing_law="linear", film_law="linear",
                                                                        thermal=False, settle_s=0.01))):
        batch_rate, wall, substeps = run(rig, cond, args.duration)
        loop_time = 0.0
        for k in range(args.baseline):  # the baseline: one condition at a time
            one = {name: values[k:k + 1] for name, values in cond.items()}
            loop_time += run(rig, one, args.duration)[1]
        loop_rate = args.baseline * (args.duration + rig.settle_s) / loop_time
        print(f"{label}: batch {args.batch}, {substeps} steps per sample: {batch_rate:.2f} rig-s per wall-s "
              f"({wall:.1f} s wall); "
              f"one at a time: {loop_rate:.3f} rig-s per wall-s; ratio {batch_rate / loop_rate:.1f}x; goal 10")


if __name__ == "__main__":
    main()
