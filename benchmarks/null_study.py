"""False-alarm rate of the diagnosis on null data (baseline + noise), with a Clopper-Pearson interval.

    python benchmarks/null_study.py [N_SEEDS] [--perturb]

``--perturb`` draws the data's true nuisances (clearance, cage stiffness, gap, rig mass) from their priors.
"""
import sys
import time

import numpy as np
from scipy import stats

from uq.diagnosis import diagnose
from uq.diagnosis.calibration.forward_support import DEFAULT_NUISANCES
from uq.diagnosis.synthetic import hidden_effect_measurements


def clopper_pearson(k: int, n: int, level: float = 0.95) -> tuple[float, float]:
    a = 1 - level
    lo = stats.beta.ppf(a / 2, k, n - k + 1) if k > 0 else 0.0
    hi = stats.beta.ppf(1 - a / 2, k + 1, n - k) if k < n else 1.0
    return float(lo), float(hi)


def main(n: int = 100, perturb: bool = False) -> None:
    alarms, verdicts, t0 = 0, {}, time.time()
    draw = np.random.default_rng(7)
    for seed in range(n):
        nu = {q.name: float(np.clip(q.neutral + q.prior_sd * draw.standard_normal(), *q.bounds))
              for q in DEFAULT_NUISANCES} if perturb else None
        d = diagnose(hidden_effect_measurements({}, seed=1000 + seed, nuisances=nu))
        alarms += bool(d.selected)
        verdicts[d.verdict] = verdicts.get(d.verdict, 0) + 1
        print(seed, d.verdict, list(d.selected), f"chi2/nu {d.ladder[0].chi2_per_dof:.2f}", flush=True)
    lo, hi = clopper_pearson(alarms, n)
    print(f"false alarms {alarms}/{n} = {alarms / n:.3f}, 95 % Clopper-Pearson [{lo:.3f}, {hi:.3f}]; "
          f"verdicts {verdicts}; {time.time() - t0:.0f} s")


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    main(int(args[0]) if args else 100, "--perturb" in sys.argv)
