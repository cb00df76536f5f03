"""The adaptive-sampling experiment (slow): runs an adaptive design needs to reach a Sobol design's
held-out Q2, over five seeds (benchmarks/bench_adaptive.py; the measured tables are in its docstring).

The issue asks for 2x fewer runs; measured, the IMSE design saves 1.1x (support network, n = 64) to
1.8x (coarse cage FE, n = 64), 2.8x only on the cage at n = 128 (too dear for a test), none at
n = 16-32 and 1.2-1.3x on the rig chain at n = 64-128. These tests hold what was measured at affordable sizes, so that a
change that loses it fails; they do not claim the 2x.
"""
import warnings

import numpy as np
import pandas as pd
import pytest

from benchmarks.bench_adaptive import cases, experiment, summary

pytestmark = pytest.mark.slow
SEEDS = range(5)


def run(name: str, sizes, budget=None):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # test points on the box's edge
        frame, stops = experiment(cases()[name], SEEDS, sizes, budget=budget)
    return summary(frame).loc[(name, "imse")], frame, stops  # the default variant: the IMSE design


def test_support_network_adaptive_needs_fewer_runs_at_n_64():
    table, frame, stops = run("support", (16, 32, 64))
    # measured (2026-12-16, the GP with its staged fit and 1e-4 stopping test, Matern 5/2): ratio n / runs
    # 0.87, 0.96, 1.12 +- 0.64 at n = 16, 32, 64; four of five seeds reached the 64-point Sobol Q2 (0.987)
    # within 64 runs (before the staged fit: 1.28 +- 0.23, all five). Deterministic seeds: 1.0 and four of
    # five hold what was measured (the seeds are fixed; 1.0 is 0.12 under the measured mean)
    assert table.loc[64, "ratio_mean"] >= 1.0
    assert np.isfinite(frame.loc[frame["n"] == 64, "runs"]).sum() >= 4
    # the leave-one-out estimate is pessimistic: where it first passed 0.99 the held-out Q2 was at least 0.99 - 0.005
    reached = stops[(stops["target"] == 0.99) & (stops["patience"] == 1) & stops["runs"].notna()]
    assert (reached["q2_test"] >= 0.985).all()


def test_cage_fe_adaptive_needs_fewer_runs_at_n_32():
    table, frame, _ = run("cage", (32,), budget=48)
    # measured (2026-12-16, sizes 16-64): ratio 1.16 +- 0.25 at n = 32 (runs 24-40), 1.71 +- 0.29 at
    # n = 64 (0.25 s a coarse solve: 64 are too dear for a test); the Sobol design and the adaptive run's
    # first 48 runs are those of that run. Standard error of the mean ~0.11: 0.9 is 2.4 of them below 1.16
    assert table.loc[32, "ratio_mean"] >= 0.9
    assert (frame["runs"] <= 40).all()


def test_rig_chain_adaptive_reaches_the_16_point_sobol_q2_and_its_estimate_holds():
    """The rig's whole chain (about 10-20 s a batch: some 5 min for the 25 batches here)."""
    table, frame, stops = run("rig", (16,), budget=24)
    # measured (2026-12-16, the chain at a fixed 3 steps per sample, sizes 16-128): ratio 0.80 +- 0.18,
    # 0.95 +- 0.23, 1.22 +- 0.25, 1.28 +- 0.23 at n = 16, 32, 64, 128: little saving on this smooth chain.
    # At n = 16 every seed reached the Sobol Q2 (0.9979-0.9995) within 24 runs
    assert (frame["runs"] <= 24).all()
    # stopping rule: where the leave-one-out Q2 first passed 0.99 (16 runs, every seed) the held-out Q2
    # was 0.9975-0.9997
    reached = stops[(stops["target"] == 0.99) & (stops["patience"] == 1)]
    assert reached["runs"].notna().all() and (reached["q2_test"] >= 0.99).all()
    assert table.loc[16, "sobol_q2"] > 0.99


def test_the_benchmarks_rig_chain_gives_a_condition_one_value_whatever_its_batch():
    """The chain's own step count was its batch's stiffest condition's (bench_adaptive_floor.py): a condition run
    beside the box's stiff corner (hot, high force, soft cage) moved by ~2e-3 of K's spread over the box. Each
    condition now takes its own count (physics/rig/simulation.py), and at the benchmark's fixed RIG_SUBSTEPS
    nothing changes either."""
    case = cases()["rig"]
    space = case.space
    mid = {n: (space[n].value if space[n].distribution == "fixed" else 0.5 * (space[n].low + space[n].high))
           for n in space.names}
    mid["record_length_s"] = 0.25  # the shortest record: the cheapest runs
    stiff = {**mid, "temperature_C": 100.0, "force_N": 3200.0, "clearance_m": space["clearance_m"].low,
             "cage_stiffness_N_per_m": space["cage_stiffness_N_per_m"].low}
    alone, beside = pd.DataFrame([mid]), pd.DataFrame([mid, stiff])
    spread = 3.55e6  # N/m, K's std over the box (63 random conditions, bench_adaptive_floor.py)
    fixed, auto = case.model(), cases()["rig-auto"].model()
    # fixed steps: the same arithmetic for the condition in both batches (round-off, measured 0)
    assert abs(fixed.evaluate(beside)["stiffness_N_per_m"][0] - fixed.evaluate(alone)["stiffness_N_per_m"][0]) \
        < 1e-9 * spread
    # the chain's own choice: 2 steps for the condition alone and beside the corner (which takes 3). It used to
    # move by more than 1e-4 of the spread (the 63 box conditions by 2e-3 rms); now round-off (the batch-size-
    # dependent order of the film's sums, ~1e-15 relative)
    moved = auto.evaluate(beside)["stiffness_N_per_m"][0] - auto.evaluate(alone)["stiffness_N_per_m"][0]
    assert abs(moved) < 1e-9 * spread
