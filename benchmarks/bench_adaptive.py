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

Variants (``--variants``, run on the same Sobol designs and test set): ``imse`` (the default
design), ``loo-imse`` (the IMSE recalibrated by the leave-one-out error field,
:mod:`uq.adaptive_loo`) and ``imse-nu3.5`` (IMSE and both GPs under Matern 7/2).

Cases (``--case``):

- ``support``: the support network (:class:`physics.support.model.SupportModel`), K and C over
  its six-input default space (microseconds a point: the cheap stand-in);
- ``rig``: the rig's whole chain on clean runs (:func:`uq.montecarlo.rig_identify`, time domain and
  identification), K and C over temperature 30-100 degC, force 1200-3200 N, clearance
  150 um +- 3 %, cage stiffness 2.27e7 N/m +- 7.5 %, record length 0.25-0.5 s at 40 Hz
  (about 8-13 s a batch of up to 128 conditions, whatever its size), at a fixed
  :data:`RIG_SUBSTEPS` = 3 integration steps per sample; ``rig-auto``: the same at the chain's own
  step count, each condition's own since commit a4c0951 (2 or 3; it was its batch's stiffest
  condition's, and a condition's K then moved by 2e-3 of the spread with its batch,
  ``benchmarks/bench_adaptive_floor.py``: the ``rig-auto`` table below was measured so);
- ``cage``: the cage FE stiffness (:func:`physics.support.cage.fe.fe_stiffness`) over bar width,
  thickness, length and ring thickness (24 bars) in the box of ``studies.cage_fe``, on the coarse
  mesh ``MeshSpec(level=0.5)`` (0.25 s a solve against about 3-4 s at the default mesh).

Printed: per case and n the Sobol Q2 (mean over seeds), the runs the adaptive design needed and
the ratio (mean, std and min over seeds), and the GP costs (the adaptive loop's fits and designs
summed, against one Sobol fit) and model seconds (the adaptive batches up to ``runs(n)``, against
the Sobol design as one batch). Run ``python benchmarks/bench_adaptive.py --case all`` (small
sizes, 5 seeds; ``--full`` adds n = 128; ``--variants imse loo-imse imse-nu3.5``; ``--csv`` keeps
the per-seed rows). Timings are noisy on the shared machine.

Measured on 2026-12-16 (two shared cores, load 2.5-7; Matern 5/2 unless the variant says 7/2, two
restarts; batches of 8; ratio = n / runs(n), mean +- std over seeds 0-4, and min; ``inf`` runs
count as ratio 0; "k of 5: a-b" where only k seeds reached the Sobol Q2 within the budget):

    case      variant     n    Sobol Q2     runs (adaptive)   ratio         min
    support   imse        16   0.77745      19.2 +- 4.4       0.87 +- 0.18  0.67
    support   imse        32   0.95926      33.6 +- 3.6       0.96 +- 0.09  0.80
    support   imse        64   0.98695      4 of 5: 40-48     1.12 +- 0.64  0
    support   loo-imse    16   0.77745      16.0 +- 0.0       1.00 +- 0.00  1.00
    support   loo-imse    32   0.95926      32.0 +- 5.7       1.03 +- 0.19  0.80
    support   loo-imse    64   0.98695      4 of 5: 48-56     1.03 +- 0.58  0
    support   imse-nu3.5  16   0.77005      19.2 +- 4.4       0.87 +- 0.18  0.67
    support   imse-nu3.5  32   0.95816      30.4 +- 3.6       1.07 +- 0.15  1.00
    support   imse-nu3.5  64   0.98457      46.4 +- 13.1      1.47 +- 0.40  1.00
    cage      imse        16   0.99795      19.2 +- 4.4       0.87 +- 0.18  0.67
    cage      imse        32   0.99856      20.8 +- 4.4       1.60 +- 0.37  1.33
    cage      imse        64   0.99950      40.0 +- 15.0      1.77 +- 0.61  1.00
    cage      imse        128  0.99960      52.8 +- 20.9      2.78 +- 1.14  1.60   (before the GP's staged fit)
    cage      imse        128  0.99960      64.0 +- 38.4      2.58 +- 1.26  1.07   (re-run at 133a617, load 1-3: seeds
                                                                               0-4 at 1.45 / 3.20 / 1.07 / 4.00 / 3.20)
    cage      loo-imse    16   0.99795      24.0 +- 8.0       0.73 +- 0.25  0.50
    cage      loo-imse    32   0.99856      27.2 +- 12.1      1.39 +- 0.60  0.80
    cage      loo-imse    64   0.99950      48.0 +- 5.7       1.35 +- 0.16  1.14
    cage      imse-nu3.5  16   0.99760      24.0 +- 13.9      0.80 +- 0.30  0.33
    cage      imse-nu3.5  32   0.99870      36.8 +- 9.1       0.92 +- 0.26  0.67
    cage      imse-nu3.5  64   0.99953      43.2 +- 7.2       1.52 +- 0.29  1.33
    rig-auto  imse        16   1 - 9.9e-4   20.8 +- 4.4       0.80 +- 0.18  0.67
    rig-auto  imse        32   1 - 7.5e-5   35.2 +- 4.4       0.92 +- 0.11  0.80
    rig-auto  imse        64   1 - 1.25e-5  57.6 +- 15.4      1.18 +- 0.31  0.80
    rig-auto  imse        128  1 - 4.2e-6   2 of 5: 56-56     0.91 +- 1.25  0
    rig       imse        16   1 - 1.0e-3   20.8 +- 4.4       0.80 +- 0.18  0.67   (fixed 3 steps, load 1-3.5)
    rig       imse        32   1 - 7.3e-5   35.2 +- 7.2       0.95 +- 0.23  0.80
    rig       imse        64   1 - 1.1e-5   54.4 +- 10.4      1.22 +- 0.25  1.00
    rig       imse        128  1 - 1.06e-6  102.4 +- 17.3     1.28 +- 0.23  1.07   (best seed 1.60: 80 runs)

Costs (per seed, mean): GP seconds, Sobol fit / adaptive fits and designs up to runs(n): support
0.2-0.3 / 2.8-8 (imse), cage 0.04-0.07 / 0.8-1.9; model seconds, Sobol batch / adaptive batches:
rig 13-17 / 24-136 (n = 16-128; the chain is vectorised, a batch of 8 costs what one of 128
does), cage 7-24 / 7-15.

Rig at n = 128 with the chain's own, then batch-dependent, step count (``rig-auto``): the two seeds whose adaptive ratio
is 2.29 (1 and 4) are those whose 128-point Sobol batch held a stiff corner and ran at three
steps against the test set's two: their Sobol Q2 stalled at 1 - 8.5e-6 and 1 - 9.7e-6 (from
1 - 7.6e-6 / 2.7e-5 at 64), where the other three reached 1 - 0.7-1.2e-6; and every adaptive
design stalled at 1 - 1.4-2.0e-6 (its batches of 8 run at two or three steps). That is a floor
of the chain (``bench_adaptive_floor.py``: 2e-3 of the spread rms, 1 - Q2 of 4-6e-6), not of
the designs: neither ratio measures sampling. Fixed steps (``rig``) remove it: the chain is then
smooth to 3e-8 of its spread, the Sobol designs' 1 - Q2 falls 7-14x per doubling down to
1.06e-6 at n = 128 (no stall), the adaptive designs reach 2.6-5.4e-7 at 128 runs, and the ratio
is 1.22 +- 0.25 (n = 64) and 1.28 +- 0.23 (n = 128): the rig chain's K and C are not sampled
with 2x fewer runs.

The leave-one-out-recalibrated IMSE (``loo-imse``) does not help: 1.00 / 1.03 / 1.03 on the
support network (imse 0.87 / 0.96 / 1.12), 0.73 / 1.39 / 1.35 on the cage (imse 0.87 / 1.60 /
1.77); it is kept as an option (``criterion="loo-imse"``), not the default. Matern 7/2 (design
and both GPs) helps the support network at n = 64 (1.47 +- 0.40 against 1.12 +- 0.64) but costs
the cage at n = 32 (0.92 against 1.60); the issue's 2x is reached by none of them.

Why: under one kernel the IMSE design's integrated variance is only 14 % (n = 32) to 35 %
(n = 64) below the Sobol design's (support network at the rig's conditions, seed 0), while the
held-out error 1 - Q2 of the Sobol designs falls 3-6x per doubling of n on the support network
and 7-14x on the rig chain: halving the runs would need that much smaller an error at equal n.
The saving is largest on the coarse cage FE, whose error falls only 1.25-2.6x per doubling (its
mesh changes with the geometry: a rough response): the 2.58-2.78 at n = 128 there, where the Sobol
designs stall (0.99950 at 64, 0.99960 at 128). In wall time the adaptive design loses on the
vectorised rig chain.

Stopping rule, where it would stop (held-out Q2 there, min over 5 seeds):

- rig (fixed steps), the estimate passing the target once (patience 1): 0.99 / 0.999 / 0.9999
  at 16 / 26 / 42 runs (mean), held-out Q2 at least 0.9975 / 0.9994 / 0.99994; patience 2 (the
  default): 24 / 34 / 50 runs, at least 0.99983 / 0.99987 / 0.99998 (rig-auto: within 0.0005);
- cage (imse), patience 1: 0.99 / 0.999 at 10 / 26 runs, held-out Q2 down to 0.9736 / 0.9836
  (the leave-one-out Q2 of the 8-point initial design passed by luck); patience 2 (the default):
  0.99 at 18 runs, held-out at least 0.9967; 0.999 (four seeds within 64 runs) at 34, held-out
  at least 0.9981.
"""
from __future__ import annotations

import argparse
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pandas as pd

from surrogates import GPSurrogate
from surrogates.validation import q2
from uq.adaptive import AcquisitionSettings, AdaptiveSettings, adaptive_design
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
# high force, soft cage); the chain's own choice was the batch's stiffest condition's (2 or 3), so that a point's K
# changed with its batch by up to 4.5e-3 of the spread (benchmarks/bench_adaptive_floor.py); since a4c0951 each
# condition takes its own count, and the tables above were measured at this fixed one


class RigChain:
    """The rig's whole chain on clean runs: ``evaluate(conditions) -> K, C`` (one batch per call), at
    ``substeps`` integration steps per sample (None: the chain's own choice, per condition)."""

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
        from physics.support.cage.fe import CageGeometry, MeshSpec, fe_stiffness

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
            acquisition = AcquisitionSettings(**{k: v for k, v in settings.items() if k == "criterion"})
            options = AdaptiveSettings(target_q2=2.0, batch=batch, budget=budget, n_initial=N_INITIAL, kernel=KERNEL,
                                       n_restarts=RESTARTS, nu=settings["nu"], acquisition=acquisition)
            result = adaptive_design(model, case.space, options, seed=seed, outputs=list(case.outputs), test=test,
                                     progress=progress)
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
