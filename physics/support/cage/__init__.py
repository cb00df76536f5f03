"""The squirrel-cage spring and its stiffness models, in one package.

- :mod:`~physics.support.cage.spring`: the constant radial spring of the support model
  (:class:`SquirrelCage`) and [Flexible supports, Eq. 5] (:func:`beam_formula_stiffness`);
- :mod:`~physics.support.cage.beam`: the guided-fixed beam model with shear, root and ring
  compliances (:func:`~physics.support.cage.beam.beam_stiffness`);
- :mod:`~physics.support.cage.fe`: the 3-D finite-element model
  (:func:`~physics.support.cage.fe.fe_stiffness`, :class:`~physics.support.cage.fe.CageGeometry`).

Only the spring is imported here: the support model needs it, and the FE model imports scikit-fem.

>>> from physics.support.cage import SquirrelCage
"""
from physics.support.cage.spring import SquirrelCage, bar_bending_stiffness, beam_formula_stiffness

__all__ = ["SquirrelCage", "bar_bending_stiffness", "beam_formula_stiffness"]
