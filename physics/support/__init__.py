"""The coupled flexible support: lubricant, squeeze film damper, four-point-contact ball bearing,
squirrel cage and the force-controlled network that couples them.

>>> from physics.support import SupportModel
"""
from physics.support.model import ConvergenceError, SupportModel, SupportState

__all__ = ["ConvergenceError", "SupportModel", "SupportState"]
