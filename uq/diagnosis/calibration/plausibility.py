"""How plausible are an explanation's calibrated nuisances under their priors?

Every explanation the diagnosis weighs (the calibrated baseline, each rung of the ladder, the reach fit)
moves the nuisances (clearance, cage stiffness, the drivetrain's stiffness scales, ...) to fit the data.
The priors say how far the configuration's ``[tolerances]`` allow them to go. For calibrated values
theta with prior means mu and prior sds s (independent normal priors, so the prior covariance is
diag(s^2)), each nuisance's z = (theta - mu) / s and the squared Mahalanobis distance

    D^2 = (theta - mu)^T Sigma^-1 (theta - mu) = sum_k z_k^2

is chi-square distributed with k (the number of nuisances) degrees of freedom when the machine is the
configuration. Its tail probability P(chi2_k >= D^2) is the plausibility. An explanation is
*implausible* when that tail probability is below :data:`TAIL_P` (one nuisance alone at about 4.0
sigma of three, 4.3 sigma of four, 4.5 sigma of five), or when a nuisance sits on its search bound
(the data would take it further). An implausible explanation does not explain *this* configuration.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats

TAIL_P = 1e-3  # below this joint prior tail probability the nuisances are implausible
BOUND_REL = 1e-3  # within this fraction of the box's width of an edge, a nuisance sits on its bound


@dataclass(frozen=True, kw_only=True)
class Plausibility:
    """The prior plausibility of one explanation's calibrated nuisances.

    ``z``: each nuisance's shift in prior sigmas (name -> z); ``mahalanobis``: sqrt(sum z^2); ``tail_p``:
    P(chi2_k >= sum z^2) with k = ``dof``; ``on_bound``: the nuisances on an edge of their search box;
    ``plausible``: ``tail_p >= threshold`` and none on its bound.
    """

    z: dict[str, float]
    mahalanobis: float
    dof: int
    tail_p: float
    on_bound: tuple[str, ...]
    threshold: float = TAIL_P

    @property
    def plausible(self) -> bool:
        return self.tail_p >= self.threshold and not self.on_bound

    def worst(self, n: int = 3) -> list[tuple[str, float]]:
        """The ``n`` nuisances farthest from their priors, (name, z), farthest first."""
        return sorted(self.z.items(), key=lambda kv: -abs(kv[1]))[:n]

    def words(self) -> str:
        """One clause: the tail probability and the nuisances beyond 2 sigma (or on their bound)."""
        far = [f"{k} {v:+.1f} sigma{' (on its bound)' if k in self.on_bound else ''}"
               for k, v in self.worst(len(self.z)) if abs(v) > 2.0 or k in self.on_bound]
        return f"prior tail probability {self.tail_p:.2g}" + (f" ({', '.join(far)})" if far else "")

    def to_dict(self) -> dict:
        return {"plausible": self.plausible, "tail_p": self.tail_p, "mahalanobis": self.mahalanobis,
                "dof": self.dof, "threshold": self.threshold, "z": dict(self.z), "on_bound": list(self.on_bound)}


def plausibility(nuisances, theta) -> Plausibility:
    """The plausibility of ``theta`` (the calibrated values; the first ``len(nuisances)`` entries are read)
    under the priors of ``nuisances`` (:class:`physics.effects.Parameter`: neutral = prior mean, prior_sd,
    bounds = the search box)."""
    nuisances = tuple(nuisances)
    k = len(nuisances)
    theta = np.asarray(theta, float)[:k]
    mu = np.array([q.neutral for q in nuisances], float)
    sd = np.array([q.prior_sd for q in nuisances], float)
    lo = np.array([q.bounds[0] for q in nuisances], float)
    hi = np.array([q.bounds[1] for q in nuisances], float)
    z = (theta - mu) / sd
    d2 = float(np.sum(z**2))
    tol = BOUND_REL * (hi - lo)
    # a nuisance whose prior mean itself sits on an edge (a gap of 0 at its lower bound) is not "pushed" there
    at_edge = ((theta - lo < tol) & (mu - lo >= tol)) | ((hi - theta < tol) & (hi - mu >= tol))
    return Plausibility(z={q.name: float(v) for q, v in zip(nuisances, z)}, mahalanobis=float(np.sqrt(d2)), dof=k,
                        tail_p=float(stats.chi2.sf(d2, k)) if k else 1.0,
                        on_bound=tuple(q.name for q, e in zip(nuisances, at_edge) if e))


def per_output_chi2(standardized: np.ndarray, outputs) -> dict[str, float]:
    """Mean squared standardised residual of each output (columns of ``standardized``, (n, k)) by name."""
    z = np.atleast_2d(np.asarray(standardized, float).T).T
    return {o: float(np.mean(z[:, j] ** 2)) for j, o in enumerate(outputs)}
