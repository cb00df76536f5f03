"""Progress of a command made of a few long steps, where the work inside a step offers no counter.

``Steps`` shows one tqdm bar on stderr (when it is a terminal), weighted by each step's expected share of the work, with
the step running, the elapsed time and tqdm's estimate of the time left::

    with Steps("surrogate train", {"read the dataset": 1, "fit 2 GPs on 500 points": 20, "save": 1}) as step:
        step("read the dataset"); ...
        step("fit 2 GPs on 500 points"); ...

The estimate is as good as the weights: it is exact for the steps already done and assumes the
rest take their weighted share of the time so far.
"""
from __future__ import annotations

import sys

from tqdm import tqdm


class Steps:
    """A context manager; calling it with a step's name finishes the previous step and starts that one."""

    def __init__(self, desc: str, weights: dict[str, float], enabled: bool = True):
        if not weights or min(weights.values()) <= 0:
            raise ValueError(f"Steps {desc!r}: give each step a positive weight, got {weights}")
        self.weights = dict(weights)
        # disable=None: shown on a terminal only, so that logs and captured stderr hold just the messages
        self.bar = tqdm(total=float(sum(self.weights.values())), desc=desc, file=sys.stderr,
                        disable=None if enabled else True,
                        bar_format="{desc}: {percentage:3.0f}%|{bar}| [{elapsed}<{remaining}] {postfix}")
        self.current = None

    def __call__(self, name: str) -> None:
        if name not in self.weights:
            raise ValueError(f"unknown step {name!r}; the steps are {list(self.weights)}")
        self.finish()
        self.current = name
        self.bar.set_postfix_str(name)

    def finish(self) -> None:
        if self.current is not None:
            self.bar.update(self.weights[self.current])
            self.current = None

    def __enter__(self) -> Steps:
        return self

    def __exit__(self, kind, error, traceback) -> None:
        if kind is None:
            self.finish()
        self.bar.close()
