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
