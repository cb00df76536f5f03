"""Benchmark: model runs an adaptive (IMSE) design needs to reach the held-out Q2 of a Sobol design.

The comparison, per case and seed:

1. Sobol designs (scrambled, the seed's) of n = 16, 32, 64 (and 128 with ``--full``) points are run,
   a :class:`surrogates.GPSurrogate` is fitted to each (Matern 5/2, two restarts) and scored on one
   held-out random test set (the same for every seed): ``Q2(n)``, the smallest over the outputs.
2. One adaptive design of the same seed (:func:`uq.adaptive.adaptive_design`: 8 initial Sobol
   points, batches of ``--batch``, the same GP class and settings, no stopping before the budget
   = the largest n) records the held-out Q2 after every batch.
3. ``runs(n)``: the first number of runs at which the adaptive GP's held-out Q2 reaches ``Q2(n)``;
   the ratio ``n / runs(n)``. A design that does not reach it within the budget counts as
   ``runs = inf`` (ratio 0 in the mean).

Cases (``--case``):

- ``support``: the support network (:class:`physics.support.model.SupportModel`), K and C over
  its six-input default space (microseconds a point: the cheap stand-in);
- ``rig``: the rig's whole chain on clean runs (:func:`uq.montecarlo.rig_identify`, time domain and
  identification), K and C over temperature 30-100 degC, force 1200-3200 N, clearance
  150 um +- 3 %, cage stiffness 2.27e7 N/m +- 7.5 %, record length 0.25-0.5 s at 40 Hz
  (about 8-13 s a batch of up to 128 conditions, whatever its size);
- ``cage``: the cage FE stiffness (:func:`physics.support.cage_fe.fe_stiffness`) over bar width,
  thickness, length and ring thickness (24 bars) in the box of ``studies.cage_fe``, on the coarse
  mesh ``MeshSpec(level=0.5)`` (0.25 s a solve against about 3-4 s at the default mesh).

Printed: per case and n the Sobol Q2 (mean over seeds), the runs the adaptive design needed and
the ratio (mean, std and min over seeds), and the GP costs (the adaptive loop's fits and designs
summed, against one Sobol fit) and model seconds (the adaptive batches up to ``runs(n)``, against
the Sobol design as one batch). Run ``python benchmarks/bench_adaptive.py --case all`` (small
sizes, 5 seeds; ``--full`` adds n = 128). Timings are noisy on the shared machine.

Measured on 2026-12-16 (two shared cores, load 5-7; batches of 8; ratio = n / runs(n), mean +- std
over seeds 0-4, min; ``inf`` runs count as ratio 0):

    case     n    Sobol Q2  runs (adaptive)   ratio         min   GP s Sobol / ad.  model s Sobol / ad.
    support  16   0.7773    19.2 +- 4.4       0.87 +- 0.18  0.67  0.30 / 2.4        0.01 / 0.04
    support  32   0.9599    35.2 +- 4.4       0.92 +- 0.11  0.80  0.37 / 3.9        0.01 / 0.07
    support  64   0.98687   51.2 +- 9.1       1.28 +- 0.23  1.00  0.55 / 6.0        0.01 / 0.10
    support  128  0.99612   4 of 5: 80-128    1.08 +- 0.64  0     1.66 / 15.9       0.01 / 0.24
    rig      16   0.99894   20.8 +- 4.4       0.80 +- 0.18  0.67  0.50 / 3.6        17 / 35
    rig      32   0.99992   33.6 +- 3.6       0.96 +- 0.09  0.80  0.74 / 6.0        18 / 58
    rig      64   0.99999   3 of 5: 40-64     0.79 +- 0.75  0     0.99 / 11.1       21 / 116
    cage     16   0.99786   19.2 +- 4.4       0.87 +- 0.18  0.67  0.13 / 0.97       8 / 12
    cage     32   0.99871   28.8 +- 7.2       1.16 +- 0.25  0.80  0.17 / 1.4        17 / 17
    cage     64   0.99950   38.4 +- 6.7       1.71 +- 0.29  1.33  0.19 / 1.9        33 / 22
    cage     128  0.99960   52.8 +- 20.9      2.78 +- 1.14  1.60  0.95 / 3.8        115 / 41   (--full)

Re-measured after the GP's staged fit and 1e-4 stopping test (same Matern 5/2, same seeds, load 2):

    case     n    Sobol Q2  runs (adaptive)   ratio         min
    support  16   0.77745   19.2 +- 4.4       0.87 +- 0.18  0.67
    support  32   0.95926   33.6 +- 3.6       0.96 +- 0.09  0.80
    support  64   0.98695   4 of 5 within 64  1.12 +- 0.64  0
    cage     16   0.99795   19.2 +- 4.4       0.87 +- 0.18  0.67
    cage     32   0.99856   20.8 +- 4.4       1.60 +- 0.37  1.33
    cage     64   0.99950   40.0 +- 15.0      1.77 +- 0.61  1.00

So the issue's 2x is reached only on the cage at n = 128 (mean 2.78, every seed at least 1.6),
where the Sobol designs stall on the coarse mesh's roughness (Q2 0.99950 at 64, 0.99960 at 128);
elsewhere the IMSE design saves 1.3x (support, n = 64) to 1.7x (cage, n = 64) and nothing at
n <= 32 or on the rig chain. Why: under one kernel the IMSE design's integrated
variance is only 14 % (n = 32) to 35 % (n = 64) below the Sobol design's (support network at the
rig's conditions, seed 0), while the held-out error 1 - Q2 of the Sobol designs falls 3-6x per
doubling of n on the support network and 8-13x on the rig chain: halving the runs would need that
much smaller an error at equal n. The saving is largest on the coarse cage FE, whose error falls
only 1.25-2.6x per doubling (its mesh changes with the geometry: a rough response). And the rig
chain is vectorised over conditions (8-13 s a batch of 1 to 128 unloaded): one Sobol batch of 64
costs about what one adaptive batch of 8 costs, so in wall time the adaptive design loses there.

Stopping rule, where it would stop (held-out Q2 there, min over 5 seeds):

- rig, the estimate passing the target once (patience 1): 0.99 / 0.999 / 0.9999 at 16 / 24 / 43
  runs (mean), held-out Q2 at least 0.9969 / 0.9979 / 0.99997;
- cage, patience 1: 0.99 / 0.999 at 11 / 13 runs, held-out Q2 down to 0.9735 / 0.9836 (the
  leave-one-out Q2 of the 8-point initial design passed by luck); patience 2 (the default):
  0.99 at 19 runs, held-out at least 0.9954; 0.999 (one seed within 40 runs) at 24, held-out 0.99927.
"""
from __future__ import annotations

import argparse
import time
import warnings
from dataclasses import dataclass
from typing import Callable

import numpy as np
import pandas as pd

from surrogates import GPSurrogate
from surrogates.validation import q2
from uq.adaptive import adaptive_design
from uq.datasets import evaluate
from uq.space import Parameter, ParameterSpace

KERNEL, NU, RESTARTS, N_INITIAL = "matern", 2.5, 2, 8  # Matern 5/2: the kernel the tables above were measured with
STOP_TARGETS = (0.99, 0.999, 0.9999)  # targets of the stopping-rule check
TEST_SEED = 20261216


@dataclass(frozen=True)
class Case:
    name: str
    model: Callable[[], object]
    space: ParameterSpace
    outputs: tuple[str, ...]
    n_test: int


RIG_SUBSTEPS = 3  # the most integration steps per sample any condition of the rig box needs (two corners: hot,
# high force, soft cage); the chain's own choice is the batch's stiffest condition's (2 or 3), so that a point's K
# changed with its batch by up to 4.5e-3 of the spread (benchmarks/bench_adaptive_floor.py): fixed, K is a
# function of the conditions alone


class RigChain:
    """The rig's whole chain on clean runs: ``evaluate(conditions) -> K, C`` (one batch per call), at
    ``substeps`` integration steps per sample (None: the chain's own, batch-dependent choice)."""

    name = "rig chain"

    def __init__(self, substeps: int | None = RIG_SUBSTEPS):
        from physics.rig import Rig

        self.rig = Rig(substeps=substeps)

    def evaluate(self, frame: pd.DataFrame) -> pd.DataFrame:
        from uq.montecarlo import rig_identify

        return rig_identify(frame.reset_index(drop=True), self.rig)


class CageFE:
    """The cage FE radial stiffness of each geometry (one solve a row: each is its own mesh)."""

    name = "cage FE (MeshSpec(level=0.5))"

    def evaluate(self, frame: pd.DataFrame) -> pd.DataFrame:
        from physics.support.cage_fe import CageGeometry, MeshSpec, fe_stiffness

        spec, fields = MeshSpec(level=0.5), ("bar_width", "bar_thickness", "bar_length", "ring_thickness")
        K = [fe_stiffness(CageGeometry(**{f: float(row[f]) for f in fields}), spec).stiffness
             for _, row in frame.iterrows()]  # one FE solve per geometry
        return pd.DataFrame({"cage_stiffness_N_per_m": K})


def _support():
    from physics.support.model import SupportModel

    return SupportModel.reference()


def cases() -> dict[str, Case]:
    P = Parameter
    rig_space = ParameterSpace((
        P("temperature_C", "uniform", "degC", low=30.0, high=100.0),
        P("force_N", "uniform", "N", low=1200.0, high=3200.0),
        P("frequency_Hz", "fixed", "Hz", value=40.0),
        P("clearance_m", "uniform", "m", low=150e-6 * 0.97, high=150e-6 * 1.03),
        P("cage_stiffness_N_per_m", "uniform", "N/m", low=2.27e7 * 0.925, high=2.27e7 * 1.075),
        P("record_length_s", "uniform", "s", low=0.25, high=0.5),
    ))
    cage_space = ParameterSpace.uniform({"bar_width": (5.0e-3, 10.0e-3), "bar_thickness": (4.0e-3, 8.0e-3),
                                         "bar_length": (50.0e-3, 90.0e-3), "ring_thickness": (8.0e-3, 14.0e-3)})
    KC = ("stiffness_N_per_m", "damping_Ns_per_m")
    return {"support": Case("support", _support, _support().default_space(), KC, 2000),
            "rig": Case("rig", RigChain, rig_space, KC, 256),
            "rig-auto": Case("rig-auto", lambda: RigChain(None), rig_space, KC, 256),
            "cage": Case("cage", CageFE, cage_space, ("cage_stiffness_N_per_m",), 200)}


def fit_score(case: Case, X, y, test, seed: int, nu: float = NU) -> tuple[float, float]:
    """Held-out Q2 (smallest over the outputs) of the GP fitted on (X, y), and the fit's seconds."""
    start = time.perf_counter()
    gp = GPSurrogate(kernel=KERNEL, nu=nu, n_restarts_optimizer=RESTARTS, random_state=seed)
    gp.fit(X, y[list(case.outputs)], space=case.space)
    fit_s = time.perf_counter() - start
    X_test, y_test = test
    return float(np.min(q2(y_test[list(case.outputs)].to_numpy(), gp.predict(X_test).to_numpy()))), fit_s


def runs_to_reach(history: pd.DataFrame, target: float) -> float:
    """First number of runs whose held-out Q2 reaches ``target`` (inf if none)."""
    reached = history.loc[history["q2_test"] >= target, "runs"]
    return float(reached.iloc[0]) if len(reached) else np.inf


def stopping(history: pd.DataFrame, patience: int = 2) -> list[dict]:
    """Where the stopping rule would stop for each of STOP_TARGETS (the leave-one-out Q2 at or above
    the target in ``patience`` fits in a row): runs, and the held-out Q2 there."""
    rows = []
    for target in STOP_TARGETS:
        above = (history["q2_loo"] >= target).astype(int)
        hit = history[above.rolling(patience).sum() == patience]
        rows.append(dict(target=target, patience=patience, runs=float(hit["runs"].iloc[0]) if len(hit) else np.nan,
                         q2_test=float(hit["q2_test"].iloc[0]) if len(hit) else np.nan))
    return rows


VARIANTS = {"imse": {}, "loo-imse": {"criterion": "loo-imse"}, "imse-nu3.5": {"nu": 3.5}}


def experiment(case: Case, seeds, sizes, batch: int = 8, test=None, budget: int | None = None,
               progress: bool = False, variants=("imse",)) -> tuple[pd.DataFrame, pd.DataFrame]:
    """One row per variant, seed and Sobol size (Sobol Q2, runs the adaptive design needed, ratio,
    costs), and one per variant, seed and stopping target (:func:`stopping`). The adaptive budget
    is ``budget`` (default the largest size). The Sobol designs and the test set are run once and
    shared by the variants (:data:`VARIANTS`: the adaptive design's settings; a variant's ``nu``
    is also the Sobol GP's)."""
    budget = budget or max(sizes)
    model = case.model()
    if test is None:
        X_test = case.space.sample(case.n_test, sampler="random", seed=TEST_SEED)
        test = (X_test, evaluate(model, X_test))
    rows, stops = [], []
    for seed in seeds:
        designs, sobol_model_s = {}, {}
        for n in sizes:  # each design one batch, timed
            X = case.space.sample(n, sampler="sobol", seed=seed)
            start = time.perf_counter()
            designs[n] = (X, evaluate(model, X))
            sobol_model_s[n] = time.perf_counter() - start
        for variant in variants:
            settings = {"nu": NU, **VARIANTS[variant]}
            start = time.perf_counter()
            result = adaptive_design(model, case.space, target_q2=2.0, batch=batch, budget=budget, seed=seed,
                                     n_initial=N_INITIAL, outputs=list(case.outputs), test=test, kernel=KERNEL,
                                     n_restarts=RESTARTS, progress=progress, **settings)
            adaptive_s = time.perf_counter() - start
            h = result.history
            stops += [dict(case=case.name, variant=variant, seed=seed, **row) for p in (1, 2) for row in stopping(h, p)]
            for n, (X, y) in designs.items():
                target, fit_s = fit_score(case, X, y, test, seed, settings["nu"])
                runs = runs_to_reach(h, target)
                upto = h[h["runs"] <= min(runs, budget)]
                rows.append(dict(case=case.name, variant=variant, seed=seed, n=n, sobol_q2=target, runs=runs,
                                 ratio=n / runs, sobol_fit_s=fit_s,
                                 adaptive_gp_s=float((upto["fit_s"] + upto["design_s"]).sum()),
                                 adaptive_model_s=float(upto["model_s"].sum()), adaptive_total_s=adaptive_s,
                                 sobol_model_s=sobol_model_s[n], final_q2=float(h["q2_test"].iloc[-1])))
    return pd.DataFrame(rows), pd.DataFrame(stops)


def summary(frame: pd.DataFrame) -> pd.DataFrame:
    """Per case and n: Sobol Q2, runs and ratio (mean, std, min over seeds), GP seconds."""
    g = frame.groupby(["case", "variant", "n"])
    return pd.DataFrame({
        "seeds": g.size(), "sobol_q2": g["sobol_q2"].mean(), "runs_mean": g["runs"].mean(),
        "runs_std": g["runs"].std(), "ratio_mean": g["ratio"].mean(), "ratio_std": g["ratio"].std(),
        "ratio_min": g["ratio"].min(), "sobol_fit_s": g["sobol_fit_s"].mean(),
        "adaptive_gp_s": g["adaptive_gp_s"].mean(), "sobol_model_s": g["sobol_model_s"].mean(),
        "adaptive_model_s": g["adaptive_model_s"].mean()})


def main(argv=None) -> pd.DataFrame:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", choices=("support", "rig", "rig-auto", "cage", "all"), default="support")
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--batch", type=int, default=8)
    parser.add_argument("--full", action="store_true", help="Sobol sizes up to 128 (default 16, 32, 64)")
    parser.add_argument("--variants", nargs="+", choices=sorted(VARIANTS), default=["imse"],
                        help="adaptive designs to compare (one run: the Sobol designs and test set shared)")
    parser.add_argument("--sizes", type=int, nargs="+", help="Sobol sizes (default 16 32 64, --full adds 128)")
    parser.add_argument("--csv", help="write the per-seed rows to this CSV")
    args = parser.parse_args(argv)
    sizes = tuple(args.sizes) if args.sizes else (16, 32, 64, 128) if args.full else (16, 32, 64)
    names = ("support", "rig", "cage") if args.case == "all" else (args.case,)
    frames, stop_frames = [], []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # the test set's points on the box edge
        for name in names:
            start = time.perf_counter()
            frame, stops = experiment(cases()[name], range(args.seeds), sizes, args.batch, variants=args.variants)
            frames.append(frame), stop_frames.append(stops)
            print(f"{name}: {time.perf_counter() - start:.0f} s", flush=True)
    frame, stops = pd.concat(frames, ignore_index=True), pd.concat(stop_frames, ignore_index=True)
    if args.csv:
        frame.to_csv(args.csv, index=False)
        stops.to_csv(args.csv.replace(".csv", "-stops.csv"), index=False)
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        print(summary(frame).round(5).to_string())
        print("stopping rule: runs at which the leave-one-out Q2 first reached the target, held-out Q2 there")
        g = stops.groupby(["case", "variant", "patience", "target"])
        print(pd.DataFrame({"runs_mean": g["runs"].mean(), "q2_test_min": g["q2_test"].min(),
                            "q2_test_mean": g["q2_test"].mean(), "reached": g["runs"].count()}).to_string())
    return frame


if __name__ == "__main__":
    main()
