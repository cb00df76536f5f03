"""Topology of the reduced drivetrain: which coordinates exist and how the bodies are connected.

* :class:`Layout`: the global coordinates. Each shaft contributes its Craig-Bampton block
  (6 DOFs per interface node, then its fixed-interface modal coordinates), in the order of
  :data:`~physics.drivetrain.geometry.SHAFTS`; then the chainring (a rigid body, 6) and the
  housing (6). Rigid bodies (rotor stack, gears, chainring, housing) add their inertia to the
  mass matrix; the shafts' reduced stiffness is the load-independent part of K.
* :class:`Springs`: every connection as a sum of rank-one springs k_s g_s g_s^T with a constant
  direction g_s over the global DOFs and a group name (``"bearing:rotor:0"``, ``"mesh:1"``,
  ``"freewheel"``, ...) by which the load dependence gives its rate k_s(T).

Motions of a node in its 6 DOFs: (ux, uy, uz, rx, ry, rz), x along the shafts.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from types import MappingProxyType
from typing import Any

import numpy as np
from scipy import sparse

from physics.drivetrain.beam import BeamSection, ShaftMesh
from physics.drivetrain.components import BallBearing
from physics.drivetrain.craig_bampton import CraigBamptonReduction, craig_bampton, node_dofs
from physics.drivetrain.geometry import GEAR_SEATS, SHAFTS, STAGES, GearGeometry, node_positions, read_only
from physics.numerics.checks import InputError

BODIES = SHAFTS + ("chainring", "housing")  # the bodies that own coordinates
# the bodies that carry mass: each shaft's beam, the rigid parts on the shafts, the chainring and the housing
MASS_BODIES = SHAFTS + ("rotor_stack", "z1", "z2", "z3", "z4", "chainring", "housing")
MOTIONS = ("axial", "lateral", "lateral", "torsion", "tilt", "tilt")  # of the 6 DOFs of a node
# the freewheel seat between the output shaft's node 1 and the chainring: (DOF, group) of each spring
SEAT_SPRINGS = ((3, "freewheel"), (0, "freewheel_axial"), (4, "freewheel_tilt"), (5, "freewheel_tilt"),
                (1, "slide_bearing"), (2, "slide_bearing"))


def skew(r: np.ndarray) -> np.ndarray:
    """Cross-product matrix: skew(r) @ v = r x v."""
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


@dataclass(frozen=True, eq=False)
class Layout:
    """The global coordinates of the drivetrain and its load-independent matrices.

    Attributes
    ----------
    reductions : tuple of CraigBamptonReduction
        The reduced rotor, intermediate and output shafts (in :data:`SHAFTS` order).
    offsets : mapping body -> int
        First global DOF of each body of :data:`BODIES`.
    node_positions : mapping (body, node) -> array (3,)
        Position of each shaft interface node and of the chainring's reference point [m].
    K_shaft : array (n_dof, n_dof)
        The shafts' reduced (Craig-Bampton) stiffness [N/m, N, N m/rad].
    M : array (n_dof, n_dof)
        Mass: the reduced shafts plus the rigid bodies [kg, kg m, kg m^2].
    housing_origin : array (3,)
        Point about which the housing's rotations are taken (the centroid of the nodes) [m].
    mass_parts : array (B, 2, n_dof, n_dof)
        The translational (kg) and rotational (kg m^2) mass of each body of :data:`MASS_BODIES`;
        M is their sum (:func:`mass_matrix`).
    """

    reductions: tuple[CraigBamptonReduction, ...]
    offsets: Mapping[str, int]
    node_positions: Mapping[tuple[str, int], np.ndarray]
    K_shaft: np.ndarray
    M: np.ndarray
    housing_origin: np.ndarray
    mass_parts: np.ndarray

    @property
    def n_dof(self) -> int:
        return int(self.M.shape[0])

    def dofs(self, body: str, node: int = 0) -> np.ndarray:
        """Global DOF indices (6,) of an interface node of a shaft, or of a rigid body (node 0)."""
        return self.offsets[body] + 6 * node + np.arange(6)

    def housing_point(self, point: np.ndarray) -> np.ndarray:
        """(6, 6) map from the housing DOFs to the motion of a housing point: u + theta x r."""
        T = np.eye(6)
        T[:3, 3:] = -skew(np.asarray(point, float) - self.housing_origin)
        return T

    def dof_labels(self) -> list[tuple[str, str]]:
        """(body, motion) of every DOF: motion in axial / lateral / torsion / tilt / modal."""
        labels: list[tuple[str, str]] = []
        for name, cb in zip(SHAFTS, self.reductions):
            labels += [(name, MOTIONS[i % 6]) for i in range(cb.n_boundary)] + [(name, "modal")] * cb.n_modes
        return labels + [("chainring", m) for m in MOTIONS] + [("housing", m) for m in MOTIONS]

    def torsion_dofs(self, shaft: str) -> np.ndarray:
        """Global indices of the rotations rx of a shaft's interface nodes."""
        cb = self.reductions[SHAFTS.index(shaft)]
        return self.offsets[shaft] + np.arange(3, cb.n_boundary, 6)


@dataclass(frozen=True, eq=False)
class Springs:
    """The connection springs: K_connections = G^T diag(k) G for rates k (one per spring).

    Attributes
    ----------
    G : array (S, n_dof)
        Direction of each spring over the global DOFs (relative motion it measures).
    group : array of str (S,)
        Group of each spring: ``bearing:SHAFT:NODE`` (one per ball contact), ``mesh:STAGE``,
        ``freewheel`` (torsion), ``freewheel_axial``, ``freewheel_tilt``, ``slide_bearing``,
        ``chain`` and ``housing`` (6, translations then rotations).
    """

    G: np.ndarray
    group: np.ndarray

    @property
    def count(self) -> int:
        return int(self.group.size)

    def columns(self, name: str) -> np.ndarray:
        """Indices of the springs of group ``name``; a name no spring has is an error."""
        cols = np.flatnonzero(self.group == name)
        if cols.size == 0:
            raise InputError(f"no spring group {name!r}; groups: {sorted(set(self.group.tolist()))}")
        return cols

    @cached_property
    def outer(self) -> sparse.csr_matrix:
        """The rank-one matrices g_s g_s^T as the columns of a sparse (n_dof^2, S) matrix (each g_s
        touches at most 12 DOFs), so that G^T diag(k) G for n load points is one sparse product."""
        return sparse.csr_matrix(np.einsum("si,sj->ijs", self.G, self.G).reshape(-1, self.count))

    def stiffness(self, k: np.ndarray) -> np.ndarray:
        """G^T diag(k) G for every row of the rates k (n, S): array (n, n_dof, n_dof)."""
        k = np.atleast_2d(np.asarray(k, float))
        n = self.G.shape[1]
        return np.ascontiguousarray((self.outer @ k.T).T).reshape(k.shape[0], n, n)


def bearing_of(config: Mapping[str, Any], shaft: str) -> BallBearing:
    """The ball bearing type of a shaft (both of its bearings), from the ``[bearings.SHAFT]`` table."""
    b = config["bearings"][shaft]
    return BallBearing(Z=int(b["Z"]), D_w=b["D_w"], d_m=b["d_m"], alpha_deg=b["alpha_deg"], preload_N=b["preload_N"])


def build_layout(config: Mapping[str, Any], gears: GearGeometry, shaft_E_scale: float = 1.0) -> Layout:
    """Reduce the shafts, place the rigid bodies and assemble K_shaft and M."""
    mat, red = config["material"], config["reduction"]
    blocks, shaft_parts, offsets, start = [], [], {}, 0
    for name in SHAFTS:
        spec = config["shafts"][name]
        xi = np.asarray(spec["x"], float)
        x = np.unique(np.r_[np.linspace(xi[0], xi[-1], int(red["n_elements"]) + 1), xi])
        section = BeamSection(spec["d"], spec["d_inner"], mat["E"] * shaft_E_scale, mat["nu"], mat["rho"])
        mesh = ShaftMesh(x, (section,) * (x.size - 1), bool(red["timoshenko"]))
        Kf, Mf = mesh.matrices()
        nodes = np.array([mesh.node_at(v) for v in xi])
        blocks.append(craig_bampton(Kf, Mf, node_dofs(nodes), int(red["n_modes"])))
        shaft_parts.append([mesh.matrices(terms)[1] for terms in ("translational", "rotational")])
        offsets[name] = start
        start += blocks[-1].K.shape[0]
    offsets["chainring"], offsets["housing"] = start, start + 6
    n = start + 12
    K0 = np.zeros((n, n))
    parts = np.zeros((len(MASS_BODIES), 2, n, n))
    for b, (name, cb) in enumerate(zip(SHAFTS, blocks)):
        sl = slice(offsets[name], offsets[name] + cb.K.shape[0])
        K0[sl, sl] = cb.K
        for j, Mf in enumerate(shaft_parts[b]):  # projected on the nominal Craig-Bampton basis
            Mr = cb.T.T @ Mf @ cb.T
            parts[b, j, sl, sl] = 0.5 * (Mr + Mr.T)

    def add_inertia(body: str, index: int, mass: float, J_polar: float, J_diametral: float) -> None:
        b, sl = MASS_BODIES.index(body), slice(index, index + 6)
        parts[b, 0, sl, sl] += np.diag([mass, mass, mass, 0.0, 0.0, 0.0])
        parts[b, 1, sl, sl] += np.diag([0.0, 0.0, 0.0, J_polar, J_diametral, J_diametral])

    # gears as rigid discs (solidity: share of a solid disc's mass), on their shaft nodes
    g, rho = config["gears"], mat["rho"]
    for k, (shaft, node) in enumerate(GEAR_SEATS):
        r, b = gears.r[k], g["face_width"][k]
        m = g["solidity"][k] * rho * np.pi * r**2 * b
        add_inertia(f"z{k + 1}", offsets[shaft] + 6 * node, m, m * r**2 / 2, m * r**2 / 4 + m * b**2 / 12)
    rs = config["rotor_stack"]
    add_inertia("rotor_stack", offsets["rotor"] + 6, rs["mass"], rs["J_polar"], rs["J_diametral"])
    cr = config["chainring"]
    add_inertia("chainring", offsets["chainring"], cr["mass"], cr["J_polar"], cr["J_diametral"])
    h = config["housing"]
    H = MASS_BODIES.index("housing"), slice(offsets["housing"], offsets["housing"] + 6)
    parts[H[0], 0, H[1], H[1]] += np.diag([h["mass"]] * 3 + [0.0] * 3)
    parts[H[0], 1, H[1], H[1]] += np.diag([0.0] * 3 + list(h["J"]))
    positions = node_positions(config["shafts"], gears)
    centroid = np.mean([p for p in positions.values()], axis=0)
    M = mass_matrix(parts, np.ones((1, len(MASS_BODIES))), np.ones((1, len(MASS_BODIES))))[0]
    return Layout(tuple(blocks), MappingProxyType(offsets), positions, read_only(K0), read_only(M), read_only(centroid),
                  read_only(parts))


def mass_matrix(parts: np.ndarray, mass_factor: np.ndarray, inertia_factor: np.ndarray) -> np.ndarray:
    """M (n, dof, dof) = sum_b (mass_factor[:, b] M_b,translational + inertia_factor[:, b] M_b,rotational).

    ``parts`` (B, 2, dof, dof) as :attr:`Layout.mass_parts`; the factors (n, B) (1 = nominal).
    The baseline M is this sum with unit factors, so unit factors give it back bit for bit.
    """
    fm, fj = np.asarray(mass_factor, float), np.asarray(inertia_factor, float)
    M = np.zeros((fm.shape[0],) + parts.shape[2:])
    for b in range(parts.shape[0]):  # B = 10 bodies; one fixed summation order
        M += fm[:, b, None, None] * parts[b, 0] + fj[:, b, None, None] * parts[b, 1]
    return M


def build_springs(config: Mapping[str, Any], layout: Layout, gears: GearGeometry) -> Springs:
    """Directions of all connection springs: bearings (one per ball contact), meshes, freewheel
    seat, chain and housing bushing."""
    rows, group = [], []

    def add(pairs: list[tuple[np.ndarray, np.ndarray]], name: str) -> None:
        g = np.zeros(layout.n_dof)
        for index, vector in pairs:
            g[index] += vector
        rows.append(g)
        group.append(name)

    H = layout.dofs("housing")
    for shaft in SHAFTS:
        bearing = bearing_of(config, shaft)
        for node in config["shafts"][shaft]["bearings"]:
            T = layout.housing_point(layout.node_positions[(shaft, node)])
            for d in bearing.directions():
                add([(layout.dofs(shaft, node), d), (H, -d @ T)], f"bearing:{shaft}:{node}")
    for stage, ((sa, na, ga), (sb, nb, gb)) in enumerate(STAGES):
        n_vec, _ = gears.line_of_action(stage)
        arm_a, arm_b = gears.r_base[ga], gears.r_base[gb]
        add([(layout.dofs(sa, na), np.r_[n_vec, arm_a, 0, 0]), (layout.dofs(sb, nb), np.r_[-n_vec, arm_b, 0, 0])],
            f"mesh:{stage}")
    seat, C = layout.dofs("output", 1), layout.dofs("chainring")
    for dof, name in SEAT_SPRINGS:
        e = np.eye(6)[dof]
        add([(seat, e), (C, -e)], name)
    R = config["chainring"]["radius"]
    add([(C, np.r_[0.0, 0.0, -1.0, -R, 0.0, 0.0])], "chain")  # [t, r x t]: leaves at r = (0, R, 0) along t = -z
    for dof in range(6):
        add([(H, np.eye(6)[dof])], "housing")
    group_array = np.array(group)
    group_array.setflags(write=False)
    return Springs(read_only(rows), group_array)
