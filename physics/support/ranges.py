"""The physical ranges of the support's parameters: one table, read by the components, the model,
the rig, the configuration loader and the command line.

Keys are the dotted names of a configuration file (``"sfd.c"``, ``"bearing.D_w"``); the optional
parameter columns of a batch of points (``"clearance_m"``, ...) have their own entries. A range is
what a real machine of the kind has, wide enough for a damper test article, an aero-engine support
or a small pump, narrow enough that a value in the wrong unit falls outside it and the message says
so (:func:`physics.numerics.ranges.check`):

    sfd.c = 0.25 m (radial clearance) is outside [1e-05, 0.005] m; a unit slip? 0.25 m is a 250 mm
    radial clearance; 0.25 mm in m is 0.00025

:func:`check_geometry` adds the checks that join two values: a clearance far too wide for its
journal, a land too long for the short-bearing film, a journal radius that reads as a diameter
beside the bearing it carries, balls too big for their pitch circle.

The operating point and the per-point columns are checked by :func:`require_point` against the same
entries, by the network (:func:`physics.support.network.solve`), the virtual rig
(:func:`physics.rig.model.condition_parameters`) and the command line alike; the supply temperature's
range is the lubricant's own viscosity fit (``lubricant.T_min_C``, ``T_max_C``: -10 to 150 degC in the
reference), since outside it the film's viscosity is an extrapolation.
"""
from __future__ import annotations

from types import MappingProxyType

import numpy as np

from physics.numerics.checks import InputError, require_in_range
from physics.numerics.ranges import PhysicalRange, check

_R = PhysicalRange
RANGES = MappingProxyType({r.name: r for r in (
    _R("rig.mass_kg", "moving mass", "kg", 1.0, 1e4),
    _R("rig.sweep_mass_kg", "moving mass of the rig's sweep", "kg", 1.0, 1e4),
    _R("rig.journal_mass_kg", "mass of the bearing outer ring and damper journal", "kg", 0.01, 1e4),
    _R("rig.oil_flow_L_per_min", "oil flow through the damper", "L/min", 1e-4, 60.0, low_open=True),
    _R("lubricant.viscosity_T_C", "temperature of a viscosity point", "degC", -60.0, 250.0),
    _R("lubricant.viscosity_cSt", "kinematic viscosity", "cSt", 0.3, 1e5),
    _R("lubricant.rho_ref", "oil density", "kg/m^3", 500.0, 1500.0),
    _R("lubricant.T_rho_ref_C", "reference temperature of the density", "degC", -60.0, 250.0),
    _R("lubricant.alpha_rho", "relative density change per kelvin", "1/K", 0.0, 3e-3),
    _R("lubricant.c_p", "specific heat of the oil", "J/(kg K)", 500.0, 5000.0),
    _R("lubricant.T_min_C", "lowest temperature of the viscosity fit", "degC", -60.0, 250.0),
    _R("lubricant.T_max_C", "highest temperature of the viscosity fit", "degC", -60.0, 300.0),
    _R("sfd.R", "journal radius", "m", 5e-3, 1.0),
    _R("sfd.L", "land length", "m", 1e-3, 0.5),
    _R("sfd.c", "radial clearance", "m", 1e-5, 5e-3),
    _R("bearing.Z", "number of balls", "-", 3, 200),
    _R("bearing.D_w", "ball diameter", "m", 5e-4, 0.2),
    _R("bearing.d_m", "pitch diameter", "m", 3e-3, 3.0),
    _R("bearing.f_i", "inner groove curvature ratio", "-", 0.5, 0.65, low_open=True),
    _R("bearing.f_o", "outer groove curvature ratio", "-", 0.5, 0.65, low_open=True),
    _R("bearing.alpha0_deg", "design contact angle", "deg", 0.0, 60.0),
    _R("bearing.E", "Young's modulus of the rolling elements", "Pa", 1e10, 1e12),
    _R("bearing.nu", "Poisson ratio", "-", 0.0, 0.49),
    # a 50 um interference (heavy preload) to 0.5 mm per contact, beyond the C5 clearance of a 200 mm bearing
    _R("bearing.gap", "bearing clearance per contact", "m", -5e-5, 5e-4),
    _R("bearing.deflection_m", "bearing deflection of the force-deflection table", "m", 0.0, 5e-3, low_open=True),
    _R("bearing.force_N", "bearing force of the force-deflection table", "N", 0.0, 1e7, low_open=True),
    _R("cage.K_sc", "cage or centring-spring stiffness", "N/m", 1e4, 1e10),
    _R("tolerances.clearance_rel", "relative uncertainty of the clearance", "-", 0.0, 0.5, low_open=True),
    _R("tolerances.cage_stiffness_rel", "relative uncertainty of the cage stiffness", "-", 0.0, 0.5, low_open=True),
    _R("tolerances.bearing_gap_m", "uncertainty of the bearing gap", "m", 0.0, 1e-4, low_open=True),
    _R("tolerances.mass_kg", "uncertainty of the moving mass", "kg", 0.0, 1e3, low_open=True),
    # the optional parameter columns of a batch of points (SupportModel.evaluate, the CLI's CSV files)
    _R("clearance_m", "radial clearance", "m", 1e-5, 5e-3),
    _R("cage_stiffness_N_per_m", "cage stiffness", "N/m", 1e4, 1e10),
    _R("bearing_gap_m", "bearing clearance per contact", "m", -5e-5, 5e-4),  # as bearing.gap
    _R("mass_kg", "moving mass", "kg", 1.0, 1e4),
    _R("oil_flow_m3_per_s", "oil flow", "m^3/s", 1e-9, 1e-3),
    # the operating point: the bearing table reaches far beyond 1e5 N; above a few kHz the squeeze-film
    # Reynolds number of such a damper exceeds 10 and the inertia-free film is wrong (and a 5 kHz test
    # is beyond the rig's 5120 Hz sampling)
    _R("force_N", "force amplitude", "N", 0.0, 1e5, low_open=True),
    _R("frequency_Hz", "excitation frequency", "Hz", 0.0, 5000.0, low_open=True),
)})
"""Every range, by dotted configuration name (or point column name)."""

POINT_RANGES = MappingProxyType({name: RANGES[name] for name in
                                 ("clearance_m", "cage_stiffness_N_per_m", "bearing_gap_m", "mass_kg",
                                  "oil_flow_m3_per_s")})
"""The ranges of the optional parameter columns of a batch of points."""

ASTM_D341_MIN_CST = 2.0
"""ASTM D341 states the Walther equation for kinematic viscosities above 2 cSt."""
SHORT_BEARING_MAX_L_OVER_D = 0.5
"""The short-bearing film holds for land length over diameter up to about 0.5."""
MAX_CLEARANCE_RATIO = 0.02
"""A squeeze-film clearance above 2 % of the journal radius is a loose fit, not a film."""


def temperature_range(lubricant) -> PhysicalRange:
    """The supply (and film) temperature's range: the lubricant's viscosity fit, ``[T_min_C, T_max_C]``."""
    return PhysicalRange("temperature_C", "oil supply temperature", "degC", float(lubricant.T_min_C),
                         float(lubricant.T_max_C))


def require_point(name: str, value, lubricant=None) -> np.ndarray:
    """``value`` (one column of operating points, per point) checked against its range, as floats.

    ``name`` is ``"temperature_C"`` (the ``lubricant``'s range, :func:`temperature_range`), ``"force_N"``,
    ``"frequency_Hz"`` or a column of :data:`POINT_RANGES`; the message names the point
    (:func:`physics.numerics.checks.require_in_range`).
    """
    rng = temperature_range(lubricant) if name == "temperature_C" else RANGES[name]
    return require_in_range(name, value, rng.low, rng.high, low_open=rng.low_open,
                            unit="" if rng.unit == "-" else rng.unit)


def check_value(name: str, value, *, where: str = "") -> np.ndarray:
    """``value`` checked against :data:`RANGES` ``[name]`` (:func:`physics.numerics.ranges.check`)."""
    return check(RANGES[name], value, where=where)


def check_sfd(R: float, L: float, c: float, *, where: str = "") -> None:
    """The damper's three lengths, each in range, then together: c/R and L/D."""
    check_value("sfd.R", R, where=where)
    check_value("sfd.L", L, where=where)
    check_value("sfd.c", c, where=where)
    if c > MAX_CLEARANCE_RATIO * R:
        raise InputError(f"{where}sfd.c = {c:g} m is {c / R:.3g} of the journal radius R = {R:g} m (above "
                         f"{MAX_CLEARANCE_RATIO:g}): a loose fit, not a squeeze film; is c in mm, or R too small?")
    if L > SHORT_BEARING_MAX_L_OVER_D * 2.0 * R:
        raise InputError(f"{where}sfd.L = {L:g} m gives L/D = {L / (2 * R):.3g} with R = {R:g} m; the short-bearing "
                         f"film holds up to L/D = {SHORT_BEARING_MAX_L_OVER_D:g}: is L the length of one land in m "
                         "and R the journal radius in m?")


def check_ball_geometry(Z: int, D_w: float, d_m: float, *, where: str = "") -> None:
    """Number of balls, ball and pitch diameters, each in range, then together."""
    check_value("bearing.Z", Z, where=where)
    check_value("bearing.D_w", D_w, where=where)
    check_value("bearing.d_m", d_m, where=where)
    if D_w >= 0.5 * d_m:
        raise InputError(f"{where}bearing.D_w = {D_w:g} m is not below half the pitch diameter d_m = {d_m:g} m: "
                         "D_w is the ball diameter and d_m the diameter of the circle through the ball centres")
    if Z * D_w > np.pi * d_m:
        raise InputError(f"{where}bearing: {Z} balls of D_w = {D_w:g} m do not fit on the pitch circle "
                         f"d_m = {d_m:g} m (Z D_w = {Z * D_w:g} m > pi d_m = {np.pi * d_m:g} m)")


def check_journal_against_bearing(R: float, outer_radius: float, *, where: str = "") -> None:
    """A journal radius more than twice the bearing's outer radius reads as a diameter."""
    if 2.0 * outer_radius < R:
        raise InputError(f"{where}sfd.R = {R:g} m is more than twice the bearing's outer radius "
                         f"(about {outer_radius:g} m): is R the journal diameter? The radius would be {R / 2:g} m")


def check_curve(name_x: str, x, name_y: str, y, *, where: str = "") -> tuple[np.ndarray, np.ndarray]:
    """A measured curve y(x): equal lengths, at least two points, each value in range, both strictly rising."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if x.ndim != 1 or y.ndim != 1 or x.size != y.size:
        raise InputError(f"{where}{name_x} and {name_y} must be lists of equal length, got {x.size} and {y.size} "
                         "entries")
    if x.size < 2:
        raise InputError(f"{where}{name_x}: give at least two points of the curve, got {x.size}")
    check_value(name_x, x, where=where)
    check_value(name_y, y, where=where)
    for name, values in ((name_x, x), (name_y, y)):
        steps = np.diff(values)
        if np.any(steps <= 0):
            k = int(np.argmax(steps <= 0))
            raise InputError(f"{where}{name} is not strictly increasing: entry {k + 1} = {values[k + 1]:g} follows "
                             f"{values[k]:g}; a force-deflection curve rises, give it in rising order without repeats")
    return x, y


__all__ = ["ASTM_D341_MIN_CST", "MAX_CLEARANCE_RATIO", "POINT_RANGES", "RANGES", "SHORT_BEARING_MAX_L_OVER_D",
           "check_ball_geometry", "check_curve", "check_journal_against_bearing", "check_sfd", "check_value",
           "require_point", "temperature_range"]
