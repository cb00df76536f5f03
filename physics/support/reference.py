"""The support's reference configuration, read once from ``reference.toml`` beside this module.

Every constant of the reference configuration of ``docs/support-model.md`` is written once, in
that file: the rig mass and oil flow, the lubricant, the damper, bearing and cage, and the
ranges of the six sampled inputs. The component dataclasses take their defaults from here and
:meth:`physics.support.model.SupportModel.reference` is built from them; other modules import
the named values below instead of writing the numbers again.

>>> from physics.support.reference import RIG_MASS_KG, CAGE_STIFFNESS_N_PER_M
"""
from __future__ import annotations

from pathlib import Path
from types import MappingProxyType

from physics.numerics.files import read_toml

REFERENCE_TOML = Path(__file__).with_name("reference.toml")


REFERENCE = read_toml(REFERENCE_TOML)
"""The whole file, read only: one mapping per table."""

LUBRICANT = REFERENCE["lubricant"]
"""ISO VG32: ``viscosity_points`` ((degC, cSt), (degC, cSt)), density law, c_p, validity range."""
SFD = REFERENCE["sfd"]
"""Damper geometry: R, L, c [m] and the film flavour."""
BEARING = REFERENCE["bearing"]
"""Four-point-contact bearing: Z, D_w, d_m, f_i, f_o, alpha0_deg, E, nu, gap, hertz."""

RIG_MASS_KG: float = float(REFERENCE["rig"]["mass_kg"])
"""Effective moving mass of the rig [kg]: f_n = sqrt(K/m) / 2 pi = 39.25 Hz on the network's K."""
RIG_SWEEP_MASS_KG: float = float(REFERENCE["rig"]["sweep_mass_kg"])
"""The rig's moving mass [kg] for which the simulated up sweep of the rig (not the network) has
its first natural frequency at the paper's 39.25 Hz (1200 N, 30 degC, 5 Hz/s)."""
RIG_JOURNAL_MASS_KG: float = float(REFERENCE["rig"]["journal_mass_kg"])
"""Mass of the virtual rig's bearing outer ring and damper journal [kg]."""
OIL_FLOW_M3_PER_S: float = REFERENCE["rig"]["oil_flow_L_per_min"] * 1e-3 / 60.0
"""Oil flow through the damper [m^3/s]."""
CAGE_STIFFNESS_N_PER_M: float = float(REFERENCE["cage"]["K_sc"])
"""Radial stiffness of the squirrel cage [N/m]."""
CLEARANCE_M: float = float(SFD["c"])
"""Radial clearance of the damper [m]."""

_RELATIVE_TO = {"clearance_m": CLEARANCE_M, "cage_stiffness_N_per_m": CAGE_STIFFNESS_N_PER_M}
SAMPLING_RANGES = MappingProxyType({
    name: (low * _RELATIVE_TO[name], high * _RELATIVE_TO[name]) if name in _RELATIVE_TO else (low, high)
    for name, (low, high) in REFERENCE["ranges"].items()
})
"""(low, high) of the six sampled inputs, in the column order of a (n, 6) points array."""

__all__ = ["BEARING", "CAGE_STIFFNESS_N_PER_M", "CLEARANCE_M", "LUBRICANT", "OIL_FLOW_M3_PER_S", "REFERENCE",
           "REFERENCE_TOML", "RIG_JOURNAL_MASS_KG", "RIG_MASS_KG", "RIG_SWEEP_MASS_KG", "SAMPLING_RANGES", "SFD"]
