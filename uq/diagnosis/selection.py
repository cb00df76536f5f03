"""Which physical effect is missing: the ladder of the diagnosis, and :func:`diagnose`, its entry point.

``diagnose(measurements, model=...)`` (a model object, the user's machine, or the name of a reference
configuration; :mod:`uq.diagnosis.targets`) walks the ladder:

0. compare the calibrated baseline with the data (:mod:`uq.diagnosis.calibration.adequacy`: residuals,
   relative RMSE of K and C, chi2/nu, lack of fit against the pure error of the repeats) and
   ``where`` the residual depends on an input;
1. screen the candidates (:mod:`uq.diagnosis.screening.signatures`): signatures s_j = df/dphi_j at the
   neutral value, the nuisance directions projected out, identifiability iota_j = |s~_j|^2 / |s_j|^2;
2. refit every candidate with the nuisances (:func:`uq.diagnosis.calibration.fit.calibrate`); grouped
   cross-validation (leave one temperature or one force level out) and delta BIC; a candidate
   is accepted when its delta BIC beats the 95 % quantile of the best delta BIC over all the
   candidates on null data (a parametric bootstrap from the calibrated baseline, linearised
   about it so that a thousand replicates cost about a second, see
   :func:`uq.diagnosis.screening.signatures.null_threshold`), (and at least 2, "positive evidence"), its
   cross-validated error falls (computed for the candidates that clear the bar only;
   ``delta_cv`` is null for the others), chi2/nu falls materially and no hook-level correction
   explains the data far better (:func:`uq.diagnosis.screening.gates.step_gates`); while chi2/nu >> 1 the
   delta BIC is weighed against the remaining misfit (a model-discrepancy variance,
   :func:`uq.diagnosis.screening.steps.misfit_scale`); a parameter on its plausible bound is refitted within
   its physical limit (:mod:`uq.diagnosis.calibration.limits`);
   beside: the hook-level discrepancy (:mod:`uq.diagnosis.discrepancy.support`), where the missing
   physics sits when the catalogue does not explain it;
3. forward selection with a backward check (effects composed inside the physics) that never
   raises chi2/nu or the cross-validated error;
4. a verdict (:class:`uq.diagnosis.calibration.verdicts.Verdict`, decided by
   :func:`uq.diagnosis.ladder.verdict.decide_verdict`): adequate, explained, incomplete, unexplained or
   ambiguous (with the test point that tells the tied candidates apart); the smallest detectable size of
   each effect.

Before step 1, :mod:`uq.diagnosis.calibration.mismatch` asks whether the data look like this configuration at
all: data from another machine or with a unit slip get the verdict ``mismatch``, said first, with how
far the nuisances would have to move, and no effect is named.

One ladder serves every model kind (:class:`uq.diagnosis.ladder.ladder.Ladder`, over the
:class:`uq.diagnosis.ladder.protocol.Diagnosable` protocol): the drivetrain's diagnosis (modal frequencies
against torque, :mod:`uq.diagnosis.ladder.drivetrain`) is the same selection, backward check included, with
grouped cross-validation by blocks of torques and the hook-level discrepancy of its spring groups and bodies.
"""
from __future__ import annotations

from dataclasses import replace

from physics.effects import find_effect
from physics.numerics.checks import InputError
from physics.support.network import ConvergenceError
from uq.diagnosis.arguments import check_arguments
from uq.diagnosis.calibration import slips
from uq.diagnosis.report.diagnosis import Diagnosis
from uq.diagnosis.targets import as_target


def diagnose(measurements, model="support", candidates=None, max_effects: int | None = None,
             n_boot: int = 1000, seed=0, discrepancy: bool = True) -> Diagnosis:
    """Diagnose which effect the baseline misses (module docstring).

    Parameters
    ----------
    measurements : DataFrame, Measurements / ModalMeasurements or path to a CSV
    model : SupportModel, Rig, DrivetrainModel, or "support", "rig", "drivetrain"
        The baseline, the user's machine: a support model (the force-controlled network, force_N is the
        support's force), a rig (its first-harmonic model: force_N is the shaker force on a rig whose
        shaft mass amplifies the orbit; :mod:`uq.diagnosis.calibration.forward_rig`), both with the same effects,
        or a drivetrain (modal frequencies against torque, docs/measurements.md). The names stand
        for the reference configurations. The nuisance priors centre on the model's own values
        (:mod:`uq.diagnosis.targets`).
    candidates : sequence of effects, optional
        The effects to try; default ``physics.effects.catalogue(kind)``. Add your own by
        composition, ``catalogue("support") + (MyEffect(),)``; a string is a catalogue name.
    max_effects : int, optional
        At most this many effects are added (default 3; 2 for the drivetrain).
    n_boot : int
        Replicates of the (linearised) null bootstrap.
    seed : int, Generator or None
        Seed of the bootstrap.
    discrepancy : bool
        Fit the hook-level discrepancy (:mod:`uq.diagnosis.discrepancy.support`); False skips it (then no
        effect is ruled out by a better correction, and the JSON's ``discrepancy`` is empty).

    Returns
    -------
    Diagnosis
        A :class:`uq.diagnosis.report.support.SupportDiagnosis` or
        :class:`uq.diagnosis.report.drivetrain.DrivetrainDiagnosis`;
        ``to_dict()`` follows the JSON contract of docs/measurements.md.
    """
    check_arguments(measurements, candidates, max_effects, n_boot, seed, discrepancy)
    target = as_target(model)
    pool = resolve_candidates(candidates, target)
    max_effects = target.max_effects if max_effects is None else max_effects
    try:
        meas = target.read(measurements)
        target.check_measurements(meas)
    except (InputError, ConvergenceError) as error:  # refused as given: a slip of units or columns may explain it
        slip = slips.refusal(measurements, target, error)
        if slip is None:
            raise
        raise slip from error
    d = target.run(meas, pool, max_effects, n_boot, seed, discrepancy)
    # the candidates' parameters (unit, bounds) by effect: the report gives each value with its unit
    return replace(d, effect_parameters={e.name: tuple(e.parameters) for e in pool},
                   nuisance_parameters=tuple(target.nuisances))


def resolve_candidates(candidates, model) -> tuple:
    """The candidate effects: the catalogue of ``model`` (a target, a model or its name) by default; names
    looked up there; names unique."""
    target = as_target(model)
    builtin = target.catalogue()
    if candidates is None:
        return builtin
    pool = tuple(find_effect(c, builtin) if isinstance(c, str) else c for c in candidates)
    for effect in pool:
        target.check_effect(effect)
    names = [e.name for e in pool]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise InputError(f"candidate effects must have distinct names; given twice: {twice}")
    return pool
