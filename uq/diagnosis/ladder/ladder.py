"""The ladder of the diagnosis, one for every model kind: screening, forward selection with a backward check,
the verdict and the best supported explanation (the method of :mod:`uq.diagnosis.selection`).

``Ladder(pool, max_effects, n_boot, seed, discrepancy).run(target)`` walks it over a
:class:`uq.diagnosis.ladder.protocol.Diagnosable` (a target with its measurements): what differs by model
kind sits behind that protocol, in one module per kind.
"""
from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass, replace
from functools import cached_property
from typing import Any

import numpy as np

from physics.effects.hooks import EffectError
from uq.diagnosis.calibration import judgement
from uq.diagnosis.calibration.adequacy import ALPHA
from uq.diagnosis.calibration.judgement import ReachFit, Weighed
from uq.diagnosis.calibration.mismatch import ConfigurationCheck
from uq.diagnosis.calibration.plausibility import plausibility
from uq.diagnosis.calibration.verdicts import Verdict
from uq.diagnosis.ladder.protocol import Diagnosable, Fitted
from uq.diagnosis.ladder.refit import cross_validate, refit, test_point
from uq.diagnosis.ladder.verdict import decide_verdict, judge_configuration
from uq.diagnosis.report.explain import best_explanation, mismatch_explanation, nuisance_table
from uq.diagnosis.screening.candidates import first_selected_bic, judge_step, rejected_candidates
from uq.diagnosis.screening.gates import step_gates
from uq.diagnosis.screening.signatures import identifiability, null_threshold, smallest_detectable
from uq.diagnosis.screening.steps import best_of_step, misfit_scale, rank_step

MIN_DELTA_BIC = 2.0  # floor of the acceptance bar: at least "positive" evidence (Kass & Raftery)
SAME = 1e-9  # relative slack of "does not raise chi2/nu" in the backward check (round-off of equal fits)


@dataclass(frozen=True)
class Ladder:
    """The selection's settings: the candidate ``pool``, at most ``max_effects`` effects, ``n_boot`` replicates of
    the null bootstrap (its ``seed``), and whether the hook-level ``discrepancy`` is fitted."""

    pool: tuple
    max_effects: int
    n_boot: int = 1000
    seed: Any = 0
    discrepancy: bool = True

    def run(self, target: Diagnosable) -> Any:
        """The diagnosis of ``target`` (its kind's record, a :class:`uq.diagnosis.report.diagnosis.Diagnosis`)."""
        target.check_validity()
        base_fw = target.forward(())
        first = target.calibrate((), forward=base_fw)
        # a nuisance move that spoils a good output to absorb another's misfit is a false lead: the residual, the
        # hook-level discrepancy and the nuisance table are read from the baseline with it held (``seen``); the
        # ladder climbs from the free one
        settled = target.settle_baseline(first, plausibility(base_fw.nuisances, first.theta))
        base, seen = settled.base, settled.seen
        base_cv = cross_validate(target, (), base, base_fw)
        base_rung = target.rung(base, base_cv)
        nominal = target.nominal()

        # screen: signatures, identifiability, null threshold, smallest detectable
        screen = target.screen(base, self.pool)
        J, sigs = screen.J, screen.signatures
        # an effect whose signature is not finite cannot act on this configuration (e.g. a compliance in series
        # with a bearing the machine does not have): it is left out, and said so
        not_applicable = tuple(e.name for e in self.pool if not np.isfinite(sigs[e.name]).all())
        pool = tuple(e for e in self.pool if e.name not in not_applicable)
        sigs = {e.name: sigs[e.name] for e in pool}
        iota = {e.name: {q.name: float(v) for q, v in zip(e.parameters, identifiability(sigs[e.name], J))}
                for e in pool}
        threshold, _ = null_threshold(J, screen.u_hat, sigs, pool, base.n_obs, n_boot=self.n_boot, seed=self.seed)
        threshold = max(float(threshold), MIN_DELTA_BIC)
        smallest = {e.name: {q.name: float(v) for q, v in zip(e.parameters, smallest_detectable(
            sigs[e.name], J, threshold, base.n_obs, len(e.parameters)))} for e in pool}
        evidence = Alternatives(target, base, pool)
        check = early_check(target, base, base_rung, base_fw.nuisances, nominal, evidence)
        max_effects, discrepancy = self.max_effects, self.discrepancy
        if not check.consistent:  # a slip, or another configuration: no effect, no hook is named
            max_effects, discrepancy, smallest = 0, False, {}
        # where the missing physics sits: a correction at each hook, weighed against the baseline's misfit
        seen_scale = misfit_scale(base_rung.chi2_per_dof if seen is base else target.rung(seen, base_cv).chi2_per_dof)
        disc, hook_dirs = target.discrepancy(seen, (), seen_scale) if discrepancy else ([], {})
        best_disc = next((d for d in disc if d.physical and d.delta_bic > threshold), None)

        selection = select(target, pool, max_effects, threshold, iota, best_disc, base, base_cv, base_rung)
        selected, current, ladder = selection.selected, selection.current, selection.ladder
        where_final = target.where(current, ALPHA / 10)
        v = decide_verdict(selected, ladder[0].consistent, ladder[-1].consistent, where_final, selection.tied,
                           check.consistent)
        v, check, ladder = judge_configuration(v, check, ladder, selection.fits, base_fw.nuisances,
                                               nominal.chi2_per_dof, settled, evidence)
        if v is Verdict.MISMATCH:  # another configuration or a slip: no effect and no hook is named
            selection = replace(selection, selected=[], ranking=(), steps=[], tied=(), point=None)
            selected, current, ladder, disc, discrepancy, smallest = [], base, ladder[:1], [], False, {}
            where_final = target.where(seen, ALPHA / 10)
        disc_final: list = []
        if discrepancy and selected and not ladder[-1].consistent:  # what is still missing beside the selected
            try:
                disc_final, _ = target.discrepancy(current, [selection.by_name[n] for n in selected],
                                                   misfit_scale(ladder[-1].chi2_per_dof))
            except EffectError as error:  # a hook refit drove an effect where it has no value: said, not fatal
                warnings.warn(f"the discrepancy beside {', '.join(selected)} was not computed: {error}",
                              stacklevel=2)
        named = v is not Verdict.MISMATCH  # data from another configuration: a shifted nuisance names no effect
        J_seen = J if seen is base else target.screen(seen, ()).J
        nuisances = nuisance_table(base_fw, seen, current if selected else seen, J_seen, sigs if named else {},
                                   hook_dirs if named else {})
        first_bic = first_selected_bic(selection.ranking, selected)
        return target.record(
            verdict=v, selected=tuple(selected), ranking=tuple(selection.ranking), where=target.where(seen, ALPHA),
            ladder=tuple(ladder), threshold=threshold, identifiability=iota, steps=tuple(selection.steps),
            calibrations=selection.calibrations, where_final=where_final, smallest_detectable=smallest,
            tied=selection.tied, discriminating_point=selection.point, nominal=nominal, not_applicable=not_applicable,
            nuisances=tuple(nuisances), discrepancy=tuple(disc), discrepancy_final=tuple(disc_final),
            rejected=tuple(rejected_candidates(selection.steps, threshold)), configuration_check=check,
            explanation=(mismatch_explanation(check) if not check.consistent or check.in_play else
                         best_explanation(selected, v, first_bic, disc, nuisances, threshold)))


class Alternatives:
    """The explanations beside the ladder's, each made once and only when the judgement asks for it: the reach fit
    (the baseline with its nuisances free in a wide box) and the rescue fits (each candidate effect calibrated from
    the priors, not from the calibrated baseline)."""

    def __init__(self, target: Diagnosable, base: Fitted, pool: Sequence) -> None:
        self.target, self.base, self.pool = target, base, tuple(pool)

    @cached_property
    def reach_fit(self) -> ReachFit:
        return self.target.reach_fit(self.base)

    @cached_property
    def rescue_fits(self) -> list[Weighed]:
        return self.target.rescue_fits(self.pool)

    def reach(self) -> ReachFit:
        return self.reach_fit

    def rescue(self) -> list[Weighed]:
        return self.rescue_fits


def early_check(target: Diagnosable, base: Fitted, base_rung: Any, nuisances: Sequence, nominal: Any,
                evidence: Alternatives) -> ConfigurationCheck:
    """The configuration check before the ladder climbs: a slip of units or columns, else another configuration
    where the calibrated baseline is implausible, the reach fit far better and no effect from the priors rescues it
    (:func:`uq.diagnosis.calibration.judgement.early`)."""
    check = target.slip_check(nominal)
    if not check.consistent:
        return check
    weighed = Weighed(effects=(), chi2_per_dof=base_rung.chi2_per_dof, consistent=base_rung.consistent,
                      plausibility=plausibility(nuisances, base.theta))
    return judgement.early(weighed, nominal.chi2_per_dof, evidence.reach, evidence.rescue) or check


@dataclass
class Selection:
    """What the forward selection leaves: the effects kept in order, the final calibration, the rungs, every
    calibration by its effects (a tuple; () for the baseline), the steps, the first step's ranking, the tied
    candidates and the test point that would tell them apart, and the effect objects as fitted."""

    selected: list
    current: Fitted
    ladder: list
    calibrations: dict
    steps: list
    ranking: tuple
    tied: tuple
    point: Any
    by_name: dict
    fits: list  # each rung's calibration, in the ladder's order


def select(target: Diagnosable, pool: Sequence, max_effects: int, threshold: float, iota: dict, best_disc,
           base: Fitted, base_cv: float, base_rung) -> Selection:
    """Forward selection with a backward check; a step only when it earns its place
    (:func:`uq.diagnosis.screening.gates.step_gates`)."""
    by_name = {e.name: e for e in pool}
    out = Selection(selected=[], current=base, ladder=[base_rung], calibrations={(): base}, steps=[], ranking=(),
                    tied=(), point=None, by_name=by_name, fits=[base])
    current, current_cv = base, base_cv
    for _ in range(max_effects):
        selected = out.selected
        scale = misfit_scale(out.ladder[-1].chi2_per_dof)
        chi2_nu_ref = current.chi2_per_dof
        def with_(e, chosen=tuple(selected), cal=current, cv=current_cv, scale=scale):  # this step's set and fit
            return refit(target, [by_name[n] for n in chosen] + [e], cal, cv, threshold, scale)

        cands = rank_step(pool, selected, with_)
        if not cands:
            break
        reasons = {c.effect: step_gates(c, threshold, chi2_nu_ref, None if selected else best_disc) for c in cands}
        out.steps.append(judge_step(selected, cands, reasons, iota, target.limit_refits,
                                    misfit_scale=scale if target.reports_misfit_scale else None))
        out.ranking = out.ranking or out.steps[-1].candidates
        best, runner_up, ties = best_of_step(cands, reasons, first=not selected)
        if best is None:
            break
        if runner_up is not None:
            fitted_with = {**by_name, **{e.name: e for e in (*best.used, *runner_up.used)}}  # as fitted (limits)
            out.tied, out.point = ties, test_point(target, best.cal, runner_up.cal, fitted_with)
        selected.append(best.effect)
        by_name[best.effect] = best.used[-1]  # with its physical limit where it needed it
        current, current_cv = backward(target, selected, by_name, best.cal, best.cv, out.ladder[-1], threshold)
        out.calibrations[tuple(selected)] = current
        out.ladder.append(target.rung(current, current_cv))
        out.fits.append(current)
    out.current = current
    return out


def backward(target: Diagnosable, selected: list, by_name: dict, current: Fitted, current_cv: float, previous,
             threshold: float) -> tuple[Fitted, float]:
    """Drop an earlier effect that the new set no longer needs, if that raises neither chi2/nu nor the
    cross-validated error above the ``previous`` rung (``selected`` is changed in place)."""
    for name in list(selected[:-1]):
        without = [by_name[n] for n in selected if n != name]
        cand = refit(target, without, current, current_cv)
        if -cand.delta_bic < threshold and cand.chi2_nu <= previous.chi2_per_dof * (1 + SAME):
            cv = cross_validate(target, without, cand.cal, target.forward(without))
            if cv <= previous.cv_error:
                selected.remove(name)
                current, current_cv = cand.cal, cv
    return current, current_cv
