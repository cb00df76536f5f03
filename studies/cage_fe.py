"""Squirrel-cage FE study: mesh convergence, where the beam formula goes wrong, and a GP surrogate.

``twinrig study cage-fe -o DIR`` writes

- ``convergence.csv`` and ``convergence.png``: K_sc on nested meshes and the Richardson estimate;
- ``switches.csv``: the reference geometry by the beam formulas ([Flexible supports, Eq. 5],
  Euler-Bernoulli, + shear, + root rotation, + ring strips) and by FE with the rings, the bar
  roots or both made rigid, so each compliance is switched in and out (the table keeps the
  row label ``seed Eq. 5`` and the column ``vs_seed_eq5`` for that formula);
- ``slender.csv``: a slender-bar geometry, FE against the shear-corrected beam formula;
- ``fe-train.csv``, ``fe-test.csv``: FE runs over the geometry box (cached: an interrupted
  run resumes, rows already computed are kept), ``cage-gp/`` the trained GP, ``parity.png``;
- ``summary.json``: the headline numbers.
"""
from __future__ import annotations

import json
import os
import time
from pathlib import Path

import matplotlib.ticker
import numpy as np
import pandas as pd
from scipy.stats import qmc
from tqdm import tqdm

from physics.numerics.checks import InputError
from physics.numerics.files import atomic_path, atomic_write
from physics.numerics.richardson import richardson
from physics.support.cage import beam_formula_stiffness
from physics.support.cage.fe import UNIFORM_FAMILY, CageGeometry, MeshSpec, fe_stiffness
from studies import html_report
from studies.figures import figure, save
from studies.figures import label as axis_label
from studies.surrogate_costs import verdict
from surrogates.cage_gp import CAGE_INPUTS, CAGE_OUTPUT, CageStiffnessGP, q2

# geometry box of the surrogate (SI): bars, width, thickness, length, ring thickness
GEOMETRY_RANGES = {
    "n_bars": (16, 32),
    "bar_width": (5.0e-3, 10.0e-3),
    "bar_thickness": (4.0e-3, 8.0e-3),
    "bar_length": (50.0e-3, 90.0e-3),
    "ring_thickness": (8.0e-3, 14.0e-3),
}
Q2_USABLE = 0.9  # a surrogate below this held-out Q2 explains less than 90 % of the variance: warn
SLENDER = CageGeometry(bar_width=6.0e-3, bar_thickness=4.0e-3, bar_length=120.0e-3)


def _write_csv(frame: pd.DataFrame, path: Path) -> None:
    """Write atomically (temporary name, then rename)."""
    with atomic_path(path) as tmp:
        frame.to_csv(tmp, index=False)


def convergence(g: CageGeometry = CageGeometry(), levels=(1.0, 1.5, 2.0), progress: bool = True):
    """FE stiffness on nested meshes (``UNIFORM_FAMILY``) and its Richardson estimate; the
    default mesh ``MeshSpec()`` is solved too and its error against the estimate reported
    (last row, level NaN).

    Returns
    -------
    table : DataFrame
        level, element size [m], n_dofs, K [N/m], seconds, relative discretisation error.
    estimate : physics.numerics.richardson.RichardsonEstimate, or None where the three meshes do not
        converge monotonically (the relative errors are then NaN)
    """
    rows = []
    for level in tqdm(levels, desc="mesh convergence", disable=not progress):
        spec = MeshSpec(level=level, **UNIFORM_FAMILY)
        r = fe_stiffness(g, spec)
        rows.append(dict(mesh="uniform family", level=level, size_m=spec.size(g), n_dofs=r.n_dofs,
                         K_N_per_m=r.stiffness, seconds=r.seconds))
    estimate = richardson_or_none([row["size_m"] for row in rows], [row["K_N_per_m"] for row in rows])
    r = fe_stiffness(g, MeshSpec())
    rows.append(dict(mesh="default", level=np.nan, size_m=MeshSpec().size(g), n_dofs=r.n_dofs,
                     K_N_per_m=r.stiffness, seconds=r.seconds))
    table = pd.DataFrame(rows)
    table["relative_error"] = table["K_N_per_m"] / (np.nan if estimate is None else estimate.extrapolated) - 1.0
    return table, estimate


def richardson_or_none(sizes, values):
    """The Richardson estimate of three meshes, or None where they do not converge monotonically
    or the observed order comes out undefined (too coarse or too close levels)."""
    try:
        return richardson(sizes, values)
    except ValueError:
        return None


def switches(g: CageGeometry = CageGeometry(), spec: MeshSpec = MeshSpec(), progress: bool = True):
    """The beam formulas and FE with compliances switched in and out, for geometry ``g``."""
    rows = [dict(model="seed Eq. 5", method="analytic",
                 K_N_per_m=float(beam_formula_stiffness(g.n_bars, g.E, g.bar_width, g.bar_thickness,
                                                        g.bar_length)))]
    for label, flags in (("Euler-Bernoulli guided-fixed", (False, False, False)),
                         ("+ shear (Timoshenko)", (True, False, False)),
                         ("+ shear + root rotation", (True, True, False)),
                         ("+ shear + root rotation + ring strips", (True, True, True))):
        rows.append(dict(model=label, method="analytic", K_N_per_m=g.beam_stiffness(*flags)))
    cases = (("rigid rings (bar ends clamped)", ("fixed_ring", "loaded_ring")),
             ("rigid fixed ring", ("fixed_ring",)),
             ("rigid loaded ring", ("loaded_ring",)),
             ("rigid bar roots only", ("roots",)),
             ("elastic (full model)", ()))
    for label, rigid in tqdm(cases, desc="switches", disable=not progress):
        rows.append(dict(model=label, method="FE", K_N_per_m=fe_stiffness(g, spec, rigid=rigid).stiffness))
    table = pd.DataFrame(rows)
    full = table["K_N_per_m"].iloc[-1]
    table["vs_seed_eq5"] = table["K_N_per_m"] / table["K_N_per_m"].iloc[0] - 1.0
    table["vs_fe_full"] = table["K_N_per_m"] / full - 1.0
    # compliance added to the Euler-Bernoulli beam, as a share of its compliance (additive)
    table["added_compliance_vs_eb"] = table["K_N_per_m"].iloc[1] / table["K_N_per_m"] - 1.0
    return table


def decomposition(table: pd.DataFrame) -> dict:
    """Where [Flexible supports, Eq. 5] and the FE part, as compliance shares of the
    Euler-Bernoulli cage: shear (Timoshenko - EB), 3-D effects (FE with rigid rings -
    Timoshenko), ring and bar-end compliance (elastic FE - FE with rigid rings), split into the
    ring material in the span of the bars (elastic - rigid roots) and between them (rigid roots
    - rigid rings), and the paper's k factor (Eq. 5 - EB)."""
    c = table.set_index("model")["added_compliance_vs_eb"]
    return dict(k_factor=float(c["seed Eq. 5"]), shear=float(c["+ shear (Timoshenko)"]),
                three_d=float(c["rigid rings (bar ends clamped)"] - c["+ shear (Timoshenko)"]),
                rings_and_bar_ends=float(c["elastic (full model)"] - c["rigid rings (bar ends clamped)"]),
                ring_under_bar_ends=float(c["elastic (full model)"] - c["rigid bar roots only"]),
                ring_between_bars=float(c["rigid bar roots only"] - c["rigid rings (bar ends clamped)"]))


def sample_geometries(n: int, seed=None, base: CageGeometry = CageGeometry()) -> pd.DataFrame:
    """``n`` geometries in ``GEOMETRY_RANGES`` by a scrambled Latin hypercube (n_bars rounded).

    ``seed`` (int, Generator or None): the same seed gives the same geometries.
    """
    lo, hi = np.array([GEOMETRY_RANGES[k] for k in CAGE_INPUTS], dtype=float).T
    unit = qmc.LatinHypercube(d=len(CAGE_INPUTS), seed=seed).random(n)
    X = pd.DataFrame(qmc.scale(unit, lo, hi), columns=list(CAGE_INPUTS))
    X["n_bars"] = np.rint(X["n_bars"]).astype(int)
    return X


def fe_runs(geometries: pd.DataFrame, path: Path, spec: MeshSpec = MeshSpec(),
            base: CageGeometry = CageGeometry(), progress: bool = True) -> pd.DataFrame:
    """FE stiffness of each geometry row, cached in ``path`` (CSV; resumes where it stopped)."""
    path = Path(path)
    done = pd.read_csv(path) if path.exists() else pd.DataFrame(columns=[*CAGE_INPUTS, CAGE_OUTPUT])
    if len(done) > len(geometries) or not np.allclose(
            done[list(CAGE_INPUTS)].to_numpy(float),
            geometries[list(CAGE_INPUTS)].to_numpy(float)[: len(done)], rtol=1e-9):
        raise InputError(f"{path} holds FE runs of other geometries (another --n-train, --n-test "
                         "or --seed); remove it or use another output folder")
    rows = done.to_dict("records")
    for i in tqdm(range(len(done), len(geometries)), desc=f"FE runs -> {path.name}", disable=not progress):
        g = base.with_(**{k: (int(v) if k == "n_bars" else float(v))
                          for k, v in geometries.iloc[i][list(CAGE_INPUTS)].items()})
        r = fe_stiffness(g, spec)
        rows.append({**{k: getattr(g, k) for k in CAGE_INPUTS}, CAGE_OUTPUT: r.stiffness,
                     "n_dofs": r.n_dofs, "seconds": r.seconds})
        _write_csv(pd.DataFrame(rows), path)
    return pd.DataFrame(rows)


def plot_convergence(table: pd.DataFrame, estimate, ax=None):
    """Discretisation error of the uniform mesh family and of the default mesh against the
    element size (log-log), the observed order in the title; without a Richardson estimate
    (``estimate`` None) K_sc itself against the element size, and a note why; returns the axes."""
    ax = ax if ax is not None else figure(figsize=(5.5, 3.8))[1]
    family, default = table[table["mesh"] == "uniform family"], table[table["mesh"] == "default"]
    where = "reference cage geometry"
    if estimate is None:
        for rows, style, name in ((family, "o-", "uniform family"), (default, "s", "default mesh")):
            ax.plot(rows["size_m"] * 1e3, rows["K_N_per_m"] * 1e-6, style, label=name)
        ax.set_ylabel(axis_label("K_N_per_m", 1e-6, "FE stiffness K_sc"))
        ax.set_title(f"mesh convergence, {where}: no observed order", fontsize=10)
        ax.text(0.0, -0.2, "K_sc does not converge monotonically on these levels (or its order is\nundefined): "
                "no Richardson estimate; use finer, wider-spaced meshes (--levels)", transform=ax.transAxes,
                fontsize=8, va="top")  # below the axes: the note hides no point
    else:
        for rows, style, name in ((family, "o-", "uniform family"), (default, "s", "default mesh")):
            ax.loglog(rows["size_m"] * 1e3, np.abs(rows["relative_error"]) * 100, style, label=name)
        ax.set_ylabel("|K_sc / K_Richardson - 1| (%)")
        ax.set_title(f"mesh convergence, {where}: observed order p = {estimate.order:.2f}", fontsize=10)
    ax.set_xlabel(axis_label("size_m", 1e3))
    ax.legend(fontsize=8)
    return ax


def plot_parity(y_true, y_pred, ax=None, q2_test: float | None = None):
    """GP against FE stiffness of the held-out geometries [MN/m] (linear, the diagonal dashed); returns the axes."""
    ax = ax if ax is not None else figure(figsize=(4.5, 4.5))[1]
    true, pred = np.asarray(y_true, float) * 1e-6, np.asarray(y_pred, float) * 1e-6
    ax.plot(true, pred, "o", ms=4, label=f"held-out geometries (n = {len(true)})")
    lims = [min(true.min(), pred.min()), max(true.max(), pred.max())]
    ax.plot(lims, lims, "k--", lw=1, label="GP = FE")
    ax.set_aspect("equal", adjustable="datalim")
    for axis in (ax.xaxis, ax.yaxis):  # plain numbers in MN/m, no offset, at most six ticks
        axis.set_major_locator(matplotlib.ticker.MaxNLocator(6))
        axis.get_major_formatter().set_useOffset(False)
    ax.set_xlabel(axis_label("K_N_per_m", 1e-6, "FE stiffness K_sc"))
    ax.set_ylabel(axis_label("K_N_per_m", 1e-6, "GP stiffness K_sc"))
    score = "" if q2_test is None else f": Q2 = {q2_test:.3f}"
    ax.set_title(f"cage GP on held-out geometries{score}", fontsize=10)
    ax.legend(fontsize=8)
    return ax


def q2_warning(score: float, n_train: int, n_test: int, threshold: float = Q2_USABLE) -> str | None:
    """A warning where the GP's held-out Q2 is below ``threshold`` (a surrogate not to be used)."""
    if score >= threshold:
        return None
    return (f"the cage GP scores Q2 = {score:.3f} on {n_test} held-out FE runs (below {threshold}): do not "
            f"use it; train it on more than {n_train} runs (--n-train)")


def run(output: str | os.PathLike, n_train: int = 60, n_test: int = 20, levels=(1.0, 1.5, 2.0),
        seed: int = 0, progress: bool = True) -> dict:
    """The whole study into the folder ``output``; returns the summary it writes to ``summary.json``."""
    out = Path(output)
    out.mkdir(parents=True, exist_ok=True)
    g = CageGeometry()
    cached = out / "convergence.csv"
    if cached.exists() and tuple(pd.read_csv(cached)["level"].dropna()) == tuple(levels):
        conv = pd.read_csv(cached)  # the fine meshes cost minutes: reuse a finished study's
        family = conv[conv["mesh"] == "uniform family"]
        est = richardson_or_none(family["size_m"].to_numpy(), family["K_N_per_m"].to_numpy())
    else:
        conv, est = convergence(g, levels, progress)
        _write_csv(conv, cached)
    save(plot_convergence(conv, est).figure, out / "convergence.png")
    table = switches(g, progress=progress)
    _write_csv(table, out / "switches.csv")
    slender = switches(SLENDER, progress=progress)
    _write_csv(slender, out / "slender.csv")

    rng = np.random.default_rng(seed)
    train = fe_runs(sample_geometries(n_train, rng), out / "fe-train.csv", progress=progress)
    fe_s = float(train["seconds"].mean())  # each FE solve's own time, recorded also for cached runs
    test = fe_runs(sample_geometries(n_test, rng), out / "fe-test.csv", progress=progress)
    start = time.perf_counter()
    gp = CageStiffnessGP(seed=seed).fit(train, train[CAGE_OUTPUT], bounds=GEOMETRY_RANGES)
    fit_s = time.perf_counter() - start
    start = time.perf_counter()
    pred = gp.predict(test)
    # where the cage GP pays (docs/surrogate-costs.md): a study of 10 n_train geometries, this run's costs
    decision = verdict("cage FE", 10 * n_train, fe_s, n_train, fit_s, (time.perf_counter() - start) / n_test)
    score = q2(test[CAGE_OUTPUT], pred)
    gp.save(out / "cage-gp", dict(q2_test=score, n_test=len(test), mesh_level=1.0,
                                  fixed_geometry={k: v for k, v in g.to_dict().items() if k not in CAGE_INPUTS}),
            overwrite=True)
    save(plot_parity(test[CAGE_OUTPUT], pred, q2_test=score).figure, out / "parity.png")

    by = table.set_index("model")["K_N_per_m"]
    summary = dict(
        geometry=g.to_dict(),
        seed_eq5_N_per_m=by["seed Eq. 5"], fe_N_per_m=by["elastic (full model)"],
        fe_richardson_N_per_m=np.nan if est is None else est.extrapolated,
        richardson_order=np.nan if est is None else est.order,
        default_mesh_error=float(conv["relative_error"].iloc[-1]),
        default_mesh_seconds=float(conv["seconds"].iloc[-1]),
        slender_fe_rigid_rings_vs_timoshenko=float(
            slender.set_index("model").loc["rigid rings (bar ends clamped)", "K_N_per_m"]
            / slender.set_index("model").loc["+ shear (Timoshenko)", "K_N_per_m"] - 1.0),
        slender_fe_vs_corrected=float(
            slender.set_index("model").loc["elastic (full model)", "K_N_per_m"]
            / slender.set_index("model").loc["+ shear + root rotation + ring strips", "K_N_per_m"] - 1.0),
        compliance_shares=decomposition(table), slender_compliance_shares=decomposition(slender),
        surrogate_q2_test=score, n_train=len(train), n_test=len(test), kernel=gp.kernel_,
        surrogate_verdict=decision.to_dict(),
        warnings=[w for w in (q2_warning(score, len(train), len(test)),
                              None if est is not None else "no Richardson estimate: the mesh levels "
                              f"{list(levels)} do not converge monotonically (or give no finite order)") if w],
    )
    atomic_write(out / "summary.json", json.dumps(summary, indent=2, default=float))
    html_report.write(out, "Squirrel cage: FE against the beam formulas, and a GP surrogate",
                      f"FE K_sc = {summary['fe_N_per_m']:.4g} N/m, "
                      f"{summary['fe_N_per_m'] / summary['seed_eq5_N_per_m'] - 1:+.1%} against Eq. 5 of [Flexible "
                      "supports]; "
                      f"cage GP Q2 = {score:.3f} on {len(test)} held-out runs. For a study of {10 * n_train} "
                      f"geometries use the {decision.use}: {decision.reason()}",
                      status="warning" if summary["warnings"] else "ok", warnings=summary["warnings"],
                      run=html_report.RunBlock(inputs=dict(n_train=n_train, n_test=n_test, levels=list(levels)),
                                               seed=seed))
    return summary
