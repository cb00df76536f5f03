"""The coupled flexible support: SFD and squirrel cage in parallel, in series with the bearing.

:class:`SupportModel` holds the configuration (components, rig mass, oil flow, solver settings,
effects), names its inputs and outputs and evaluates a batch of operating points with
:meth:`SupportModel.evaluate`, the one evaluation call: a DataFrame (or array) of points in, a
DataFrame of the outputs out. The branch solver behind it, [Flexible supports, Sec. 2.4] as fixed
in ``docs/support-model.md``, is :mod:`physics.support.network`.

Every input broadcasts against the batch of operating points: a study can sample the clearance,
the cage stiffness, the bearing gap, the rig mass or the oil flow per point.

The reference support at one operating point (40 degC, 100 N, 50 Hz):

>>> point = pd.DataFrame({"temperature_C": [40.0], "force_N": [100.0], "frequency_Hz": [50.0]})
>>> row = SupportModel.reference().evaluate(point).iloc[0]
>>> f"K = {row.stiffness_N_per_m:.4g} N/m, C = {row.damping_Ns_per_m:.4g} N s/m"
'K = 7.399e+06 N/m, C = 917.6 N s/m'
>>> round(float(row.natural_frequency_Hz), 2)
24.53
>>> bool(row.eccentricity_ratio < 0.95 and row.iterations < 10)
True
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace

import numpy as np
import pandas as pd

from physics.numerics.checks import InputError, require_in_range, require_positive
from physics.numerics.configuration import Configuration
from physics.numerics.space import ParameterSpace
from physics.support import network
from physics.support.bearing import FourPointContactBearing
from physics.support.bearing_kinds import Bearing
from physics.support.cage import SquirrelCage
from physics.support.lubricant import Lubricant
from physics.support.network import ConvergenceError, SupportState
from physics.support.ranges import check_journal_against_bearing, check_value
from physics.support.reference import OIL_FLOW_M3_PER_S, RIG_MASS_KG, SAMPLING_RANGES
from physics.support.sfd import SqueezeFilmDamper
from physics.support.tolerances import NuisanceTolerances

# the columns of a batch of points: the operating point, and parameters that override the model's per point
POINT_COLUMNS = ("temperature_C", "force_N", "frequency_Hz")
PARAMETER_COLUMNS = {
    "clearance_m": "m",
    "cage_stiffness_N_per_m": "N/m",
    "bearing_gap_m": "m",
    "mass_kg": "kg",
    "oil_flow_m3_per_s": "m^3/s",
}
# the six sampled inputs and their reference ranges (``reference.toml``), in the column order of a (n, 6) array
DEFAULT_RANGES = SAMPLING_RANGES
UNITS = {"temperature_C": "degC", "force_N": "N", "frequency_Hz": "Hz", **PARAMETER_COLUMNS}
# outputs a support without a bearing does not have (its series element is rigid: infinite stiffness)
RIGID_BEARING_DROPS = ("bearing_secant_N_per_m", "bearing_tangent_N_per_m")


@dataclass(frozen=True)
class SupportModel:
    """The coupled support and its rig, with the reference configuration as defaults.

    Attributes
    ----------
    lubricant, sfd, bearing, cage
        Component parameters (see their modules).
    mass : float
        Effective moving mass of the rig [kg], for the natural frequency and the rig's K.
    oil_flow : float
        Oil flow through the damper [m^3/s] (0.5 L/min).
    relaxation : float
        Relaxation factor of [Flexible supports, Eq. 17], in (0, 1].
    tol : float
        Relative convergence tolerance on the parallel stiffness and the film temperature (K).
    max_iter : int
        Iterations before :class:`ConvergenceError` is raised.
    solver : {"newton", "relaxation"}
        Newton on (e, T_f) (default), or the relaxed fixed point of [Flexible supports, Eq. 17]
        with the factor ``relaxation``; see :mod:`physics.support.network`.
    effects : tuple of (effect, {parameter: value or array}) pairs
        Effects the baseline leaves out (:mod:`physics.effects.base`), acting inside the components;
        parameter values broadcast against the points. Empty (default): the baseline, unchanged.
    tolerances : NuisanceTolerances
        Widths of the diagnosis' nuisance priors about this configuration's values.
    configuration : Configuration or None
        Where the configuration came from (file, text, hash, keys taken from the reference);
        None for a model built in Python. Not part of equality.
    sampling_ranges : tuple of (name, (low, high)) or None
        The sampled inputs of :meth:`default_space` (a configuration file's ``[ranges]``, made absolute);
        None: the reference's. Not part of equality.
    """

    lubricant: Lubricant = field(default_factory=Lubricant.iso_vg32)
    sfd: SqueezeFilmDamper = field(default_factory=SqueezeFilmDamper)
    bearing: Bearing = field(default_factory=FourPointContactBearing)
    cage: SquirrelCage = field(default_factory=SquirrelCage)
    mass: float = RIG_MASS_KG
    oil_flow: float = OIL_FLOW_M3_PER_S
    relaxation: float = 0.5
    tol: float = 1e-9
    max_iter: int = 500
    solver: str = "newton"
    effects: tuple = ()
    tolerances: NuisanceTolerances = field(default_factory=NuisanceTolerances)
    configuration: Configuration | None = field(default=None, compare=False, repr=False)
    sampling_ranges: tuple | None = field(default=None, compare=False, repr=False)

    name = "support"
    input_names = POINT_COLUMNS
    all_output_names = (
        "stiffness_N_per_m",
        "damping_Ns_per_m",
        "bearing_secant_N_per_m",
        "bearing_tangent_N_per_m",
        "bearing_deflection_m",
        "sfd_stiffness_N_per_m",
        "sfd_damping_Ns_per_m",
        "sfd_orbit_m",
        "eccentricity_ratio",
        "film_temperature_C",
        "parallel_stiffness_N_per_m",
        "series_stiffness_N_per_m",
        "bearing_share",
        "natural_frequency_Hz",
        "iterations",
    )

    @property
    def output_names(self) -> tuple[str, ...]:
        """The output columns of :meth:`evaluate`; without a bearing (rigid series element) its stiffnesses,
        infinite, are left out."""
        if self.bearing.rigid:
            return tuple(n for n in self.all_output_names if n not in RIGID_BEARING_DROPS)
        return self.all_output_names

    def __post_init__(self) -> None:
        require_in_range("relaxation", self.relaxation, 0.0, 1.0, low_open=True)
        require_positive("tol", self.tol)
        check_value("rig.mass_kg", self.mass)
        check_value("oil_flow_m3_per_s", self.oil_flow)
        if isinstance(self.bearing, FourPointContactBearing):  # a ball bearing: the journal sits on its outer ring
            check_journal_against_bearing(self.sfd.R, 0.5 * (self.bearing.d_m + self.bearing.D_w))
        if self.solver not in ("newton", "relaxation"):
            raise InputError(f"solver = {self.solver!r}; choose 'newton' or 'relaxation'")

    @classmethod
    def reference(cls) -> SupportModel:
        """The reference configuration of ``docs/support-model.md`` (``physics/support/reference.toml``)."""
        return cls()

    @classmethod
    def from_toml(cls, path) -> SupportModel:
        """The support of a configuration file: any subset of ``reference.toml``'s keys, the rest the reference's.

        Strict (:mod:`physics.support.config`): an unknown or misspelt key, a wrong type or length, a value
        outside its physical range raises :class:`~physics.numerics.config_files.ConfigError` (a ValueError)
        naming the file, the key and the fix. The model carries the file's
        :class:`~physics.numerics.configuration.Configuration` and its ``[tolerances]``.
        """
        from physics.support.config import read_support_config, support_from_config

        return support_from_config(read_support_config(path), cls)

    def with_(self, **changes) -> SupportModel:
        """A copy with some fields replaced (dataclasses.replace)."""
        return replace(self, **changes)

    def config(self) -> dict:
        """Plain-data description of the configuration (for dataset and surrogate metadata)."""
        return {"model": self.name, **asdict(self)}

    def default_space(self):
        """The :class:`~uq.space.ParameterSpace` of the sampled inputs over their ranges: the reference's six, or
        a configuration file's ``[ranges]``; without a bearing gap (a table bearing, no bearing) the gap is left out."""
        ranges = dict(self.sampling_ranges) if self.sampling_ranges is not None else dict(DEFAULT_RANGES)
        if self.bearing.gap is None:
            ranges.pop("bearing_gap_m", None)
        return ParameterSpace.uniform(ranges, units={k: UNITS[k] for k in ranges})

    # -- evaluation -------------------------------------------------------------------------
    def evaluate(self, points: pd.DataFrame | np.ndarray) -> pd.DataFrame:
        """Evaluate a batch of operating points.

        Parameters
        ----------
        points : DataFrame or ndarray (n, 3)
            Columns ``temperature_C``, ``force_N``, ``frequency_Hz`` and optionally any of
            ``clearance_m``, ``cage_stiffness_N_per_m``, ``bearing_gap_m``, ``mass_kg``,
            ``oil_flow_m3_per_s``; an array holds the first three (or the six of
            :data:`DEFAULT_RANGES`) in that order. Other columns are refused.

        Returns
        -------
        DataFrame
            One row per point, the columns of ``support-reference.csv`` and the extra
            outputs of :class:`SupportState`; the index of ``points`` is kept.

        Raises
        ------
        ValueError
            Unknown, missing or non-numeric columns; an input outside its valid range; a converged
            eccentricity ratio of 0.95 or more (see :func:`physics.support.network.solve`).
        ConvergenceError
            Some point did not converge within ``max_iter`` iterations.
        """
        frame = _as_frame(points)
        kwargs = {name: frame[name].to_numpy(dtype=float) for name in frame.columns}
        state = network.solve(self, **kwargs)
        # one frame straight from the output arrays (one copy into one block, in the output order)
        return pd.DataFrame({name: np.ravel(getattr(state, name)) for name in self.output_names}, index=frame.index)


def _as_frame(points: pd.DataFrame | np.ndarray) -> pd.DataFrame:
    """Validate the columns of ``points`` (DataFrame or (n, 3|6) array) and return a DataFrame."""
    if isinstance(points, pd.Series):  # one point, read by its labels (never by position)
        points = points.to_frame().T.infer_objects()
    if isinstance(points, pd.DataFrame):
        frame = points
    else:
        raw = np.asarray(points)
        if raw.dtype.kind in "bc" or raw.dtype.kind not in "iufO":
            raise InputError(f"points array has dtype {raw.dtype}; give real numbers (not booleans, complex or text)")
        try:
            array = raw.astype(float)
        except (TypeError, ValueError):
            raise InputError("points array holds values that are not numbers") from None
        if array.ndim == 1:
            array = array[None, :]
        six = list(DEFAULT_RANGES)
        if array.ndim != 2 or array.shape[1] not in (3, 6):
            raise InputError(
                f"points array must have shape (n, 3) {list(POINT_COLUMNS)} or (n, 6) {six}, got {array.shape}"
            )
        frame = pd.DataFrame(array, columns=six[: array.shape[1]])
    if frame.columns.duplicated().any():  # frame[name] would be a DataFrame
        raise InputError(f"points have the column(s) {sorted(set(frame.columns[frame.columns.duplicated()]))} "
                         "more than once; give each column once")
    missing = [c for c in POINT_COLUMNS if c not in frame.columns]
    if missing:
        raise InputError(f"points lack the required columns {missing}; they have {list(frame.columns)}")
    unknown = [c for c in frame.columns if c not in POINT_COLUMNS and c not in PARAMETER_COLUMNS]
    if unknown:
        raise InputError(
            f"points have unknown columns {unknown}; allowed: {list(POINT_COLUMNS) + list(PARAMETER_COLUMNS)}"
        )
    if len(frame) == 0:
        raise InputError("points is empty: give at least one operating point")
    for column in frame.columns:
        dtype = frame[column].dtype
        if pd.api.types.is_bool_dtype(dtype) or pd.api.types.is_complex_dtype(dtype) or not (
                pd.api.types.is_numeric_dtype(dtype)):
            raise InputError(f"column {column!r} is not real numbers (dtype {dtype}); give floats in its unit")
    return frame


__all__ = ["DEFAULT_RANGES", "PARAMETER_COLUMNS", "POINT_COLUMNS", "UNITS", "ConvergenceError", "SupportModel",
           "SupportState"]
