"""Richardson extrapolation of a mesh-convergence study (three meshes, any refinement ratios)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike

from physics.numerics.checks import InputError, require_positive


@dataclass(frozen=True)
class RichardsonEstimate:
    """Richardson extrapolation of three mesh solutions (Celik et al. 2008, non-constant ratio).

    Attributes
    ----------
    sizes, values : ndarray, shape (3,)
        Element sizes (fine to coarse) and the solutions on them.
    order : float
        Observed order of convergence p.
    extrapolated : float
        Mesh-independent estimate.
    relative_error : ndarray, shape (3,)
        (value - extrapolated) / extrapolated on each mesh.
    """

    sizes: np.ndarray
    values: np.ndarray
    order: float
    extrapolated: float
    relative_error: np.ndarray

    def to_frame(self) -> pd.DataFrame:
        return pd.DataFrame({"size_m": self.sizes, "value": self.values,
                             "relative_error": self.relative_error})


def richardson(sizes: ArrayLike, values: ArrayLike, max_iter: int = 200) -> RichardsonEstimate:
    """Observed order and extrapolated value from three meshes (any order of the inputs).

    Raises ValueError when the three solutions do not converge monotonically, or when the
    fixed-point iteration for the order does not reach a finite value (meshes too close in
    size, or outside the asymptotic range): the estimate is then meaningless.
    """
    sizes, values = np.asarray(sizes, float), np.asarray(values, float)
    if sizes.shape != (3,) or values.shape != (3,):
        raise InputError(f"richardson needs three sizes and three values, got {sizes.shape}, {values.shape}")
    require_positive("sizes", sizes, "m")
    order = np.argsort(sizes)
    (h1, h2, h3), (f1, f2, f3) = sizes[order], values[order]
    r21, r32 = h2 / h1, h3 / h2
    e21, e32 = f2 - f1, f3 - f2
    if not (r21 > 1 and r32 > 1) or e21 == 0 or e32 / e21 <= 0:
        raise InputError(f"richardson: the solutions {values[order]} on sizes {sizes[order]} do not "
                         "converge monotonically")
    p = np.log(abs(e32 / e21)) / np.log(r21)
    converged = False
    with np.errstate(all="ignore"):  # a diverging order overflows on its way to NaN: refused below
        for _ in range(max_iter):
            p_new = abs(np.log(abs(e32 / e21)) + np.log((r21**p - 1.0) / (r32**p - 1.0))) / np.log(r21)
            converged = abs(p_new - p) < 1e-10
            p = p_new
            if converged or not np.isfinite(p):
                break
        f_ext = (r21**p * f1 - f2) / (r21**p - 1.0)
    if not (converged and np.isfinite(p) and np.isfinite(f_ext)):
        raise InputError(f"richardson: no finite observed order from the solutions {values[order]} on sizes "
                         f"{sizes[order]} (refinement ratios {r21:.4g}, {r32:.4g}): the meshes are too close in "
                         "size or outside the asymptotic range")
    return RichardsonEstimate(sizes=sizes[order], values=values[order], order=float(p),
                              extrapolated=float(f_ext), relative_error=(values[order] - f_ext) / f_ext)
