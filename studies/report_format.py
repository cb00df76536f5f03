"""Numbers and text as a report shows them: every value formatted by its meaning.

:func:`cell` writes one table value: 4 significant digits for a float, a p-value as ``< 0.001``
below that, a relative error (a column named ``rmse_rel*``, ``delta_cv`` or ``explains``) in %, a list of
names as ``a, b``, a dict of parameters as ``name = 1.234`` pairs, and nothing at all for a
missing value (``None``, NaN, an empty list or dict, the strings ``nan`` / ``None`` / ``null``).
:func:`header` turns a column name into words with its unit. :func:`markdown_html` renders
Markdown (Python-Markdown with its table extension) with any HTML in the source escaped.

>>> cell(2.218546056489954e-140, "lack_of_fit_p"), cell(0.0352463, "rmse_rel_stiffness")
('< 0.001', '3.52 %')
"""
from __future__ import annotations

import math
import re

import markdown as _markdown

SIGNIFICANT = 4
P_FLOOR = 1e-3  # p-values below this are shown as "< 0.001": the digits below carry no meaning
EMPTY = {"", "nan", "none", "null", "[]", "{}", "na", "n/a"}
P_COLUMN = re.compile(r"(^|_)p(_value)?$|^p_|lack_of_fit_p")
PERCENT_COLUMN = re.compile(r"^rmse_rel|^explains$|^delta_cv$")
# readable headers of the diagnosis' columns (the rest: underscores to spaces, unit from the suffix)
HEADERS = {
    "rmse_rel_stiffness": "RMSE of K (%)", "rmse_rel_damping": "RMSE of C (%)",
    "rmse_rel_frequency": "RMSE of f (%)", "chi2_per_dof": "chi²/ν", "lack_of_fit_p": "lack-of-fit p",
    "cv_error": "CV error (-)", "delta_bic": "ΔBIC vs baseline", "delta_bic_noise": "ΔBIC vs noise",
    "delta_cv": "CV error fall (%)", "params": "parameters", "explains": "share of chi² excess (%)", "p_value": "p",
}
UNIT_SUFFIXES = (("_Ns_per_m", "N s/m"), ("_N_per_m", "N/m"), ("_pct", "%"), ("_pts", "points"), ("_Hz", "Hz"),
                 ("_Nm", "N m"), ("_kg", "kg"), ("_C", "°C"), ("_N", "N"), ("_m", "m"), ("_s", "s"))


def is_empty(value) -> bool:
    """True for a value a report shows as nothing: None, NaN, an empty container, 'nan', 'None', 'null'."""
    if value is None:
        return True
    if isinstance(value, float) and math.isnan(value):
        return True
    if isinstance(value, (list, tuple, dict, set)) and not value:
        return True
    return isinstance(value, str) and value.strip().lower() in EMPTY


def number(value: float, digits: int = SIGNIFICANT) -> str:
    """``value`` with ``digits`` significant digits: ``0.1619``, ``29280`` (no exponent from 1e3 to 1e6),
    ``1.487e-20`` (a short exponent beyond)."""
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value) if abs(value) < 10**6 else f"{value:.{digits - 1}e}"
    if not math.isfinite(value):
        return "" if math.isnan(value) else ("∞" if value > 0 else "−∞")
    if value == 0:
        return "0"
    if 1e3 <= abs(value) < 1e6:  # whole numbers read better than 2.928e+04: 29280
        return f"{round(value, digits - 1 - math.floor(math.log10(abs(value)))):.0f}"
    text = f"{value:.{digits}g}"
    if "e" in text:
        mantissa, exponent = text.split("e")
        return f"{mantissa}e{int(exponent)}"
    return text


def p_value(value: float) -> str:
    """A p-value: 2 significant digits, ``< 0.001`` below :data:`P_FLOOR`."""
    return f"< {P_FLOOR:g}" if value < P_FLOOR else f"{value:.2g}"


def cell(value, column: str = "") -> str:
    """One value of a table by its meaning (module docstring); ``column`` names its column."""
    if is_empty(value):
        return ""
    if isinstance(value, float) and P_COLUMN.search(column):
        return p_value(value)
    if isinstance(value, float) and PERCENT_COLUMN.search(column):
        return f"{100 * value:.3g} %"
    if isinstance(value, (int, float)):
        return number(value)
    if isinstance(value, (list, tuple)):
        return ", ".join(cell(v) for v in value if not is_empty(v))
    if isinstance(value, dict):
        return ", ".join(f"{k} = {cell(v, str(k))}" for k, v in value.items() if not is_empty(v))
    return str(value)


def header(column: str) -> str:
    """A column name in words with its unit: ``damping_30C_Ns_per_m`` -> ``damping 30C (N s/m)``."""
    if column in HEADERS:
        return HEADERS[column]
    for suffix, unit in UNIT_SUFFIXES:
        if column.endswith(suffix) and len(column) > len(suffix):
            return f"{column[: -len(suffix)].replace('_', ' ')} ({unit})"
    return column.replace("_", " ")


def unit_of(name: str) -> str:
    """The unit a name's suffix gives (``clearance_m`` -> ``"m"``, ``cage_stiffness_N_per_m`` -> ``"N/m"``), ``"-"``
    for a name without one."""
    return next((unit for suffix, unit in UNIT_SUFFIXES if name.endswith(suffix) and len(name) > len(suffix)), "-")


def markdown_html(text: str) -> str:
    """Markdown rendered as HTML (tables and lists); HTML tags in ``text`` are shown, not obeyed."""
    safe = text.replace("&", "&amp;").replace("<", "&lt;")
    return _markdown.markdown(safe, extensions=["tables", "sane_lists"], output_format="html")


__all__ = ["cell", "header", "is_empty", "markdown_html", "number", "p_value", "unit_of"]
