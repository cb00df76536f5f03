"""Diagnosis of the drivetrain: measured modal frequencies against torque, which effect is missing.

Measurements (CSV): one row per (torque, mode, repeat) with ``torque_Nm``, ``mode`` (integer
>= 0) and ``frequency_Hz``; optional ``repeat`` and ``frequency_sigma`` [Hz]. Mode j is the
baseline's j-th mode at the lowest measured torque, followed through the torques by MAC
(:func:`physics.drivetrain.modal.track_modes`); synthetic data label their modes so (at every
torque the model's modes are matched to the baseline's by MAC). The calibration does not use
shapes (measurements have none): at every torque it gives the measured modes the model's
modes by a Hungarian assignment on the squared standardized frequency differences, which keeps
the objective continuous in the parameters (a MAC matching jumps where modes veer).

The method follows :mod:`uq.diagnosis.selection` for the support, reduced to what fits here:
MAP calibration of the nuisances (the five stiffness scales of the drivetrain with informative
5 % priors) and of the effect parameters (weak priors, bounds) by ``least_squares`` with a
batched finite-difference Jacobian (one modal solve of (p + 1) x m load points); the screening
(signatures, identifiability) and the linearised null-bootstrap threshold of
:mod:`uq.diagnosis.screening`; forward selection by delta BIC (no grouped cross-validation here); the
ladder of relative RMSE and chi2 / nu; verdicts adequate / unexplained / explained / incomplete.
"""
from __future__ import annotations

import io
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats
from scipy.optimize import least_squares, linear_sum_assignment

from physics.drivetrain import effect_modes
from physics.drivetrain.modal import mac, track_modes
from physics.drivetrain.model import DrivetrainModel
from physics.effects.drivetrain import DRIVETRAIN_REGISTRY, catalogue, get
from uq.diagnosis.measurements import MeasurementError
from uq.diagnosis.screening import identifiability, null_threshold

COLUMNS = ("torque_Nm", "mode", "frequency_Hz")
FALLBACK_NOISE = 0.002  # relative one-sigma noise on frequencies without sigmas or repeats
NUISANCES = {name: (1.0, 0.05, (0.7, 1.4)) for name in
             ("bearing_scale", "mesh_scale", "freewheel_scale", "chain_scale", "housing_scale")}
ALPHA = 0.01
MIN_DELTA_BIC = 2.0
EXTRA_TRACKED = 4  # modes above the highest measured one that the tracking may hand over to


# ------------------------------------------------------------------------------ measurements
@dataclass(frozen=True)
class ModalMeasurements:
    """Validated modal frequencies: frame (n rows), sigma (n,) [Hz], torques (m,) distinct sorted,
    condition (n,) index into torques, mode (n,) int, noise_source, source."""

    frame: pd.DataFrame
    sigma: np.ndarray
    torques: np.ndarray
    condition: np.ndarray
    mode: np.ndarray
    noise_source: str
    source: str

    @property
    def y(self) -> np.ndarray:
        return self.frame["frequency_Hz"].to_numpy(float)

    @property
    def n(self) -> int:
        return len(self.frame)


def read_modal_measurements(path) -> ModalMeasurements:
    """Read and validate a modal CSV; errors name the file, the line and the column."""
    path = Path(path)
    text = path.read_text()
    if not text.strip():
        raise MeasurementError(f"{path}: the file is empty; expected a header with {list(COLUMNS)}")
    header = [h.strip() for h in text.splitlines()[0].split(",")]
    dup = [h for i, h in enumerate(header) if h in header[:i]]
    if dup:
        raise MeasurementError(f"{path}: row 1 (header): column {dup[0]!r} appears twice")
    frame = pd.read_csv(io.StringIO(text), dtype=str, skipinitialspace=True, keep_default_na=False)
    frame.columns = [c.strip() for c in frame.columns]
    return validate_modal(frame, str(path), first_line=2)


def validate_modal(frame: pd.DataFrame, source: str = "<DataFrame>", first_line: int = 1,
                   model: DrivetrainModel | None = None) -> ModalMeasurements:
    """Validate a frame (strings or numbers); ``first_line`` is the file line of the first row."""
    def row(i):
        return f"row {i} (index {frame.index[i]!r})" if first_line == 1 else f"row {i + first_line}"

    missing = [c for c in COLUMNS if c not in frame.columns]
    if missing:
        raise MeasurementError(f"{source}: missing column(s) {missing}; required {list(COLUMNS)}, found {list(frame.columns)}")
    if len(frame) == 0:
        raise MeasurementError(f"{source}: no data rows after the header")
    lo_T, hi_T = (model or _reference()).valid_torque_range
    limits = {"torque_Nm": (lo_T, hi_T, "N m (the drivetrain's curves)"), "mode": (0, 200, "(an integer >= 0)"),
              "frequency_Hz": (0.0, np.inf, "Hz (positive)"), "frequency_sigma": (0.0, np.inf, "Hz (positive)")}
    values = {}
    for column in [c for c in limits if c in frame.columns]:
        raw = frame[column]
        v = pd.to_numeric(raw, errors="coerce").to_numpy(float)
        bad = ~np.isfinite(v)
        if bad.any():
            i = int(np.argmax(bad))
            raise MeasurementError(f"{source}: {row(i)}, column {column!r}: {raw.iloc[i]!r} is not a finite number")
        lo, hi, unit = limits[column]
        bad = (v < lo) | (v > hi) | ((v <= 0) if column in ("frequency_Hz", "frequency_sigma") else False)
        if column == "mode":
            bad |= v != np.round(v)
        if bad.any():
            i = int(np.argmax(bad))
            raise MeasurementError(f"{source}: {row(i)}, column {column!r}: {v[i]:g} is outside the valid range "
                                   f"[{lo:g}, {hi:g}] {unit}")
        values[column] = v
    clean = frame.copy()
    for column, v in values.items():
        clean[column] = v
    clean["mode"] = clean["mode"].astype(int)
    torques, condition = np.unique(values["torque_Nm"], return_inverse=True)
    y, mode = values["frequency_Hz"], clean["mode"].to_numpy()
    group = condition * 1000 + mode
    if "frequency_sigma" in values:
        sigma, noise = values["frequency_sigma"], "sigmas"
    elif len(np.unique(group)) < len(y):
        _, g = np.unique(group, return_inverse=True)
        mean = np.bincount(g, y) / np.bincount(g)
        rel = (y - mean[g]) / mean[g]
        s = np.sqrt(np.sum(rel**2) / (len(y) - g.max() - 1))
        sigma, noise = s * mean[g], "repeats"
    else:
        sigma, noise = FALLBACK_NOISE * y, "fallback"
    return ModalMeasurements(clean, sigma, torques, condition, mode, noise, source)


_REF = {}


def _reference() -> DrivetrainModel:
    if "model" not in _REF:
        _REF["model"] = DrivetrainModel.reference()
    return _REF["model"]


# ------------------------------------------------------------------------------ forward model
class DrivetrainForward:
    """Tracked modal frequencies (P, m torques, n_modes) for a batch of parameter vectors (P, p)."""

    def __init__(self, torques, n_modes: int, effects=(), model: DrivetrainModel | None = None):
        self.model = model or _reference()
        self.torques = np.sort(np.asarray(torques, float))
        self.n_modes, self.effects = int(n_modes), tuple(effects)
        self.names = list(NUISANCES) + [f"{e.name}.{q.name}" for e in self.effects for q in e.parameters]
        self.mean = np.array([v[0] for v in NUISANCES.values()] + [q.neutral for e in self.effects for q in e.parameters])
        self.sd = np.array([v[1] for v in NUISANCES.values()] + [q.prior_sd for e in self.effects for q in e.parameters])
        self.lower = np.array([v[2][0] for v in NUISANCES.values()] + [q.bounds[0] for e in self.effects for q in e.parameters])
        self.upper = np.array([v[2][1] for v in NUISANCES.values()] + [q.bounds[1] for e in self.effects for q in e.parameters])
        self.typical = np.r_[np.zeros(len(NUISANCES)), [q.typical for e in self.effects for q in e.parameters]]
        # the baseline's modes, followed by MAC from the lowest torque: mode j at every torque
        _, phi = effect_modes(self.model, self.torques)
        n_track = self.n_modes + EXTRA_TRACKED
        order = track_modes(phi[..., :n_track])[:, : self.n_modes]
        self.reference_shapes = np.take_along_axis(phi[..., :n_track], order[:, None, :], axis=2)  # (m, dof, n_modes)

    def predict(self, theta: np.ndarray, sorted_only: bool = False) -> np.ndarray:
        """Frequencies [Hz] (P, m, n_modes) matched by MAC to the baseline's modes, or with
        ``sorted_only`` the lowest n_modes + EXTRA_TRACKED sorted ones (P, m, n_track)."""
        theta = np.atleast_2d(theta)
        P, m = len(theta), self.torques.size
        col = lambda j: np.repeat(theta[:, j], m)  # noqa: E731
        scales = {name: col(j) for j, name in enumerate(NUISANCES)}
        params, j = {}, len(NUISANCES)
        for e in self.effects:
            params[e.name] = {}
            for q in e.parameters:
                params[e.name][q.name] = col(j)
                j += 1
        lam, phi = effect_modes(self.model, np.tile(self.torques, P), self.effects, params, **scales)
        n_track = self.n_modes + EXTRA_TRACKED
        lam = lam.reshape(P, m, -1)[..., :n_track]
        if sorted_only:
            return np.sqrt(lam) / (2 * np.pi)
        phi = phi.reshape(P, m, phi.shape[1], -1)[..., :n_track]
        # each mode is the one most like the baseline's mode j at the same torque (Hungarian on 1 - MAC)
        anchor = mac(self.reference_shapes[None], phi)  # (P, m, n_modes, n_track)
        out = np.empty((P, m, self.n_modes))
        for r in range(P):  # small assignments, one per load point
            for t in range(m):
                _, cols = linear_sum_assignment(1.0 - anchor[r, t])
                out[r, t] = np.sqrt(lam[r, t, cols]) / (2 * np.pi)
        return out


def assign_modes(meas: ModalMeasurements, f: np.ndarray) -> np.ndarray:
    """Sorted model mode (m, n_modes) given to each measured mode at each torque: the Hungarian
    assignment on the squared standardized differences of all its rows; f (m, n_track) [Hz]."""
    n_modes = int(meas.mode.max()) + 1
    onehot = np.zeros((meas.n, len(meas.torques), n_modes))
    onehot[np.arange(meas.n), meas.condition, meas.mode] = 1.0
    z2 = ((meas.y[:, None] - f[meas.condition]) / meas.sigma[:, None]) ** 2  # (n, n_track)
    cost = np.einsum("ntj,nk->tjk", onehot, z2)
    return np.array([linear_sum_assignment(c)[1] for c in cost])


@dataclass(frozen=True)
class ModalCalibration:
    names: list
    theta: np.ndarray
    chi2: float
    penalty: float
    prediction: np.ndarray  # (n rows,) [Hz]
    standardized: np.ndarray  # (n rows,)
    effects: tuple
    jac: np.ndarray = field(repr=False)

    @property
    def objective(self) -> float:
        return self.chi2 + self.penalty

    def params(self) -> dict:
        return {n: float(v) for n, v in zip(self.names, self.theta) if "." in n}


def calibrate_modal(meas: ModalMeasurements, effects=(), max_nfev: int = 30) -> ModalCalibration:
    """MAP fit of the scale nuisances and the effects' parameters (module docstring)."""
    fw = DrivetrainForward(meas.torques, meas.mode.max() + 1, effects)
    y, s = meas.y, meas.sigma
    assign = lambda f: assign_modes(meas, f)  # noqa: E731
    rows = lambda f, idx: (y - f[meas.condition, idx[meas.condition, meas.mode]]) / s  # noqa: E731

    u_lo, u_hi = (fw.lower - fw.mean) / fw.sd, (fw.upper - fw.mean) / fw.sd
    theta_of = lambda u: fw.mean + fw.sd * u  # noqa: E731
    cache = {}

    def evaluate(u):
        h = 1e-3 * np.maximum(1.0, np.abs(u))
        step = np.where(u + h > u_hi, -h, h)
        preds = fw.predict(theta_of(np.vstack([u, u + np.diag(step)])), sorted_only=True)
        idx = assign(preds[0])  # the finite differences keep the base point's assignment
        r0 = rows(preds[0], idx)
        J = np.stack([(rows(p, idx) - r0) / d for p, d in zip(preds[1:], step)], axis=1)
        cache[u.tobytes()] = (np.r_[r0, u], np.vstack([J, np.eye(len(u))]))
        return cache[u.tobytes()]

    fun = lambda u: (cache.get(u.tobytes()) or evaluate(u))[0]  # noqa: E731
    jac = lambda u: (cache.get(u.tobytes()) or evaluate(u))[1]  # noqa: E731
    inward = np.where(u_hi > 1e-12, 1.0, -1.0)  # start effect parameters a little inside their box
    u0 = np.clip(0.5 * inward * fw.typical / fw.sd, u_lo, u_hi)
    u0[: len(NUISANCES)] = 0.0
    res = least_squares(fun, u0, jac=jac, bounds=(u_lo, u_hi), method="trf", xtol=1e-8, ftol=1e-8, max_nfev=max_nfev)
    r, J = evaluate(res.x)
    n = meas.n
    pred = y - r[:n] * s
    return ModalCalibration(fw.names, theta_of(res.x), float(np.sum(r[:n] ** 2)), float(np.sum(res.x**2)), pred,
                            r[:n], tuple(e.name for e in effects), J[:n])


# ------------------------------------------------------------------------------ diagnosis
def _ladder(meas, cal) -> dict:
    nu = max(meas.n - sum("." in n for n in cal.names), 1)
    rel = (meas.y - cal.prediction) / meas.y
    return {"effects": list(cal.effects), "rmse_rel_frequency": float(np.sqrt(np.mean(rel**2))),
            "chi2_per_dof": cal.chi2 / nu, "lack_of_fit_p": float(stats.chi2.sf(cal.chi2, nu))}


def where_modal(meas: ModalMeasurements, z: np.ndarray, alpha: float = ALPHA) -> list[dict]:
    """Modes whose standardized residuals fail a chi2 test, and whether they trend with torque."""
    out = []
    for j in np.unique(meas.mode):
        sel = meas.mode == j
        p = float(stats.chi2.sf(np.sum(z[sel] ** 2), sel.sum()))
        if p < alpha:
            rho, p_trend = stats.spearmanr(meas.frame["torque_Nm"].to_numpy(float)[sel], z[sel])
            out.append({"output": f"frequency:mode{j}", "input": "torque_Nm" if p_trend < alpha else "none (offset)",
                        "strength": float(rho) if p_trend < alpha else float(np.mean(z[sel])), "p_value": p})
    return out


def diagnose_drivetrain(measurements, effects=None, max_effects: int = 2, n_boot: int = 1000, rng=0) -> dict:
    """Verdict, selected, ranking (delta_bic, identifiability), where, ladder: the JSON contract's shape."""
    if isinstance(measurements, ModalMeasurements):
        meas = measurements
    elif isinstance(measurements, pd.DataFrame):
        meas = validate_modal(measurements)
    else:
        meas = read_modal_measurements(measurements)
    pool = list(catalogue()) if effects is None else [get(e) if isinstance(e, str) else e for e in effects]
    by_name = {e.name: e for e in pool}
    base = calibrate_modal(meas)
    log_n = np.log(meas.n)
    # screening at the baseline: signatures (standardized) of each effect's parameters
    fw0 = DrivetrainForward(meas.torques, meas.mode.max() + 1, pool)
    theta0 = np.r_[base.theta, [q.neutral for e in pool for q in e.parameters]]
    steps = [q.typical for e in pool for q in e.parameters]
    k0 = len(NUISANCES)
    thetas = np.tile(theta0, (1 + len(steps), 1))
    thetas[1:, k0:] += np.diag(steps)
    preds = fw0.predict(thetas, sorted_only=True)
    idx = assign_modes(meas, preds[0])
    f = lambda p: p[meas.condition, idx[meas.condition, meas.mode]] / meas.sigma  # noqa: E731
    sig_all = np.stack([(f(p) - f(preds[0])) / d for p, d in zip(preds[1:], steps)], axis=1)
    J = base.jac[:, :k0]
    sigs, iota, i = {}, {}, 0
    for e in pool:
        sigs[e.name] = sig_all[:, i : i + len(e.parameters)]
        iota[e.name] = {q.name: float(v) for q, v in zip(e.parameters, identifiability(sigs[e.name], J))}
        i += len(e.parameters)
    u_hat = (base.theta - fw0.mean[:k0]) / fw0.sd[:k0]
    threshold, _ = null_threshold(J, u_hat, sigs, pool, meas.n, n_boot=n_boot, rng=rng)
    threshold = max(float(threshold), MIN_DELTA_BIC)

    selected, current, ranking = [], base, []
    ladder, steps_out = [_ladder(meas, base)], []
    for _ in range(max_effects):
        remaining = [e for e in pool if e.name not in selected]
        if not remaining:
            break
        cands = []
        for e in remaining:
            cal = calibrate_modal(meas, [by_name[n] for n in selected] + [e])
            delta = current.objective - cal.objective - len(e.parameters) * log_n
            cands.append((delta, e.name, cal))
        cands.sort(key=lambda c: -c[0])
        rows = [{"effect": name, "params": {k.split(".", 1)[1]: v for k, v in cal.params().items()
                                            if k.startswith(name + ".")},
                 "delta_bic": float(d), "identifiability": max(iota[name].values())} for d, name, cal in cands]
        steps_out.append({"base": list(selected), "candidates": rows})
        ranking = ranking or rows
        if cands[0][0] <= threshold:
            break
        selected.append(cands[0][1])
        current = cands[0][2]
        ladder.append(_ladder(meas, current))
    final = ladder[-1]
    consistent = final["lack_of_fit_p"] > ALPHA
    where_after = where_modal(meas, current.standardized, ALPHA / 10)
    if not selected:
        verdict = "adequate" if consistent else "unexplained"
    else:
        verdict = "explained" if consistent and not where_after else "incomplete"
    return {"verdict": verdict, "selected": selected, "ranking": ranking,
            "where": where_modal(meas, base.standardized), "ladder": ladder,
            "null_threshold_delta_bic": threshold, "identifiability": iota, "where_after": where_after,
            "steps": steps_out, "noise": {"source": meas.noise_source}, "source": meas.source, "rows": meas.n,
            "model": "drivetrain", "parameters": {"baseline": base.params() | dict(zip(base.names, map(float, base.theta))),
                                                  "final": dict(zip(current.names, map(float, current.theta)))}}


def drivetrain_measurements(hidden: dict | None = None, torques=None, n_modes: int = 6, noise: float = 0.002,
                            repeats: int = 3, rng=0) -> pd.DataFrame:
    """Synthetic modal data: the drivetrain with ``hidden`` effects ({name: {param: value}}),
    tracked frequencies of the first ``n_modes`` modes times (1 + noise N(0, 1)), ``repeats`` per point."""
    rng = np.random.default_rng(rng)
    torques = np.geomspace(2.0, 100.0, 10) if torques is None else np.asarray(torques, float)
    hidden = hidden or {}
    effects = [DRIVETRAIN_REGISTRY[n] for n in hidden]
    fw = DrivetrainForward(torques, n_modes, effects)
    theta = fw.mean.copy()
    for j, name in enumerate(fw.names):
        if "." in name:
            e, q = name.split(".", 1)
            theta[j] = hidden[e].get(q, theta[j])
    f = fw.predict(theta)[0]  # (m, n_modes)
    T, mode, rep = np.meshgrid(fw.torques, np.arange(n_modes), np.arange(repeats), indexing="ij")
    y = f[:, :, None] * (1.0 + noise * rng.standard_normal(T.shape))
    return pd.DataFrame({"torque_Nm": T.ravel(), "mode": mode.ravel(), "repeat": rep.ravel(), "frequency_Hz": y.ravel()})


def summary_drivetrain(d: dict) -> str:
    """The diagnosis in plain words."""
    first, last = d["ladder"][0], d["ladder"][-1]
    lines = [f"drivetrain diagnosis of {d['source']} ({d['rows']} rows): verdict {d['verdict']}"]
    for w in d["where"]:
        lines.append(f"  {w['output']} misfits (p = {w['p_value']:.2g}), depends on {w['input']}")
    if d["selected"]:
        lines.append(f"  explained by: {', '.join(d['selected'])}")
    lines.append(f"  relative RMSE of the frequencies {first['rmse_rel_frequency']:.3%} -> {last['rmse_rel_frequency']:.3%}, "
                 f"chi2/nu {first['chi2_per_dof']:.3g} -> {last['chi2_per_dof']:.3g}"
                 + (" (consistent with the noise)" if last["lack_of_fit_p"] > ALPHA else ""))
    return "\n".join(lines)
