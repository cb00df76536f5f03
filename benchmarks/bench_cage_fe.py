"""Benchmark: one squirrel-cage FE solve at the default mesh (goal: under 10 s).

Prints the time of each stage at the default mesh, and two ratios measured in the same run
on a coarse mesh (level 0.5): the vectorised assembly against skfem's ``linear_elasticity``
form, and the default FE solve against the corrected beam formula (the cheap baseline the
surrogate replaces). Run: ``python benchmarks/bench_cage_fe.py``.
"""
import time

import numpy as np
from skfem import Basis, ElementHex2, ElementVector
from skfem.models.elasticity import lame_parameters, linear_elasticity

from physics.support.cage.fe import CageGeometry, MeshSpec, assemble_elasticity, build_mesh, fe_stiffness


def main() -> None:
    g = CageGeometry()
    fe_stiffness(g, MeshSpec(level=0.5))  # warm-up (imports, caches)
    t0 = time.perf_counter()
    mesh, _ = build_mesh(g)
    t1 = time.perf_counter()
    assemble_elasticity(mesh, np.full(mesh.nelements, g.E), g.nu)
    t2 = time.perf_counter()
    result = fe_stiffness(g)
    t3 = time.perf_counter()
    print(f"default mesh: {result.n_elements} hex27 elements, {result.n_dofs} dofs")
    print(f"  mesh {t1 - t0:.3f} s, assembly {t2 - t1:.2f} s, full solve {t3 - t2:.2f} s "
          f"(goal < 10 s): K_sc = {result.stiffness:.4e} N/m")

    coarse, _ = build_mesh(g, MeshSpec(level=0.5))
    t0 = time.perf_counter()
    assemble_elasticity(coarse, np.full(coarse.nelements, g.E), g.nu)
    t1 = time.perf_counter()
    lam, mu = lame_parameters(g.E, g.nu)
    linear_elasticity(lam, mu).assemble(Basis(coarse, ElementVector(ElementHex2()), intorder=4))
    t2 = time.perf_counter()
    print(f"assembly on {coarse.nelements} elements: vectorised {t1 - t0:.2f} s, skfem form "
          f"{t2 - t1:.2f} s, speed-up {(t2 - t1) / (t1 - t0):.1f}x")
    n = 2000
    t0 = time.perf_counter()
    for _ in range(n):
        g.beam_stiffness()
    per_formula = (time.perf_counter() - t0) / n
    print(f"corrected beam formula {per_formula * 1e6:.1f} us per geometry: one FE solve costs "
          f"{result.seconds / per_formula:.2e} formula evaluations")


if __name__ == "__main__":
    main()
