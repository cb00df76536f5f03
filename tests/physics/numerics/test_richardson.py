"""Tests of physics.numerics.richardson."""
import numpy as np
import pytest

from physics.numerics.richardson import richardson


def test_richardson_recovers_order_and_limit():
    # f(h) = 2 + 0.3 h^1.5 on non-uniform ratios: exact order and limit
    h = np.array([0.1, 0.15, 0.2])
    est = richardson(h, 2 + 0.3 * h**1.5)
    assert est.order == pytest.approx(1.5, rel=1e-6)
    assert est.extrapolated == pytest.approx(2.0, rel=1e-9)
    with pytest.raises(ValueError, match="monotonically"):
        richardson(h, [1.0, 2.0, 1.5])


def test_richardson_rejects_bad_shapes():
    with pytest.raises(ValueError, match="three"):
        richardson([0.1, 0.2], [1.0, 2.0])
    with pytest.raises(ValueError, match="sizes"):
        richardson([0.1, -0.2, 0.3], [1.0, 2.0, 3.0])


def test_richardson_refuses_an_order_that_does_not_converge():
    # Meshes 1e-4 apart in size: the order iteration overflows to NaN; it must say so, not return NaN
    with pytest.raises(ValueError, match="no finite observed order"):
        richardson([1.0, 1.0001, 2.0], [1.0, 1.00001, 1.5])
