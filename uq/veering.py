"""Mode-veering prediction for the drivetrain: datasets over torque and stiffness parameters,
surrogates of the smooth two-mode coefficients (a, b, c), validation against direct computation.

Near a veering the sorted pair follows lambda+- = (a+b)/2 +- sqrt(((a-b)/2)^2 + c^2) with a, b, c
smooth in the parameters, while the sorted eigenvalues themselves have a kink-like turn. So the
surrogates learn, per parameter set theta,

    A(theta) = a(T0), a1(theta) = da/dT, B(theta) = b(T0), b1(theta) = db/dT, c(theta),

from a local fit at the veering (a, b linear in T about a fixed reference torque T0), and predict
the veering torque T* = T0 + (B - A) / (a1 - b1) and the minimum gap 2 |c| (in lambda = w^2) or
f+ - f- at T* [Hz]. The direct reference finds the minimum of the sorted pair's gap on nested
fine torque grids of the model itself. All model evaluations are batched over parameter sets.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy.stats import qmc
from tqdm.auto import tqdm

from physics.drivetrain.modal import detect_events, fit_veering, modal_analysis, track_modes
from physics.numerics.checks import InputError

# the stiffness parameters sampled by the veering study (multipliers of the reference, -)
VEERING_RANGES: dict[str, tuple[float, float]] = {
    "bearing_scale": (0.8, 1.2),
    "mesh_scale": (0.8, 1.2),
    "freewheel_scale": (0.8, 1.2),
    "chain_scale": (0.8, 1.2),
    "housing_scale": (0.8, 1.2),
}
COEFFICIENTS = ("A", "a1", "B", "b1", "c")


def sample_parameters(
    n: int, ranges: dict[str, tuple[float, float]] = VEERING_RANGES, seed=None, method: str = "sobol"
) -> pd.DataFrame:
    """``n`` parameter sets in the box ``ranges`` (scrambled Sobol or Latin hypercube)."""
    if int(n) < 1:
        raise InputError(f"n = {n}; give at least one parameter set")
    for name, (low, high) in ranges.items():
        if not 0 < low < high:
            raise InputError(f"range of {name} = ({low}, {high}) must satisfy 0 < low < high")
    d = len(ranges)
    sampler = qmc.Sobol(d, scramble=True, seed=seed) if method == "sobol" else qmc.LatinHypercube(d, seed=seed)
    unit = sampler.random(int(n))
    low = np.array([r[0] for r in ranges.values()])
    high = np.array([r[1] for r in ranges.values()])
    return pd.DataFrame(qmc.scale(unit, low, high), columns=list(ranges))


def _sweep(model, params: pd.DataFrame, torques: np.ndarray):
    """Undamped modes for every parameter row at its own torques.

    torques (r, k) -> lam (r, k, m), shapes (r, k, dof, m).
    """
    r, k = torques.shape
    scales = {name: np.repeat(params[name].to_numpy(float), k) for name in params.columns}
    res = modal_analysis(model, torques.ravel(), damped=False, **scales)
    lam = (2 * np.pi * res.frequency_Hz) ** 2
    return lam.reshape(r, k, -1), res.shapes.reshape(r, k, *res.shapes.shape[1:])


def _chunks(params: pd.DataFrame, points_per_row: int, progress: bool, desc: str, budget: int = 400):
    """Row blocks of ``params`` holding about ``budget`` load points each (memory ~ budget dof^2)."""
    size = max(1, budget // max(points_per_row, 1))
    starts = range(0, len(params), size)
    for start in tqdm(starts, disable=not progress, desc=desc, unit=f"x{size} sets"):
        yield params.iloc[start : start + size]


@dataclass(frozen=True)
class VeeringTarget:
    """Which veering to follow and how to resolve it.

    Attributes
    ----------
    pair : int
        Lower sorted mode index k of the veering pair (k, k + 1).
    torque_grid : array
        Coarse torque grid [N m] for detection.
    T0 : float
        Reference torque of the surrogate coefficients [N m].
    n_fine : int
        Points of each local refinement grid (fit and direct minimum).
    half_window : int
        Coarse grid steps either side of the gap minimum spanned by the refinement.
    window : int
        Coarse grid steps either side of the minimum for the MAC identity test (wide veerings
        exchange their shapes over several steps).
    """

    pair: int
    torque_grid: np.ndarray = field(default_factory=lambda: np.linspace(2.0, 100.0, 50))
    T0: float = 10.0
    n_fine: int = 15
    half_window: int = 1
    window: int = 4

    def _resolve(self, model, row: pd.DataFrame, grid: np.ndarray, index: int) -> list:
        """Veerings of the pair on a fine grid over the coarse steps next to ``index`` (one set).

        The identity window may span the whole fine grid; the 3x-gap rule of ``detect_events`` limits it.
        """
        fine = np.linspace(grid[max(index - 2, 0)], grid[min(index + 2, grid.size - 1)], 4 * self.n_fine)
        lam, shapes = _sweep(model, row, fine[None, :])
        events = detect_events(fine, lam[0], shapes[0], window=fine.size // 2, pairs=[self.pair], M=model.layout.M)
        return [e for e in events if e.kind == "veering"]

    def locate(self, model, params: pd.DataFrame) -> pd.DataFrame:
        """Direct computation for a block of parameter sets, batched over the sets.

        1. coarse sweep, veering of the pair detected by MAC (:func:`detect_events`);
        2. a fine grid over the coarse steps around the gap minimum: the (a, b, c) fit;
        3. a second, finer grid around the fine minimum and a parabola through the three
           least gaps: the direct minimum (torque, gap in lambda, gap in Hz).

        Returns one row per set: ``COEFFICIENTS`` (A and B at T0), the fitted veering torque and
        gap, and the direct ones; NaN where no veering of the pair lies inside the grid.
        """
        grid = np.asarray(self.torque_grid, float)
        k = self.pair
        lam, shapes = _sweep(model, params, np.tile(grid, (len(params), 1)))
        lo = np.full(len(params), np.nan)
        hi = np.full(len(params), np.nan)
        for r in range(len(params)):  # detection follows each set's modes: sequential in the grid
            events = detect_events(grid, lam[r], shapes[r], window=self.window, pairs=[k], M=model.layout.M)
            veerings = [e for e in events if e.kind == "veering"]
            if not veerings:  # a veering narrower than a grid step looks like a crossing: look closer
                veerings = [v for e in events for v in self._resolve(model, params.iloc[r : r + 1], grid, e.index)]
            if veerings:
                t = min(veerings, key=lambda e: e.gap).parameter
                step = self.half_window * (grid[1] - grid[0])
                lo[r], hi[r] = max(t - step, grid[0]), min(t + step, grid[-1])
        out = pd.DataFrame(
            np.nan,
            index=params.index,
            columns=list(COEFFICIENTS) + ["fit_torque_Nm", "fit_gap", "torque_Nm", "gap", "gap_Hz"],
        )
        found = np.flatnonzero(np.isfinite(lo))
        if found.size == 0:
            return out
        sub = params.iloc[found]
        u = np.linspace(0.0, 1.0, self.n_fine)
        fine = lo[found, None] + (hi - lo)[found, None] * u
        lf, _ = _sweep(model, sub, fine)
        gap = lf[:, :, k + 1] - lf[:, :, k]
        j = np.clip(np.argmin(gap, axis=1), 1, self.n_fine - 2)
        rows = np.arange(found.size)
        finer = fine[rows, j - 1, None] + (fine[rows, j + 1] - fine[rows, j - 1])[:, None] * u
        l2, _ = _sweep(model, sub, finer)
        g2 = l2[:, :, k + 1] - l2[:, :, k]
        i = np.clip(np.argmin(g2, axis=1), 1, self.n_fine - 2)
        x = np.stack([finer[rows, i - 1], finer[rows, i], finer[rows, i + 1]], 1)
        y = np.stack([g2[rows, i - 1], g2[rows, i], g2[rows, i + 1]], 1)
        h = x[:, 1] - x[:, 0]
        curvature = y[:, 0] - 2 * y[:, 1] + y[:, 2]
        convex = curvature > 0
        safe = np.where(convex, curvature, 1.0)
        t_star = np.where(convex, x[:, 1] + 0.5 * h * (y[:, 0] - y[:, 2]) / safe, x[:, 1])  # vertex of the parabola
        g_star = np.where(convex, y[:, 1] - (y[:, 0] - y[:, 2]) ** 2 / (8 * safe), y[:, 1])
        lam_star, _ = _sweep(model, sub, t_star[:, None])
        f_star = np.sqrt(lam_star[:, 0, [k, k + 1]]) / (2 * np.pi)
        for n, r in enumerate(found):
            fit = fit_veering(fine[n], lf[n, :, k], lf[n, :, k + 1])
            shift = self.T0 - fit.p_ref
            out.iloc[r] = [
                fit.a0 + fit.a1 * shift, fit.a1, fit.b0 + fit.b1 * shift, fit.b1, fit.c,
                fit.parameter, fit.gap, t_star[n], g_star[n], f_star[n, 1] - f_star[n, 0],
            ]
        return out


def veering_dataset(model, params: pd.DataFrame, target: VeeringTarget, progress: bool = True) -> pd.DataFrame:
    """Direct veering results for every parameter row (columns of :meth:`VeeringTarget.locate`)."""
    n_grid = np.size(target.torque_grid)
    blocks = [target.locate(model, block) for block in _chunks(params, n_grid, progress, "veering")]
    return pd.concat(blocks) if blocks else pd.DataFrame()


def tracked_frequencies(
    model, params: pd.DataFrame, torque_grid: np.ndarray, n_modes: int = 6, progress: bool = True
) -> pd.DataFrame:
    """Frequencies [Hz] of the first ``n_modes`` modes followed by MAC from the lowest torque.

    One row per (parameter set, torque): the parameter columns, ``torque_Nm`` and ``f{j}_Hz``
    (mode j = sorted index j at the lowest torque, followed through the grid).
    """
    grid = np.asarray(torque_grid, float)
    frames = []
    for block in _chunks(params, grid.size, progress, "tracking"):
        lam, shapes = _sweep(model, block, np.tile(grid, (len(block), 1)))
        for r in range(len(block)):  # the Hungarian assignment runs step by step
            order = track_modes(shapes[r], model.layout.M)[:, :n_modes]  # mass-weighted MAC
            f = np.sqrt(np.take_along_axis(lam[r], order, axis=1)) / (2 * np.pi)
            frame = pd.DataFrame(f, columns=[f"f{j}_Hz" for j in range(n_modes)])
            frame.insert(0, "torque_Nm", grid)
            for name in reversed(block.columns):
                frame.insert(0, name, float(block[name].iloc[r]))
            frames.append(frame)
    return pd.concat(frames, ignore_index=True)


def make_gp(seed: int = 0, transforms="auto"):
    """The project's GP surrogate, with an optimiser restart and the hyper-parameters fitted on
    all points: the tracked frequencies kink at veerings and a single start on a subset can
    settle in a poor optimum of the marginal likelihood."""
    from surrogates import GPSurrogate

    return GPSurrogate(n_restarts_optimizer=1, optimizer_subset=None, random_state=seed, transforms=transforms)


@dataclass
class VeeringSurrogate:
    """GP surrogates of the smooth coefficients (A, a1, B, b1, c); predicts veering torque and gap.

    Attributes
    ----------
    T0 : float
        Reference torque of A and B [N m].
    seed : int
        Seed of the GP optimiser restarts.
    max_fit_error : float
        Training sets whose two-mode fit misses the direct minimum gap by more than this share
        (a third mode takes part: the two-mode model does not hold there) are left out;
        their count is ``n_excluded_``.
    """

    T0: float = 10.0
    seed: int = 0
    max_fit_error: float = 0.03

    def fit(self, params: pd.DataFrame, data: pd.DataFrame) -> VeeringSurrogate:
        found = data[list(COEFFICIENTS)].notna().all(axis=1)
        two_mode = (data["fit_gap"] / data["gap"] - 1).abs() <= self.max_fit_error
        ok = found & two_mode
        self.n_excluded_ = int((found & ~two_mode).sum())
        if ok.sum() < 5:
            raise InputError(f"only {int(ok.sum())} parameter sets have the veering; need at least 5 to fit")
        self.names_ = list(params.columns)
        # the coefficients are smooth in the parameters as they are: no log transform
        self.gp_ = make_gp(self.seed, transforms={name: "none" for name in COEFFICIENTS}).fit(
            params[ok], data.loc[ok, list(COEFFICIENTS)]
        )
        return self

    def predict(self, params: pd.DataFrame) -> pd.DataFrame:
        """Columns A, a1, B, b1, c, torque_Nm (where a = b), gap (2 c) and gap_Hz."""
        coef = self.gp_.predict(params[self.names_])
        if isinstance(coef, tuple):
            coef = coef[0]
        coef = pd.DataFrame(
            np.asarray(coef, float), columns=list(COEFFICIENTS), index=params.index
        )  # any index the GP returns
        torque = self.T0 + (coef["B"] - coef["A"]) / (coef["a1"] - coef["b1"])
        mean = coef["A"] + coef["a1"] * (torque - self.T0)
        c = coef["c"].abs()
        gap_Hz = (np.sqrt(mean + c) - np.sqrt(mean - c)) / (2 * np.pi)
        return coef.assign(torque_Nm=torque, gap=2 * c, gap_Hz=gap_Hz)


def validate(predicted: pd.DataFrame, direct: pd.DataFrame, torque_range: tuple[float, float]) -> pd.DataFrame:
    """Per held-out set: veering-torque error as a share of the load range, relative gap error."""
    span = torque_range[1] - torque_range[0]
    return pd.DataFrame(
        {
            "torque_direct_Nm": direct["torque_Nm"], "torque_predicted_Nm": predicted["torque_Nm"],
            "torque_error_of_range": (predicted["torque_Nm"] - direct["torque_Nm"]).abs() / span,
            "gap_direct": direct["gap"], "gap_predicted": predicted["gap"],
            "gap_relative_error": (predicted["gap"] / direct["gap"] - 1).abs(),
        },
        index=direct.index,
    )
