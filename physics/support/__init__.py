"""The coupled flexible support: lubricant, squeeze film damper, four-point-contact ball bearing,
squirrel cage, the force-controlled network that couples them (:mod:`physics.support.network`)
and the model that evaluates it (:mod:`physics.support.model`).

>>> from physics.support import SupportModel
"""
from physics.support.model import SupportModel
from physics.support.network import ConvergenceError, SupportState

__all__ = ["ConvergenceError", "SupportModel", "SupportState"]
