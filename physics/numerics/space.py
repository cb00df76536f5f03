"""Parameter spaces: named inputs with units, bounds and distributions.

The space is the declared input domain of a model, so it sits below the models (each model
offers its ``default_space()``); users import it from its public home :mod:`uq.space`, beside
the samplers, datasets and Sobol analysis that consume it.

A :class:`ParameterSpace` is an ordered tuple of :class:`Parameter`. Each parameter carries a
distribution (``uniform``, ``normal``, ``truncnormal``, ``lognormal`` or ``fixed``) realised as
a frozen ``scipy.stats`` distribution; the map from the unit cube to the parameter values is its
``ppf`` and the inverse its ``cdf``. Fixed parameters take no dimension in the unit cube: a space
of ``d`` parameters of which ``f`` are fixed has a ``(d - f)``-dimensional cube.

Distribution fields (SI units, as the parameter's ``unit``):

=============  ==========================================================================
uniform        ``low``, ``high``
normal         ``mean``, ``std``
truncnormal    ``mean``, ``std``, ``low``, ``high`` (the normal restricted to [low, high])
lognormal      ``median``, ``sigma`` (ln X ~ N(ln median, sigma**2))
fixed          ``value``
=============  ==========================================================================
"""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from scipy import stats

from physics.numerics.checks import InputError
from physics.numerics.files import user_path
from physics.numerics.frames import finite_values, require_columns

DISTRIBUTIONS = {
    "uniform": ("low", "high"),
    "normal": ("mean", "std"),
    "truncnormal": ("mean", "std", "low", "high"),
    "lognormal": ("median", "sigma"),
    "fixed": ("value",),
}


@dataclass(frozen=True)
class Parameter:
    """One named input.

    Attributes
    ----------
    name : str
        Column name (also the name in datasets and surrogates), e.g. ``"temperature_C"``.
    distribution : str
        One of :data:`DISTRIBUTIONS`.
    unit : str
        Unit label (informative; values are in SI as the name says).
    low, high, mean, std, median, sigma, value : float or None
        The fields the distribution needs (see the module docstring); the others are None.
    """

    name: str
    distribution: str = "uniform"
    unit: str = ""
    low: float | None = None
    high: float | None = None
    mean: float | None = None
    std: float | None = None
    median: float | None = None
    sigma: float | None = None
    value: float | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise InputError(f"parameter name {self.name!r} must be a non-empty string")
        if self.distribution not in DISTRIBUTIONS:
            raise InputError(
                f"parameter {self.name!r}: distribution {self.distribution!r} is unknown; "
                f"choose one of {sorted(DISTRIBUTIONS)}"
            )
        needed = DISTRIBUTIONS[self.distribution]
        for field_name in ("low", "high", "mean", "std", "median", "sigma", "value"):
            given = getattr(self, field_name)
            if field_name in needed:
                if given is None:
                    raise InputError(
                        f"parameter {self.name!r} ({self.distribution}) needs {field_name!r}; "
                        f"it takes {list(needed)}"
                    )
                try:
                    number = float(given)
                except (TypeError, ValueError):
                    raise InputError(f"parameter {self.name!r}: {field_name} = {given!r} is not a number") from None
                if not math.isfinite(number):
                    raise InputError(f"parameter {self.name!r}: {field_name} = {given!r} is not finite")
                object.__setattr__(self, field_name, number)
            elif given is not None:
                raise InputError(
                    f"parameter {self.name!r} ({self.distribution}) does not take {field_name!r}; "
                    f"it takes {list(needed)}"
                )
        if self.low is not None and not self.low < self.given("high"):
            raise InputError(f"parameter {self.name!r}: low = {self.low!r} must be below high = {self.high!r}")
        if self.low is not None and not math.isfinite(self.given("high") - self.low):
            raise InputError(f"parameter {self.name!r}: the width high - low overflows; give a narrower range")
        for positive in ("std", "median", "sigma"):
            if getattr(self, positive) is not None and not getattr(self, positive) > 0:
                raise InputError(f"parameter {self.name!r}: {positive} = {getattr(self, positive)!r} must be > 0")

    def given(self, field_name: str) -> float:
        """The number ``field_name`` of this distribution (``__post_init__`` refuses a distribution without it)."""
        return getattr(self, field_name)

    @property
    def is_fixed(self) -> bool:
        return self.distribution == "fixed"

    @property
    def dist(self) -> Any:
        """The frozen ``scipy.stats`` distribution (None for a fixed parameter)."""
        if self.distribution == "uniform":
            return stats.uniform(loc=self.low, scale=self.given("high") - self.given("low"))
        if self.distribution == "normal":
            return stats.norm(loc=self.mean, scale=self.std)
        if self.distribution == "truncnormal":
            low, high, mean, std = (self.given(k) for k in ("low", "high", "mean", "std"))
            a, b = (low - mean) / std, (high - mean) / std
            return stats.truncnorm(a, b, loc=self.mean, scale=self.std)
        if self.distribution == "lognormal":
            return stats.lognorm(s=self.sigma, scale=self.median)
        return None

    @property
    def bounds(self) -> tuple[float, float]:
        """Support of the distribution (infinite ends for normal; (value, value) when fixed)."""
        if self.is_fixed:
            return (self.given("value"), self.given("value"))
        if self.low is not None:
            return (self.low, self.given("high"))
        low, high = self.dist.support()
        return (float(low), float(high))

    def to_dict(self) -> dict:
        """Plain data: distribution, unit and the distribution's fields."""
        out = {"distribution": self.distribution, "unit": self.unit}
        out.update({k: getattr(self, k) for k in DISTRIBUTIONS[self.distribution]})
        return out


@dataclass(frozen=True)
class ParameterSpace:
    """An ordered set of named parameters.

    Attributes
    ----------
    parameters : tuple of Parameter
        In column order; names must be unique.
    """

    parameters: tuple[Parameter, ...]

    def __post_init__(self) -> None:
        params = tuple(self.parameters)
        object.__setattr__(self, "parameters", params)
        if not params:
            raise InputError("a ParameterSpace needs at least one parameter")
        for p in params:
            if not isinstance(p, Parameter):
                raise InputError(f"ParameterSpace takes Parameter objects, got {type(p).__name__}")
        names = [p.name for p in params]
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise InputError(f"parameter names must be unique; repeated: {duplicates}")
        if all(p.is_fixed for p in params):
            raise InputError("every parameter is fixed: a space needs at least one that varies")

    # -- construction ----------------------------------------------------------------------
    @classmethod
    def uniform(cls, ranges: dict, units: dict | None = None) -> ParameterSpace:
        """Independent uniform parameters, the shortest way to a space.

        Parameters
        ----------
        ranges : dict name -> (low, high)
        units : dict name -> str, optional
        """
        units = dict(units or {})
        unknown = sorted(set(units) - set(ranges))
        if unknown:
            raise InputError(f"units given for unknown parameters {unknown}; parameters: {list(ranges)}")
        params = []
        for name, bounds in ranges.items():
            try:
                low, high = bounds
            except (TypeError, ValueError):
                raise InputError(f"range of {name!r} must be a pair (low, high), got {bounds!r}") from None
            params.append(Parameter(name, "uniform", units.get(name, ""), low=low, high=high))
        return cls(tuple(params))

    @classmethod
    def from_dict(cls, data: dict) -> ParameterSpace:
        """From ``{"parameters": {name: {"distribution": ..., "unit": ..., fields}}}`` or the inner dict.

        A parameter given as a two-element list ``[low, high]`` is uniform.
        """
        if not isinstance(data, dict):
            raise InputError(f"a space description must be a mapping, got {type(data).__name__}")
        inner = data.get("parameters", data)
        if not isinstance(inner, dict) or not inner:
            raise InputError("a space description needs a non-empty 'parameters' table")
        params = []
        for name, spec in inner.items():
            if isinstance(spec, (list, tuple)):
                if len(spec) != 2:
                    raise InputError(f"parameter {name!r}: a list must be [low, high], got {spec!r}")
                params.append(Parameter(name, "uniform", low=spec[0], high=spec[1]))
                continue
            if not isinstance(spec, dict):
                raise InputError(f"parameter {name!r}: expected a table of fields, got {spec!r}")
            spec = dict(spec)
            distribution = spec.pop("distribution", "uniform")
            unit = spec.pop("unit", "")
            extra = sorted(set(spec) - {"low", "high", "mean", "std", "median", "sigma", "value"})
            if extra:
                raise InputError(f"parameter {name!r}: unknown fields {extra}")
            params.append(Parameter(name, distribution, unit, **spec))
        return cls(tuple(params))

    @classmethod
    def from_toml(cls, path: str | Path) -> ParameterSpace:
        """Read a TOML file with a ``[parameters.<name>]`` table per parameter."""
        path = Path(path)
        if path.is_dir():
            raise InputError(f"{path} is a folder; give a TOML file")
        try:
            with user_path(path), open(path, "rb") as handle:
                data = tomllib.load(handle)
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as error:
            raise InputError(f"{path}: not valid TOML ({error})") from error
        try:
            return cls.from_dict(data)
        except InputError as error:
            raise InputError(f"{path}: {error}") from error

    def to_dict(self) -> dict:
        """Plain data that :meth:`from_dict` reads back (and JSON stores exactly)."""
        return {"parameters": {p.name: p.to_dict() for p in self.parameters}}

    # -- description -----------------------------------------------------------------------
    @property
    def names(self) -> list[str]:
        """All parameter names, in column order."""
        return [p.name for p in self.parameters]

    @property
    def varying(self) -> list[str]:
        """Names of the parameters that are not fixed (the unit-cube dimensions)."""
        return [p.name for p in self.parameters if not p.is_fixed]

    @property
    def units(self) -> dict[str, str]:
        return {p.name: p.unit for p in self.parameters}

    @property
    def dim(self) -> int:
        """Dimension of the unit cube (number of varying parameters)."""
        return len(self.varying)

    @property
    def bounds(self) -> np.ndarray:
        """(d, 2) support of each varying parameter (infinite for unbounded distributions)."""
        return np.array([p.bounds for p in self.parameters if not p.is_fixed])

    def __getitem__(self, name: str) -> Parameter:
        for p in self.parameters:
            if p.name == name:
                return p
        raise KeyError(f"no parameter {name!r}; the space has {self.names}")

    def __len__(self) -> int:
        return len(self.parameters)

    def to_frame(self) -> pd.DataFrame:
        """One row per parameter: distribution, unit, fields and support."""
        rows = [{"name": p.name, **p.to_dict(), "lower": p.bounds[0], "upper": p.bounds[1]} for p in self.parameters]
        return pd.DataFrame(rows).set_index("name")

    def to_salib_problem(self) -> dict:
        """The SALib ``problem`` dict over the varying parameters (fixed ones are left out).

        SALib's conventions: ``unif`` [low, high], ``norm`` [mean, std], ``truncnorm``
        [low, high, mean, std], ``lognorm`` [ln-mean, ln-std].
        """
        dists, bounds = [], []
        for p in self.parameters:
            if p.is_fixed:
                continue
            if p.distribution == "uniform":
                dists.append("unif")
                bounds.append([p.low, p.high])
            elif p.distribution == "normal":
                dists.append("norm")
                bounds.append([p.mean, p.std])
            elif p.distribution == "truncnormal":
                dists.append("truncnorm")
                bounds.append([p.low, p.high, p.mean, p.std])
            else:
                dists.append("lognorm")
                bounds.append([math.log(p.given("median")), p.sigma])
        return {"num_vars": self.dim, "names": self.varying, "bounds": bounds, "dists": dists}

    # -- transforms ------------------------------------------------------------------------
    def from_unit(self, u: np.ndarray) -> pd.DataFrame:
        """Map unit-cube points (n, dim) to parameter values (DataFrame, all columns).

        Each varying column is its distribution's ``ppf``; fixed columns hold their value.
        """
        u = np.asarray(u, dtype=float)
        if u.ndim != 2 or u.shape[1] != self.dim:
            raise InputError(f"unit-cube points must have shape (n, {self.dim}) for {self.varying}, got {u.shape}")
        if not np.all(np.isfinite(u)) or u.min(initial=0.5) < 0.0 or u.max(initial=0.5) > 1.0:
            row = int(np.argmax(~np.isfinite(u).all(axis=1) | (u < 0).any(axis=1) | (u > 1).any(axis=1)))
            raise InputError(f"unit-cube point {row} = {u[row].tolist()} is outside [0, 1]^{self.dim}")
        columns, j = {}, 0
        for p in self.parameters:
            if p.is_fixed:
                columns[p.name] = np.full(len(u), p.value)
            else:
                columns[p.name] = p.dist.ppf(u[:, j])
                j += 1
        return pd.DataFrame(columns)

    def to_unit(self, points: pd.DataFrame) -> np.ndarray:
        """Map parameter values (DataFrame with the space's columns) to the unit cube (n, dim)."""
        frame = self.check(points)
        return np.column_stack([self[name].dist.cdf(frame[name].to_numpy()) for name in self.varying])

    def check(self, points: pd.DataFrame, *, within_bounds: bool = True) -> pd.DataFrame:
        """Validate points: exactly the space's columns, numeric, finite and (optionally) in bounds.

        Returns the columns in the space's order as floats. Raises ``ValueError`` naming the
        column, the first bad row and the valid range.
        """
        frame = require_columns("points", points, self.names, "the space")
        for name in self.names:
            if not pd.api.types.is_numeric_dtype(frame[name]):
                raise InputError(f"column {name!r} is not numeric (dtype {frame[name].dtype})")
        frame = frame.astype(float)
        finite_values(frame, "", "give finite numbers")
        if within_bounds:
            for p in self.parameters:
                low, high = p.bounds
                column = frame[p.name].to_numpy()
                outside = (column < low) | (column > high)
                if outside.any():
                    row, unit = int(np.argmax(outside)), f" {p.unit}" if p.unit else ""
                    raise InputError(f"column {p.name!r} = {float(column[row])!r} at row {frame.index[row]!r} is "
                                     f"outside [{low:g}, {high:g}]{unit} ({int(outside.sum())} of {len(column)} rows)")
        return frame

    def sample(self, n: int, sampler: str = "sobol", seed: int | np.random.Generator | None = None) -> pd.DataFrame:
        """Draw ``n`` points (see :func:`physics.numerics.sampling.sample`)."""
        from physics.numerics.sampling import sample

        return sample(self, n, sampler=sampler, seed=seed)
