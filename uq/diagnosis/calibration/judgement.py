"""Another machine, or a missing effect? One judgement on the evidence, before any effect is named.

Every explanation the ladder weighs (the nominal model, the calibrated baseline, each rung with its
effects) is scored by its fit (chi2/nu) and by the plausibility of its calibrated nuisances under their
priors (:mod:`uq.diagnosis.calibration.plausibility`). "Another configuration" is scored by a *reach
fit*: the baseline with its nuisances free in a box :data:`uq.diagnosis.calibration.mismatch.REACH`
times the prior's. The rule (:func:`judge`):

- the final explanation is plausible and fits within the noise: the ladder's verdict stands (an effect,
  however large, that fits with plausible nuisances is an effect);
- effects with plausible nuisances that leave the data far from the model (chi2/nu :data:`LEFT_CHI2` or
  more, the nominal model's :data:`FAR_NOMINAL` or more) explain only part of a large misfit: another
  configuration stays in play beside them (``ambiguous``);
- otherwise the reach fit is made. It *fits far better* when its chi2/nu is :data:`FAR_RATIO` times
  smaller than that of every explanation with plausible nuisances (the nominal model among them);
- ``mismatch`` when the reach fit fits far better and the final explanation is implausible, unless its
  effects fit :data:`CLOSE_RATIO` times better than the reach fit (then both stay in play), or unless a
  candidate effect calibrated from the priors (the *rescue* fits: the ladder climbs from the calibrated
  baseline, whose nuisances may already have absorbed the effect) fits with plausible nuisances within
  :data:`CLOSE_RATIO` of the reach fit: then that effect and another configuration stay in play;
- ``ambiguous`` (effects and "another configuration" in play) when the reach fit fits far better but a
  plausible explanation with effects also stands, or when effects fit only with implausible nuisances:
  no effect is named while the final model's nuisances are implausible.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from uq.diagnosis.calibration.mismatch import ConfigurationCheck, NuisanceMove
from uq.diagnosis.calibration.plausibility import Plausibility
from uq.diagnosis.calibration.verdicts import Verdict

FAR_RATIO = 10.0  # the reach fit "fits far better": chi2/nu this many times smaller
CLOSE_RATIO = 3.0  # effects with implausible nuisances stay in play when they fit this many times better than reach
LEFT_CHI2 = 10.0  # effects that leave chi2/nu this high explain only part of the misfit ...
FAR_NOMINAL = 100.0  # ... of a nominal model this far off (chi2/nu)
ANOTHER = "another configuration"
QUESTION = "Did you forget --config, or are its [tolerances] too tight?"


@dataclass(frozen=True, kw_only=True)
class Weighed:
    """One explanation as the judgement sees it: its effects, chi2/nu, whether it fits within the noise and
    the plausibility of its nuisances."""

    effects: tuple[str, ...]
    chi2_per_dof: float
    consistent: bool
    plausibility: Plausibility


@dataclass(frozen=True, kw_only=True)
class ReachFit:
    """The baseline with its nuisances free in a wide box: chi2/nu, how far each nuisance moved."""

    chi2_per_dof: float
    moves: tuple[NuisanceMove, ...]


def _moves_words(moves) -> str:
    far = [m for m in moves if abs(m.shift_sigma) > 2.0] or list(moves)[:2]
    return "; ".join(f"{m.name} from {m.nominal:.4g} to {m.value:.4g}{' ' + m.unit if m.unit != '-' else ''} "
                     f"({m.shift_sigma:+.1f} sigma{', on the edge of the search box' if m.on_bound else ''})"
                     for m in far)


def _check(status, nominal_chi2, text, final, reach=None, in_play=()) -> ConfigurationCheck:
    return ConfigurationCheck(status=status, nominal_chi2_per_dof=float(nominal_chi2), statement=text,
                              moves=tuple(reach.moves) if reach else (), plausibility=final.plausibility.to_dict(),
                              reach_chi2_per_dof=None if reach is None else float(reach.chi2_per_dof),
                              in_play=tuple(in_play))


def _in_play(nominal_chi2: float, text: str, explanation: Weighed, fit: ReachFit) -> tuple[Verdict, ConfigurationCheck]:
    """``ambiguous``: ``explanation``'s effects and another configuration both stay in play, said by ``text``."""
    return Verdict.AMBIGUOUS, _check(f"{ANOTHER} in play", nominal_chi2, text, explanation, fit,
                                     (*explanation.effects, ANOTHER))


def best_plausible(explanations, nominal_chi2: float) -> float:
    """The lowest chi2/nu of the explanations whose nuisances are plausible (the nominal model always is)."""
    return min([float(nominal_chi2)] + [e.chi2_per_dof for e in explanations if e.plausibility.plausible])


def rescued(fit: ReachFit, rescue: Callable[[], list[Weighed]]) -> Weighed | None:
    """The best candidate effect calibrated from the priors that fits with plausible nuisances within
    :data:`CLOSE_RATIO` of the reach fit, or None."""
    fits = [w for w in rescue() if w.plausibility.plausible and w.chi2_per_dof <= CLOSE_RATIO * fit.chi2_per_dof]
    return min(fits, key=lambda w: w.chi2_per_dof) if fits else None


def early(base: Weighed, nominal_chi2: float, reach: Callable[[], ReachFit],
          rescue: Callable[[], list[Weighed]]) -> ConfigurationCheck | None:
    """The mismatch decided before the ladder climbs, or None: the calibrated baseline is implausible, the
    reach fit fits far better than the nominal model, and no candidate effect calibrated from the priors
    fits with plausible nuisances within :data:`CLOSE_RATIO` of the reach fit (the ladder would climb from
    nuisances no tolerance allows)."""
    if base.plausibility.plausible:
        return None
    fit = reach()
    if fit.chi2_per_dof * FAR_RATIO > nominal_chi2 or rescued(fit, rescue) is not None:
        return None
    verdict, check = judge(Verdict.UNEXPLAINED, [base], nominal_chi2, lambda: fit)
    return check if verdict is Verdict.MISMATCH else None


def judge(verdict: Verdict, explanations: list[Weighed], nominal_chi2: float, reach: Callable[[], ReachFit],
          rescue: Callable[[], list[Weighed]] = list) -> tuple[Verdict, ConfigurationCheck]:
    """The verdict and the configuration check from the evidence (module docstring).

    ``verdict``: the ladder's; ``explanations``: the baseline first, then each rung, the final last;
    ``nominal_chi2``: chi2/nu of the nominal model; ``reach``: makes the reach fit, ``rescue`` the candidate
    effects calibrated from the priors (each called only when needed).
    """
    final, base = explanations[-1], explanations[0]
    partial = bool(final.effects) and final.chi2_per_dof >= LEFT_CHI2 and nominal_chi2 >= FAR_NOMINAL
    if final.plausibility.plausible and (final.consistent or base.plausibility.plausible) and not partial:
        return verdict, _check("consistent", nominal_chi2, None, final)
    fit = reach()
    if final.plausibility.plausible and partial:
        text = (f"Two explanations stay in play: the effect(s) {', '.join(final.effects)} explain only part of the "
                f"misfit (chi2/nu {nominal_chi2:.3g} nominal, {final.chi2_per_dof:.3g} with them), or another "
                f"configuration (with {_moves_words(fit.moves)}, chi2/nu {fit.chi2_per_dof:.3g}). {QUESTION}")
        return _in_play(nominal_chi2, text, final, fit)
    plausible_best = best_plausible(explanations, nominal_chi2)
    far_better = fit.chi2_per_dof * FAR_RATIO <= plausible_best
    effects = ", ".join(final.effects)
    moved = _moves_words(fit.moves)
    if final.plausibility.plausible:  # effects fit with plausible nuisances; another configuration may too
        if not far_better:
            return verdict, _check("consistent", nominal_chi2, None, final, fit)
        text = (f"Two explanations stay in play: the effect(s) {effects} with plausible nuisances (chi2/nu "
                f"{final.chi2_per_dof:.3g}), or another configuration: with {moved}, the baseline fits far better "
                f"(chi2/nu {fit.chi2_per_dof:.3g}). {QUESTION}")
        return _in_play(nominal_chi2, text, final, fit)
    implausible = f"its nuisances are implausible under their priors ({final.plausibility.words()})"
    if far_better and (not final.effects or fit.chi2_per_dof <= CLOSE_RATIO * final.chi2_per_dof):
        saved = rescued(fit, rescue)
        if saved is not None:
            text = (f"Two explanations stay in play: the effect(s) {', '.join(saved.effects)}, fitted from the priors, "
                    f"fit with plausible nuisances (chi2/nu {saved.chi2_per_dof:.3g}), or another configuration: with "
                    f"{moved}, the baseline fits (chi2/nu {fit.chi2_per_dof:.3g}). {QUESTION}")
            return _in_play(nominal_chi2, text, saved, fit)
        text = (f"The data may not come from this configuration: no explanation with plausible nuisances fits "
                f"(the best, chi2/nu {plausible_best:.3g}; the final model's {implausible}), while with "
                f"{moved} the baseline fits far better (chi2/nu {fit.chi2_per_dof:.3g}). {QUESTION} "
                "Diagnose against the machine the data come from; no effect is named.")
        return Verdict.MISMATCH, _check(ANOTHER, nominal_chi2, text, final, fit)
    if final.effects:
        text = (f"The effect(s) {effects} fit (chi2/nu {final.chi2_per_dof:.3g}) only where {implausible}, so "
                f"they are not named: another configuration stays in play (with {moved}, chi2/nu "
                f"{fit.chi2_per_dof:.3g}). {QUESTION}")
        return _in_play(nominal_chi2, text, final, fit)
    text = (f"The calibrated baseline fits only where {implausible}; a wider search does not fit far better "
            f"(chi2/nu {fit.chi2_per_dof:.3g}), so the misfit is read as missing physics, not as another machine.")
    return verdict, _check("implausible nuisances", nominal_chi2, text, final, fit)
