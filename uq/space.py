"""Parameter spaces, the inputs of every sampling, dataset and sensitivity study.

>>> from uq.space import ParameterSpace
>>> box = ParameterSpace.uniform({"x1": (-3.14, 3.14), "x2": (0.0, 1.0)})
>>> X = box.sample(16, seed=0)
>>> X.shape, list(X.columns)
((16, 2), ['x1', 'x2'])
>>> bool(X["x1"].between(-3.14, 3.14).all() and X["x2"].between(0.0, 1.0).all())
True

The types are defined in :mod:`physics.numerics.space` because the physics models declare
their own default spaces (``SupportModel.default_space()``) and may not import ``uq``.
"""
from physics.numerics.space import Parameter, ParameterSpace

__all__ = ["Parameter", "ParameterSpace"]
