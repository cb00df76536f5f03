"""Squirrel-cage radial stiffness: a 3-D finite-element model and the corrected beam formula.

The cage is a cylindrical shell (bore radius ``R_i``) of three axial zones: a fixed ring
(flange) of axial length ``L_r`` and radial thickness ``t_r``, ``n`` bars of width ``b``
(tangential), thickness ``h`` (radial) and length ``L``, and a loaded ring like the first.
The mesh is a structured (r, theta, z) hexahedral grid mapped onto the cylinder, from which
the window elements between the bars (and the ring/bar excess thickness) are dropped.
Quadratic 27-node hexahedra (``ElementHex2``) carry the bending of the bars; the mesh is
graded towards the re-entrant bar/ring corners. Only the symmetric sector is solved: a
quarter for an even number of bars, a half for an odd one.

Boundary conditions: the outer end face of the fixed ring (z = 0) is clamped; the outer end
face of the loaded ring (z = H) is a rigid ring translated radially by ``u_x = delta``,
``u_y = u_z = 0`` (no tilt: the guided-fixed condition that [Flexible supports, Eq. 5] assumes). The radial
stiffness is the reaction over delta.

Switches: the modulus of the fixed ring, the loaded ring or only the "root blocks" (the ring
material in the angular span of each bar) can be multiplied by ``RIGID_FACTOR`` to remove
that compliance; :func:`beam_stiffness` gives the analytic guided-fixed stiffness with
shear (Timoshenko) and ring/root compliances switched in or out (:mod:`physics.support.cage.beam`).
"""
from __future__ import annotations

import time
from dataclasses import asdict, dataclass, replace

import numpy as np
import pandas as pd
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from skfem import Basis, ElementHex2, MeshHex, condense

from physics.numerics.checks import InputError, require_in_range, require_positive
from physics.support.cage.beam import BeamCorrections, beam_stiffness

RIGID_FACTOR = 1.0e3
REGIONS = ("fixed_ring", "loaded_ring", "roots")


@dataclass(frozen=True)
class CageGeometry:
    """Geometry and material of a squirrel cage (SI units).

    The defaults are this project's stand-in for the cage of [Flexible supports], whose
    dimensions the paper does not give: 24 steel bars (ANSYS structural steel, E = 200 GPa,
    nu = 0.3) on a 200 mm bore, 8 x 6 mm, and the length for which [Flexible supports, Eq. 5]
    gives its 4.06e7 N/m (65.68 mm).

    Attributes
    ----------
    n_bars : int
        Number of bars n (>= 3).
    bar_width : float
        Tangential width b of a bar [m].
    bar_thickness : float
        Radial thickness h of a bar [m].
    bar_length : float
        Free (effective) length L of a bar between the rings [m].
    ring_thickness : float
        Radial thickness t_r of the two end rings [m].
    ring_length : float
        Axial length L_r of each end ring between the bars and its constrained face [m].
    inner_radius : float
        Bore radius R_i of the cage [m].
    E : float
        Young's modulus [Pa].
    nu : float
        Poisson's ratio [-].
    """

    n_bars: int = 24
    bar_width: float = 8.0e-3
    bar_thickness: float = 6.0e-3
    bar_length: float = 65.68e-3  # [Flexible supports, Eq. 5] gives 4.06e7 N/m
    ring_thickness: float = 10.0e-3
    ring_length: float = 12.0e-3
    inner_radius: float = 0.100
    E: float = 2.0e11
    nu: float = 0.3

    def __post_init__(self) -> None:
        require_in_range("n_bars", self.n_bars, 3, 400)
        if int(self.n_bars) != self.n_bars:
            raise InputError(f"n_bars must be an integer, got {self.n_bars}")
        for name in ("bar_width", "bar_thickness", "bar_length", "ring_thickness", "ring_length",
                     "inner_radius", "E"):
            require_positive(name, getattr(self, name), "Pa" if name == "E" else "m")
        require_in_range("nu", self.nu, 0.0, 0.5, high_open=True)
        pitch = 2.0 * np.pi * (self.inner_radius + 0.5 * self.bar_thickness) / self.n_bars
        if self.bar_width >= 0.95 * pitch:
            raise InputError(
                f"bar_width = {self.bar_width:g} m leaves no window: it must be below 0.95 of the "
                f"bar pitch {pitch:g} m (n_bars = {self.n_bars})")

    @property
    def pitch(self) -> float:
        """Bar pitch at the bar mid radius [m]."""
        return 2.0 * np.pi * (self.inner_radius + 0.5 * self.bar_thickness) / self.n_bars

    @property
    def height(self) -> float:
        """Axial length H = L + 2 L_r [m]."""
        return self.bar_length + 2.0 * self.ring_length

    def with_(self, **changes) -> CageGeometry:
        """A copy with some fields changed."""
        return replace(self, **changes)

    def to_dict(self) -> dict:
        return asdict(self)

    def beam_stiffness(self, shear: bool = True, root: bool = True, ring: bool = True) -> float:
        """Corrected beam formula for this geometry [N/m] (see :func:`beam_stiffness`)."""
        return float(beam_stiffness(**self.to_dict(), corrections=BeamCorrections(shear=shear, root=root, ring=ring)))


@dataclass(frozen=True)
class MeshSpec:
    """Mesh density: element counts scale linearly with ``level`` (1 = default).

    Attributes
    ----------
    level : float
        Refinement factor; element counts are ``ceil(level * base)``.
    through_thickness : int
        Base elements through the bar thickness h.
    across_width : int
        Base elements across the bar width b.
    along_length_per_h : float
        Base elements along the bar per bar thickness of length (L / h of them).
    window_per_b : float
        Base elements across a window per bar width of window.
    ring_axial : int
        Base elements along each ring's axial length.
    grading : float
        0: uniform element sizes; 1: cosine spacing, refined towards the bar/ring corners
        along z and towards the bar edges across the windows.
    """

    level: float = 1.0
    through_thickness: int = 2
    across_width: int = 4
    along_length_per_h: float = 0.75
    window_per_b: float = 1.8
    ring_axial: int = 3
    grading: float = 1.0

    def __post_init__(self) -> None:
        require_in_range("level", self.level, 0.25, 16.0)
        require_in_range("grading", self.grading, 0.0, 1.0)

    def base_counts(self, g: CageGeometry) -> dict:
        """Element counts at level 1 for geometry ``g`` (n_b and n_w even: the symmetry planes
        cut bars and windows in halves)."""
        window = g.pitch - g.bar_width
        extra = abs(g.ring_thickness - g.bar_thickness) / min(g.ring_thickness, g.bar_thickness)

        def even(x):  # the even count of at least x, at least 2
            return 2 * int(max(1, np.ceil(0.5 * x - 1e-9)))

        return dict(
            n_h=int(self.through_thickness),
            n_b=even(self.across_width),
            n_L=int(max(1, np.ceil(self.along_length_per_h * g.bar_length / g.bar_thickness - 1e-9))),
            n_w=even(self.window_per_b * window / g.bar_width),
            n_rz=int(self.ring_axial),
            n_rr=0 if extra < 1e-9 else int(max(1, np.ceil(0.5 * self.through_thickness * extra))),
        )

    def counts(self, g: CageGeometry) -> dict:
        """Element counts at this level: ``level`` times the base counts (rounded up; n_b and
        n_w to even numbers), so that integer and half-integer levels nest exactly."""
        counts = {}
        for name, n in self.base_counts(g).items():
            if name in ("n_b", "n_w"):
                counts[name] = 2 * int(np.ceil(0.5 * self.level * n - 1e-9))
            else:
                counts[name] = 0 if n == 0 else int(np.ceil(self.level * n - 1e-9))
        return counts

    def size(self, g: CageGeometry) -> float:
        """Representative element size h_e = (bar volume / bar elements)^(1/3) [m], for Richardson."""
        c = self.counts(g)
        return float((g.bar_width * g.bar_thickness * g.bar_length / (c["n_b"] * c["n_h"] * c["n_L"])) ** (1 / 3))


# the uniformly refined family of the convergence study (levels 1, 1.5, 2 nest exactly)
UNIFORM_FAMILY = dict(through_thickness=2, across_width=4, along_length_per_h=0.5, window_per_b=1.2,
                      ring_axial=2)


@dataclass(frozen=True)
class CageFEResult:
    """One FE solve.

    Attributes
    ----------
    stiffness : float
        Radial stiffness K_sc [N/m].
    n_dofs, n_elements : int
        Size of the model.
    level : float
        Mesh level.
    rigid : tuple of str
        Regions whose modulus was multiplied by ``RIGID_FACTOR``.
    seconds : float
        Wall time of mesh, assembly and solve [s].
    """

    stiffness: float
    n_dofs: int
    n_elements: int
    level: float
    rigid: tuple
    seconds: float

    def to_frame(self) -> pd.DataFrame:
        row = asdict(self)
        row["rigid"] = "+".join(self.rigid) or "none"
        return pd.DataFrame([row])


def _axis(edges: list[tuple], grading: float = 0.0) -> np.ndarray:
    """Concatenate 1-D grids [(start, stop, n_elements, cluster), ...] into one node array.

    ``cluster`` is "" (uniform), "both", "start" or "end": the nodes are blended by ``grading``
    (0: uniform, 1: cosine spacing) towards that end, where the bar/ring corners are.
    """
    parts = []
    for a, b, n, cluster in edges:
        s = np.linspace(0.0, 1.0, n + 1)
        graded = {"": s, "both": 0.5 * (1.0 - np.cos(np.pi * s)),
                  "start": 1.0 - np.cos(0.5 * np.pi * s),
                  "end": np.sin(0.5 * np.pi * s)}[cluster]
        parts.append(a + (b - a) * ((1.0 - grading) * s + grading * graded)[:-1])
    return np.concatenate(parts + [[edges[-1][1]]])


def sector_angle(n_bars: int) -> float:
    """Angle of the modelled symmetric sector [rad]: pi/2 for even n (quarter), else pi (half)."""
    return 0.5 * np.pi if n_bars % 2 == 0 else np.pi


def build_mesh(g: CageGeometry, spec: MeshSpec = MeshSpec()) -> tuple[MeshHex, dict]:
    """Structured hexahedral mesh of the modelled sector 0 <= theta <= ``sector_angle``.

    The load acts along x; the cage is symmetric about the xz-plane (theta = 0, pi) and, for
    an even number of bars, antisymmetric about the yz-plane (theta = pi/2), so a half or a
    quarter of it is meshed. Bar 0 is centred on theta = 0.

    Returns
    -------
    mesh : skfem.MeshHex
        Linear-geometry hexahedra in (x, y, z) [m]; z along the axis.
    regions : dict of str -> ndarray of int
        Element indices of ``fixed_ring``, ``loaded_ring``, ``bars`` and ``roots`` (the ring
        elements in the angular span of a bar).
    """
    c = spec.counts(g)
    R, h, tr = g.inner_radius, g.bar_thickness, g.ring_thickness
    r_edges = [(R, R + min(h, tr), c["n_h"], "")]
    if c["n_rr"]:
        r_edges.append((R + min(h, tr), R + max(h, tr), c["n_rr"], ""))
    r = _axis(r_edges)
    beta = g.bar_width / (2.0 * (R + 0.5 * h))  # half angle of a bar
    half = np.pi / g.n_bars  # half pitch angle
    theta_edges = []
    for j in range(int(round(sector_angle(g.n_bars) / half))):
        bar = (j * half, j * half + beta) if j % 2 == 0 else ((j + 1) * half - beta, (j + 1) * half)
        window = (bar[1], (j + 1) * half) if j % 2 == 0 else (j * half, bar[0])
        parts = [(*bar, c["n_b"] // 2, ""),
                 (*window, c["n_w"] // 2, "start" if j % 2 == 0 else "end")]
        theta_edges += parts if j % 2 == 0 else parts[::-1]
    theta = _axis(theta_edges, spec.grading)
    Lr, L = g.ring_length, g.bar_length
    z = _axis([(0.0, Lr, c["n_rz"], "end"), (Lr, Lr + L, c["n_L"], "both"),
               (Lr + L, 2 * Lr + L, c["n_rz"], "start")], spec.grading)

    box = MeshHex.init_tensor(r, theta, z)
    rc, tc, zc = box.p[:, box.t].mean(axis=1)  # element centroids in (r, theta, z)
    in_bar_span = np.abs((tc + half) % (2 * half) - half) < beta
    ring_a, ring_b = zc < Lr, zc > Lr + L
    keep_ring = (ring_a | ring_b) & (rc < R + tr)
    keep_bar = ~(ring_a | ring_b) & in_bar_span & (rc < R + h)
    keep = np.flatnonzero(keep_ring | keep_bar)
    used, t = np.unique(box.t[:, keep], return_inverse=True)
    rn, tn, zn = box.p[:, used]
    mesh = MeshHex(np.vstack([rn * np.cos(tn), rn * np.sin(tn), zn]),
                   t.reshape(8, -1).astype(np.int64))
    labels = dict(fixed_ring=ring_a[keep], loaded_ring=ring_b[keep], bars=keep_bar[keep],
                  roots=((ring_a | ring_b) & in_bar_span)[keep])
    return mesh, {k: np.flatnonzero(v) for k, v in labels.items()}


def assemble_elasticity(mesh: MeshHex, modulus: np.ndarray, nu: float):
    """Global stiffness matrix of isotropic linear elasticity with 27-node hexahedra.

    Vectorised over elements (the 81 x 81 element matrices from one batched product of the
    shape-function gradients) instead of skfem's form loop over the 81^2 local pairs, some
    30 times slower here; equal to ``skfem.models.elasticity.linear_elasticity`` on
    ``ElementVector(ElementHex2())`` (tested).

    Parameters
    ----------
    mesh : MeshHex
    modulus : ndarray, shape (n_elements,)
        Young's modulus of each element [Pa].
    nu : float
        Poisson's ratio.

    Returns
    -------
    A : scipy.sparse.csr_matrix, shape (3 N, 3 N)
        Stiffness [N/m]; dof 3 d + i is component i of the scalar dof d of ``basis``.
    basis : skfem.CellBasis
        The scalar ``ElementHex2`` basis (3x3x3 Gauss points).
    """
    basis = Basis(mesh, ElementHex2(), intorder=4)
    grads = np.stack([phi[0].grad for phi in basis.basis])  # (27, 3, E, Q)
    n, _, n_el, n_q = grads.shape
    X = grads.transpose(2, 3, 0, 1).reshape(n_el, n_q, 3 * n)  # local index 3 a + i
    M = np.matmul((X * (basis.dx * modulus[:, None])[:, :, None]).transpose(0, 2, 1), X)
    M = M.reshape(n_el, n, 3, n, 3)  # M[e, a, i, b, j] = sum_q E dN_a/dx_i dN_b/dx_j dV
    lam = nu / ((1.0 + nu) * (1.0 - 2.0 * nu))
    mu = 0.5 / (1.0 + nu)
    Ke = lam * M + mu * M.transpose(0, 1, 4, 3, 2)
    S = np.einsum("eaibi->eab", M)
    for i in range(3):
        Ke[:, :, i, :, i] += mu * S
    Ke = Ke.reshape(n_el, 3 * n, 3 * n)
    dofs = (3 * basis.element_dofs[:, None, :] + np.arange(3)[None, :, None]).reshape(3 * n, n_el)
    rows = np.broadcast_to(dofs.T[:, :, None], Ke.shape)
    cols = np.broadcast_to(dofs.T[:, None, :], Ke.shape)
    A = sp.coo_matrix((Ke.ravel(), (rows.ravel(), cols.ravel())), shape=(3 * basis.N, 3 * basis.N))
    return A.tocsr(), basis


def fe_stiffness(g: CageGeometry, spec: MeshSpec = MeshSpec(), rigid: tuple = (),
                 return_solution: bool = False):
    """Radial stiffness of the cage by 3-D linear elastic FE.

    Parameters
    ----------
    g : CageGeometry
        Geometry and material.
    spec : MeshSpec
        Mesh density.
    rigid : tuple of str
        Regions among ``REGIONS`` ("fixed_ring", "loaded_ring", "roots") made rigid by a
        modulus ``RIGID_FACTOR * E``.
    return_solution : bool
        Also return ``(basis, u)``: the scalar basis of the sector and the displacement
        (N, 3) [m] of its nodes for a translation delta = 1 m.

    Returns
    -------
    CageFEResult, optionally followed by (basis, u).
    """
    unknown = set(rigid) - set(REGIONS)
    if unknown:
        raise InputError(f"rigid: unknown region(s) {sorted(unknown)}; valid: {REGIONS}")
    start = time.perf_counter()
    mesh, regions = build_mesh(g, spec)
    factor = np.ones(mesh.nelements)
    for name in rigid:
        factor[regions[name]] = RIGID_FACTOR
    A, basis = assemble_elasticity(mesh, g.E * factor, g.nu)
    tol = 1e-9 * g.height

    def on(axis, value):  # the first dof (x) of every node on the plane coordinate[axis] = value
        return 3 * basis.get_dofs(lambda p: np.isclose(p[axis], value, atol=tol)).all()

    loaded = on(2, g.height)
    D = [on(2, 0.0)[:, None] + np.arange(3), loaded[:, None] + np.arange(3),
         on(1, 0.0) + 1]  # clamped face, rigid loaded face, mirror plane y = 0: u_y = 0
    if sector_angle(g.n_bars) < np.pi:  # antisymmetry about the plane x = 0: u_y = u_z = 0
        D.append(on(0, 0.0)[:, None] + np.arange(1, 3))
    u = np.zeros(A.shape[0])
    u[loaded] = 1.0  # rigid translation (1, 0, 0) m of the loaded face
    Ac, bc, _, free = condense(A, np.zeros(A.shape[0]), x=u,
                            D=np.unique(np.concatenate([d.ravel() for d in D])))
    u[free] = spla.spsolve(Ac.tocsc(), bc, permc_spec="MMD_AT_PLUS_A")
    reaction = 2.0 * np.pi / sector_angle(g.n_bars) * (A @ u)[loaded].sum()
    result = CageFEResult(stiffness=float(reaction), n_dofs=int(A.shape[0]),
                          n_elements=int(mesh.nelements), level=float(spec.level),
                          rigid=tuple(rigid), seconds=time.perf_counter() - start)
    return (result, (basis, u.reshape(-1, 3))) if return_solution else result
