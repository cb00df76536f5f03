"""The support's (and the rig's) diagnosis: screening, the hook-level discrepancy, the ladder and the verdict.

The method of :mod:`uq.diagnosis.selection`; here for K and C identified on the support or the rig,
whichever configuration the target (:class:`uq.diagnosis.targets.SupportTarget` or ``RigTarget``)
carries: its forward model, nuisances, hook corrections, design grid and validity check.
"""
from __future__ import annotations

import numpy as np

from uq.diagnosis.calibration import mismatch
from uq.diagnosis.calibration.adequacy import ALPHA, OUTPUTS, compare, verdict, where
from uq.diagnosis.calibration.fit import calibrate
from uq.diagnosis.calibration.mismatch import ConfigurationCheck
from uq.diagnosis.calibration.rungs import NominalFit, support_nominal, support_rung
from uq.diagnosis.discrepancy.support import hook_discrepancy
from uq.diagnosis.measurements.support import OUTPUT_COLUMNS, Measurements, check_validity
from uq.diagnosis.report.explain import best_explanation, mismatch_explanation, nuisance_table
from uq.diagnosis.report.support import SupportDiagnosis
from uq.diagnosis.screening.candidates import first_selected_bic, judge_step, rejected_candidates
from uq.diagnosis.screening.gates import step_gates
from uq.diagnosis.screening.signatures import (
    identifiability,
    nuisance_jacobian,
    null_threshold,
    signature,
    smallest_detectable,
)
from uq.diagnosis.screening.steps import (
    best_of_step,
    cv_folds,
    discriminating_point,
    grouped_cv,
    misfit_scale,
    rank_step,
    refit,
)

MIN_DELTA_BIC = 2.0  # floor of the acceptance bar: at least "positive" evidence (Kass & Raftery)


def configuration_check(meas: Measurements, target, base, base_fw, base_comp, nominal_pred,
                        nominal: NominalFit) -> ConfigurationCheck:
    """Do the data look like this configuration (:mod:`uq.diagnosis.calibration.mismatch`)? A unit slip of an output, or
    data far from the nominal model and from the calibrated baseline; then how far the nuisances would move."""
    slips = mismatch.unit_slips(meas.y, nominal_pred[meas.condition], OUTPUT_COLUMNS)
    shifts = (base.theta - base_fw.mean) / base_fw.sd
    if not slips and not mismatch.is_far(nominal.chi2_per_dof, shifts, base_comp.rmse_rel):
        return mismatch.consistent(nominal.chi2_per_dof)
    moved = []
    if not slips:
        fw = target.forward(meas.conditions, [], nuisances=mismatch.reach_nuisances(base_fw.nuisances))
        moved = mismatch.moves(fw.nuisances, calibrate(meas, forward=fw, x0=base.theta).theta)
    return mismatch.check(nominal.chi2_per_dof, slips, moved, dict(zip(OUTPUTS, map(float, base_comp.rmse_rel))))


def diagnose_network(meas: Measurements, target, pool, max_effects: int, n_boot: int, seed,
                     discrepancy: bool = True) -> SupportDiagnosis:
    forward = target.forward
    by_name = {e.name: e for e in pool}
    check_validity(meas, target.check)
    folds = cv_folds(meas)
    base_fw = forward(meas.conditions, [])
    base = calibrate(meas, forward=base_fw)
    base_comp = compare(meas, base)
    base_cv = grouped_cv(meas, [], base, folds, forward, base_fw)
    nominal_pred = base_fw.predict(base_fw.mean)
    nominal = support_nominal(meas, nominal_pred)
    where_base = where(meas, base_comp.standardized)

    # screen: signatures, identifiability, null threshold, smallest detectable
    J = nuisance_jacobian(meas, base, base_fw)
    sigs = {e.name: signature(meas, base, e, forward) for e in pool}
    # an effect whose signature is not finite cannot act on this configuration (e.g. a compliance in series
    # with a bearing the machine does not have): it is left out, and said so
    not_applicable = tuple(e.name for e in pool if not np.isfinite(sigs[e.name]).all())
    pool = tuple(e for e in pool if e.name not in not_applicable)
    sigs = {e.name: sigs[e.name] for e in pool}
    by_name = {e.name: e for e in pool}
    iota = {e.name: {q.name: float(v) for q, v in zip(e.parameters, identifiability(sigs[e.name], J))} for e in pool}
    u_hat = (base.theta - base_fw.mean) / base_fw.sd
    threshold, _ = null_threshold(J, u_hat, sigs, pool, base.n_obs, n_boot=n_boot, seed=seed)
    threshold = max(threshold, MIN_DELTA_BIC)
    smallest = {e.name: {q.name: float(v) for q, v in
                         zip(e.parameters, smallest_detectable(sigs[e.name], J, threshold, base.n_obs,
                                                               len(e.parameters)))} for e in pool}
    config_check = configuration_check(meas, target, base, base_fw, base_comp, nominal_pred, nominal)
    if not config_check.consistent:  # another machine or a unit slip: no effect, no hook is named
        max_effects, discrepancy, smallest = 0, False, {}
    # where the missing physics sits: a correction at each hook, weighed against the baseline's misfit
    disc, hook_dirs = (hook_discrepancy(meas, base, (), J, u_hat, misfit_scale(base_comp.chi2_per_dof), target)
                       if discrepancy else ([], {}))
    best_disc = next((d for d in disc if d.physical and d.delta_bic > threshold), None)

    # forward selection with a backward check; a step only when it earns its place (gates.step_gates)
    selected: list = []
    current, current_cv, current_comp = base, base_cv, base_comp
    ladder = [support_rung([], base_comp, base_cv)]
    calibrations, comparisons = {"baseline": base}, {"baseline": base_comp}
    steps, tied, point, ranking = [], (), None, []
    for _ in range(max_effects):
        scale = misfit_scale(current_comp.chi2_per_dof)
        chi2_nu_ref = current.chi2 / max(current.n_obs - len(current.theta), 1)
        # rank_step calls the refit within this step, so the loop's variables are the step's own
        cands = rank_step(pool, selected, lambda e: refit(meas, [by_name[n] for n in selected] + [e], current,  # noqa: B023
                                                          current_cv, folds, threshold, forward, scale))  # noqa: B023
        if not cands:
            break
        reasons = {c.effect: step_gates(c, threshold, chi2_nu_ref, None if selected else best_disc) for c in cands}
        steps.append(judge_step(selected, cands, reasons, iota, target.limit_refits, misfit_scale=scale))
        ranking = ranking or steps[-1].candidates
        best, runner_up, ties = best_of_step(cands, reasons, first=not selected)
        if best is None:
            break
        if runner_up is not None:
            fitted_with = {**by_name, **{e.name: e for e in (*best.used, *runner_up.used)}}  # as fitted (limits)
            tied, point = ties, discriminating_point(best.cal, runner_up.cal, meas, fitted_with, forward,
                                                     target.design_grid())
        selected.append(best.effect)
        by_name[best.effect] = best.used[-1]  # with its physical limit where it needed it
        previous = ladder[-1]
        current, current_cv = best.cal, best.cv
        # backward check: drop an earlier effect that the new set no longer needs, if that raises neither
        # chi2/nu nor the cross-validated error above the previous rung
        for name in list(selected[:-1]):
            without = [by_name[n] for n in selected if n != name]
            cand = refit(meas, without, current, current_cv, folds, forward=forward)
            if -cand.delta_bic < threshold and cand.chi2_nu <= previous.chi2_per_dof * (1 + 1e-9):
                cv = grouped_cv(meas, without, cand.cal, folds, forward)
                if cv <= previous.cv_error:
                    selected.remove(name)
                    current, current_cv = cand.cal, cv
        current_comp = compare(meas, current)
        key = "+".join(selected)
        calibrations[key], comparisons[key] = current, current_comp
        ladder.append(support_rung(selected, current_comp, current_cv))

    final_comp = current_comp
    where_final = where(meas, final_comp.standardized, alpha=ALPHA / 10)
    v = verdict(selected, base_comp.consistent, final_comp.consistent, where_final, tied)
    v = "mismatch" if not config_check.consistent else v
    disc_final = []
    if discrepancy and selected and not final_comp.consistent:  # what is still missing beside the selected
        fw_final = forward(meas.conditions, [by_name[n] for n in selected])
        J_f = nuisance_jacobian(meas, current, fw_final)[:, : len(base_fw.nuisances)]
        u_f = (current.theta - fw_final.mean)[: len(base_fw.nuisances)] / base_fw.sd
        disc_final, _ = hook_discrepancy(meas, current, [by_name[n] for n in selected], J_f, u_f,
                                         misfit_scale(final_comp.chi2_per_dof), target)
    named = v != "mismatch"  # data from another configuration: a shifted nuisance names no effect
    nuisances = nuisance_table(base_fw, base, current, J, sigs if named else {}, hook_dirs if named else {})
    first_bic = first_selected_bic(ranking, selected)
    rejected = rejected_candidates(steps, threshold)
    return SupportDiagnosis(
        model=target.kind, configuration=target.configuration,
        verdict=v, selected=tuple(selected), ranking=tuple(ranking), where=where_base, ladder=tuple(ladder),
        threshold=float(threshold), identifiability=iota, steps=tuple(steps), measurements=meas,
        calibrations=calibrations,
        where_final=where_final, smallest_detectable=smallest, tied=tied, discriminating_point=point,
        comparisons=comparisons, nominal=nominal, not_applicable=not_applicable, nuisances=tuple(nuisances),
        discrepancy=tuple(disc), discrepancy_final=tuple(disc_final), rejected=tuple(rejected),
        configuration_check=config_check,
        explanation=(mismatch_explanation(config_check) if v == "mismatch" else
                     best_explanation(selected, v, first_bic, disc, nuisances, threshold)))
