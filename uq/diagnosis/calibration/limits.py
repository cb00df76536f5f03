"""Plausible ranges and physical limits of the effect parameters: bounds that do not hide the answer.

An effect parameter's ``bounds`` (:class:`physics.effects.Parameter`) are its *plausible* range
for a well-built support or drivetrain. A candidate whose best fit sits on that range's edge is
refitted within the wider *physical limit* below before it is compared with the others, and is
reported as "present, needs ``param`` beyond its plausible range" with the value the wider fit
wants (:func:`uq.diagnosis.screening.steps.refit`). A user's parameter may carry its own ``limit``
attribute (a (low, high) pair); without one its physical limit is its bounds.

Physical limits of the catalogues and their sources:

=============================================  ================  ============================================
parameter                                      limit             physical source
=============================================  ================  ============================================
``end_seals.seal_fraction``                    (0, 1)            1 is the perfectly sealed, long-bearing film
                                                                 (Reynolds' long-bearing limit of the pi film)
``oring_support.K_o``                          (0, 1e8) N/m      four times the squirrel cage: rings stiffer
                                                                 than the cage would carry the rotor alone
``oring_support.K_q``                          (0, 1.5e8) N/m    loss factor eta <= 1.5 of a filled elastomer
                                                                 and K_o <= 1e8 N/m: K_q = eta K_o
``oring_support.C_o``                          (0, 1e5) N s/m    the viscous form: eta <= 1.5 at 40 Hz and
                                                                 K_o <= 1e8 N/m: C = eta K / w
``interface_compliance.compliance``            (0, 2e-7) m/N     a fit that yields 0.2 um per N: one tenth of
                                                                 the housing's 1e7 N/m, a loose, rattling fit
``thermal_clearance.expansion``                (0, 2e-2) 1/K     a filled-polymer sleeve (42e-6 1/K) on a
                                                                 steel journal: (42 - 12) 1e-6 R / c, R/c = 670
``fluid_inertia.inertia_factor``               (0, 30)           a tenth of the sealed (long) damper's added
                                                                 mass pi rho R^3 L / c, 12 (R/L)^2 = 340 times
                                                                 the short film's for this damper
``full_film.film_blend``                       (0, 1)            1 is the uncavitated 2-pi film
``cage_softening.softening``                   (0, 1.2e-2) 1/K   the cage keeps a positive stiffness at
                                                                 100 degC: b < 1 / (100 - 20) K
``housing_fixation.factor``                    (0.005, 1)        a bushing with 0.5 % of its rocking rate
                                                                 (the rate of the bare rubber sleeve)
``clutch_lash.lash_torque_Nm``                 (0, 150) N m      the top of the drivetrain's torque range
``mesh_load_stiffening.knee_torque_Nm``        (0, 150) N m      the top of the drivetrain's torque range
``rotor_inertia.factor``                       (0.2, 5)          a rotor stack of a fifth to five times its
                                                                 drawn inertia: a wrong part, not a tolerance
=============================================  ================  ============================================
"""
from __future__ import annotations

from dataclasses import fields, is_dataclass, replace

import numpy as np

PHYSICAL_LIMITS = {
    "end_seals.seal_fraction": (0.0, 1.0),
    "oring_support.K_o": (0.0, 1e8),
    "oring_support.K_q": (0.0, 1.5e8),
    "oring_support.C_o": (0.0, 1e5),
    "interface_compliance.compliance": (0.0, 2e-7),
    "thermal_clearance.expansion": (0.0, 2e-2),
    "fluid_inertia.inertia_factor": (0.0, 30.0),
    "full_film.film_blend": (0.0, 1.0),
    "cage_softening.softening": (0.0, 1.2e-2),
    "housing_fixation.factor": (0.005, 1.0),
    "clutch_lash.lash_torque_Nm": (0.0, 150.0),
    "mesh_load_stiffening.knee_torque_Nm": (0.0, 150.0),
    "rotor_inertia.factor": (0.2, 5.0),
}
EDGE = 0.01  # a fit within 1 % of the range from a bound sits on it


def limit_of(name: str, parameter) -> tuple[float, float]:
    """The physical limit of the vector parameter ``name`` ("effect.param"): its own ``limit``, the table,
    or its bounds."""
    own = getattr(parameter, "limit", None)
    lo, hi = own if own is not None else PHYSICAL_LIMITS.get(name, parameter.bounds)
    return min(float(lo), parameter.bounds[0]), max(float(hi), parameter.bounds[1])


def on_bound(fw, theta: np.ndarray, lower: np.ndarray | None = None, upper: np.ndarray | None = None) -> list[str]:
    """The effect parameters of ``fw`` whose value sits on a bound (default the plausible range) that is not
    their neutral value (an effect at its neutral value is simply absent)."""
    lower = fw.vector.lower if lower is None else lower
    upper = fw.vector.upper if upper is None else upper
    out = []
    for i, (name, is_effect) in enumerate(zip(fw.names, fw.vector.is_effect)):
        if not is_effect:
            continue
        span = upper[i] - lower[i]
        neutral = fw.vector.mean[i]
        at_hi = theta[i] > upper[i] - EDGE * span and upper[i] != neutral
        at_lo = theta[i] < lower[i] + EDGE * span and lower[i] != neutral
        if at_hi or at_lo:
            out.append(name)
    return out


def _copyable(effect: object) -> bool:
    """Whether ``effect`` is a dataclass with a ``parameters`` field (a copy with other bounds can be made)."""
    return is_dataclass(effect) and "parameters" in {f.name for f in fields(effect)}


def widened(effects, names) -> tuple:
    """``effects`` with the parameters ``names`` ("effect.param") given their physical limit as bounds.

    The physics refuses values outside a parameter's bounds, so the wider box needs a copy of the
    effect (a dataclass with a ``parameters`` field; any other effect is kept as it is).
    """
    out = []
    for e in effects:
        mine = [q for q in e.parameters if f"{e.name}.{q.name}" in names]
        if mine and _copyable(e):
            params = tuple(replace(q, bounds=limit_of(f"{e.name}.{q.name}", q)) if q in mine else q
                           for q in e.parameters)
            e = replace(e, parameters=params)
        out.append(e)
    return tuple(out)
