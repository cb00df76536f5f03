"""Parameters, excitations and records of the virtual rig (``physics.rig.simulation``)."""
from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from physics.numerics.checks import InputError, require_in_range, require_positive
from physics.rig.forces import BearingLaw, FilmLaw
from physics.support import network
from physics.support.lubricant import Lubricant
from physics.support.model import SupportModel
from physics.support.ranges import check_value, require_point
from physics.support.reference import RIG_JOURNAL_MASS_KG

if TYPE_CHECKING:  # for the annotation only: condition_parameters imports it where the rig has effects
    from physics.rig.effects import RigEffects

SAMPLE_RATE_HZ = 5120.0


@dataclass(frozen=True)
class Sine:
    """Constant-frequency rotating force: phase omega t. ``frequency_Hz`` shape (batch,)."""

    frequency_Hz: np.ndarray

    def phase(self, t: float) -> np.ndarray:
        return 2.0 * np.pi * self.frequency_Hz * t

    def start_frequency(self) -> np.ndarray:
        return self.frequency_Hz

    def frequencies(self) -> list[np.ndarray]:
        """Frequencies [Hz] the run passes through (for the step-size estimate)."""
        return [self.frequency_Hz]


@dataclass(frozen=True)
class LinearSweep:
    """Linear sweep f(t) = f0 + (f1 - f0) t / T [Hz] for 0 <= t <= T, then constant f1."""

    f0: np.ndarray
    f1: np.ndarray
    duration_s: float

    def frequency(self, t) -> np.ndarray:
        t = np.minimum(t, self.duration_s)
        return self.f0 + (self.f1 - self.f0) * t / self.duration_s

    def phase(self, t) -> np.ndarray:
        tc = np.minimum(t, self.duration_s)
        k = (self.f1 - self.f0) / self.duration_s
        return 2.0 * np.pi * (self.f0 * tc + 0.5 * k * tc * tc + self.f1 * (t - tc))

    def start_frequency(self) -> np.ndarray:
        return self.f0

    def frequencies(self, n: int = 24) -> list[np.ndarray]:
        """Frequencies [Hz] the run passes through (for the step-size estimate)."""
        return [self.f0 + (self.f1 - self.f0) * k / (n - 1) for k in range(n)]


# -- parameters, results ----------------------------------------------------------------------
@dataclass(frozen=True)
class Rig:
    """The virtual rig: the support's components plus the rig's own choices.

    Attributes
    ----------
    support : SupportModel
        Components (lubricant, SFD geometry, bearing, cage), rig mass and oil flow.
    journal_mass : float
        Mass of the bearing outer ring and damper journal [kg].
    bearing_law : {"hertz", "linear"}
        Hertz ball forces, or a constant stiffness (the model's secant at the condition).
    film_law : {"pi", "2pi", "linear"}
        Short-bearing film from the pressure field, or constant K, C (the model's at the condition).
    thermal : bool
        Film temperature from the thermal balance (True) or fixed at the supply temperature.
    thermal_tau_s : float
        Time constant of the film-temperature lag [s].
    n_theta : int
        Circumferential Gauss nodes of the film force over the pressurised half (16 agree with
        200 to 6e-6 at eps = 0.9, 1e-8 at eps = 0.7).
    sample_rate_Hz : float
        Output sample rate [Hz].
    substeps : int or None
        Integrator steps per output sample; None lets each condition take its own from
        :func:`stable_substeps` (see :func:`physics.rig.simulation.step_counts`).
    settle_s : float
        Simulated start-up that is discarded before the output begins [s].
    integrator : {"etdrk4", "rk4"}
        ``"etdrk4"`` (default): exponential time differencing RK4 (Cox & Matthews 2002) with the
        film's damping on the journal, D = -dF_film/dv frozen over a step, as the linear part
        (closed-form 2 x 2 matrix functions), so the squeeze damping, stiff at high eccentricity,
        no longer limits the step; ``"rk4"``: classical RK4 (also used for the 2pi film).
    effects : tuple of (effect or name, {parameter: value or (batch,) array}) pairs
        Effects of :mod:`physics.effects.base` acting inside the rig's physics (:mod:`physics.rig.effects`);
        empty (default): the baseline rig, unchanged. They need the nonlinear laws (hertz, pi).
    min_substeps : int
        Fewest steps per output sample. The frozen D costs accuracy at high eccentricity (order
        reduction): at 40 Hz on the paper's test matrix (eps 0.68-0.89) K and C agree with the harmonic
        balance to 1e-3 with 2 steps per sample, 2.5e-4 with 4, 5e-5 with 8 (RK4 needs 16 to be stable).
    """

    support: SupportModel = field(default_factory=SupportModel.reference)
    journal_mass: float = RIG_JOURNAL_MASS_KG
    bearing_law: BearingLaw = "hertz"
    film_law: FilmLaw = "pi"
    thermal: bool = True
    thermal_tau_s: float = 0.02
    n_theta: int = 16
    sample_rate_Hz: float = SAMPLE_RATE_HZ
    substeps: int | None = None
    settle_s: float = 0.3
    integrator: str = "etdrk4"
    min_substeps: int = 2
    effects: tuple = ()

    def __post_init__(self) -> None:
        if self.effects and (self.bearing_law != "hertz" or self.film_law != "pi"):
            raise InputError("the rig takes effects with bearing_law='hertz' and film_law='pi' only, "
                             f"not {self.bearing_law!r} and {self.film_law!r}")
        check_value("rig.journal_mass_kg", self.journal_mass)
        require_positive("thermal_tau_s", self.thermal_tau_s, "s")
        require_positive("sample_rate_Hz", self.sample_rate_Hz, "Hz")
        require_in_range("settle_s", self.settle_s, 0.0, np.inf, unit="s")
        if self.bearing_law not in ("hertz", "linear"):
            raise InputError(f"bearing_law = {self.bearing_law!r}; choose 'hertz' or 'linear'")
        if self.film_law not in ("pi", "2pi", "linear"):
            raise InputError(f"film_law = {self.film_law!r}; choose 'pi', '2pi' or 'linear'")
        if self.integrator not in ("etdrk4", "rk4"):
            raise InputError(f"integrator = {self.integrator!r}; choose 'etdrk4' or 'rk4'")
        if self.min_substeps < 1:
            raise InputError(f"min_substeps = {self.min_substeps}; give a positive integer")
        if self.substeps is not None and self.substeps < 1:
            raise InputError(f"substeps = {self.substeps}; give a positive integer or None")

    def with_(self, **changes) -> Rig:
        return replace(self, **changes)

    @classmethod
    def from_toml(cls, path) -> Rig:
        """The rig on the support of a configuration file (:meth:`SupportModel.from_toml`, the same file);
        ``[rig] journal_mass_kg`` sets :attr:`journal_mass`."""
        from physics.support.config import read_support_config

        return rig_from_config(read_support_config(path))


def rig_from_config(merged) -> Rig:
    """The rig of a merged support configuration (:mod:`physics.support.config`): its support and journal mass."""
    from physics.support.config import support_from_config

    journal_mass = float(merged.values["rig"]["journal_mass_kg"])
    return Rig(support=support_from_config(merged, SupportModel), journal_mass=journal_mass)


@dataclass(frozen=True)
class RigRecord:
    """Signals of a batch of rig runs, sampled at ``sample_rate_Hz``.

    Attributes
    ----------
    time_s : ndarray (n,)
        Sample times after the discarded start-up [s], starting at 0.
    force_N : ndarray (batch, n, 2)
        Shaker forces on the shaft (x, y) [N].
    disp_m, velocity_m_per_s : ndarray (batch, n, 2)
        Shaft (inner-ring) displacement [m] and velocity [m/s], what the probes see.
    journal_disp_m : ndarray (batch, n, 2)
        Damper-journal displacement [m].
    film_temperature_C : ndarray (batch,)
        Mean film temperature over the record [degC].
    max_eccentricity_ratio : ndarray (batch,)
        Largest |r2| / c over the record.
    sample_rate_Hz, mass_kg : float
        Output rate [Hz] and the shaft mass m [kg] (for K = Re(F/z) + m w^2).
    substeps : int
        The most integrator steps per output sample any condition used.
    condition_substeps : ndarray of int (batch,) or None
        Each condition's own steps per sample (its step is 1 / (sample_rate_Hz * that)).
    """

    time_s: np.ndarray
    force_N: np.ndarray
    disp_m: np.ndarray
    velocity_m_per_s: np.ndarray
    journal_disp_m: np.ndarray
    film_temperature_C: np.ndarray
    max_eccentricity_ratio: np.ndarray
    sample_rate_Hz: float
    mass_kg: float
    substeps: int = 1
    condition_substeps: np.ndarray | None = None


def as_batch(conditions, n=None):
    """Columns temperature_C, force_N, frequency_Hz (+ optional) of a mapping/DataFrame as arrays (batch,)."""
    arrays = {k: np.atleast_1d(np.asarray(conditions[k], dtype=float)) for k in conditions}
    for name in ("temperature_C", "force_N", "frequency_Hz"):
        if name not in arrays:
            raise InputError(f"conditions lack the column {name!r}; they have {sorted(arrays)}")
    size = max(a.size for a in arrays.values())
    return {k: np.broadcast_to(a, (size,)).copy() for k, a in arrays.items()}


@dataclass(frozen=True)
class RigConditions:
    """The per-condition physical parameters of a batch of rig runs, arrays (batch,) checked against their ranges.

    Attributes
    ----------
    T_s : supply (oil) temperature [degC]
    F : shaker force amplitude [N]
    c : damper clearance [m]
    K_sc : cage stiffness [N/m] (with the effects' cage hook applied)
    gap : bearing gap [m] (0 for a bearing without fit gap)
    m : moving mass of the shaft [kg]
    lub : the support's Lubricant
    Q : oil flow [m^3/s]
    effects : the rig's effects (:class:`physics.rig.effects.RigEffects`), or None for the baseline rig
    K_x, C_x : the effects' parallel spring [N/m] and damper [N s/m] beside the cage (0 without effects)
    """

    T_s: np.ndarray
    F: np.ndarray
    c: np.ndarray
    K_sc: np.ndarray
    gap: np.ndarray
    m: np.ndarray
    lub: Lubricant
    Q: float
    effects: RigEffects | None
    K_x: np.ndarray
    C_x: np.ndarray

    def as_column(self) -> RigConditions:
        """The arrays as columns (batch, 1), to broadcast against a grid along the second axis."""
        columns: dict[str, Any] = {f.name: v[:, None] for f in fields(self)
                                   if isinstance(v := getattr(self, f.name), np.ndarray)}
        return replace(self, **columns)


def condition_parameters(rig: Rig, cond: dict) -> RigConditions:
    """Per-condition physical parameters (batch,) with validated inputs."""
    s = rig.support
    lub = s.lubricant
    # the conditions against the support's one table of ranges, as the network model checks them
    T_s = require_point("temperature_C", cond["temperature_C"], lub)
    F = require_point("force_N", cond["force_N"])
    require_point("frequency_Hz", cond["frequency_Hz"])
    c = require_point("clearance_m", cond.get("clearance_m", np.full_like(F, s.sfd.c)))
    K_sc = require_point("cage_stiffness_N_per_m", cond.get("cage_stiffness_N_per_m", np.full_like(F, s.cage.K_sc)))
    nominal_gap = s.bearing.gap  # None: a bearing without fit gap (a table, no bearing)
    if nominal_gap is None and np.any(np.asarray(cond.get("bearing_gap_m", 0.0)) != 0.0):
        raise InputError("bearing_gap_m: this support's bearing has no fit gap (a force-deflection table or no "
                         "bearing); drop the bearing_gap_m column")
    gap = require_point("bearing_gap_m", cond.get("bearing_gap_m", np.full_like(F, nominal_gap or 0.0)))
    m = require_point("mass_kg", cond.get("mass_kg", np.full_like(F, s.mass)))
    p = RigConditions(T_s=T_s, F=F, c=c, K_sc=K_sc, gap=gap, m=m, lub=lub, Q=s.oil_flow, effects=None,
                      K_x=np.zeros_like(F), C_x=np.zeros_like(F))
    if rig.effects:  # cage and parallel elements are fixed per condition (supply temperature, test frequency)
        from physics.rig.effects import RigEffects

        fx = RigEffects(rig.effects, F.size)
        if s.bearing.rigid and fx.mods.uses("bearing_stiffness"):
            raise InputError("this support has no bearing: the rig takes no effect on the bearing stiffness "
                             "(a compliance in series with the journal is not modelled on a rigid element)")
        K_x, C_x = fx.mods.parallel(T_s, 2.0 * np.pi * cond["frequency_Hz"])
        p = replace(p, effects=fx, K_sc=fx.mods.cage_stiffness(K_sc, T_s) * np.ones_like(F),
                    K_x=K_x * np.ones_like(F), C_x=C_x * np.ones_like(F))
    return p


LINEAR_COLUMNS = ("bearing_stiffness_N_per_m", "sfd_stiffness_N_per_m", "sfd_damping_Ns_per_m")


def linear_coefficients(rig: Rig, conditions) -> tuple:
    """Constant coefficients (K_b, K_sfd, C_sfd) of the linear laws, arrays (batch,) or None.

    Taken from the conditions' columns ``bearing_stiffness_N_per_m``, ``sfd_stiffness_N_per_m``,
    ``sfd_damping_Ns_per_m`` where given, else from the network model at the condition
    (bearing secant, film coefficients at the force-controlled orbit and film temperature).
    """
    if rig.bearing_law != "linear" and rig.film_law != "linear":
        return None, None, None
    cond = as_batch(conditions)
    if all(k in cond for k in LINEAR_COLUMNS):
        return tuple(require_positive(k, cond[k]) if k != "sfd_stiffness_N_per_m" else
                     require_in_range(k, cond[k], 0.0) for k in LINEAR_COLUMNS)
    p = condition_parameters(rig, cond)
    state = network.solve(rig.support, p.T_s, p.F, cond["frequency_Hz"], clearance_m=p.c,
                          cage_stiffness_N_per_m=p.K_sc, bearing_gap_m=gap_or_none(rig, p))
    values = [state.bearing_secant_N_per_m, state.sfd_stiffness_N_per_m, state.sfd_damping_Ns_per_m]
    return tuple(cond.get(k, v) for k, v in zip(LINEAR_COLUMNS, values))


def gap_or_none(rig: Rig, p: RigConditions) -> np.ndarray | None:
    """The per-condition bearing gap, or None where all equal the bearing's (the model's 1-D table)."""
    nominal = rig.support.bearing.gap
    return None if nominal is None or np.all(p.gap == nominal) else p.gap
