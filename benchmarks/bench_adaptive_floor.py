"""The rig chain's numerical floor: how rough its K and C are at the level a GP's Q2 would see.

A Sobol design's held-out Q2 stalls where the response is rough at the level of its error (the
coarse cage FE's mesh changes with the geometry: ``benchmarks/bench_adaptive.py``). Whether the
rig's whole chain (:func:`uq.montecarlo.rig_identify` over ``bench_adaptive``'s rig space) has
such a floor is measured here directly, every figure relative to the output's standard deviation
over the box (63 random conditions), so that its square is the floor on ``1 - Q2``:

1. record length: the physical K and C do not depend on it; the chain's spread over 65 record
   lengths 0.25-0.5 s (every 20th sample count at 5120 Hz) at the box's centre is the
   identification's record-length error (leakage, the start-up transient, the fit window);
2. smoothness: 64 conditions on a line through the centre along the temperature and along the
   force; the residual of a Chebyshev fit of degree 12-20 (where it stops falling) is the
   roughness of the chain (tolerances of the thermal fixed point and the Newton steps, round-off);
3. batch company: the chain takes its integration steps per sample from the batch's stiffest
   condition (two over most of the box, three at its hot, high-force, soft-cage corners); the 63
   box conditions run again together with one such corner give each condition's K and C at three
   steps instead of two: what a condition's value changes by with the batch it runs in;
4. ``--substeps``: the integration error, K and C at the default steps (the batch's stiffest
   condition decides; two per sample over this box) against 16 steps per sample. The same step
   count for every condition of the box makes it a smooth bias, no roughness, but it says how
   close the chain is to its converged values.

Run ``python benchmarks/bench_adaptive_floor.py [--substeps]`` (three batches, about 1 min; with
``--substeps`` about 4 min more).

Measured on 2026-12-16 (two shared cores, load 3-7; each figure over the box std, K 3.55e6 N/m,
C 5866 N s/m):

    test                                      K (stiffness)   C (damping)
    record length 0.25-0.5 s, std             2.0e-8          6.1e-9
    line in temperature, Chebyshev residual   1.2e-8          3.2e-8     (degree 16; 5e-7 / 4e-6 at degree 8)
    line in force, Chebyshev residual         1.6e-8          2.4e-8
    batch with a stiff corner, rms (max)      2.0e-3 (3.4e-3) 2.4e-3 (4.3e-3)
    substeps 2 (default here) vs 16, rms      4.1e-3          5.0e-3     (max 6.9e-4 / 2.7e-3 of K / C itself)
    substeps 4 vs 16, rms                     1.3e-3          1.5e-3
    substeps 8 vs 16, rms                     2.4e-4          2.8e-4

So at fixed steps the chain is smooth to about 3e-8 of its spread (a floor on ``1 - Q2`` near
1e-15). Its floor is the batch: a condition run beside a stiff corner is integrated at three
steps, elsewhere at two, and moves by 2e-3 of the spread (rms): ``1 - Q2`` of 4e-6 (K) and 6e-6
(C) between data run in different batches. That is where the Sobol designs of seeds 1 and 4 at
n = 128 stalled (1 - Q2 5e-6 / 9e-6: their batch held a stiff corner, the test set's did not)
and where the adaptive designs stalled (1-2e-6: batches of 8 at two or three steps). The
benchmark therefore runs the chain at three steps for every batch (``bench_adaptive.RIG_SUBSTEPS``;
the chain's own choice is the case ``rig-auto``). The integration error left (0.4-0.5 % of the
spread at two steps against 16) is a smooth bias, which the GP learns as part of the function.

Since commit a4c0951 the chain takes each condition's own step count (``physics/rig/simulation.py``),
so test 3 gives round-off (a condition in a batch equals its lone run to ~1e-15,
``tests/physics/rig/test_simulation.py::test_a_condition_runs_the_same_whatever_its_batch``); the
table above was measured before. The chain's own choice is still not smooth over the box: where the
count steps from two to three (the hot corners), K and C jump by about the 2e-3 of the spread that
test 3 measured, so surrogates of the chain are best trained at a fixed count (``RIG_SUBSTEPS``).
"""
from __future__ import annotations

import argparse
import time

import numpy as np
import pandas as pd
from numpy.polynomial import chebyshev

from benchmarks.bench_adaptive import cases

FS = 5120.0  # the rig's sample rate (physics.rig.model.SAMPLE_RATE_HZ)
DEGREES = (8, 12, 16, 20)


def centre(space) -> dict:
    return {n: (space[n].value if space[n].distribution == "fixed" else 0.5 * (space[n].low + space[n].high))
            for n in space.names}


def chebyshev_residual(x: np.ndarray, y: np.ndarray, degree: int) -> float:
    """RMS residual of a least-squares Chebyshev fit of ``degree`` to y(x)."""
    u = 2.0 * (x - x.min()) / np.ptp(x) - 1.0
    return float(np.sqrt(np.mean((y - chebyshev.chebval(u, chebyshev.chebfit(u, y, degree))) ** 2)))


def main(argv=None) -> pd.DataFrame:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--substeps", action="store_true", help="also the integration error (about 4 min)")
    args = parser.parse_args(argv)
    case = cases()["rig-auto"]  # the chain's own choice of steps: what the floor is measured on
    model, space, outputs = case.model(), case.space, list(case.outputs)
    mid = centre(space)
    lengths = np.arange(1280, 2561, 20) / FS  # 65 record lengths 0.25-0.5 s
    box = space.sample(63, sampler="random", seed=1).reset_index(drop=True)
    first = pd.concat([pd.DataFrame([{**mid, "record_length_s": v} for v in lengths]), box], ignore_index=True)
    start = time.perf_counter()
    out = model.evaluate(first)
    along_L, at_box = out.iloc[: len(lengths)], out.iloc[len(lengths):].reset_index(drop=True)
    std = at_box[outputs].std()
    rows = [dict(test="record length std", **{c: along_L[c].std() / std[c] for c in outputs})]
    lines = {name: np.linspace(space[name].low, space[name].high, 64) for name in ("temperature_C", "force_N")}
    second = pd.DataFrame([{**mid, name: v} for name, x in lines.items() for v in x])
    out = model.evaluate(second)
    for i, (name, x) in enumerate(lines.items()):
        part = out.iloc[64 * i: 64 * (i + 1)]
        for degree in DEGREES:
            rows.append(dict(test=f"line {name}, Chebyshev {degree}",
                             **{c: chebyshev_residual(x, part[c].to_numpy(), degree) / std[c] for c in outputs}))
    stiff = {**mid, "temperature_C": space["temperature_C"].high, "force_N": space["force_N"].high,
             "clearance_m": space["clearance_m"].low, "cage_stiffness_N_per_m": space["cage_stiffness_N_per_m"].low}
    out = model.evaluate(pd.concat([box, pd.DataFrame([stiff])], ignore_index=True)).iloc[:-1]
    diff = out[outputs] - at_box[outputs]
    rows.append(dict(test="batch with a stiff corner, rms",
                     **{c: np.sqrt(np.mean(diff[c] ** 2)) / std[c] for c in outputs}))
    rows.append(dict(test="batch with a stiff corner, max", **{c: np.abs(diff[c]).max() / std[c] for c in outputs}))
    if args.substeps:
        from uq.montecarlo import rig_identify

        runs = {s: rig_identify(box, model.rig.with_(substeps=s)) for s in (4, 8, 16)}
        for s in (4, 8):
            rows.append(dict(test=f"substeps {s} vs 16, rms",
                             **{c: np.sqrt(np.mean((runs[s][c] - runs[16][c]) ** 2)) / std[c] for c in outputs}))
        rows.append(dict(test="substeps default vs 16, rms",
                         **{c: np.sqrt(np.mean((at_box[c] - runs[16][c]) ** 2)) / std[c] for c in outputs}))
    table = pd.DataFrame(rows).set_index("test")
    print(f"rig chain: {time.perf_counter() - start:.0f} s; each figure over the output's std over the box "
          f"(K {std[outputs[0]]:.4g} N/m, C {std[outputs[1]]:.4g} N s/m)")
    print(table.to_string(float_format=lambda v: f"{v:.2e}"))
    return table


if __name__ == "__main__":
    main()
