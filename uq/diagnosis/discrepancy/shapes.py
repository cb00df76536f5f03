"""What the hook-level discrepancies share: the Legendre basis, the coefficient holder, the shape and its
words."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uq.diagnosis.discrepancy.rows import Shape, significant

INPUT_WORDS = {"temperature_C": ("temperature", "°C"), "force_N": ("force", "N"),
               "frequency_Hz": ("frequency", "Hz"), "torque_Nm": ("torque", "N m")}
N_SHAPE = 25  # points of the reported shape


@dataclass(frozen=True)
class Coefficients:
    """The coefficients c_j of a correction g(x) = sum c_j P_j(x), as the 'effect' a parameter vector holds."""

    name: str
    parameters: tuple


def legendre(x: np.ndarray, degree: int) -> np.ndarray:
    """(len(x), degree + 1): P_0 = 1, P_1 = x, P_2 = (3 x^2 - 1) / 2 at x in [-1, 1]."""
    x = np.asarray(x, float)
    cols = [np.ones_like(x), x, 1.5 * x * x - 0.5][: degree + 1]
    return np.stack(cols, axis=1)


def mapped(v: np.ndarray, values: np.ndarray, log: bool) -> np.ndarray:
    """``v`` mapped to [-1, 1] as the measured ``values`` are (log scale for force, frequency, torque)."""
    t = np.log(values) if log else values
    s = np.log(v) if log else v
    return (s - 0.5 * (t.max() + t.min())) / (0.5 * np.ptp(t) or 1.0)


def correction_shape(input_name: str, values: np.ndarray, coef: np.ndarray, cov: np.ndarray,
                     additive: bool, scale: float, what: str, unit: str) -> tuple[Shape, str]:
    """The correction against its input (:class:`~uq.diagnosis.discrepancy.rows.Shape`) and the statement.

    ``values``: the input at the measured conditions (the shape spans their range); a factor
    correction is y = exp(g) (y_std by the delta method), an additive one y = g * scale [unit].
    """
    log = input_name != "temperature_C"
    x = np.geomspace(values.min(), values.max(), N_SHAPE) if log else np.linspace(values.min(), values.max(), N_SHAPE)
    B = legendre(mapped(x, values, log), len(coef) - 1)
    g = B @ coef
    g_sd = np.sqrt(np.maximum(np.einsum("ij,jk,ik->i", B, cov, B), 0.0))
    y, y_std = (g * scale, g_sd * scale) if additive else (np.exp(g), np.exp(g) * g_sd)
    shape = Shape(x=tuple(x.tolist()), y=tuple(y.tolist()), y_std=tuple(y_std.tolist()), unit=unit)
    return shape, statement(what, input_name, x, y, y_std, additive, unit)


def statement(what: str, input_name: str, x, y, y_std, additive: bool, unit: str) -> str:
    """'a damping of about 40 kN s/m in parallel with the film, nearly constant in temperature, is missing';
    a correction whose one-sigma band holds no correction everywhere (:func:`significant`) is said to be none:
    'no significant change of the film damping (about x1.02, but its one-sigma band holds x1 over the whole
    temperature range)'."""
    word, xunit = INPUT_WORDS[input_name]
    mean = float(np.mean(y))
    if not significant(y, y_std, additive):
        if additive:
            element = what.removeprefix("an ").removeprefix("a ")
            return (f"no significant {element} is missing (about {quantity(mean, unit)}, but its one-sigma band holds "
                    f"zero over the whole {word} range)")
        return (f"no significant change of {what} (about x{mean:.3g}, but its one-sigma band holds x1 over the whole "
                f"{word} range)")
    spread = float(np.ptp(y))
    if spread <= 2.0 * float(np.mean(y_std)) or spread < 0.05 * max(abs(mean), 1e-300) * (not additive):
        trend = f"nearly constant in {word}"
    else:
        i, j = (0, -1)
        sense = "rising" if y[j] > y[i] else "falling"
        trend = (f"{sense} with {word} from {_size(y[i], additive, unit)} at {quantity(x[i], xunit, 3)} to "
                 f"{_size(y[j], additive, unit)} at {quantity(x[j], xunit, 3)}")
        k = int(np.argmax(np.abs(y - 0.5 * (y[i] + y[j]))))
        if 0 < k < len(y) - 1 and abs(y[k] - y[i]) > abs(y[j] - y[i]):
            trend += f" (extreme {_size(y[k], additive, unit)} near {quantity(x[k], xunit, 3)})"
    if additive:
        return f"{what} of about {quantity(mean, unit)}, {trend}, is missing"
    return f"{what} is about {mean:.3g} times the model's, {trend}"


def _size(v: float, additive: bool, unit: str) -> str:
    return quantity(v, unit) if additive else f"x{v:.3g}"


PREFIXES = ((1e9, "G"), (1e6, "M"), (1e3, "k"), (1.0, ""), (1e-3, "m"), (1e-6, "µ"))


def quantity(value: float, unit: str, digits: int = 2) -> str:
    """``value`` in ``unit`` with an SI prefix and ``digits`` significant digits, as an engineer writes it:
    ``quantity(1234.0, "N s/m") == "1.2 kN s/m"``, ``quantity(4e4, "N/m") == "40 kN/m"``; kg and units
    that already carry a prefix ("mm", "kg") are left as they are, and a compound unit takes no prefix below one
    (``0.7 N s/m``, not ``700 mN s/m``)."""
    if not np.isfinite(value) or value == 0.0 or unit[:1] not in ("N", "m", "s") or unit in ("mm", "m/N"):
        return f"{value:.{digits}g} {unit}"
    if abs(value) < 0.9995 and ("/" in unit or " " in unit):  # 0.7 N s/m, not 700 mN s/m
        return f"{value:.{digits}g} {unit}"
    factor, prefix = next(((f, p) for f, p in PREFIXES if abs(value) >= 0.9995 * f), PREFIXES[-1])
    scaled = float(f"{value / factor:.{digits}g}")
    return f"{scaled:g} {prefix}{unit}"
