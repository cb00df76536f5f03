"""Machines that are not the paper's, built in Python: a support differing from the reference in every
component, and a drive unit with a larger chainring and a softer housing."""
from __future__ import annotations

import tomllib

from physics.drivetrain import DrivetrainModel
from physics.drivetrain.model import REFERENCE_TOML
from physics.numerics.files import frozen
from physics.support import SupportModel
from physics.support.bearing import FourPointContactBearing
from physics.support.cage import SquirrelCage
from physics.support.lubricant import Lubricant
from physics.support.sfd import SqueezeFilmDamper


def user_support() -> SupportModel:
    """Journal R = 63.5 mm, land L = 25.4 mm, clearance 0.25 mm, ISO VG 68 (two grades above the reference's
    VG 32: 68 cSt at 40 degC, 8.7 cSt at 100 degC), cage 5e6 N/m, a smaller four-point bearing, 45 kg."""
    return SupportModel(
        lubricant=Lubricant.from_two_points(40.0, 68.0, 100.0, 8.7),
        sfd=SqueezeFilmDamper(R=63.5e-3, L=25.4e-3, c=0.25e-3),
        bearing=FourPointContactBearing(Z=16, D_w=12.7e-3, d_m=110e-3, alpha0_deg=30.0, gap=10e-6),
        cage=SquirrelCage(K_sc=5e6),
        mass=45.0,
    )


def user_drivetrain() -> DrivetrainModel:
    """The reference drive unit with a 44-tooth chainring (radius 88.9 mm) and a housing bushing half as stiff."""
    config = tomllib.loads(REFERENCE_TOML.read_text(encoding="utf-8"))
    config["chainring"]["radius"] = 0.0889
    config["housing"]["k_translation"] = [1.0e8, 1.0e8, 1.0e8]
    config["housing"]["k_rotation"] = [1.5e5, 1.5e5, 1.5e5]
    return DrivetrainModel(config=frozen(config))


# the same support as a configuration file (every component differs from the reference)
USER_SUPPORT_TOML = """\
[rig]
mass_kg = 45.0

[lubricant]
viscosity_points = [[40.0, 68.0], [100.0, 8.7]]

[sfd]
R = 0.0635
L = 0.0254
c = 0.25e-3

[bearing]
Z = 16
D_w = 12.7e-3
d_m = 110e-3
alpha0_deg = 30.0
gap = 10e-6

[cage]
K_sc = 5.0e6
"""

# the drive unit of user_drivetrain() as a configuration file
USER_DRIVETRAIN_TOML = """\
[chainring]
radius = 0.0889

[housing]
k_translation = [1.0e8, 1.0e8, 1.0e8]
k_rotation = [1.5e5, 1.5e5, 1.5e5]
"""
