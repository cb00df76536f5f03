"""A hook-level correction as the JSON contract has it: ``discrepancy`` and ``discrepancy_details``."""
import numpy as np
import pytest

from tests.uq.diagnosis.records import check_record
from uq.diagnosis.discrepancy.rows import DiscrepancyRow, Shape
from uq.diagnosis.discrepancy.shapes import correction_shape, quantity
from uq.diagnosis.discrepancy.support import HOOK_CORRECTIONS, physical, rank

CONTRACT = ["hook", "explains", "delta_bic", "input", "shape", "statement"]


def row(**kw) -> DiscrepancyRow:
    shape = Shape(x=(20.0, 60.0), y=(1.5, 1.5), y_std=(0.1, 0.1), unit="-")
    return DiscrepancyRow(**{"hook": "film_C", "input": "temperature_C", "shape": shape, "statement": "...",
                             "explains": 0.9, "delta_bic": 80.0, "degree": 0, "chi2_per_dof": 1.0,
                             "physical": True, **kw})


def test_the_row_is_the_contract_entry_and_its_details():
    r = row(physics_hook="film", chi2_drop=500.0)
    out = check_record(r, CONTRACT)
    assert out["shape"] == {"x": [20.0, 60.0], "y": [1.5, 1.5], "y_std": [0.1, 0.1]}  # the unit goes to the details
    assert r.details() == {"hook": "film_C", "degree": 0, "chi2_per_dof": 1.0, "physical": True, "unit": "-"}
    check_record(r.shape, ["x", "y", "y_std"])


def test_the_shape_of_a_correction_and_its_sign_check():
    shape, words = correction_shape("temperature_C", np.array([20.0, 40.0, 60.0]), np.array([1e-3]),
                                    np.array([[1e-8]]), True, 1e3, "a damping in parallel with the film", "N s/m")
    assert isinstance(shape, Shape) and shape.unit == "N s/m" and len(shape.x) == len(shape.y) == len(shape.y_std)
    assert np.allclose(shape.y, 1.0) and "a damping in parallel with the film of about 1 N s/m" in words
    parallel_c = next(h for h in HOOK_CORRECTIONS if h.name == "parallel_C")
    assert physical(shape, parallel_c)
    negative = Shape(x=shape.x, y=tuple(-v for v in shape.y), y_std=shape.y_std, unit=shape.unit)
    assert not physical(negative, parallel_c)


def test_physical_corrections_rank_first():
    ranked = rank([row(hook="a", physical=False, explains=0.99), row(hook="b", explains=0.5),
                   row(hook="c", explains=0.5, delta_bic=90.0)])
    assert [r.hook for r in ranked] == ["c", "b", "a"]


@pytest.mark.parametrize("value, unit, text", [
    (1234.0, "N s/m", "1.2 kN s/m"), (4e4, "N/m", "40 kN/m"), (2.3e7, "N/m", "23 MN/m"), (7.0, "N s/m", "7 N s/m"),
    (-3e3, "N s/m", "-3 kN s/m"), (1.2e-5, "m", "12 µm"), (0.5, "kg", "0.5 kg"), (1e-9, "m/N", "1e-09 m/N"),
])
def test_a_discrepancy_states_its_size_with_an_si_prefix(value, unit, text):
    """The statements read as an engineer writes a size ('1.2 kN s/m', never '1.2e+03 N s/m')."""
    assert quantity(value, unit) == text
