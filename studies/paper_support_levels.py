"""The three levels of the paper-support study: the paper's network, the rig's own dynamics, the diagnosed rig.

- (a) :func:`network_level`: the paper's force-controlled network ([Flexible supports, Sec. 2.4]),
  the support carrying the shaker force: "the paper's algorithm";
- (b) :func:`rig_level`: the same components solved at the rig's own orbit, the first-harmonic
  balance of the rig (:func:`physics.rig.harmonic_balance`; it matches the time-domain rig
  identified as on the real rig to a few 1e-4, tests/physics/rig), identified as the rig does,
  K = Re(F/z) + m w^2, C = Im(F/z) / w;
- (c) :func:`diagnosed_level`: level (b) with the effect that the diagnosis
  (:func:`uq.diagnosis.diagnose` with ``model="rig"``) selects on the paper's own few numbers
  (:func:`paper_measurements`), at its calibrated parameters and nuisances.

Every level returns the two sweeps of the paper's test matrix with the same column names, so one
claims table compares them (:mod:`studies.paper_support`).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from physics.effects import EffectValues, catalogue, find_effect
from physics.numerics.checks import InputError
from physics.rig import Rig, harmonic_balance
from physics.support.model import SupportModel

TEMPERATURES_C = np.linspace(30.0, 100.0, 36)
FORCES_N = np.linspace(1200.0, 3200.0, 41)
TEST_FREQUENCY_HZ = 40.0
# the paper's numbers [Flexible supports, Sec. 4.2-4.3]: damping at 1200 N, 40 Hz
PAPER_DAMPING_NS_PER_M = {30.0: 4.9e4, 100.0: 2.4e4}
PAPER_DAMPING_SIGMA = 0.10  # relative: two significant figures read off the text, repeatability not stated
PAPER_STIFFNESS_SIGMA = 0.10  # relative: "marginal" over temperature, no number given
NUISANCE_COLUMNS = ("clearance_m", "cage_stiffness_N_per_m", "bearing_gap_m", "mass_kg")


@dataclass(frozen=True)
class Level:
    """One level: its name, the two sweeps (DataFrames), its first natural frequency [Hz] and notes."""

    name: str
    temperature: pd.DataFrame
    force: pd.DataFrame
    natural_frequency_Hz: float
    notes: dict = field(default_factory=dict)


def conditions() -> tuple[pd.DataFrame, pd.DataFrame]:
    """The paper's sweeps: temperature at 1200 N and force at 30 degC, both at 40 Hz."""
    by_t = pd.DataFrame({"temperature_C": TEMPERATURES_C, "force_N": 1200.0, "frequency_Hz": TEST_FREQUENCY_HZ})
    by_f = pd.DataFrame({"temperature_C": 30.0, "force_N": FORCES_N, "frequency_Hz": TEST_FREQUENCY_HZ})
    return by_t, by_f


def network_level(model: SupportModel) -> Level:
    """(a) The paper's force-controlled network on the sweeps."""
    by_t, by_f = conditions()
    t = pd.concat([by_t, model.evaluate(by_t)], axis=1)
    f = pd.concat([by_f, model.evaluate(by_f)], axis=1)
    return Level("(a) paper's network", t, f, float(t.natural_frequency_Hz.iloc[0]))


def _rig_frame(rig: Rig, cond: pd.DataFrame) -> pd.DataFrame:
    """The rig's harmonic balance at ``cond``, identified as on the rig and split into components."""
    hb = harmonic_balance(rig, {k: cond[k].to_numpy(float) for k in cond.columns})
    if not hb.converged.all():
        raise InputError("the rig's journal orbit reaches the housing at some sweep point (no steady orbit)")
    omega = 2.0 * np.pi * cond["frequency_Hz"].to_numpy(float)
    F = cond["force_N"].to_numpy(float)
    Z = F / hb.shaft_phasor
    ball_orbit = np.abs(hb.shaft_phasor - hb.journal_phasor)
    journal = np.abs(hb.journal_phasor)
    ball_force = hb.K_b * ball_orbit
    bearing = rig.support.bearing
    tangent = np.where(hb.in_contact, bearing.table.deflection(np.maximum(ball_force, np.exp(bearing.table.v[0])))[1],
                       0.0)
    c = cond["clearance_m"].to_numpy(float) if "clearance_m" in cond else rig.support.sfd.c
    K_sc = cond["cage_stiffness_N_per_m"].to_numpy(float) if "cage_stiffness_N_per_m" in cond else rig.support.cage.K_sc
    return cond.assign(
        # identified with the rig's nominal mass (a ``mass_kg`` column is the true moving mass), as the
        # rig's identification does [Flexible supports, Sec. 3.3]
        stiffness_N_per_m=Z.real + rig.support.mass * omega**2,
        damping_Ns_per_m=Z.imag / omega,
        bearing_secant_N_per_m=hb.K_b, bearing_tangent_N_per_m=tangent, bearing_deflection_m=ball_orbit,
        sfd_stiffness_N_per_m=hb.K_sfd, sfd_damping_Ns_per_m=hb.C_sfd, sfd_orbit_m=journal,
        eccentricity_ratio=journal / c, film_temperature_C=hb.film_temperature_C,
        parallel_stiffness_N_per_m=K_sc + hb.K_sfd, bearing_share=ball_orbit / (ball_orbit + journal),
        support_force_N=ball_force, shaft_orbit_m=np.abs(hb.shaft_phasor), in_contact=hb.in_contact,
    )


def rig_natural_frequency(rig: Rig, extra: dict | None = None, f_lo: float = 25.0, f_hi: float = 80.0) -> float:
    """The rig's first natural frequency [Hz] at 1200 N, 30 degC: where Re(F/z) of its balance crosses zero.

    The phase-quadrature definition of :func:`physics.rig.sweep.natural_frequency`, on the
    harmonic balance's smallest orbit (a scan of 0.25 Hz, linear interpolation between the two
    points around the crossing); NaN if there is none in [f_lo, f_hi].
    """
    f = np.arange(f_lo, f_hi + 1e-9, 0.25)
    cond = {"temperature_C": np.full(f.size, 30.0), "force_N": np.full(f.size, 1200.0), "frequency_Hz": f}
    cond.update({k: np.full(f.size, v) for k, v in (extra or {}).items()})
    hb = harmonic_balance(rig, cond)
    re = (1200.0 / hb.shaft_phasor).real
    i = np.flatnonzero((re[:-1] > 0) & (re[1:] <= 0))
    if i.size == 0:
        return float("nan")
    k = int(i[0])
    return float(f[k] + 0.25 * re[k] / (re[k] - re[k + 1]))


def rig_level(rig: Rig | None = None, name: str = "(b) rig's own dynamics", extra: dict | None = None,
              notes: dict | None = None) -> Level:
    """(b) The support at the rig's own orbit (harmonic balance), on the sweeps; ``extra`` adds condition columns."""
    rig = rig or Rig()
    by_t, by_f = conditions()
    if extra:
        by_t, by_f = by_t.assign(**extra), by_f.assign(**extra)
    return Level(name, _rig_frame(rig, by_t), _rig_frame(rig, by_f), rig_natural_frequency(rig, extra), notes or {})


def paper_measurements(rig_b: Level) -> pd.DataFrame:
    """The paper's own numbers as a measurement set: two damping values; the stiffness only as "marginal".

    The paper states C = 4.9e4 and 2.4e4 N s/m at 30 and 100 degC (1200 N, 40 Hz) and no
    stiffness number ("a marginal reduction", Fig. 12): the stiffness rows hold level (b)'s own K
    with a 10 % sigma, so they carry that claim and nothing more. The first natural frequency
    (39.25 Hz) and the hardening with force carry no number the diagnosis could fit.
    """
    t = rig_b.temperature.set_index("temperature_C")
    rows = [{"temperature_C": T, "force_N": 1200.0, "frequency_Hz": TEST_FREQUENCY_HZ,
             "stiffness_N_per_m": float(t.loc[T, "stiffness_N_per_m"]), "damping_Ns_per_m": C,
             "stiffness_sigma": PAPER_STIFFNESS_SIGMA * float(t.loc[T, "stiffness_N_per_m"]),
             "damping_sigma": PAPER_DAMPING_SIGMA * C} for T, C in PAPER_DAMPING_NS_PER_M.items()]
    return pd.DataFrame(rows)


def diagnosed_level(rig_b: Level, n_boot: int = 200, max_effects: int = 1) -> tuple[Level, object]:
    """(c) Level (b) with the effect the diagnosis selects on :func:`paper_measurements`; returns (level, diagnosis).

    The diagnosis is the public :func:`uq.diagnosis.diagnose` with the rig's baseline
    (``model="rig"``) and the whole support catalogue; the selected effects and the calibrated
    nuisances (clearance, cage stiffness, bearing gap, moving mass) are then put into the rig and
    the sweeps solved again. With nothing selected, (c) is (b) at the calibrated nuisances.
    """
    from uq.diagnosis import diagnose

    d = diagnose(paper_measurements(rig_b), model="rig", max_effects=max_effects, n_boot=n_boot)
    cal = d.calibrations["+".join(d.selected) if d.selected else "baseline"]
    values = dict(zip(cal.names, np.asarray(cal.theta, dtype=float)))
    nuisances = {k: values[k] for k in NUISANCE_COLUMNS if k in values}
    effects = []
    for name in d.selected:
        effect = find_effect(name, catalogue("rig"))
        effects.append(EffectValues(effect, {q.name: values[f"{name}.{q.name}"] for q in effect.parameters}))
    rig = Rig().with_(effects=tuple(effects))
    params = {k: v for k, v in values.items() if k not in NUISANCE_COLUMNS}
    best = min(d.steps[0].candidates, key=lambda r: r.chi2_per_dof) if d.steps else None
    notes = {"selected": ", ".join(d.selected) or "none", "verdict": d.verdict, "parameters": params,
             "nuisances": nuisances, "explanation": d.explanation.statement,
             "baseline_chi2_per_dof": float(d.ladder[0].chi2_per_dof),
             "best_fit": None if best is None else (best.effect, float(best.chi2_per_dof))}
    label = "(c) rig + diagnosed effect" if d.selected else "(c) rig, nuisances only (no effect supported)"
    return rig_level(rig, label, extra=nuisances, notes=notes), d


__all__ = [
    "FORCES_N",
    "PAPER_DAMPING_NS_PER_M",
    "TEMPERATURES_C",
    "TEST_FREQUENCY_HZ",
    "Level",
    "conditions",
    "diagnosed_level",
    "network_level",
    "paper_measurements",
    "rig_level",
    "rig_natural_frequency",
]
