"""Three-dimensional beam finite elements for straight shafts (axis along global x).

Each node carries six DOF ``(ux, uy, uz, rx, ry, rz)``: axial, two lateral translations,
torsion and two bending rotations. An element couples

* axial:    EA/L [[1, -1], [-1, 1]],         mass rho A L / 6 [[2, 1], [1, 2]]
* torsion:  GJ/L [[1, -1], [-1, 1]],         mass rho I_p L / 6 [[2, 1], [1, 2]]
* bending in x-y (uy, rz) and x-z (uz, -ry): the Timoshenko element of Przemieniecki
  (Theory of Matrix Structural Analysis, 1968, Sec. 5.6 and 11.4) with the shear parameter
  Phi = 12 E I / (kappa G A L^2); Phi = 0 and no rotary inertia give the Euler-Bernoulli
  element with the consistent (cubic Hermite) mass.

All functions are vectorised over the elements (batch axis first).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from physics.numerics.checks import InputError, require_in_range, require_positive


@dataclass(frozen=True)
class BeamSection:
    """Solid or hollow circular steel section.

    Attributes
    ----------
    d : float
        Outer diameter [m].
    d_inner : float
        Bore diameter [m] (0 for a solid shaft).
    E : float
        Young's modulus [Pa].
    nu : float
        Poisson ratio [-].
    rho : float
        Density [kg/m^3].
    """

    d: float
    d_inner: float = 0.0
    E: float = 2.1e11
    nu: float = 0.3
    rho: float = 7850.0

    def __post_init__(self) -> None:
        require_positive("d", self.d, "m")
        require_in_range("d_inner", self.d_inner, 0.0, self.d, high_open=True, unit="m")
        require_positive("E", self.E, "Pa")
        require_in_range("nu", self.nu, -1.0, 0.5, low_open=True, high_open=True)
        require_positive("rho", self.rho, "kg/m^3")

    @property
    def G(self) -> float:
        """Shear modulus E / (2 (1 + nu)) [Pa]."""
        return self.E / (2.0 * (1.0 + self.nu))

    @property
    def A(self) -> float:
        """Area [m^2]."""
        return np.pi / 4.0 * (self.d**2 - self.d_inner**2)

    @property
    def I(self) -> float:  # noqa: E743 (the second moment of area, as in every beam text)
        """Second moment of area about a diameter [m^4]."""
        return np.pi / 64.0 * (self.d**4 - self.d_inner**4)

    @property
    def J(self) -> float:
        """Polar moment (torsion constant of a circular section) [m^4]."""
        return 2.0 * self.I

    @property
    def kappa(self) -> float:
        """Timoshenko shear coefficient of a circular (tube) section, Hutchinson/Cowper [-]."""
        m = self.d_inner / self.d
        nu = self.nu
        return 6.0 * (1 + nu) * (1 + m**2) ** 2 / ((7 + 6 * nu) * (1 + m**2) ** 2 + (20 + 12 * nu) * m**2)


def _bending(L: np.ndarray, EI: np.ndarray, rhoA: np.ndarray, rhoI: np.ndarray, phi: np.ndarray):
    """4x4 stiffness, translational mass and rotary mass for DOFs (v1, t1, v2, t2), t = dv/dx."""
    L = L[:, None, None]
    p = phi[:, None, None]
    one = np.ones_like(p)
    k = np.concatenate(
        [
            np.concatenate([12 * one, 6 * L, -12 * one, 6 * L], axis=2),
            np.concatenate([6 * L, (4 + p) * L**2, -6 * L, (2 - p) * L**2], axis=2),
            np.concatenate([-12 * one, -6 * L, 12 * one, -6 * L], axis=2),
            np.concatenate([6 * L, (2 - p) * L**2, -6 * L, (4 + p) * L**2], axis=2),
        ],
        axis=1,
    ) * (EI[:, None, None] / ((1 + p) * L**3))
    m11 = 13 / 35 + 7 / 10 * p + p**2 / 3
    m12 = (11 / 210 + 11 / 120 * p + p**2 / 24) * L
    m13 = 9 / 70 + 3 / 10 * p + p**2 / 6
    m14 = -(13 / 420 + 3 / 40 * p + p**2 / 24) * L
    m22 = (1 / 105 + p / 60 + p**2 / 120) * L**2
    m24 = -(1 / 140 + p / 60 + p**2 / 120) * L**2
    mt = np.concatenate(
        [
            np.concatenate([m11, m12, m13, m14], axis=2),
            np.concatenate([m12, m22, -m14, m24], axis=2),
            np.concatenate([m13, -m14, m11, -m12], axis=2),
            np.concatenate([m14, m24, -m12, m22], axis=2),
        ],
        axis=1,
    ) * (rhoA[:, None, None] * L / (1 + p) ** 2)
    r1 = 6 / 5 * one
    r2 = (1 / 10 - p / 2) * L
    r22 = (2 / 15 + p / 6 + p**2 / 3) * L**2
    r24 = (-1 / 30 - p / 6 + p**2 / 6) * L**2
    mr = np.concatenate(
        [
            np.concatenate([r1, r2, -r1, r2], axis=2),
            np.concatenate([r2, r22, -r2, r24], axis=2),
            np.concatenate([-r1, -r2, r1, -r2], axis=2),
            np.concatenate([r2, r24, -r2, r22], axis=2),
        ],
        axis=1,
    ) * (rhoI[:, None, None] / ((1 + p) ** 2 * L))
    return k, mt, mr


def element_matrices(
    L: np.ndarray,
    sections: list[BeamSection] | BeamSection,
    *,
    timoshenko: bool = False,
    rotary_inertia: bool | None = None,
    mass_terms: str = "all",
) -> tuple[np.ndarray, np.ndarray]:
    """Local stiffness and consistent mass of beam elements along x.

    Parameters
    ----------
    L : array (n,)
        Element lengths [m], positive.
    sections : BeamSection or list of n BeamSection
        Cross sections.
    timoshenko : bool
        Include shear deformation (Phi > 0) and rotary inertia.
    rotary_inertia : bool, optional
        Override the rotary-inertia choice (default: same as ``timoshenko``).
    mass_terms : "all", "translational" or "rotational"
        Which part of the mass to return: the rho A terms (axial and bending translation) or
        the rho J (torsion) and rho I (rotary) terms; the two parts sum to "all".

    Returns
    -------
    K, M : arrays (n, 12, 12)
        [N/m, N, N m] stiffness and [kg, kg m, kg m^2] mass in node DOF order
        (ux, uy, uz, rx, ry, rz) of node 1 then node 2.
    """
    L = require_positive("L", np.atleast_1d(np.asarray(L, dtype=float)), "m")
    n = L.size
    if isinstance(sections, BeamSection):
        sections = [sections] * n
    if len(sections) != n:
        raise InputError(f"sections has {len(sections)} entries for {n} elements; give one per element")
    rot = timoshenko if rotary_inertia is None else rotary_inertia

    def prop(f):  # one property of every section, as an array (n,)
        return np.array([f(s) for s in sections], dtype=float)

    E, G, A, I, J, rho = (prop(lambda s, a=a: getattr(s, a)) for a in ("E", "G", "A", "I", "J", "rho"))  # noqa: E741
    kappa = prop(lambda s: s.kappa)
    phi = 12 * E * I / (kappa * G * A * L**2) if timoshenko else np.zeros(n)
    if mass_terms not in ("all", "translational", "rotational"):
        raise InputError(f"mass_terms = {mass_terms!r}; give 'all', 'translational' or 'rotational'")
    w_t, w_r = float(mass_terms != "rotational"), float(mass_terms != "translational")
    kb, mt, mr = _bending(L, E * I, rho * A, rho * I if rot else np.zeros(n), phi)
    mb = w_t * mt + w_r * mr
    K = np.zeros((n, 12, 12))
    M = np.zeros((n, 12, 12))
    bar = np.array([[1.0, -1.0], [-1.0, 1.0]])
    lumped = np.array([[2.0, 1.0], [1.0, 2.0]]) / 6.0
    for dof, stiff, mass in ((0, E * A / L, w_t * rho * A * L), (3, G * J / L, w_r * rho * J * L)):
        idx = np.ix_(range(n), [dof, dof + 6], [dof, dof + 6])
        K[idx] = stiff[:, None, None] * bar
        M[idx] = mass[:, None, None] * lumped
    # x-y plane: (uy, rz); x-z plane: (uz, -ry)
    for dofs, sign in (
        ([1, 5, 7, 11], np.array([1.0, 1.0, 1.0, 1.0])),
        ([2, 4, 8, 10], np.array([1.0, -1.0, 1.0, -1.0])),
    ):
        S = np.outer(sign, sign)
        idx = np.ix_(range(n), dofs, dofs)
        K[idx] = kb * S
        M[idx] = mb * S
    return K, M


@dataclass(frozen=True)
class ShaftMesh:
    """A straight shaft along x discretised into beam elements.

    Attributes
    ----------
    x : array (n_nodes,)
        Node positions along the axis [m], strictly increasing.
    sections : tuple of BeamSection
        One section per element (n_nodes - 1).
    timoshenko : bool
        Shear-deformable elements with rotary inertia.
    """

    x: np.ndarray
    sections: tuple[BeamSection, ...]
    timoshenko: bool = False

    @classmethod
    def uniform(cls, length: float, n_elements: int, section: BeamSection, timoshenko: bool = False) -> ShaftMesh:
        require_positive("length", length, "m")
        if int(n_elements) < 1:
            raise InputError(f"n_elements = {n_elements}; give at least 1")
        return cls(np.linspace(0.0, length, int(n_elements) + 1), (section,) * int(n_elements), timoshenko)

    @property
    def n_dof(self) -> int:
        return 6 * len(self.x)

    def node_at(self, x: float) -> int:
        """Index of the node at position x [m] (within 1e-9 m)."""
        i = int(np.argmin(np.abs(self.x - x)))
        if abs(self.x[i] - x) > 1e-9:
            raise InputError(f"no node at x = {x} m; nodes lie at {np.round(self.x, 6).tolist()}")
        return i

    def matrices(self, mass_terms: str = "all") -> tuple[np.ndarray, np.ndarray]:
        """Global stiffness and mass, arrays (6 n_nodes, 6 n_nodes); ``mass_terms`` as in :func:`element_matrices`."""
        x = np.asarray(self.x, dtype=float)
        if np.any(np.diff(x) <= 0):
            raise InputError("shaft node positions x must be strictly increasing")
        Ke, Me = element_matrices(np.diff(x), list(self.sections), timoshenko=self.timoshenko, mass_terms=mass_terms)
        n = self.n_dof
        dofs = 6 * np.arange(len(x) - 1)[:, None] + np.arange(12)[None, :]
        rows = np.broadcast_to(dofs[:, :, None], Ke.shape).ravel()
        cols = np.broadcast_to(dofs[:, None, :], Ke.shape).ravel()
        K = np.zeros((n, n))
        M = np.zeros((n, n))
        np.add.at(K, (rows, cols), Ke.ravel())
        np.add.at(M, (rows, cols), Me.ravel())
        return K, M
