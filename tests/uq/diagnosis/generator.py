"""Data made outside the catalogue: missing physics in other forms and sizes, for judging the diagnosis.

Nothing here reuses the catalogue's effect classes (:mod:`physics.effects.support`,
:mod:`physics.effects.drivetrain`): every hidden effect is written below against the hook contract
of :mod:`physics.effects.base` (or, where no hook reaches, as a per-condition value of a component
the physics takes as an array), and the noise is drawn here. The truth is the component physics
itself: the support network (:func:`physics.support.network.solve`), the rig's first harmonic
(:func:`physics.rig.harmonic_balance`, which matches the time-domain rig to a few 1e-4) and the
drivetrain's undamped modes (:func:`physics.drivetrain.modal.undamped_modes`).

:data:`CASES` lists the cases of the issue's "How to test it": name -> :class:`Case` (model, kind
"catalogue form" / "other form" / "outside" / "null", the catalogue effects that are the true
cause, the discrepancy hooks where the physics sits, and the maker of the data).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
import pandas as pd

from physics.drivetrain import DrivetrainModel
from physics.drivetrain.modal import undamped_modes
from physics.effects import BaseEffect, DrivetrainEffect, EffectValues, Parameter
from physics.rig import Rig, harmonic_balance
from physics.support import SupportModel, network
from physics.support.reference import CAGE_STIFFNESS_N_PER_M, RIG_MASS_KG

T_REF = 20.0  # [degC] assembly temperature of the temperature-dependent forms


# -- support: hidden effects written against the hooks -------------------------------------------------
def _tangential_scaled(F, motion, k_factor, c_factor):
    """Film force with its radial part times k_factor and its tangential part times c_factor."""
    r_hat, t_hat, _ = motion.frame()
    Fr = F[0] * r_hat[0] + F[1] * r_hat[1]
    Ft = F[0] * t_hat[0] + F[1] * t_hat[1]
    return tuple(k_factor * Fr * r_hat[k] + c_factor * Ft * t_hat[k] for k in (0, 1))


@dataclass(frozen=True)
class FilmFactors(BaseEffect):
    """Film coefficients times constant factors: K_sfd kf, C_sfd cf (a uniform damping; seals as a pure factor)."""

    name: str = "gen_film_factors"
    parameters: tuple = (Parameter("kf", 1.0, (0.1, 10.0), 1.0), Parameter("cf", 1.0, (0.1, 10.0), 1.0))

    def film(self, p, K, C, film):
        return K * p["kf"], C * p["cf"]

    def film_force(self, p, F, motion):
        return _tangential_scaled(F, motion, p["kf"], p["cf"])

    def film_damping(self, p, D, motion):
        return p["cf"][..., None, None] * D


@dataclass(frozen=True)
class HystereticRing(BaseEffect):
    """An elastomer ring K (1 + i eta) in parallel with the film: K_x = K, C_x = eta K / omega (no softening)."""

    name: str = "gen_hysteretic_ring"
    parameters: tuple = (Parameter("K", 0.0, (0.0, 1e8), 1e6, "N/m"), Parameter("eta", 0.0, (0.0, 2.0), 0.1))

    def parallel(self, p, T_s, omega):
        return p["K"] * np.ones_like(T_s), p["eta"] * p["K"] / omega


@dataclass(frozen=True)
class ViscousRing(BaseEffect):
    """A viscous ring damping C (1 - 5e-3 (T_s - 20 degC)) in parallel with the film, of any size."""

    name: str = "gen_viscous_ring"
    parameters: tuple = (Parameter("C", 0.0, (0.0, 1e6), 1e3, "N s/m"),)

    def parallel(self, p, T_s, omega):
        return 0.0 * T_s, p["C"] * (1.0 - 5e-3 * (T_s - T_REF))


@dataclass(frozen=True)
class QuadraticClearance(BaseEffect):
    """Clearance growing as the square of the film temperature rise: c (1 + a (T_f - 20 degC)^2)."""

    name: str = "gen_quadratic_clearance"
    parameters: tuple = (Parameter("a", 0.0, (0.0, 1e-3), 1e-5, "1/K^2"),)

    def clearance(self, p, c, T_f):
        return c * (1.0 + p["a"] * (T_f - T_REF) ** 2)


@dataclass(frozen=True)
class LoadedFitCompliance(BaseEffect):
    """A housing-fit compliance that grows with the bearing load, h = h0 (K_b / 1e8 N/m)^2, in series.

    The ball secant stiffness K_b rises with the force (Hertz), so the compliance does too.
    """

    name: str = "gen_loaded_fit"
    parameters: tuple = (Parameter("h0", 0.0, (0.0, 1e-6), 1e-9, "m/N"),)

    def bearing_stiffness(self, p, K_b, T_s):
        return K_b / (1.0 + K_b * p["h0"] * (K_b / 1e8) ** 2)

    def series_compliance(self, p, T_s):
        return p["h0"]  # the time-domain form at K_b = 1e8 N/m (unused by the harmonic balance)


# -- the support's data --------------------------------------------------------------------------------
def support_conditions() -> pd.DataFrame:
    """24 conditions: 30, 50, 65, 80, 100 degC at 1200 N, 40 Hz; 2200, 3200 N at 30 degC; frequency sweeps
    20-320 Hz at (30, 80 degC) x (1200, 3200 N), written here (the matrix of [Flexible supports, Sec. 3])."""
    rows = [(T, 1200.0, 40.0) for T in (30.0, 50.0, 65.0, 80.0, 100.0)] + [(30.0, F, 40.0) for F in (2200.0, 3200.0)]
    rows += [(T, F, f) for T in (30.0, 80.0) for F in (1200.0, 3200.0) for f in (20.0, 40.0, 80.0, 160.0, 320.0)]
    return pd.DataFrame(list(dict.fromkeys(rows)), columns=["temperature_C", "force_N", "frequency_Hz"])


def rig_conditions() -> pd.DataFrame:
    """27 rig conditions below its 40 Hz resonance: 30, 55, 80 degC x 500, 1200, 2200 N x 15, 20, 30 Hz."""
    T, F, f = np.meshgrid([30.0, 55.0, 80.0], [500.0, 1200.0, 2200.0], [15.0, 20.0, 30.0], indexing="ij")
    return pd.DataFrame({"temperature_C": T.ravel(), "force_N": F.ravel(), "frequency_Hz": f.ravel()})


@lru_cache(maxsize=1)
def _support() -> SupportModel:
    return SupportModel.reference()


@lru_cache(maxsize=1)
def _rig() -> Rig:
    return Rig()


def support_truth(conditions: pd.DataFrame, effects=(), arrays=None, rig: bool = False) -> np.ndarray:
    """True (K, C) (m, 2) [N/m, N s/m] with ``effects`` (EffectValues) and per-condition component values.

    ``arrays``: callable conditions -> {clearance_m | cage_stiffness_N_per_m | bearing_gap_m: (m,) array}.
    ``rig``: the rig's identified K = Re(F / z_shaft) + m_rig w^2, C = Im(F / z_shaft) / w instead of the
    force-controlled network.
    """
    c = {k: conditions[k].to_numpy(float) for k in ("temperature_C", "force_N", "frequency_Hz")}
    extra = arrays(conditions) if arrays else {}
    if not rig:
        model = _support().with_(effects=tuple(effects))
        s = network.solve(model, c["temperature_C"], c["force_N"], c["frequency_Hz"], **extra)
        return np.stack([s.stiffness_N_per_m, s.damping_Ns_per_m], axis=1)
    hb = harmonic_balance(_rig().with_(effects=tuple(effects)), {**c, **extra})
    assert hb.converged.all(), "the hidden effect makes the rig's orbit reach the housing"
    omega = 2.0 * np.pi * c["frequency_Hz"]
    Z = c["force_N"] / hb.shaft_phasor
    return np.stack([Z.real + RIG_MASS_KG * omega**2, Z.imag / omega], axis=1)


def noisy(conditions: pd.DataFrame, truth: np.ndarray, repeats: int, noise=(0.01, 0.02), seed=0) -> pd.DataFrame:
    """``repeats`` rows per condition: the truth times (1 + noise N(0, 1)), relative one-sigma noise on K, C."""
    rng = np.random.default_rng(seed)
    idx = np.repeat(np.arange(len(conditions)), repeats)
    out = conditions.iloc[idx].reset_index(drop=True)
    y = truth[idx] * (1.0 + np.asarray(noise) * rng.standard_normal((len(idx), 2)))
    out["repeat"] = np.tile(np.arange(1, repeats + 1), len(conditions))
    out["stiffness_N_per_m"], out["damping_Ns_per_m"] = y[:, 0], y[:, 1]
    return out


# -- drivetrain: hidden effects ------------------------------------------------------------------------
@dataclass(frozen=True)
class GroupRate(DrivetrainEffect):
    """The rates of the springs of ``group`` (a prefix; ``columns`` picks some of them) times
    (a + b T / 100 N m), or times T / (T + T0) when ``saturating`` (a lash of another form)."""

    group: str = "chain"
    a: float = 1.0
    b: float = 0.0
    columns: tuple | None = None
    T0: float = 0.0
    name: str = "gen_group_rate"
    parameters: tuple = ()

    def rates(self, p, k, group, T):
        cols = np.flatnonzero(np.char.startswith(group.astype(str), self.group))
        cols = cols if self.columns is None else cols[list(self.columns)]
        k = k.copy()
        factor = self.a + self.b * T / 100.0 if not self.T0 else T / (T + self.T0)
        k[:, cols] *= factor[:, None]
        return k


def drivetrain_frequencies(torques, n_modes: int, effect=None, body: str | None = None,
                           mass_factor: float = 1.0, inertia_factor: float = 1.0) -> np.ndarray:
    """Sorted natural frequencies [Hz] (m, n_modes) with an effect on the rates and one body's mass/inertia changed.

    The body's translational DOFs (axial, lateral, modal) have their mass rows and columns scaled by
    sqrt(mass_factor), its rotational ones (torsion, tilt) by sqrt(inertia_factor): M -> D M D.
    """
    model = DrivetrainModel.reference()
    T = np.asarray(torques, float)
    k, _ = model.spring_rates(T)
    if effect is not None:
        k = effect.rates({}, k, model.springs.group, T)
    d = np.ones(model.n_dof)
    for j, (b, motion) in enumerate(model.dof_labels()):
        if b == body:
            d[j] = np.sqrt(inertia_factor if motion in ("torsion", "tilt") else mass_factor)
    M = model.layout.M * np.outer(d, d)
    lam, _ = undamped_modes(model.layout.K_shaft + model.springs.stiffness(k), M)
    return np.sqrt(lam[:, :n_modes]) / (2.0 * np.pi)


def drivetrain_frame(f: np.ndarray, torques, repeats: int, noise: float, seed) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    T, mode, rep = np.meshgrid(torques, np.arange(f.shape[1]), np.arange(repeats), indexing="ij")
    y = f[:, :, None] * (1.0 + noise * rng.standard_normal(T.shape))
    return pd.DataFrame({"torque_Nm": T.ravel(), "mode": mode.ravel(), "repeat": rep.ravel(),
                         "frequency_Hz": y.ravel()})


# -- the cases -----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Case:
    """One test case: ``make(seed) -> DataFrame``; ``true_effects``: catalogue effects that are the cause
    (acting on the same component in the catalogue's form); ``hooks``: discrepancy hooks where it sits."""

    model: str
    kind: str
    make: object = field(repr=False)
    true_effects: tuple = ()
    hooks: tuple = ()


def _support_case(effects=(), arrays=None, rig=False, repeats=3):
    def make(seed=0):
        cond = rig_conditions() if rig else support_conditions()
        return noisy(cond, support_truth(cond, effects, arrays, rig), repeats, seed=seed)
    return make


def _drive_case(effect=None, body=None, mass_factor=1.0, inertia_factor=1.0, repeats=2):
    def make(seed=0):
        torques = np.geomspace(2.0, 100.0, 8)
        f = drivetrain_frequencies(torques, 6, effect, body, mass_factor, inertia_factor)
        return drivetrain_frame(f, torques, repeats, 0.002, seed)
    return make


_ev = EffectValues


def _cage_falling(c: pd.DataFrame) -> dict:
    """The squirrel-cage stiffness falling 6 % per kN of force (no catalogue member acts on the force)."""
    return {"cage_stiffness_N_per_m": CAGE_STIFFNESS_N_PER_M * (1.0 - 0.06 * c["force_N"].to_numpy() / 1000.0)}

CASES = {
    # support network: other forms and sizes of catalogue kinds
    "support: uniform damping x1.5": Case("support", "other form", _support_case(
        [_ev(FilmFactors(), {"cf": 1.5})]), ("end_seals", "full_film"), ("film_C",)),
    "support: hysteretic O-ring K(1+0.3i)": Case("support", "other form", _support_case(
        [_ev(HystereticRing(), {"K": 3e6, "eta": 0.3})]), ("oring_support",), ("parallel_K", "parallel_C")),
    "support: O-ring damping 4e4 > bound": Case("support", "other size", _support_case(
        [_ev(ViscousRing(), {"C": 4e4})]), ("oring_support",), ("parallel_C",)),
    "support: end seals as a pure factor": Case("support", "other form", _support_case(
        [_ev(FilmFactors(), {"kf": 1.2, "cf": 1.4})]), ("end_seals",), ("film_C", "film_K")),
    "support: quadratic thermal clearance": Case("support", "other form", _support_case(
        [_ev(QuadraticClearance(), {"a": 4e-5})]), ("thermal_clearance",), ("clearance",)),
    "support: force-dependent fit compliance": Case("support", "other form", _support_case(
        [_ev(LoadedFitCompliance(), {"h0": 4e-9})]), ("interface_compliance",), ("bearing_stiffness",)),
    # support network: outside the catalogue
    "support: bearing gap rising with temperature": Case("support", "outside", _support_case(
        arrays=lambda c: {"bearing_gap_m": 6e-6 + 0.15e-6 * (c["temperature_C"].to_numpy() - T_REF)}),
        (), ("bearing_stiffness",)),
    "support: cage stiffness falling with force": Case("support", "outside", _support_case(
        arrays=_cage_falling),
        (), ("cage_stiffness",)),
    "support: null": Case("support", "null", _support_case()),
    # the rig's first harmonic
    "rig: uniform damping x1.5": Case("rig", "other form", _support_case(
        [_ev(FilmFactors(), {"cf": 1.5})], rig=True), ("end_seals", "full_film"), ("film_C",)),
    "rig: O-ring damping 4e4 > bound": Case("rig", "other size", _support_case(
        [_ev(ViscousRing(), {"C": 4e4})], rig=True), ("oring_support",), ("parallel_C",)),
    "rig: hysteretic O-ring K(1+0.3i)": Case("rig", "other form", _support_case(
        [_ev(HystereticRing(), {"K": 3e6, "eta": 0.3})], rig=True), ("oring_support",), ("parallel_K", "parallel_C")),
    "rig: end seals as a pure factor": Case("rig", "other form", _support_case(
        [_ev(FilmFactors(), {"kf": 1.2, "cf": 1.4})], rig=True), ("end_seals",), ("film_C", "film_K")),
    "rig: cage stiffness falling with force": Case("rig", "outside", _support_case(
        arrays=_cage_falling,
        rig=True), (), ("cage_stiffness",)),
    "rig: null": Case("rig", "null", _support_case(rig=True)),
    # drivetrain
    "drivetrain: lash of another form T/(T+4)": Case("drivetrain", "other form", _drive_case(
        GroupRate("freewheel", columns=(0,), T0=4.0)), ("clutch_lash",), ("rate:freewheel",)),
    "drivetrain: chain stiffness rising with load": Case("drivetrain", "outside", _drive_case(
        GroupRate("chain", a=0.8, b=0.8)), (), ("rate:chain",)),
    "drivetrain: housing translations x0.4": Case("drivetrain", "outside", _drive_case(
        GroupRate("housing", a=0.4, columns=(0, 1, 2))), (), ("rate:housing:translations",)),
    "drivetrain: chainring inertia x1.3": Case("drivetrain", "outside", _drive_case(
        body="chainring", inertia_factor=1.3), (), ("inertia:chainring",)),
    "drivetrain: null": Case("drivetrain", "null", _drive_case()),
}
