"""The drivetrain's diagnosis: :class:`DrivetrainDiagnosis` of modal frequencies against torque, its JSON and
its summary."""
from __future__ import annotations

from dataclasses import dataclass, field

from uq.diagnosis.report.diagnosis import Diagnosis, smallest_lines
from uq.diagnosis.report.words import change_words, one_blank, output_words, p_words
from uq.diagnosis.screening.steps import TIE_BIC, TestPoint


@dataclass(frozen=True, kw_only=True)
class DrivetrainDiagnosis(Diagnosis):
    """The drivetrain's diagnosis of modal frequencies against torque: also smallest sizes, ties, the torque
    that tells tied candidates apart."""

    model: str = "drivetrain"
    smallest_detectable: dict = field(default_factory=dict)
    tied: tuple = ()
    discriminating_point: TestPoint | None = None

    def to_dict(self) -> dict:
        base, final = self.calibrations[()], self.calibrations[self.final_key]
        common = self.common_keys()
        return {"verdict": common["verdict"], "selected": common["selected"], "ranking": common["ranking"],
                "where": [w.to_dict() for w in self.where], "ladder": common["ladder"],
                "null_threshold_delta_bic": self.threshold, "identifiability": self.identifiability,
                "where_after": [w.to_dict() for w in self.where_final], "steps": common["steps"],
                "smallest_detectable": self.smallest_detectable, "tied": list(self.tied),
                "discriminating_point": self.discriminating_point.to_dict() if self.discriminating_point else None,
                "noise": {"source": self.noise_source}, "source": self.measurements.source,
                "rows": self.measurements.n, "model": "drivetrain",
                "parameters": {"baseline": base.params() | dict(zip(base.names, map(float, base.theta))),
                               "final": dict(zip(final.names, map(float, final.theta)))}, **self.open_keys()}

    def summary(self) -> str:
        """The diagnosis in plain words."""
        first, last = self.ladder[0], self.ladder[-1]
        lines = [f"# Drivetrain diagnosis of {self.measurements.source}", "",
                 f"**{self.headline().text}.** (Verdict: {self.verdict}; {self.measurements.n} rows.)", ""]
        lines += self.check_lines()
        if self.where:
            lines += ["Where the baseline misfits (modes counted from 1: the CSV's label 0 is mode 1):", ""]
            lines += [f"- {output_words(w.output)} ({p_words(w.p_value)}): "
                      + ("a constant offset" if w.offset else f"depends on {w.input}")
                      for w in self.where]
            lines.append("")
        if self.selected:
            in_play = self.configuration_check is not None and self.configuration_check.in_play
            lines.append(f"{'In play, beside another configuration' if in_play else 'Selected'}: "
                         f"**{', '.join(self.selected)}**.")
        if self.tied:
            p = self.discriminating_point
            test = ("" if p is None else  # no grid torque where they differ finitely: no test to propose
                    f"; a test at {p.conditions['torque_Nm']:.3g} N m would separate them by "
                    f"{p.separation_sigma:.1f} sigma ({output_words(p.output)})")
            lines.append(f"{', '.join(self.tied)} explain the data equally well (delta BIC within {TIE_BIC:g})"
                         f"{test}.")
        rmse = change_words(first.rmse_rel["frequency"], last.rmse_rel["frequency"])
        lines.append(f"The relative RMSE of the frequencies {rmse}"
                     f", chi2/nu {change_words(first.chi2_per_dof, last.chi2_per_dof, pct=False)}"
                     + (", consistent with the noise." if last.consistent else "."))
        lines += self.open_lines() + smallest_lines(self.smallest_detectable, self.effect_parameters)
        return one_blank("\n".join(lines)) + "\n"
