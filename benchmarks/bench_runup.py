"""Run-up of the reference drivetrain: simulated time against wall time.

    python benchmarks/bench_runup.py [--duration 10] [--fs 20000] [--substeps 16] [--baseline 0.05] [--scheduled 1]

Simulates the run-up of [E-bike drive units, Sec. 2.4] (0 -> 5000 1/min in ``duration`` s, 20 kHz
output, motor ripple and mesh orders) of ``DrivetrainModel.reference()`` at 5 N m and prints the wall time, the ratio of
simulated to wall time, and the same for a simple baseline measured in this run: plain
generalised-alpha steps (one LU solve per step, the path used when K changes along the run) over
``baseline`` s of the same run-up, and the run with K, C following a torque ramp 5 -> 80 N m
(held for 10 ms each) over ``scheduled`` s. Goal: 10 s in under 5 minutes on 2 cores; the paper's
commercial HHT solver needed 19 h 34 min for 10 s.
"""
from __future__ import annotations

import argparse
import time

from physics.drivetrain import DrivetrainModel
from physics.drivetrain.runup import Excitation, Ramp, drivetrain_drive, drivetrain_schedule, simulate_runup

SEED_WALL_S = 19 * 3600 + 34 * 60  # [E-bike drive units]: 10 s of run-up in MSC Adams (HHT)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=10.0, help="simulated time [s]")
    parser.add_argument("--fs", type=float, default=20_000.0, help="output rate [Hz]")
    parser.add_argument("--substeps", type=int, default=16, help="integration steps per output sample")
    parser.add_argument("--baseline", type=float, default=0.05, help="simulated time of the stepped baseline [s]")
    parser.add_argument(
        "--scheduled", type=float, default=1.0, help="simulated time with K, C following a torque ramp [s]"
    )
    args = parser.parse_args(argv)
    model = DrivetrainModel.reference()
    drive = drivetrain_drive(model, 5.0)
    ramp = Ramp(0.0, 5000.0, 0.0, args.duration)

    start = time.perf_counter()
    run = simulate_runup(drive, ramp, Excitation(), fs_Hz=args.fs, substeps=args.substeps, progress=True)
    wall = time.perf_counter() - start

    short = Ramp(0.0, 5000.0, 0.0, args.duration, duration_s=args.baseline)
    start = time.perf_counter()
    simulate_runup(
        drive, short, Excitation(), fs_Hz=args.fs, substeps=args.substeps, schedule=lambda t: (drive.K, drive.C)
    )
    base_wall = time.perf_counter() - start

    start = time.perf_counter()
    ramp_torque = drivetrain_schedule(model, [5.0, 80.0], [0.0, args.duration])  # 5 -> 80 N m over the run
    part = Ramp(0.0, 5000.0, 0.0, args.duration, duration_s=args.scheduled)
    simulate_runup(
        drive, part, Excitation(), fs_Hz=args.fs, substeps=args.substeps, schedule=ramp_torque, update_s=0.01
    )
    sched_wall = time.perf_counter() - start

    steps = (run.t.size - 1) * args.substeps
    print(f"model: reference drivetrain, {model.n_dof} DOF, 5 N m; {args.duration:g} s at {args.fs:g} Hz output, "
          f"{args.substeps} steps per sample ({steps:,} steps, h = {1 / (args.fs * args.substeps):.3g} s)")
    print(f"lifted constant-step recursion : wall {wall:8.1f} s   simulated / wall {args.duration / wall:8.3f}   "
          f"{steps / wall:12,.0f} steps/s   (goal: wall < 300 s)")
    print(
        f"plain stepped baseline         : wall {base_wall:8.1f} s for {args.baseline:g} s   simulated / wall "
        f"{args.baseline / base_wall:8.4f}   "
        f"ratio lifted / stepped {(args.duration / wall) / (args.baseline / base_wall):8.1f} x"
    )
    print(f"K, C along 5 -> 80 N m (10 ms): wall {sched_wall:8.1f} s for {args.scheduled:g} s   simulated / wall "
          f"{args.scheduled / sched_wall:8.4f}")
    print(f"seed (MSC Adams HHT, 4 cores)  : wall {SEED_WALL_S:8.0f} s   simulated / wall {10.0 / SEED_WALL_S:8.6f}   "
          f"ratio this / seed {(args.duration / wall) / (10.0 / SEED_WALL_S):8.0f} x")


if __name__ == "__main__":
    main()
