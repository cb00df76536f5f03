"""Do the data come from this configuration? The records of the check, and the unit slip of a factor 1000.

- a **unit slip**: an output whose measured values sit a uniform factor of about 1000 from the nominal
  model (damping given in kN s/m, stiffness in N/mm, frequencies in kHz): the median ratio of the
  measured to the nominal values lies within a factor :data:`SLIP_BAND` of 1e3 or 1e-3 (:func:`unit_slips`;
  the other slips engineers make: :mod:`uq.diagnosis.calibration.slips`);
- **another machine**: judged after the ladder from the plausibility of every explanation's nuisances and a
  reach fit (:mod:`uq.diagnosis.calibration.judgement`): the nuisances in a box :data:`REACH` times the
  prior's (:func:`reach_nuisances`), and how far each had to move (:func:`moves`).

Either makes the verdict ``mismatch``: the diagnosis then names no effect and no hook-level discrepancy,
and ``configuration_check`` (:class:`ConfigurationCheck`) says which parameters would have to move how far,
or which column looks off and its fix.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, replace

import numpy as np

SLIP_FACTOR = 1000.0
SLIP_BAND = 3.0  # a median ratio within this factor of 1e3 (or 1e-3) reads as a unit slip
FAR_SIGMA = 5.0  # a calibrated nuisance this far from its prior's mean has moved implausibly far (the words)
REACH = 5.0  # the box of the reach fit: five times the prior's box about the prior mean

SLIP_UNITS = {  # column -> (the unit a file 1000 times too small was likely written in, its SI unit)
    "stiffness_N_per_m": ("N/mm (or kN/m)", "N/m"),
    "damping_Ns_per_m": ("kN s/m (or N s/mm)", "N s/m"),
    "frequency_Hz": ("kHz", "Hz"),
}


@dataclass(frozen=True, kw_only=True)
class UnitSlip:
    """An output whose measured values sit a uniform factor of about 1000 from the nominal model: the median
    ratio of measured to nominal, the factor it reads as (1e-3 or 1e3) and the statement."""

    output: str
    ratio: float
    factor: float
    statement: str
    fix: str = ""  # the fix in words (the slips of uq.diagnosis.calibration.slips)
    chi2_per_dof_fixed: float | None = None  # the nominal model's chi2/nu on the fixed data

    def to_dict(self) -> dict:
        return asdict(self)  # every field, in order: the contract's keys


@dataclass(frozen=True, kw_only=True)
class NuisanceMove:
    """How far a nuisance had to move to match the data (the reach fit): its nominal value and the value
    reached, the shift in prior sigmas, the factor (None for a nominal value of 0) and whether it sits on
    the edge of the search box."""

    name: str
    unit: str
    nominal: float
    value: float
    shift_sigma: float
    factor: float | None
    on_bound: bool

    def to_dict(self) -> dict:
        return asdict(self)  # every field, in order: the contract's keys


@dataclass(frozen=True, kw_only=True)
class ConfigurationCheck:
    """Whether the data look like this configuration: ``status`` "consistent", "unit slip" or "another
    configuration", the nominal chi2/nu, the statement (None when consistent), the unit slips and how far
    the nuisances would have to move (largest first)."""

    status: str
    nominal_chi2_per_dof: float
    statement: str | None = None
    unit_slips: tuple[UnitSlip, ...] = ()
    moves: tuple[NuisanceMove, ...] = ()
    plausibility: dict | None = None  # the final explanation's (uq.diagnosis.calibration.plausibility)
    reach_chi2_per_dof: float | None = None  # the reach fit's, where one was made
    in_play: tuple[str, ...] = ()  # the explanations still in play: effects and "another configuration"

    @property
    def consistent(self) -> bool:
        """No slip and no other configuration: the data may be diagnosed (an "ambiguous" check still names
        the effects in play, beside another configuration)."""
        return self.status not in ("unit slip", "another configuration")

    def to_dict(self) -> dict:
        return {"status": self.status, "nominal_chi2_per_dof": self.nominal_chi2_per_dof, "statement": self.statement,
                "unit_slips": [s.to_dict() for s in self.unit_slips], "moves": [m.to_dict() for m in self.moves],
                "plausibility": self.plausibility, "reach_chi2_per_dof": self.reach_chi2_per_dof,
                "in_play": list(self.in_play)}


def unit_slips(y: np.ndarray, nominal: np.ndarray, columns) -> list[UnitSlip]:
    """The outputs whose measured values ``y`` (n, k) sit a uniform factor of about 1000 from ``nominal`` (n, k)."""
    y, nominal = np.atleast_2d(np.asarray(y, float).T).T, np.atleast_2d(np.asarray(nominal, float).T).T
    out = []
    for k, column in enumerate(columns):
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = float(np.nanmedian(y[:, k] / nominal[:, k]))
        if not np.isfinite(ratio) or ratio <= 0:
            continue
        for factor in (1.0 / SLIP_FACTOR, SLIP_FACTOR):
            if abs(np.log(ratio / factor)) < np.log(SLIP_BAND):
                given, si = SLIP_UNITS.get(column, ("another unit", "the model's unit"))
                sense = "smaller" if factor < 1 else "larger"
                guess = f"given in {given}? In {si}" if factor < 1 else f"in {si}"
                out.append(UnitSlip(output=column, ratio=ratio, factor=factor,
                                    statement=f"{column} is about {SLIP_FACTOR:g} times {sense} than this "
                                              f"configuration predicts (median ratio {ratio:.3g}): {guess} the "
                                              f"values would be {1 / factor:g} times those in the file"))
    return out


def reach_nuisances(nuisances) -> tuple:
    """The nuisances in a box :data:`REACH` times their prior's about the prior mean (a positive parameter
    stays above a tenth of its mean, a non-negative one at or above 0)."""
    out = []
    for q in nuisances:
        lo = q.neutral - REACH * (q.neutral - q.bounds[0])
        hi = q.neutral + REACH * (q.bounds[1] - q.neutral)
        if q.bounds[0] > 0:
            lo = max(lo, 0.1 * q.neutral)
        elif q.bounds[0] == 0:
            lo = 0.0
        out.append(replace(q, bounds=(lo, hi)))
    return tuple(out)


def moves(nuisances, theta: np.ndarray) -> list[NuisanceMove]:
    """How far each nuisance moved: name, unit, nominal value, value, shift in prior sigmas, factor, on the box."""
    rows = []
    for q, v in zip(nuisances, np.asarray(theta, float)):
        span = q.bounds[1] - q.bounds[0]
        rows.append(NuisanceMove(name=q.name, unit=q.unit, nominal=float(q.neutral), value=float(v),
                                 shift_sigma=float((v - q.neutral) / q.prior_sd),
                                 factor=float(v / q.neutral) if q.neutral else None,
                                 on_bound=bool(min(v - q.bounds[0], q.bounds[1] - v) < 1e-3 * span)))
    return sorted(rows, key=lambda r: -abs(r.shift_sigma))


def consistent(nominal_chi2_nu: float) -> ConfigurationCheck:
    """The check when the data look like this configuration."""
    return ConfigurationCheck(status="consistent", nominal_chi2_per_dof=float(nominal_chi2_nu))


def check(nominal_chi2_nu: float, slips: list[UnitSlip], moved: list[NuisanceMove],
          rmse_rel: dict) -> ConfigurationCheck:
    """The ``configuration_check`` of a mismatch: a unit slip (``slips``) or another machine (``moved``, the
    reach fit's :func:`moves`; ``rmse_rel``: output -> the calibrated baseline's relative RMS error)."""
    if slips:
        status = "unit slip"
        text = ("The measurements may be in another unit: " + "; ".join(s.statement for s in slips)
                + ". Fix the unit and diagnose again; no effect is named.")
    else:
        status = "another configuration"
        far = [m for m in moved if abs(m.shift_sigma) > FAR_SIGMA]
        words = "; ".join(f"{m.name} from {m.nominal:.4g} to {m.value:.4g} {m.unit} "
                          f"({m.shift_sigma:+.0f} sigma{', at the edge of the search' if m.on_bound else ''})"
                          for m in far)
        misses = ", ".join(f"{k} by {100 * v:.0f} %" for k, v in rmse_rel.items())
        text = (f"The data may not come from this configuration (nominal chi2/nu = {nominal_chi2_nu:.3g}; the "
                f"calibrated baseline still misses {misses}). To match them, {words or 'the nuisances'} would "
                "have to move. Diagnose against the machine the data come from (--config FILE, or model= a model "
                "built with its values); no effect is named.")
    return ConfigurationCheck(status=status, nominal_chi2_per_dof=float(nominal_chi2_nu), statement=text,
                              unit_slips=tuple(slips), moves=tuple(moved))

