"""Acceptance sweep: every catalogue effect hidden at its demo size and at twice its smallest detectable
size, and pairs of effects; prints what was selected, delta BIC, chi2/nu before and after.

    python benchmarks/hidden_effect_sweep.py
"""
import time

from physics.effects import catalogue
from uq.diagnosis import diagnose
from uq.diagnosis.synthetic import DEMO_MAGNITUDES, hidden_effect_measurements

SUPPORT_CATALOGUE = [e.name for e in catalogue("support")]

PAIRS = [("end_seals", "fluid_inertia"), ("thermal_clearance", "interface_compliance"),
         ("oring_support", "full_film"), ("cage_softening", "end_seals")]


def line(label, d, hidden):
    first = d.ranking[0]
    ok = set(d.selected) == set(hidden)
    print(f"{label:48s} {d.verdict:10s} selected={list(d.selected)} first={first.effect} "
          f"dBIC={first.delta_bic:.1f} thr={d.threshold:.1f} iota={first.identifiability:.3f} "
          f"chi2/nu {d.ladder[0].chi2_per_dof:.2f} -> {d.ladder[-1].chi2_per_dof:.2f} {'OK' if ok else 'MISS'}",
          flush=True)


def main() -> None:
    t0 = time.time()
    probe = diagnose(hidden_effect_measurements({}, seed=8))
    for name in SUPPORT_CATALOGUE:
        data = hidden_effect_measurements({name: DEMO_MAGNITUDES[name]}, seed=7)
        line(f"{name} {DEMO_MAGNITUDES[name]}", diagnose(data), [name])
    for name in SUPPORT_CATALOGUE:
        size = {k: 2 * v for k, v in probe.smallest_detectable[name].items()}
        line(f"{name} 2x smallest {({k: float(f'{v:.3g}') for k, v in size.items()})}",
             diagnose(hidden_effect_measurements({name: size}, seed=9)), [name])
    for a, b in PAIRS:
        data = hidden_effect_measurements({a: DEMO_MAGNITUDES[a], b: DEMO_MAGNITUDES[b]}, seed=4)
        line(f"{a} + {b}", diagnose(data), [a, b])
    print(f"{time.time() - t0:.0f} s")


if __name__ == "__main__":
    main()
