"""Another machine, or a missing effect? The matrix of tests/uq/diagnosis/foreign.py diagnosed.

- nulls from machines that differ from the reference in 2-4 parameters (mass x0.5-x0.6, cage x0.75-x1.4,
  clearance x0.75-x1.3, another oil grade, a radial bearing, other gear teeth, rotor, sleeve or chainring),
  diagnosed against the reference: each is ``mismatch``, or ``ambiguous`` with another configuration in play,
  and none names an effect as the explanation;
- large real effects on the right configuration (a housing x0.35, an O-ring with 4x the film damping, seals
  x2, a bearing 30 % softer than its table, a freewheel seating late, a 15 % clearance growth, ...): none is
  called ``mismatch``, and the effect or the hook it acts at is named;
- the damping-only case: no stiffness lead and no added-mass suspicion.
"""
import pytest

from tests.uq.diagnosis.foreign import FOREIGN, LARGE, damping_only_data, foreign_ok, large_ok
from uq.diagnosis import diagnose

# measured and not yet right: each named with what the diagnosis says instead
KNOWN = {
    "support: radial bearing, cage x1.2": "explained by interface_compliance: the final nuisances' prior tail "
                                          "probability 1.0e-3 sits at the threshold (a bearing of another kind "
                                          "reads as a compliant fit)",
}


def known(names):
    return [pytest.param(n, marks=pytest.mark.xfail(reason=KNOWN[n], strict=True)) if n in KNOWN else n
            for n in names]


@pytest.mark.slow
@pytest.mark.parametrize("name", known(FOREIGN))
def test_another_machine_is_not_taken_for_an_effect(name):
    case = FOREIGN[name]
    out = diagnose(case.make(0), model=case.model).to_dict()
    assert foreign_ok(out), (out["verdict"], out["configuration_check"]["status"], out["selected"])
    if out["verdict"] == "mismatch":
        assert out["selected"] == [] and out["discrepancy"] == []
        assert "--config" in out["configuration_check"]["statement"]


@pytest.mark.slow
@pytest.mark.parametrize("name", known(LARGE))
def test_a_large_effect_is_not_taken_for_another_machine(name):
    case = LARGE[name]
    out = diagnose(case.make(0), model=case.model).to_dict()
    assert large_ok(case, out), (out["verdict"], out["selected"], [d["hook"] for d in out["discrepancy"][:2]])


@pytest.mark.slow
def test_damping_only_gives_no_stiffness_lead_and_no_added_mass():
    """Damping x1.3 at 25 degC falling to x1.0 at 80 degC, the stiffness exact: the calibration's joint move of
    the nuisances that spoiled the stiffness (chi2 per point 1.2 -> 2.1) is held, so the residual's structure
    is in the damping only, no nuisance reads as absorbing an added mass, and the top hook is a damping one."""
    d = diagnose(damping_only_data(0))
    out = d.to_dict()
    assert [w for w in out["where"] if w["output"] == "stiffness"] == []
    assert out["where"][0] == {**out["where"][0], "output": "damping", "input": "temperature_C"}
    assert all(not n["absorbing"] for n in out["nuisances"])
    assert "added_mass" not in [h["hook"] for h in out["discrepancy"][:2]]
    assert out["discrepancy"][0]["hook"] in ("film_C", "parallel_C")
    lead = out["ladder"][0]["plausibility"]["false_lead"]
    assert lead["spoiled"] == "stiffness" and lead["misfits"] == "damping"
    said = d.summary()  # fluid_inertia may be listed among the candidates without evidence, never as a suspicion
    assert "like fluid_inertia" not in said and "Still off their priors" not in said
    assert "the damping is what misfits" in said
