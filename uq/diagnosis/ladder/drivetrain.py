"""The drivetrain's diagnosis: modal frequencies against torque, at par with the support's.

Screening (signatures, identifiability, the linearised null bootstrap, the smallest detectable
size), the hook-level discrepancy (:mod:`uq.diagnosis.discrepancy.drivetrain`), forward selection
where a step is taken only when its delta BIC (weighed against the model-discrepancy variance)
beats the null threshold, chi2/nu falls materially and the grouped cross-validated error
(leave one block of torques out, :func:`modal_folds`) falls; ties and the torque that tells the
tied candidates apart; the verdict and the best supported explanation. The drivetrain is the
target's (:class:`uq.diagnosis.targets.DrivetrainTarget`): its model and nuisances.
"""
from __future__ import annotations

from dataclasses import replace
from functools import cache

import numpy as np

from uq.diagnosis.calibration import judgement, mismatch
from uq.diagnosis.calibration import slips as unit_slips
from uq.diagnosis.calibration.adequacy import ALPHA, verdict, where_modal
from uq.diagnosis.calibration.fit import calibrate_modal
from uq.diagnosis.calibration.forward_drivetrain import assign_modes, note_reassigned
from uq.diagnosis.calibration.mismatch import ConfigurationCheck
from uq.diagnosis.calibration.plausibility import plausibility
from uq.diagnosis.calibration.rungs import NominalFit, modal_nominal, modal_rung
from uq.diagnosis.discrepancy.drivetrain import RateCorrection, hooks, modal_discrepancy
from uq.diagnosis.measurements.modal import ModalMeasurements
from uq.diagnosis.report.drivetrain import DrivetrainDiagnosis
from uq.diagnosis.report.explain import best_explanation, mismatch_explanation, nuisance_table
from uq.diagnosis.screening.candidates import Candidate, first_selected_bic, judge_step, rejected_candidates
from uq.diagnosis.screening.gates import step_gates
from uq.diagnosis.screening.signatures import identifiability, null_threshold, smallest_detectable
from uq.diagnosis.screening.steps import best_of_step, misfit_scale, rank_step

MIN_DELTA_BIC = 2.0  # floor of the acceptance bar: at least "positive" evidence (Kass & Raftery)
N_FOLDS = 4  # blocks of neighbouring torques left out in turn
CV_MAX_NFEV = 6


def modal_folds(meas: ModalMeasurements) -> list[np.ndarray]:
    """Leave one block of neighbouring torque levels out ((up to) N_FOLDS blocks of the sorted torques)."""
    blocks = np.array_split(np.arange(len(meas.torques)), min(N_FOLDS, len(meas.torques)))
    return [np.isin(meas.condition, b) for b in blocks if len(b)]


def subset(meas: ModalMeasurements, rows: np.ndarray) -> ModalMeasurements:
    return replace(meas, frame=meas.frame[rows], sigma=meas.sigma[rows], condition=meas.condition[rows],
                   mode=meas.mode[rows])


def modal_cv(meas: ModalMeasurements, effects, full, folds, target) -> float:
    """Mean squared standardised prediction error of the left-out torques (their modes assigned among themselves)."""
    total, count = 0.0, 0
    fw = target.forward(meas.torques, meas.mode.max() + 1, effects)
    for held in folds:
        cal = calibrate_modal(subset(meas, ~held), effects, max_nfev=CV_MAX_NFEV, x0=full.theta, model=target.model)
        f = fw.predict(cal.theta, sorted_only=True)[0]
        out = subset(meas, held)
        idx = assign_modes(out, f)
        z = (out.y - f[out.condition, idx[out.condition, out.mode]]) / out.sigma
        total += float(np.sum(z**2))
        count += z.size
    return total / count


def _chi2_nu(meas, cal) -> float:
    return cal.chi2 / max(meas.n - len(cal.theta), 1)


def discriminating_torque(meas, a, b, by_name, target) -> dict:
    """The torque (within the valid range) where two fitted models' frequencies differ most, in sigma."""
    lo, hi = target.model.valid_torque_range
    grid = np.geomspace(max(meas.torques.min() / 2, lo), min(meas.torques.max() * 1.5, hi), 20)
    n_modes = meas.mode.max() + 1
    preds = [target.forward(grid, n_modes, [by_name[n] for n in c.effects]).predict(c.theta, sorted_only=True)[0]
             [:, :n_modes] for c in (a, b)]
    rel = float(np.median(meas.sigma / meas.y))
    gap = np.abs(preds[0] - preds[1]) / (rel * preds[0])
    i, j = np.unravel_index(int(np.argmax(gap)), gap.shape)
    return {"torque_Nm": float(grid[i]), "mode": int(j), "separation_sigma": float(gap[i, j])}


def slip_check(meas: ModalMeasurements, target, nominal_rows: np.ndarray, nominal: NominalFit) -> ConfigurationCheck:
    """A unit slip of the frequencies (:mod:`uq.diagnosis.calibration.mismatch`) or a slip of units and columns
    (:mod:`uq.diagnosis.calibration.slips`), before any effect is screened."""
    slips = mismatch.unit_slips(meas.y[:, None], nominal_rows[:, None], ("frequency_Hz",))
    slips = slips or [s for s in (unit_slips.find(meas.frame, target, nominal.chi2_per_dof),) if s]
    return mismatch.check(nominal.chi2_per_dof, slips, [], {}) if slips else mismatch.consistent(nominal.chi2_per_dof)


def reach_fit(meas: ModalMeasurements, target, base, nuisances) -> judgement.ReachFit:
    """The baseline with its scales free in a wide box (:func:`uq.diagnosis.calibration.mismatch.reach_nuisances`)."""
    reach = mismatch.reach_nuisances(nuisances)
    cal = calibrate_modal(meas, model=target.model, nuisances=reach, x0=base.theta)
    return judgement.ReachFit(chi2_per_dof=_chi2_nu(meas, cal), moves=tuple(mismatch.moves(reach, cal.theta)))


RESCUE_GROUPS = ("mesh", "freewheel", "chain", "housing")  # the hooks also tried from the priors (their rates)


def rescue_fits(meas: ModalMeasurements, target, pool, nuisances) -> list[judgement.Weighed]:
    """Each candidate effect, and the rate correction of each spring group of :data:`RESCUE_GROUPS` (a constant
    factor, :func:`uq.diagnosis.discrepancy.drivetrain.hooks`), calibrated from the priors (not from the
    calibrated baseline), as weighed."""
    rates = [h for h in hooks(target.model, (float(meas.torques.min()), float(meas.torques.max())))
             if isinstance(h, RateCorrection) and h.group.split(":")[0] in RESCUE_GROUPS]
    pool = (*pool, *rates)
    cals = [calibrate_modal(meas, [e], model=target.model) for e in pool]
    return [judgement.Weighed(effects=(e.name,), chi2_per_dof=_chi2_nu(meas, c), consistent=False,
                              plausibility=plausibility(nuisances, c.theta)) for e, c in zip(pool, cals)]


def diagnose_modal(meas: ModalMeasurements, target, pool, max_effects: int, n_boot: int, seed,
                   discrepancy: bool = True) -> DrivetrainDiagnosis:
    by_name = {e.name: e for e in pool}
    model = target.model
    base = calibrate_modal(meas, model=model)
    log_n = np.log(meas.n)
    folds = modal_folds(meas)
    # screening at the baseline: signatures (standardized) of each effect's parameters
    fw0 = target.forward(meas.torques, meas.mode.max() + 1, pool)
    k0 = len(fw0.nuisances)
    theta0 = np.r_[base.theta, fw0.mean[k0:]]
    steps = fw0.vector.typical[k0:]
    thetas = np.tile(theta0, (1 + len(steps), 1))
    thetas[1:, k0:] += np.diag(steps)
    preds = fw0.predict(thetas, sorted_only=True)
    idx = assign_modes(meas, preds[0])
    note_reassigned(meas, idx)
    f = lambda p: p[meas.condition, idx[meas.condition, meas.mode]] / meas.sigma  # noqa: E731
    sig_all = np.stack([(f(p) - f(preds[0])) / d for p, d in zip(preds[1:], steps)], axis=1)
    J = -base.jac[:, :k0]  # d(f / sigma) / du: the support's convention
    sigs, iota, i = {}, {}, 0
    for e in pool:
        sigs[e.name] = sig_all[:, i : i + len(e.parameters)]
        iota[e.name] = {q.name: float(v) for q, v in zip(e.parameters, identifiability(sigs[e.name], J))}
        i += len(e.parameters)
    u_hat = (base.theta - fw0.mean[:k0]) / fw0.sd[:k0]
    threshold, _ = null_threshold(J, u_hat, sigs, pool, meas.n, n_boot=n_boot, seed=seed)
    threshold = max(float(threshold), MIN_DELTA_BIC)
    smallest = {e.name: {q.name: float(v) for q, v in zip(e.parameters, smallest_detectable(
        sigs[e.name], J, threshold, meas.n, len(e.parameters)))} for e in pool}
    base_chi2_nu = _chi2_nu(meas, base)
    f_nom = target.forward(meas.torques, meas.mode.max() + 1).predict(fw0.mean[:k0], sorted_only=True)[0]
    idx_nom = assign_modes(meas, f_nom)
    f_rows = f_nom[meas.condition, idx_nom[meas.condition, meas.mode]]
    nominal = modal_nominal(meas, f_rows)
    config_check = slip_check(meas, target, f_rows, nominal)
    reach = cache(lambda: reach_fit(meas, target, base, fw0.nuisances))
    rescue = cache(lambda: rescue_fits(meas, target, pool, fw0.nuisances))
    if config_check.consistent:  # another configuration, decided before the ladder (uq.diagnosis.calibration.judgement)
        base_weighed = judgement.Weighed(effects=(), chi2_per_dof=_chi2_nu(meas, base), consistent=False,
                                         plausibility=plausibility(fw0.nuisances, base.theta))
        config_check = judgement.early(base_weighed, nominal.chi2_per_dof, reach, rescue) or config_check
    if not config_check.consistent:  # a unit slip or another configuration: no effect, no hook is named
        max_effects, discrepancy, smallest = 0, False, {}
    disc = modal_discrepancy(meas, base, (), misfit_scale(base_chi2_nu), model) if discrepancy else []
    best_disc = next((d for d in disc if d.delta_bic > threshold), None)
    base_cv = modal_cv(meas, (), base, folds, target)

    def refit(e, selected, current, current_cv, scale) -> Candidate:
        effects = [by_name[n] for n in selected] + [e]
        cal = calibrate_modal(meas, effects, model=model)
        k = len(e.parameters)
        delta = (current.chi2 - cal.chi2) / scale + current.penalty - cal.penalty - k * log_n
        cv = modal_cv(meas, effects, cal, folds, target) if delta > threshold else np.nan
        return Candidate(effects=(*selected, e.name), cal=cal, delta_bic=float(delta), cv=cv,
                         delta_cv=float((current_cv - cv) / current_cv), chi2_nu=_chi2_nu(meas, cal),
                         delta_bic_noise=float(current.objective - cal.objective - k * log_n))

    selected, current, current_cv, ranking, history = [], base, base_cv, [], []
    ladder = [modal_rung(meas, base, base_cv)]
    calibrations, tied, point = {"baseline": base}, (), None
    for _ in range(max_effects):
        scale, ref_nu = misfit_scale(_chi2_nu(meas, current)), _chi2_nu(meas, current)
        cands = rank_step(pool, selected, lambda e: refit(e, selected, current, current_cv, scale))
        if not cands:
            break
        reasons = {c.effect: step_gates(c, threshold, ref_nu, None if selected else best_disc) for c in cands}
        history.append(judge_step(selected, cands, reasons, iota, target.limit_refits))
        ranking = ranking or history[-1].candidates
        best, runner_up, ties = best_of_step(cands, reasons, first=not selected)
        if best is None:
            break
        if runner_up is not None:
            tied, point = ties, discriminating_torque(meas, best.cal, runner_up.cal, by_name, target)
        selected.append(best.effect)
        current, current_cv = best.cal, best.cv
        calibrations["+".join(selected)] = current
        ladder.append(modal_rung(meas, current, current_cv))
    consistent = ladder[-1].consistent
    where_after = where_modal(meas, current.standardized, ALPHA / 10)
    v = verdict(selected, ladder[0].consistent, consistent, where_after, tied)
    # -- is this the configuration at all? (uq.diagnosis.calibration.judgement) --------------------------------
    cals = [base, *(calibrations["+".join(selected[: i + 1])] for i in range(len(selected)))]
    ladder = [replace(r, plausibility=plausibility(fw0.nuisances, c.theta).to_dict()) for r, c in zip(ladder, cals)]
    if config_check.consistent:
        weighed = [judgement.Weighed(effects=r.effects, chi2_per_dof=r.chi2_per_dof, consistent=r.consistent,
                                     plausibility=plausibility(fw0.nuisances, c.theta)) for r, c in zip(ladder, cals)]
        v, config_check = judgement.judge(v, weighed, nominal.chi2_per_dof, reach, rescue)
    else:
        v = "mismatch"
    if v == "mismatch":  # another configuration or a unit slip: no effect and no hook is named
        selected, ranking, history, disc, ladder, discrepancy = [], [], [], [], ladder[:1], False
        tied, point, smallest, current, consistent = (), None, {}, base, ladder[0].consistent
        where_after = where_modal(meas, base.standardized, ALPHA / 10)
    # ----------------------------------------------------------------------------------------------------------
    disc_final = []
    if discrepancy and selected and not consistent:  # what is still missing beside the selected effects
        disc_final = modal_discrepancy(meas, current, [by_name[n] for n in selected],
                                       misfit_scale(_chi2_nu(meas, current)), model)
    hook_dirs = {}
    named = v != "mismatch"  # data from another configuration: a shifted nuisance names no effect
    nuisances = nuisance_table(fw0, base, current, J, sigs if named else {}, hook_dirs if named else {})
    first_bic = first_selected_bic(ranking, selected)
    rejected = rejected_candidates(history, threshold)
    return DrivetrainDiagnosis(
        configuration=target.configuration,
        verdict=v, selected=tuple(selected), ranking=tuple(ranking), where=where_modal(meas, base.standardized),
        ladder=tuple(ladder), threshold=threshold, identifiability=iota, steps=tuple(history), measurements=meas,
        calibrations=calibrations, where_final=where_after, smallest_detectable=smallest, tied=tied,
        discriminating_point=point, nominal=nominal, nuisances=tuple(nuisances), discrepancy=tuple(disc),
        discrepancy_final=tuple(disc_final), rejected=tuple(rejected), configuration_check=config_check,
        explanation=(mismatch_explanation(config_check) if not config_check.consistent or config_check.in_play else
                     best_explanation(selected, v, first_bic, disc, nuisances, threshold)))
