"""Multi-fidelity surrogate: a cheap model evaluated directly, a GP learning what it misses.

The high fidelity ``y_H(x)`` is expensive (the rig's whole chain: time-domain simulation plus
impedance identification, about 0.1 s per run in a batch of 128); the low fidelity ``y_L(x)`` is a
model cheap enough to evaluate wherever the surrogate predicts (the support network, about
1e5 points/s; the rig's first-harmonic balance, about 2e4 points/s). So ``y_L`` is not itself
replaced by a GP on many cheap runs (a GP predicts at 1e4-1e5 points/s with its std, no faster than
these models): it is evaluated exactly, and only the map from it to ``y_H`` is learned from the
``n_H`` expensive runs. Both work on the latent outputs of :mod:`surrogates.base` (``ln K``,
``ln C``, standardised with the high fidelity's mean and scale, the low fidelity with the same):

``method="ar1"`` (Kennedy & O'Hagan 2000, "Predicting the output from a complex computer code
when fast approximations are available", Biometrika 87, 1-13, eq. 2, with a constant ``rho``)::

    t_H(x) = a + rho t_L(x) + delta(x),    delta ~ GP (ARD Matern 5/2 or RBF, white noise)

``rho`` per output by maximum likelihood, the GP's hyper-parameters refitted at each ``rho``
(profile likelihood; a golden-section search from the least-squares ``rho`` of ``t_H`` on
``[1, t_L]``, which is kept where it is as likely, e.g. for exact data). Least squares alone is
biased where the discrepancy correlates with ``t_L`` (a factor of the temperature on a model that
also depends on it). ``a`` is the residual's mean, ``delta`` the GP on what is left. With ``t_L``
known exactly, the predictive std is delta's.

``method="nargp"`` (Perdikaris et al. 2017, "Nonlinear information fusion algorithms for
data-efficient multi-fidelity modelling", Proc. R. Soc. A 473, 20160751): one ARD GP on the
inputs augmented by the low fidelity's latent outputs ``[x, t_L(x)]``, which can learn a
non-linear, input-dependent map from ``y_L`` to ``y_H`` (the plain ARD kernel on the augmented
inputs, not the paper's structured ``k_rho(x) k_f(t_L) + k_delta(x)``; with ``t_L`` exact there
is no uncertainty of the low fidelity to propagate).

Which wins is measured (benchmarks/bench_multifidelity.py): with the rig's harmonic balance as
the low fidelity AR(1) is the more accurate (the discrepancy is a few 1e-4 and smooth); with the
support network, evaluated at the shaker force while on the rig the support carries several
times that force, the relation is non-linear and NARGP is the better of the two.

The low fidelity is named (:data:`LOW_FIDELITIES`), so that a saved surrogate rebuilds it
(the reference models of :mod:`physics`); a function ``f(X) -> DataFrame`` is accepted in memory
but cannot be saved. The inner GP is a :class:`surrogates.gp.GPSurrogate` used through its public
interface; its weights (``gp.npz``) and metadata are saved inside this surrogate's folder and
covered by its integrity hash.
"""
from __future__ import annotations

import warnings
from functools import lru_cache
from pathlib import Path

import numpy as np
import pandas as pd

from physics.numerics.checks import InputError
from surrogates.base import Surrogate
from surrogates.gp import GPSurrogate

METHODS = ("ar1", "nargp")
WEIGHTS = "multifidelity.npz"
NETWORK_COLUMNS = ("temperature_C", "force_N", "frequency_Hz", "clearance_m", "cage_stiffness_N_per_m",
                   "bearing_gap_m")
RHO_ESTIMATES = ("likelihood", "least-squares")
RHO_HALF_WIDTH, RHO_TOLERANCE = 1.0, 2e-3  # golden-section bracket about the least-squares rho, and its end width
HB_GRID = 40  # bracketing grid of the harmonic balance (as uq.diagnosis.forward_rig: unique root on the rig's box)


@lru_cache(maxsize=4)
def _rig_of(text: str | None = None):
    """The rig of a recorded configuration text (:mod:`physics.support.config`); None: the reference rig."""
    from physics.rig import Rig

    if text is None:
        return Rig()
    from physics.rig.model import rig_from_config
    from physics.support.config import read_support_text

    return rig_from_config(read_support_text(text, "the surrogate's rig configuration"))


def _operating_points(X: pd.DataFrame, frequency_Hz: float) -> dict[str, np.ndarray]:
    """The columns of ``X`` the support components know, with the frequency added when absent."""
    points = {c: X[c].to_numpy(dtype=float) for c in NETWORK_COLUMNS if c in X.columns}
    for name in ("temperature_C", "force_N"):
        if name not in points:
            raise InputError(f"the low fidelity needs the input {name!r}; the inputs are {list(X.columns)}")
    points.setdefault("frequency_Hz", np.full(len(X), float(frequency_Hz)))
    return points


def support_network(X: pd.DataFrame, frequency_Hz: float = 40.0, rig_config: str | None = None) -> pd.DataFrame:
    """K and C of the force-controlled support network (:class:`physics.support.model.SupportModel`,
    the rig's support) with ``force_N`` taken as the force on the support.

    On the rig ``force_N`` is the shakers' force on the shaft, and near the 40 Hz resonance the
    support carries several times it: the network at the shaker force is a correlated but
    biased cheap model of the rig (its K about 0.7 and its C 0.1-0.5 of the rig's).
    """
    frame = pd.DataFrame(_operating_points(X, frequency_Hz), index=X.index)
    out = _rig_of(rig_config).support.evaluate(frame)
    return out[["stiffness_N_per_m", "damping_Ns_per_m"]]


def rig_harmonic_balance(X: pd.DataFrame, frequency_Hz: float = 40.0, rig_config: str | None = None) -> pd.DataFrame:
    """K and C the rig's first-harmonic balance (:func:`physics.rig.harmonic_balance`) gives, identified
    as on the rig: Z = F / z of the shaft, K = Re Z + m w^2, C = Im Z / w (m the nominal shaft mass).

    The same components as the network, assembled as on the rig (shaker force on the shaft mass),
    so the rig-consistent cheap model; it matches the time-domain rig to a few 1e-4.
    """
    from physics.rig import harmonic_balance

    rig = _rig_of(rig_config)
    cond = _operating_points(X, frequency_Hz)
    hb = harmonic_balance(rig, cond, n_grid=HB_GRID)
    if not np.all(hb.converged):
        row = int(np.argmin(hb.converged))
        raise InputError(f"the rig's harmonic balance has no steady orbit at row {X.index[row]!r} "
                         f"({ {k: float(v[row]) for k, v in cond.items()} }): the journal would reach the housing")
    omega = 2.0 * np.pi * cond["frequency_Hz"]
    Z = cond["force_N"] / hb.shaft_phasor
    return pd.DataFrame({"stiffness_N_per_m": Z.real + rig.support.mass * omega**2,
                         "damping_Ns_per_m": Z.imag / omega}, index=X.index)


LOW_FIDELITIES = {"support-network": support_network, "rig-harmonic-balance": rig_harmonic_balance}


class MultiFidelitySurrogate(Surrogate):
    """High fidelity from a directly evaluated low fidelity and a GP (AR(1) co-kriging or NARGP).

    Parameters
    ----------
    low_fidelity : str or callable
        A name of :data:`LOW_FIDELITIES` (``"rig-harmonic-balance"``, ``"support-network"``), or
        ``f(X: DataFrame, frequency_Hz) -> DataFrame`` holding the outputs (not saveable).
    method : {"ar1", "nargp"}
        See the module docstring.
    rho_estimate : {"likelihood", "least-squares"}
        AR(1)'s rho: maximum profile likelihood (default) or least squares of t_H on [1, t_L].
    kernel : {"matern", "rbf"}
        Kernel of the inner GP (:class:`surrogates.gp.GPSurrogate`).
    frequency_Hz : float
        Excitation frequency given to the low fidelity when the inputs have no ``frequency_Hz``.
    transforms : "auto" or dict
        As :class:`surrogates.gp.GPSurrogate` (log for positive outputs such as K and C).
    n_restarts_optimizer, random_state, n_threads
        Passed to the inner GP.
    rig_config : str or None
        The TOML text of the machine's configuration (``Rig.from_toml``'s format) whose rig or network the named
        low fidelities evaluate; None (default): the reference rig.
    """

    kind = "multifidelity"
    saved_keys = ("coefficients", "gp")

    def __init__(self, low_fidelity="rig-harmonic-balance", method: str = "ar1", kernel: str = "matern",
                 rho_estimate: str = "likelihood", frequency_Hz: float = 40.0, transforms="auto",
                 n_restarts_optimizer: int = 0, random_state: int = 0, n_threads: int | None = 1,
                 rig_config: str | None = None):
        self.low_fidelity = low_fidelity
        self.rig_config = rig_config
        self.method = method
        self.rho_estimate = rho_estimate
        self.kernel = kernel
        self.frequency_Hz = frequency_Hz
        self.transforms = transforms
        self.n_restarts_optimizer = n_restarts_optimizer
        self.random_state = random_state
        self.n_threads = n_threads

    # -- the low fidelity ------------------------------------------------------------------
    def _low_function(self):
        if callable(self.low_fidelity):
            return self.low_fidelity
        if self.low_fidelity not in LOW_FIDELITIES:
            raise InputError(f"low_fidelity = {self.low_fidelity!r}; choose one of {sorted(LOW_FIDELITIES)} "
                             f"or give a function f(X, frequency_Hz) -> DataFrame")
        named = LOW_FIDELITIES[self.low_fidelity]
        if self.rig_config is None:
            return named
        return lambda X, frequency_Hz: named(X, frequency_Hz, rig_config=self.rig_config)

    def low_fidelity_values(self, X: pd.DataFrame) -> pd.DataFrame:
        """The low fidelity's outputs at ``X`` (original units, the surrogate's output columns)."""
        values = self._low_function()(X, float(self.frequency_Hz))
        missing = [c for c in self.output_names_ if c not in values.columns]
        if missing:
            raise InputError(f"the low fidelity gives no {missing}; it gives {list(values.columns)}")
        return values[self.output_names_]

    def _low_standardised(self, X: pd.DataFrame) -> np.ndarray:
        """t_L: the low fidelity in the high fidelity's latent, standardised space (n, k)."""
        values = self.low_fidelity_values(X)
        latent = np.empty((len(X), len(self.output_names_)))
        for j, name in enumerate(self.output_names_):
            v = values[name].to_numpy(dtype=float)
            if self.transforms_[name] == "log":
                if np.any(v <= 0):
                    raise InputError(f"the low fidelity's {name} has values <= 0 (min {v.min():.4g}): it cannot "
                                     f"share the high fidelity's log transform")
                v = np.log(v)
            latent[:, j] = v
        if not np.all(np.isfinite(latent)):
            raise InputError("the low fidelity gave non-finite values")
        return (latent - self.y_mean_) / self.y_scale_

    def _inputs_of(self, Z: np.ndarray) -> pd.DataFrame:
        """The original inputs (fixed ones included) back from the scaled features."""
        values = self.input_low_ + Z * (self.input_high_ - self.input_low_)
        frame = pd.DataFrame(values, columns=self.features_)
        for name, value in self.fixed_.items():
            frame[name] = value
        return frame[self.input_names_]

    def _inner_inputs(self, Z: np.ndarray, t_low: np.ndarray) -> pd.DataFrame:
        frame = pd.DataFrame(Z, columns=self.features_)
        if self.method == "nargp":
            for j, name in enumerate(self.output_names_):
                frame[f"low_fidelity:{name}"] = t_low[:, j]
        return frame

    # -- fitting and prediction ------------------------------------------------------------
    def fit(self, X: pd.DataFrame, y: pd.DataFrame, space=None) -> MultiFidelitySurrogate:
        """Fit on the high fidelity's runs: inputs ``X`` (n, d), outputs ``y`` (n, k) DataFrames.

        The low fidelity is evaluated at ``X`` (it counts ``n`` cheap runs); ``space`` as
        :meth:`surrogates.gp.GPSurrogate.fit`.
        """
        if self.method not in METHODS:
            raise InputError(f"method = {self.method!r}; choose one of {METHODS}")
        if self.rho_estimate not in RHO_ESTIMATES:
            raise InputError(f"rho_estimate = {self.rho_estimate!r}; choose one of {RHO_ESTIMATES}")
        self._low_function()
        Z, T = self._prepare(X, y, space, self.transforms)
        t_low = self._low_standardised(self._inputs_of(Z))
        k = T.shape[1]
        self.offset_, self.rho_ = np.zeros(k), np.zeros(k)
        features = self._inner_inputs(Z, t_low)
        if self.method == "nargp":
            self.inner_ = self._delta_gp(features, T)
            return self
        for j in range(k):  # least squares of t_H on [1, t_L]: the start, and exact where delta = 0
            A = np.column_stack([np.ones(len(T)), t_low[:, j]])
            self.offset_[j], self.rho_[j] = np.linalg.lstsq(A, T[:, j], rcond=None)[0]
        if self.rho_estimate == "likelihood":
            self.rho_ = self._likelihood_rho(features, T, t_low, self.rho_)
            self.offset_ = np.mean(T - self.rho_ * t_low, axis=0)
        self.inner_ = self._delta_gp(features, T - self.offset_ - self.rho_ * t_low)
        return self

    def _delta_gp(self, features: pd.DataFrame, target: np.ndarray) -> GPSurrogate:
        gp = GPSurrogate(kernel=self.kernel, transforms={name: "none" for name in self.output_names_},
                         n_restarts_optimizer=self.n_restarts_optimizer, random_state=self.random_state,
                         n_threads=self.n_threads)
        return gp.fit(features, pd.DataFrame(target, columns=self.output_names_))

    def _profile(self, features: pd.DataFrame, T: np.ndarray, t_low: np.ndarray, rho: np.ndarray) -> np.ndarray:
        """-log p(t_H - rho t_L) per output at the delta GP's optimum, in the units of t_H (the
        inner GP standardises its targets by s, which adds n log s to its likelihood)."""
        residual = T - rho * t_low
        gp = self._delta_gp(features, residual - residual.mean(axis=0))
        return gp.nll_ + len(T) * np.log(np.maximum(residual.std(axis=0), 1e-300))

    def _likelihood_rho(self, features, T, t_low, start: np.ndarray) -> np.ndarray:
        """Maximum profile likelihood rho per output (Kennedy & O'Hagan's estimate, with the GP's
        hyper-parameters refitted at each rho): a golden-section search, all outputs in one batch,
        over start +- RHO_HALF_WIDTH to RHO_TOLERANCE; the least-squares start is kept where it is
        at least as likely (so exact data keep their exact rho)."""
        g = (np.sqrt(5.0) - 1.0) / 2.0
        a, b = start - RHO_HALF_WIDTH, start + RHO_HALF_WIDTH
        c, d = b - g * (b - a), a + g * (b - a)
        fc, fd = self._profile(features, T, t_low, c), self._profile(features, T, t_low, d)
        while np.max(b - a) > RHO_TOLERANCE:
            left = fc < fd  # the minimum lies in [a, d]
            a, b = np.where(left, a, c), np.where(left, d, b)
            c_new, d_new = np.where(left, b - g * (b - a), d), np.where(left, c, a + g * (b - a))
            probe = np.where(left, c_new, d_new)
            fp = self._profile(features, T, t_low, probe)
            fc, fd = np.where(left, fp, fd), np.where(left, fc, fp)
            c, d = c_new, d_new
        best = np.where(fc < fd, c, d)
        keep = self._profile(features, T, t_low, start) <= self._profile(features, T, t_low, best)
        return np.where(keep, start, best)

    def _trend(self, t_low: np.ndarray) -> np.ndarray:
        return self.offset_ + self.rho_ * t_low if self.method == "ar1" else np.zeros_like(t_low)

    def _predict_standardised(self, Z: np.ndarray, return_std: bool):
        t_low = self._low_standardised(self._inputs_of(Z))
        with warnings.catch_warnings():  # the outer box check has warned already
            warnings.simplefilter("ignore", UserWarning)
            mean, std = self.inner_.predict(self._inner_inputs(Z, t_low), return_std=True)
        mean = mean.to_numpy() + self._trend(t_low)
        return (mean, std.to_numpy()) if return_std else mean

    def _sample_standardised(self, Z: np.ndarray, n_draws: int, rng: np.random.Generator) -> np.ndarray:
        t_low = self._low_standardised(self._inputs_of(Z))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            draws = self.inner_.sample_predictions(self._inner_inputs(Z, t_low), n_draws,
                                                   seed=int(rng.integers(2**31 - 1)))
        return draws + self._trend(t_low)

    @property
    def coefficients_(self) -> dict[str, dict]:
        """Per output, in the latent units (``ln y`` for a log output): AR(1)'s ``rho`` and offset
        ``a`` of ``t_H = a + rho t_L + delta`` (zero for NARGP), and the RMS of the learned
        correction ``delta`` at the training runs."""
        out = {}
        for j, name in enumerate(self.output_names_):
            offset = self.offset_[j] * self.y_scale_[j] + self.y_mean_[j] * (1.0 - self.rho_[j])
            delta = self.inner_.train_targets_[:, j] * self.inner_.y_scale_[j] + self.inner_.y_mean_[j]
            out[name] = {"rho": float(self.rho_[j]), "offset": float(offset),
                         "delta_rms": float(np.sqrt(np.mean(delta**2)) * self.y_scale_[j])}
        return out

    # -- persistence -----------------------------------------------------------------------
    def _extra_metadata(self) -> dict:
        return {"coefficients": self.coefficients_, "gp": self.inner_.metadata()}

    def save_weights(self, folder: Path) -> None:
        if callable(self.low_fidelity):
            raise InputError(f"a low fidelity given as a function cannot be saved; use one of "
                             f"{sorted(LOW_FIDELITIES)}")
        self.inner_.save_weights(folder)
        np.savez(folder / WEIGHTS, offset=self.offset_, rho=self.rho_)

    def load_weights(self, folder: Path, meta: dict) -> None:
        if not (folder / WEIGHTS).exists():
            raise InputError(f"{folder} has no {WEIGHTS}")
        with np.load(folder / WEIGHTS) as w:
            self.offset_, self.rho_ = w["offset"], w["rho"]
        self.inner_ = GPSurrogate.from_saved(meta["gp"], folder)
