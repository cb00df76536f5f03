"""What the benchmark scripts share: the best-of-N rate of a call."""
import time

import numpy as np


def best_rate(fn, n_items: int, repeats: int = 3) -> float:
    """Items per second of ``fn()`` (which handles ``n_items`` at once), best of ``repeats`` runs."""
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return n_items / best
