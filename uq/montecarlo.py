"""Monte Carlo scatter of the identified K and C at the paper's test conditions.

What five repeats of the paper's protocol should scatter by, from the uncertainties of the test:

=============================  ==============  ================================================
input                          distribution    meaning
=============================  ==============  ================================================
``temperature_error_C``        U(-0.1, 0.1)    oil-supply temperature control +-0.1 degC
``force_error``                N(0, 0.01)      relative shaker-force amplitude error (1 %)
``clearance_m``                U(147, 153) um  damper radial clearance, tolerance +-3 um (2 %)
``cage_stiffness_N_per_m``     U(+-5 %)        squirrel-cage stiffness tolerance about 2.27e7 N/m
``probe_sensitivity_error``    U(-0.01, 0.01)  eddy-current probe gain error (seed: below 1 %)
``lag_error_rad``              N(0, 1e-3)      residual error of the calibrated phase lag [rad]
``record_length_s``            U(0.225, 0.525) record length, taken to whole 256-sample DAQ
                                               blocks: 0.25 ... 0.50 s, six equally likely
``force_noise_N``              fixed 2 N       white-noise level of the force channels
``disp_noise_m``               fixed 0.2 um    white-noise level of the probes
=============================  ==============  ================================================

The noise levels are fixed; each test draws its own noise realisation (from ``seed``).

Every stochastic function takes ``seed`` (an int, a numpy Generator or None).

Two propagations, both vectorised over all samples of all conditions:

(a) :func:`whole_chain_scatter`: the virtual rig in the time domain (:func:`physics.rig.simulation.simulate`,
    one batch holding every sample of every condition), the sensor chain
    (:func:`physics.rig.sensors.measure` with the probe gain and lag error of each sample) and the
    impedance identification (:func:`physics.rig.identification.identify`, one call per record
    length, at most six).
(b) :func:`surrogate_scatter`: a surrogate trained on clean rig runs (ideal sensors) over the
    physical inputs (actual temperature and force, clearance, cage stiffness, record length;
    :func:`training_runs`) predicts the clean K and C; the sensor errors are then applied to
    the identified dynamic stiffness exactly as the identification sees them
    (:func:`apply_sensors`): the gain g and lag error e turn Z = F / z into Z exp(-i e) / g,
    and the white noise adds to the least-squares phasors an error of std sigma sqrt(3 / N)
    per quadrature (Hann-weighted fit over N samples). So the surrogate learns only the smooth
    physics, and the sensors, linear in the identification, cost nothing.

Results: :class:`Scatter` (samples, per-condition statistics, convergence with the sample count),
:class:`Repeats` (what groups of five repeats show), :class:`Dominance` (correlation ratio
eta^2 = Var(E[Y | X_i]) / Var(Y) of each input: its first-order variance share).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from physics.numerics.checks import InputError
from physics.rig import SAMPLE_RATE_HZ, Rig, simulate, with_one_step_count
from physics.rig.identification import identify
from physics.rig.sensors import Sensors, measure
from physics.support.reference import CAGE_STIFFNESS_N_PER_M, CLEARANCE_M, RIG_MASS_KG
from uq.space import Parameter, ParameterSpace

SEED_CONDITIONS = pd.DataFrame({
    "temperature_C": [30.0, 50.0, 65.0, 80.0, 100.0, 30.0, 30.0],
    "force_N": [1200.0] * 5 + [2200.0, 3200.0],
    "frequency_Hz": [40.0] * 7,
})
BLOCK_SAMPLES = 256
OUTPUTS = ("stiffness_N_per_m", "damping_Ns_per_m")
SURROGATE_INPUTS = ("temperature_C", "force_N", "clearance_m", "cage_stiffness_N_per_m", "record_length_s")


def scatter_space(clearance_m: float = CLEARANCE_M,
                  cage_stiffness_N_per_m: float = CAGE_STIFFNESS_N_PER_M) -> ParameterSpace:
    """The uncertainties of the test, with the distributions of the module docstring.

    ``clearance_m`` and ``cage_stiffness_N_per_m``: the nominal values the tolerances scatter about
    (default the reference's, :mod:`physics.support.reference`).
    """
    P = Parameter
    return ParameterSpace((
        P("temperature_error_C", "uniform", "degC", low=-0.1, high=0.1),
        P("force_error", "normal", "-", mean=0.0, std=0.01),
        P("clearance_m", "uniform", "m", low=clearance_m * 0.98, high=clearance_m * 1.02),
        P("cage_stiffness_N_per_m", "uniform", "N/m", low=cage_stiffness_N_per_m * 0.95,
          high=cage_stiffness_N_per_m * 1.05),
        P("probe_sensitivity_error", "uniform", "-", low=-0.01, high=0.01),
        P("lag_error_rad", "normal", "rad", mean=0.0, std=1e-3),
        P("record_length_s", "uniform", "s", low=0.225, high=0.525),
        P("force_noise_N", "fixed", "N", value=2.0),
        P("disp_noise_m", "fixed", "m", value=0.2e-6),
    ))


def draw(space: ParameterSpace, conditions: pd.DataFrame, n: int, seed=None, sampler: str = "random") -> pd.DataFrame:
    """``n`` independent draws of ``space`` per condition: (n_conditions n) rows.

    Columns: ``condition`` (row of ``conditions``), the condition's columns and the space's.
    """
    if n < 2:
        raise InputError(f"n = {n}: a scatter needs at least 2 samples per condition")
    X = space.sample(n * len(conditions), sampler=sampler, seed=seed)
    which = np.repeat(np.arange(len(conditions)), n)
    cond = conditions.reset_index(drop=True).iloc[which].reset_index(drop=True)
    return pd.concat([pd.DataFrame({"condition": which}), cond, X], axis=1)


def record_samples(record_length_s: np.ndarray, sample_rate_Hz: float) -> np.ndarray:
    """Samples per record: the length rounded to whole DAQ blocks of 256 samples (at least one)."""
    block_s = BLOCK_SAMPLES / sample_rate_Hz
    return BLOCK_SAMPLES * np.maximum(np.round(np.asarray(record_length_s, dtype=float) / block_s), 1).astype(int)


def actual_conditions(inputs: pd.DataFrame, sample_rate_Hz: float) -> pd.DataFrame:
    """What the rig runs at: temperature + error, force (1 + error), tolerances, record length in blocks."""
    n = record_samples(inputs["record_length_s"], sample_rate_Hz)
    return pd.DataFrame({
        "temperature_C": inputs["temperature_C"] + inputs["temperature_error_C"],
        "force_N": inputs["force_N"] * (1.0 + inputs["force_error"]),
        "frequency_Hz": inputs["frequency_Hz"],
        "clearance_m": inputs["clearance_m"],
        "cage_stiffness_N_per_m": inputs["cage_stiffness_N_per_m"],
        "record_length_s": n / sample_rate_Hz,
    })


def simulated_conditions(actual: pd.DataFrame) -> dict:
    """The columns of :func:`actual_conditions` that the rig simulates, as float arrays (the record
    length is the identification's, not the rig's)."""
    return {c: actual[c].to_numpy(dtype=float) for c in actual.columns if c != "record_length_s"}


def rig_identify(actual: pd.DataFrame, rig: Rig, sensors: pd.DataFrame | None = None, seed=None,
                 progress: bool = False) -> pd.DataFrame:
    """Simulate one batch of rig tests and identify K and C (x axis) on each record.

    Parameters
    ----------
    actual : DataFrame (batch,)
        :func:`actual_conditions` columns.
    sensors : DataFrame (batch,), optional
        Columns ``probe_sensitivity_error``, ``lag_error_rad``, ``force_noise_N``,
        ``disp_noise_m`` (noise levels equal over the batch); None: ideal sensors.
    seed : int, Generator or None
        Seed of the sensor noise.
    progress : bool
        Show a progress bar of the rig's simulation.

    Returns
    -------
    DataFrame (batch,): ``stiffness_N_per_m`` [N/m], ``damping_Ns_per_m`` [N s/m]
    """
    fs = rig.sample_rate_Hz
    n_rec = np.round(actual["record_length_s"].to_numpy() * fs).astype(int)
    cond = simulated_conditions(actual)
    record = simulate(rig, cond, n_rec.max() / fs, progress=progress)
    force, disp, lag = record.force_N, record.disp_m, np.zeros(len(actual))
    if sensors is not None:
        levels = {k: np.unique(sensors[k]) for k in ("force_noise_N", "disp_noise_m")}
        if any(len(v) > 1 for v in levels.values()):
            raise InputError(f"the noise levels must be equal over a batch; got {levels}")
        gain = 1.0 + sensors["probe_sensitivity_error"].to_numpy()[:, None, None]
        chain = Sensors(force_noise_N=float(levels["force_noise_N"][0]), disp_noise_m=float(levels["disp_noise_m"][0]))
        meas = measure(chain, record.time_s, force, gain * disp, gain * record.velocity_m_per_s, cond["frequency_Hz"],
                       seed)
        force, disp = meas.force_N, meas.disp_m
        lag = meas.phase_lag_rad + sensors["lag_error_rad"].to_numpy()
    K, C = np.empty(len(actual)), np.empty(len(actual))
    for n in np.unique(n_rec):  # one identification per record length (at most six), each batched
        idx = np.flatnonzero(n_rec == n)
        ident = identify(force[idx, :n], disp[idx, :n], fs, cond["frequency_Hz"][idx], record.mass_kg, lag[idx])
        K[idx], C[idx] = ident.stiffness_N_per_m[:, 0], ident.damping_Ns_per_m[:, 0]
    return pd.DataFrame({"stiffness_N_per_m": K, "damping_Ns_per_m": C}, index=actual.index)


def apply_sensors(K: np.ndarray, C: np.ndarray, actual: pd.DataFrame, inputs: pd.DataFrame, mass_kg: float,
                  sample_rate_Hz: float, seed=None) -> tuple[np.ndarray, np.ndarray]:
    """K and C as the sensor chain lets the identification see them (module docstring, (b)).

    Z = K - m w^2 + i w C; z = F / Z; the identification reads
    Z' = (F + dF) / (g z + dz) exp(-i e) with dF, dz complex normal of std sigma sqrt(3 / N) per
    quadrature (the Hann-weighted least-squares error of a phasor from white noise over N samples).
    """
    rng = np.random.default_rng(seed)
    omega = 2.0 * np.pi * actual["frequency_Hz"].to_numpy()
    Z = np.asarray(K) - mass_kg * omega**2 + 1j * omega * np.asarray(C)
    F = actual["force_N"].to_numpy()
    z = F / Z
    scale = np.sqrt(3.0 / np.round(actual["record_length_s"].to_numpy() * sample_rate_Hz))
    n = len(F)

    def noise(sigma):
        return sigma * scale * (rng.standard_normal(n) + 1j * rng.standard_normal(n))

    g = 1.0 + inputs["probe_sensitivity_error"].to_numpy()
    Zm = (F + noise(inputs["force_noise_N"].to_numpy())) / (g * z + noise(inputs["disp_noise_m"].to_numpy()))
    Zm = Zm * np.exp(-1j * inputs["lag_error_rad"].to_numpy())
    return Zm.real + mass_kg * omega**2, Zm.imag / omega


# -- results ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Repeats:
    """What groups of ``size`` repeats show, per condition and output.

    ``std_quantiles`` / ``range_quantiles``: (n_conditions, 2, 3) quantiles 5 %, 50 %, 95 % of
    the groups' sample std (ddof 1) and range (max - min), in the output's units.
    """

    size: int
    n_groups: int
    std_quantiles: np.ndarray
    range_quantiles: np.ndarray

    def to_frame(self) -> pd.DataFrame:
        rows = []
        for i in range(self.std_quantiles.shape[0]):
            for j, out in enumerate(OUTPUTS):
                s, r = self.std_quantiles[i, j], self.range_quantiles[i, j]
                rows.append({"condition": i, "output": out, "group_size": self.size, "groups": self.n_groups,
                             "std_q05": s[0], "std_median": s[1], "std_q95": s[2],
                             "range_q05": r[0], "range_median": r[1], "range_q95": r[2]})
        return pd.DataFrame(rows)


@dataclass(frozen=True)
class Dominance:
    """Correlation ratio eta^2 = Var(E[Y | X_i]) / Var(Y) per input (first-order variance share).

    ``share``: (n_conditions, 2, n_inputs), by quantile bins of each input (``n_bins``); the
    estimate carries a positive bias of about (n_bins - 1) / n from the noise of the bin means,
    and loses the variance within the bins (of a linear effect: 1 / n_bins^2 for a uniform
    input, 1.7 % for a normal one at 20 bins). ``names`` the inputs.
    """

    names: list[str]
    share: np.ndarray
    n_bins: int

    def dominant(self) -> pd.DataFrame:
        """The input of largest share per condition and output."""
        frame = self.to_frame()
        return frame.loc[frame.groupby(["condition", "output"], sort=False).share.idxmax()].reset_index(drop=True)

    def to_frame(self) -> pd.DataFrame:
        rows = [{"condition": i, "output": out, "input": name, "share": self.share[i, j, k]}
                for i in range(self.share.shape[0]) for j, out in enumerate(OUTPUTS)
                for k, name in enumerate(self.names)]
        return pd.DataFrame(rows)


@dataclass(frozen=True)
class Scatter:
    """Monte Carlo samples of the identified K and C per condition.

    Attributes
    ----------
    method : str
        ``"whole-chain"`` or ``"surrogate"``.
    conditions : DataFrame (n_conditions,)
        The nominal conditions.
    inputs : DataFrame (n_conditions n,)
        The drawn inputs (:func:`draw`), condition-major.
    values : ndarray (n_conditions, n, 2)
        Identified K [N/m] and C [N s/m] of each sample.
    model_evaluations : int
        Rig runs this scatter cost (training runs for a surrogate).
    """

    method: str
    conditions: pd.DataFrame
    inputs: pd.DataFrame
    values: np.ndarray
    model_evaluations: int

    @property
    def n(self) -> int:
        return self.values.shape[1]

    def to_frame(self) -> pd.DataFrame:
        """Per condition and output: mean, std, coefficient of variation, 2.5 % and 97.5 % quantiles."""
        mean, std = self.values.mean(axis=1), self.values.std(axis=1, ddof=1)
        lo, hi = np.quantile(self.values, [0.025, 0.975], axis=1)
        rows = []
        for i, cond in self.conditions.reset_index(drop=True).iterrows():
            for j, out in enumerate(OUTPUTS):
                rows.append({"method": self.method, "condition": i, **cond.to_dict(), "output": out, "n": self.n,
                             "mean": mean[i, j], "std": std[i, j], "cv": std[i, j] / mean[i, j],
                             "q025": lo[i, j], "q975": hi[i, j]})
        return pd.DataFrame(rows)

    def samples_frame(self) -> pd.DataFrame:
        """The inputs with the identified K and C of each sample."""
        flat = self.values.reshape(-1, 2)
        return self.inputs.assign(**{out: flat[:, j] for j, out in enumerate(OUTPUTS)})

    def convergence(self, sizes=None) -> pd.DataFrame:
        """Mean and std from the first n samples, for growing n (default: powers of two up to all)."""
        if sizes is None:
            sizes = [int(2**k) for k in range(3, int(np.log2(self.n)) + 1)] + [self.n]
        rows = []
        for n in sorted(set(int(s) for s in sizes if 2 <= s <= self.n)):
            v = self.values[:, :n]
            for i in range(v.shape[0]):
                for j, out in enumerate(OUTPUTS):
                    rows.append({"method": self.method, "condition": i, "output": out, "n": n,
                                 "mean": v[i, :, j].mean(), "std": v[i, :, j].std(ddof=1)})
        return pd.DataFrame(rows)

    def repeats(self, size: int = 5) -> Repeats:
        """Split each condition's samples into groups of ``size`` (the paper's repeats)."""
        n_groups = self.n // size
        if n_groups < 1:
            raise InputError(f"size = {size}: the scatter has only {self.n} samples per condition")
        groups = self.values[:, :n_groups * size].reshape(self.values.shape[0], n_groups, size, 2)
        std = groups.std(axis=2, ddof=1)
        spread = groups.max(axis=2) - groups.min(axis=2)
        q = [0.05, 0.5, 0.95]
        return Repeats(size=size, n_groups=n_groups, std_quantiles=np.moveaxis(np.quantile(std, q, axis=1), 0, -1),
                       range_quantiles=np.moveaxis(np.quantile(spread, q, axis=1), 0, -1))

    def dominance(self, space: ParameterSpace, n_bins: int = 10) -> Dominance:
        """Correlation ratio of each varying input of ``space`` (see :class:`Dominance`)."""
        names = list(space.varying)
        n_bins = int(min(n_bins, self.n // 2))
        X = self.inputs[names].to_numpy().reshape(self.values.shape[0], self.n, len(names))
        ranks = X.argsort(axis=1).argsort(axis=1)
        bins = ranks * n_bins // self.n  # (n_cond, n, d) equal-count bins
        share = np.empty((X.shape[0], 2, len(names)))
        total = self.values.var(axis=1)  # (n_cond, 2)
        onehot = bins[..., None] == np.arange(n_bins)  # (n_cond, n, d, bins)
        counts = onehot.sum(axis=1)  # (n_cond, d, bins)
        for j in range(2):
            sums = np.einsum("cndb,cn->cdb", onehot, self.values[:, :, j])
            means = sums / counts
            grand = self.values[:, :, j].mean(axis=1)[:, None, None]
            share[:, j, :] = (counts * (means - grand) ** 2).sum(axis=2) / self.n / total[:, j, None]
        return Dominance(names=names, share=share, n_bins=n_bins)


# -- the two propagations ---------------------------------------------------------------------
def whole_chain_scatter(inputs: pd.DataFrame, conditions: pd.DataFrame, rig: Rig | None = None, seed=None,
                        progress: bool = False) -> Scatter:
    """(a): rig + sensors + identification for every row of ``inputs`` (:func:`draw`), in one batch."""
    rig = rig or Rig()
    actual = actual_conditions(inputs, rig.sample_rate_Hz)
    out = rig_identify(actual, rig, sensors=inputs, seed=seed, progress=progress)
    n = len(inputs) // len(conditions)
    return Scatter("whole-chain", conditions.reset_index(drop=True), inputs,
                   out[list(OUTPUTS)].to_numpy().reshape(len(conditions), n, 2), model_evaluations=len(inputs))


def training_runs(space: ParameterSpace, conditions: pd.DataFrame, n: int, rig: Rig | None = None, seed=None,
                  widen: float = 1.5, progress: bool = False) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Clean rig runs (ideal sensors) for a surrogate: ``n`` per condition, one batch.

    The physical inputs are drawn from a Sobol design over their ranges widened by ``widen``
    about their centre (normal inputs: +-3 std widened), so the Monte Carlo stays inside the
    training data. Returns (X with :data:`SURROGATE_INPUTS`, y with K and C).
    """
    rig = rig or Rig()
    box = {}
    for name in ("temperature_error_C", "force_error", "clearance_m", "cage_stiffness_N_per_m", "record_length_s"):
        p = space[name]
        lo, hi = (p.mean - 3 * p.std, p.mean + 3 * p.std) if p.distribution == "normal" else p.bounds
        mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo) * widen
        box[name] = (mid - half, mid + half)
    if box["record_length_s"][0] < BLOCK_SAMPLES / rig.sample_rate_Hz:
        box["record_length_s"] = (BLOCK_SAMPLES / rig.sample_rate_Hz, box["record_length_s"][1])
    design = draw(ParameterSpace.uniform(box), conditions, n, seed=seed, sampler="sobol")
    actual = actual_conditions(design, rig.sample_rate_Hz)
    # one step count for the whole design: K and C jump where a condition's own count steps
    rig = with_one_step_count(rig, simulated_conditions(actual))
    y = rig_identify(actual, rig, progress=progress)
    return actual[list(SURROGATE_INPUTS)], y


def surrogate_space(X: pd.DataFrame) -> ParameterSpace:
    """Uniform bounds of the training inputs (the surrogate's scaling box)."""
    return ParameterSpace.uniform({c: (float(X[c].min()), float(X[c].max())) for c in SURROGATE_INPUTS})


def surrogate_scatter(surrogate, inputs: pd.DataFrame, conditions: pd.DataFrame, mass_kg: float = RIG_MASS_KG,
                      sample_rate_Hz: float = SAMPLE_RATE_HZ, seed=None, model_evaluations: int = 0) -> Scatter:
    """(b): the surrogate's clean K and C at the physical inputs, then the sensors by :func:`apply_sensors`."""
    actual = actual_conditions(inputs, sample_rate_Hz)
    clean = surrogate.predict(actual[list(SURROGATE_INPUTS)])
    K, C = apply_sensors(clean["stiffness_N_per_m"].to_numpy(), clean["damping_Ns_per_m"].to_numpy(), actual, inputs,
                         mass_kg, sample_rate_Hz, seed)
    n = len(inputs) // len(conditions)
    return Scatter("surrogate", conditions.reset_index(drop=True), inputs,
                   np.stack([K, C], axis=-1).reshape(len(conditions), n, 2), model_evaluations=model_evaluations)


__all__ = [
    "OUTPUTS",
    "SEED_CONDITIONS",
    "SURROGATE_INPUTS",
    "Dominance",
    "Repeats",
    "Scatter",
    "actual_conditions",
    "apply_sensors",
    "draw",
    "record_samples",
    "rig_identify",
    "scatter_space",
    "surrogate_scatter",
    "surrogate_space",
    "training_runs",
    "whole_chain_scatter",
]
