"""False leads of the calibration: a nuisance that spoils a good output to absorb another's misfit.

A calibrated baseline moves its nuisances to lower the total chi2. Where one output misfits (the damping,
say) and a nuisance acts on both (the moving mass shifts the identified stiffness), the calibration may move
that nuisance far enough to pull the misfitting output a little closer while it spoils an output the
nominal model fitted within the noise. The residual then shows structure in the spoiled output and the
nuisance's shift reads like an effect of its own (a mass "like fluid inertia"): a lead to nothing.

:func:`find` flags it from the per-output chi2 (mean squared standardised residual) of the nominal model
and of the calibrated baseline: an output the nominal model fitted within :data:`WITHIN` whose calibrated
chi2 is :data:`SPOIL` times the nominal's or more, while another output misfits (nominal chi2 per point
:data:`MISFIT` or more). The nuisances behind it are the one that moved most, where it moved beyond
:data:`MOVE` prior sigmas, else every nuisance that moved beyond :data:`JOINT` sigma (a joint move). The
baseline is then also calibrated with them held at their priors (:func:`held`): the residual, the hook-level
discrepancy and the nuisance table are read from it, so they name the output that really misfits; the
ladder climbs from the free baseline as before.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, replace

from uq.diagnosis.calibration.plausibility import Plausibility

WITHIN = 2.0  # the nominal model fits an output within the noise: its chi2 per point at most this
SPOIL = 1.5  # the calibration spoils it: its chi2 per point at least this many times the nominal's
MISFIT = 4.0  # while another output misfits: its nominal chi2 per point at least this
MOVE = 2.0  # the nuisance behind it moved beyond this many prior sigmas ...
JOINT = 0.5  # ... or, where none did, the nuisances that moved beyond this many (a joint move)
HELD_REL = 1e-6  # a held nuisance's box: its prior mean +- this many prior sds


@dataclass(frozen=True, kw_only=True)
class FalseLead:
    """A nuisance move that spoils ``spoiled`` (fitted within the noise by the nominal model) to absorb the
    misfit of ``misfits``: the nuisances held, their shifts, the per-output chi2 per point, nominal and calibrated."""

    nuisances: tuple[str, ...]
    shift_sigma: tuple[float, ...]
    spoiled: str
    misfits: str
    chi2_nominal: dict[str, float]
    chi2_calibrated: dict[str, float]
    held: tuple[str, ...] = ()  # the nuisances the baseline was calibrated with at their priors

    @property
    def statement(self) -> str:
        a, b = self.chi2_nominal[self.spoiled], self.chi2_calibrated[self.spoiled]
        moved = ", ".join(f"{n} {z:+.1f} sigma" for n, z in zip(self.nuisances, self.shift_sigma))
        return (f"The calibration moved {moved} to absorb part of the {self.misfits} misfit, at the price of the "
                f"{self.spoiled}, which the nominal model fitted within the noise (chi2 per point {a:.2g}, calibrated "
                f"{b:.2g}): with {', '.join(self.held or self.nuisances)} held at the prior, the {self.misfits} is "
                "what misfits, not the " + self.spoiled)

    def to_dict(self) -> dict:
        return {**asdict(self), "statement": self.statement}


def find(chi2_nominal: dict[str, float], chi2_calibrated: dict[str, float],
         baseline: Plausibility) -> FalseLead | None:
    """The false lead of a calibrated baseline (the module's rule), or None."""
    spoiled = [o for o, a in chi2_nominal.items() if a <= WITHIN and chi2_calibrated[o] >= SPOIL * max(a, 1.0)]
    others = [o for o, a in chi2_nominal.items() if o not in spoiled and a >= MISFIT]
    if not baseline.z or not spoiled or not others:
        return None
    name, z = baseline.worst(1)[0]
    moved = [(name, z)] if abs(z) > MOVE else [(n, v) for n, v in baseline.worst(len(baseline.z)) if abs(v) > JOINT]
    if not moved:
        return None
    misfits = max(others, key=lambda o: chi2_nominal[o])
    return FalseLead(nuisances=tuple(n for n, _ in moved), shift_sigma=tuple(float(v) for _, v in moved),
                     spoiled=spoiled[0], misfits=misfits,
                     chi2_nominal=dict(chi2_nominal), chi2_calibrated=dict(chi2_calibrated))


def held(nuisances, names) -> tuple:
    """The nuisances with those of ``names`` held at their prior's mean (a box of +- HELD_REL prior sds)."""
    return tuple(replace(q, bounds=(q.neutral - HELD_REL * q.prior_sd, q.neutral + HELD_REL * q.prior_sd))
                 if q.name in names else q for q in nuisances)
