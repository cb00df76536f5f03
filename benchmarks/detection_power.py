"""Detection power against effect size: the fraction of data sets in which the hidden effect is selected,
at multiples of the smallest detectable size the diagnosis reports.

    python benchmarks/detection_power.py [EFFECT] [N_SEEDS]
"""
import sys

from uq.diagnosis import diagnose
from uq.diagnosis.synthetic import hidden_effect_measurements


def main(name: str = "end_seals", n: int = 10) -> None:
    probe = diagnose(hidden_effect_measurements({}, seed=8))
    smallest = probe.smallest_detectable[name]
    print(f"{name}: smallest detectable {smallest}")
    for factor in (0.5, 1.0, 2.0):
        size = {k: factor * v for k, v in smallest.items()}
        hits = sum(diagnose(hidden_effect_measurements({name: size}, seed=500 + s)).selected == (name,)
                   for s in range(n))
        print(f"  {factor:.1f} x smallest: selected in {hits}/{n}", flush=True)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "end_seals", int(sys.argv[2]) if len(sys.argv) > 2 else 10)
