"""The support's (and the rig's) diagnosis: screening, the hook-level discrepancy, the ladder and the verdict.

The method of :mod:`uq.diagnosis.selection`; here for K and C identified on the support or the rig,
whichever configuration the target (:class:`uq.diagnosis.targets.SupportTarget` or ``RigTarget``)
carries: its forward model, nuisances, hook corrections, design grid and validity check.
"""
from __future__ import annotations

import warnings
from dataclasses import replace
from functools import cache

import numpy as np

from physics.effects.hooks import EffectError
from uq.diagnosis.calibration import judgement, leads, mismatch
from uq.diagnosis.calibration import slips as unit_slips
from uq.diagnosis.calibration.adequacy import ALPHA, OUTPUTS, compare, verdict, where
from uq.diagnosis.calibration.fit import calibrate
from uq.diagnosis.calibration.mismatch import ConfigurationCheck
from uq.diagnosis.calibration.plausibility import per_output_chi2, plausibility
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


def slip_check(meas: Measurements, target, nominal_pred, nominal: NominalFit) -> ConfigurationCheck:
    """A unit slip of an output (:mod:`uq.diagnosis.calibration.mismatch`) or a slip of units and columns
    (:mod:`uq.diagnosis.calibration.slips`), checked before any effect is screened."""
    slips = mismatch.unit_slips(meas.y, nominal_pred[meas.condition], OUTPUT_COLUMNS)
    slips = slips or [s for s in (unit_slips.find(meas.frame, target, nominal.chi2_per_dof),) if s]
    return mismatch.check(nominal.chi2_per_dof, slips, [], {}) if slips else mismatch.consistent(nominal.chi2_per_dof)


def reach_fit(meas: Measurements, target, base, base_fw) -> judgement.ReachFit:
    """The baseline with its nuisances free in a wide box (:func:`uq.diagnosis.calibration.mismatch.reach_nuisances`).
    """
    fw = target.forward(meas.conditions, [], nuisances=mismatch.reach_nuisances(base_fw.nuisances))
    cal = calibrate(meas, forward=fw, x0=base.theta)
    return judgement.ReachFit(chi2_per_dof=float(compare(meas, cal).chi2_per_dof),
                              moves=tuple(mismatch.moves(fw.nuisances, cal.theta)))


def output_chi2(meas: Measurements, nominal_pred, base_comp) -> dict:
    """The chi2 per point of each output, of the nominal model and of the calibrated baseline."""
    z_nominal = (meas.y - nominal_pred[meas.condition]) / meas.sigma
    return {"nominal": per_output_chi2(z_nominal, OUTPUTS), "calibrated": per_output_chi2(base_comp.standardized,
                                                                                          OUTPUTS)}


def held_baseline(meas: Measurements, forward, base_fw, lead: leads.FalseLead, nominal_chi2: dict):
    """The baseline calibrated with the lead's nuisances held at their priors; where the spoiled output is still
    spoiled (the others took over the move), with every nuisance held: the nominal model. Returns the
    calibration, its comparison and the names held."""
    for names in (lead.nuisances, tuple(q.name for q in base_fw.nuisances)):
        base = calibrate(meas, forward=forward(meas.conditions, [], leads.held(base_fw.nuisances, names)))
        comp = compare(meas, base)
        spoiled = per_output_chi2(comp.standardized, OUTPUTS)[lead.spoiled]
        if spoiled < leads.SPOIL * max(nominal_chi2[lead.spoiled], 1.0):
            break
    return base, comp, names


def rescue_fits(meas: Measurements, forward, pool, nuisances) -> list[judgement.Weighed]:
    """Each candidate effect calibrated from the priors (not from the calibrated baseline), as weighed."""
    out = []
    for e in pool:
        cal = calibrate(meas, [e], forward=forward(meas.conditions, [e]))
        comp = compare(meas, cal)
        out.append(judgement.Weighed(effects=(e.name,), chi2_per_dof=float(comp.chi2_per_dof),
                                     consistent=comp.consistent, plausibility=plausibility(nuisances, cal.theta)))
    return out


def weighed(ladder, calibrations, keys, nuisances) -> list[judgement.Weighed]:
    """The ladder's rungs as the judgement weighs them (``keys``: each rung's calibration key)."""
    return [judgement.Weighed(effects=r.effects, chi2_per_dof=r.chi2_per_dof, consistent=r.consistent,
                              plausibility=plausibility(nuisances, calibrations[k].theta))
            for r, k in zip(ladder, keys)]


def diagnose_network(meas: Measurements, target, pool, max_effects: int, n_boot: int, seed,
                     discrepancy: bool = True) -> SupportDiagnosis:
    forward = target.forward
    by_name = {e.name: e for e in pool}
    check_validity(meas, target.check)
    folds = cv_folds(meas)
    base_fw = forward(meas.conditions, [])
    base = calibrate(meas, forward=base_fw)
    base_comp = compare(meas, base)
    nominal_pred = base_fw.predict(base_fw.mean)
    nominal = support_nominal(meas, nominal_pred)
    chi2_out = output_chi2(meas, nominal_pred, base_comp)
    lead = leads.find(chi2_out["nominal"], chi2_out["calibrated"], plausibility(base_fw.nuisances, base.theta))
    seen, seen_comp = base, base_comp  # the baseline the residual and the hook-level discrepancy are read from
    if lead is not None:  # with those nuisances held at their priors (uq.diagnosis.calibration.leads)
        seen, seen_comp, held = held_baseline(meas, forward, base_fw, lead, chi2_out["nominal"])
        lead = replace(lead, held=held)
    base_cv = grouped_cv(meas, [], base, folds, forward, base_fw)
    where_base = where(meas, seen_comp.standardized)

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
    config_check = slip_check(meas, target, nominal_pred, nominal)
    reach = cache(lambda: reach_fit(meas, target, base, base_fw))
    rescue = cache(lambda: rescue_fits(meas, forward, pool, base_fw.nuisances))
    if config_check.consistent:  # another configuration, decided before the ladder (uq.diagnosis.calibration.judgement)
        base_weighed = judgement.Weighed(effects=(), chi2_per_dof=float(base_comp.chi2_per_dof),
                                         consistent=base_comp.consistent,
                                         plausibility=plausibility(base_fw.nuisances, base.theta))
        config_check = judgement.early(base_weighed, nominal.chi2_per_dof, reach, rescue) or config_check
    if not config_check.consistent:  # a unit slip or another configuration: no effect, no hook is named
        max_effects, discrepancy, smallest = 0, False, {}
    # where the missing physics sits: a correction at each hook, weighed against the baseline's misfit
    J_seen, u_seen = ((J, u_hat) if seen is base else
                      (nuisance_jacobian(meas, seen, base_fw), (seen.theta - base_fw.mean) / base_fw.sd))
    disc, hook_dirs = (hook_discrepancy(meas, seen, (), J_seen, u_seen, misfit_scale(seen_comp.chi2_per_dof), target)
                       if discrepancy else ([], {}))
    best_disc = next((d for d in disc if d.physical and d.delta_bic > threshold), None)

    # forward selection with a backward check; a step only when it earns its place (gates.step_gates)
    selected: list = []
    current, current_cv, current_comp = base, base_cv, base_comp
    ladder = [support_rung([], base_comp, base_cv)]
    calibrations, comparisons = {"baseline": base}, {"baseline": base_comp}
    keys = ["baseline"]
    steps, tied, point, ranking = [], (), None, []
    for _ in range(max_effects):
        scale = misfit_scale(current_comp.chi2_per_dof)
        chi2_nu_ref = current.chi2 / max(current.n_obs - len(current.theta), 1)
        cands = rank_step(pool, selected, lambda e: refit(meas, [by_name[n] for n in selected] + [e], current,
                                                          current_cv, folds, threshold, forward, scale))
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
        keys.append(key)

    final_comp = current_comp
    where_final = where(meas, final_comp.standardized, alpha=ALPHA / 10)
    v = verdict(selected, base_comp.consistent, final_comp.consistent, where_final, tied)
    # -- is this the configuration at all? (uq.diagnosis.calibration.judgement) --------------------------------
    ladder = [replace(r, plausibility=plausibility(base_fw.nuisances, calibrations[k].theta).to_dict())
              for r, k in zip(ladder, keys)]
    if config_check.consistent:
        v, config_check = judgement.judge(v, weighed(ladder, calibrations, keys, base_fw.nuisances),
                                          nominal.chi2_per_dof, reach, rescue)
    else:
        v = "mismatch"
    ladder[0] = replace(ladder[0], plausibility={**ladder[0].plausibility, "chi2_per_output": chi2_out,
                                                 "false_lead": None if lead is None else lead.to_dict()})
    if lead is not None:
        if config_check.statement is None:
            config_check = replace(config_check, statement=lead.statement + ".")
    if v == "mismatch":  # another configuration or a unit slip: no effect and no hook is named
        selected, ranking, steps, disc, ladder, discrepancy = [], [], [], [], ladder[:1], False
        tied, point, smallest, current, final_comp = (), None, {}, base, base_comp
        where_final = where(meas, base_comp.standardized, alpha=ALPHA / 10)
    # ----------------------------------------------------------------------------------------------------------
    disc_final = []
    if discrepancy and selected and not final_comp.consistent:  # what is still missing beside the selected
        fw_final = forward(meas.conditions, [by_name[n] for n in selected])
        J_f = nuisance_jacobian(meas, current, fw_final)[:, : len(base_fw.nuisances)]
        u_f = (current.theta - fw_final.mean)[: len(base_fw.nuisances)] / base_fw.sd
        try:
            disc_final, _ = hook_discrepancy(meas, current, [by_name[n] for n in selected], J_f, u_f,
                                             misfit_scale(final_comp.chi2_per_dof), target)
        except EffectError as error:  # a hook refit drove an effect where it has no value: said, not fatal
            warnings.warn(f"{meas.source}: the discrepancy beside {', '.join(selected)} was not computed: {error}",
                          stacklevel=2)
    named = v != "mismatch"  # data from another configuration: a shifted nuisance names no effect
    nuisances = nuisance_table(base_fw, seen, current, J_seen, sigs if named else {}, hook_dirs if named else {})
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
        explanation=(mismatch_explanation(config_check) if not config_check.consistent or config_check.in_play else
                     best_explanation(selected, v, first_bic, disc, nuisances, threshold)))
