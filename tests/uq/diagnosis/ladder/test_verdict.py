"""The verdict, decided in one place for every model kind, and the kinds that satisfy the ladder's protocol."""
import pytest

from uq.diagnosis.calibration.adequacy import WhereEntry
from uq.diagnosis.calibration.verdicts import Verdict
from uq.diagnosis.ladder.drivetrain import DrivetrainCase
from uq.diagnosis.ladder.protocol import Diagnosable
from uq.diagnosis.ladder.support import SupportCase
from uq.diagnosis.ladder.verdict import decide_verdict

TREND = WhereEntry(output="damping", input="temperature_C", strength=0.4, p_value=1e-4)


@pytest.mark.parametrize(("selected", "base_ok", "final_ok", "where_after", "tied", "config_ok", "expected"), [
    ((), True, True, [], (), True, Verdict.ADEQUATE),
    ((), False, False, [], (), True, Verdict.UNEXPLAINED),
    (("end_seals",), False, True, [], (), True, Verdict.EXPLAINED),
    (("end_seals",), False, True, [TREND], (), True, Verdict.INCOMPLETE),  # structure remains
    (("end_seals",), False, False, [], (), True, Verdict.INCOMPLETE),  # still above the noise
    (("oring_support",), False, True, [], ("oring_support", "cage_softening"), True, Verdict.AMBIGUOUS),
    ((), True, True, [], (), False, Verdict.MISMATCH),  # another configuration: said before anything else
    ((), False, False, [], (), False, Verdict.MISMATCH),
])
def test_each_verdict_and_its_rule(selected, base_ok, final_ok, where_after, tied, config_ok, expected):
    assert decide_verdict(selected, base_ok, final_ok, where_after, tied, config_ok) is expected


def test_the_verdicts_are_the_contracts_words():
    # the JSON contract of docs/measurements.md: six verdicts, each a str equal to its name
    assert [str(v) for v in Verdict] == ["adequate", "explained", "incomplete", "unexplained", "ambiguous",
                                         "mismatch"]
    assert Verdict("mismatch") is Verdict.MISMATCH and Verdict.EXPLAINED != "incomplete"


def test_both_kinds_offer_everything_the_ladder_asks():
    asked = {name for name in dir(Diagnosable) if not name.startswith("_")}
    asked |= set(Diagnosable.__annotations__)
    for kind in (SupportCase, DrivetrainCase):
        fields = set(getattr(kind, "__dataclass_fields__", {}))
        missing = {n for n in asked if not hasattr(kind, n) and n not in fields}
        assert not missing, (kind.__name__, missing)
    assert SupportCase.limit_refits and not DrivetrainCase.limit_refits  # the drivetrain refits within plausible
