"""The reduced e-bike drivetrain (seed 001): three Craig-Bampton shafts, gears, bearings,
freewheel, clutch, slide bearing, chain and a housing on a bushing.

Coordinates: the reduced DOFs of the rotor, intermediate and output shafts (6 per interface
node plus the fixed-interface modal coordinates), then the chainring body (6) and the housing
(6). Every connection is a sum of rank-one springs k_s g_s g_s^T with a constant direction
g_s over the global DOFs and a load-dependent rate k_s(T), so for a batch of n load points

    K(T) = K_shafts + G^T diag(k(T)) G,   C(T) = beta_shaft K_shafts + G^T diag(beta k(T)) G,

assembled for all n at once (arrays (n, dof, dof)). The static load distribution follows
from the output torque T: motor torque T / i_total, tooth forces along the lines of action,
chain pull T / R_chainring, bearing loads from each shaft's statics on its two bearings.
The reference geometry is ``reference.toml`` next to this module.
"""
from __future__ import annotations

import tomllib
from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path
from types import MappingProxyType
from typing import Any, Mapping

import numpy as np

from physics.drivetrain.beam import BeamSection, ShaftMesh
from physics.drivetrain.components import (
    BallBearing,
    Bushing,
    StiffnessCurve,
    contact_tangent_stiffness,
    mesh_stiffness_per_width,
)
from physics.drivetrain.craig_bampton import craig_bampton, node_dofs
from physics.numerics.checks import require_in_range, require_positive

REFERENCE_TOML = Path(__file__).with_name("reference.toml")
SHAFTS = ("rotor", "intermediate", "output")
# parameters that scale groups of connection stiffnesses (datasets sample them)
SCALES = ("bearing_scale", "mesh_scale", "freewheel_scale", "chain_scale", "housing_scale")


def _freeze(obj: Any) -> Any:
    if isinstance(obj, dict):
        return MappingProxyType({k: _freeze(v) for k, v in obj.items()})
    if isinstance(obj, list):
        return tuple(_freeze(v) for v in obj)
    return obj


def _skew(r: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


@dataclass(frozen=True)
class Assembly:
    """Matrices of a batch of load points.

    Attributes
    ----------
    K, C : arrays (n, dof, dof)
        Linearised stiffness [N/m ...] and damping [N s/m ...].
    M : array (dof, dof)
        Mass (load independent).
    K_shaft : array (dof, dof)
        The Craig-Bampton shaft stiffness alone (for the energy split into flexible / rigid).
    torque_Nm : array (n,)
        Output torque of each load point [N m].
    """

    K: np.ndarray
    C: np.ndarray
    M: np.ndarray
    K_shaft: np.ndarray
    torque_Nm: np.ndarray


@dataclass(frozen=True)
class DrivetrainModel:
    """Reduced drivetrain at a load point; ``DrivetrainModel.reference()`` is the recorded configuration.

    Attributes
    ----------
    config : mapping
        The geometry and curves (``reference.toml`` layout), read only.
    bearing_scale, mesh_scale, freewheel_scale, chain_scale, housing_scale : float
        Multipliers of the ball contact, tooth mesh, freewheel (with clutch), chain and bushing
        stiffnesses [-] (1 = reference); arrays of these enter through ``assemble``.
    shaft_E_scale : float
        Multiplier of the shafts' Young's modulus (large values make the shafts rigid).
    """

    config: Mapping[str, Any] = field(repr=False)
    bearing_scale: float = 1.0
    mesh_scale: float = 1.0
    freewheel_scale: float = 1.0
    chain_scale: float = 1.0
    housing_scale: float = 1.0
    shaft_E_scale: float = 1.0

    def __post_init__(self) -> None:
        for name in SCALES + ("shaft_E_scale",):
            require_positive(name, getattr(self, name))

    # ---------------------------------------------------------------- construction
    @classmethod
    def from_toml(cls, path: str | Path) -> "DrivetrainModel":
        with open(path, "rb") as handle:
            return cls(config=_freeze(tomllib.load(handle)))

    @classmethod
    def reference(cls) -> "DrivetrainModel":
        """The configuration of ``reference.toml`` (meets the targets of drivetrain-model.md)."""
        return cls.from_toml(REFERENCE_TOML)

    def with_(self, **changes: Any) -> "DrivetrainModel":
        return replace(self, **changes)

    # ---------------------------------------------------------------- geometry
    @cached_property
    def gear_geometry(self) -> dict[str, np.ndarray]:
        g = self.config["gears"]
        z = np.asarray(g["z"], float)
        r = np.asarray(g["module"], float) * z / 2
        alpha = np.deg2rad(g["pressure_angle_deg"])
        c_rotor = np.zeros(2)
        c_inter = c_rotor + np.array([r[0] + r[1], 0.0])
        angle = np.deg2rad(g["stage2_angle_deg"])
        c_out = c_inter + (r[2] + r[3]) * np.array([np.cos(angle), np.sin(angle)])
        return {"z": z, "r": r, "r_base": r * np.cos(alpha), "alpha": alpha, "centres": np.stack([c_rotor, c_inter, c_out])}

    @property
    def ratios(self) -> tuple[float, float]:
        """Stage ratios i1 = z2 / z1 and i2 = z4 / z3 (Eq. 18)."""
        z = self.gear_geometry["z"]
        return float(z[1] / z[0]), float(z[3] / z[2])

    @property
    def i_total(self) -> float:
        i1, i2 = self.ratios
        return i1 * i2

    @property
    def torque_range(self) -> tuple[float, float]:
        low, high = self.config["load"]["torque_range"]
        return float(low), float(high)

    @property
    def valid_torque_range(self) -> tuple[float, float]:
        """Output torques [N m] covered by the freewheel curve and (through T / R) the chain curve."""
        fw, ch = self.curves["freewheel"], self.curves["chain"]
        R = self.config["chainring"]["radius"]
        return max(fw.load[0], ch.load[0] * R), min(fw.load[-1], ch.load[-1] * R)

    @cached_property
    def curves(self) -> dict[str, StiffnessCurve]:
        fw, ch = self.config["freewheel"], self.config["chain"]
        return {
            "freewheel": StiffnessCurve("freewheel", tuple(fw["torque"]), tuple(fw["stiffness"]), "N m"),
            "chain": StiffnessCurve("chain", tuple(ch["tension"]), tuple(ch["stiffness"]), "N"),
        }

    @cached_property
    def layout(self) -> dict[str, Any]:
        """Shaft reductions, DOF offsets, node positions and rigid inertias (load independent)."""
        mat, red = self.config["material"], self.config["reduction"]
        gg = self.gear_geometry
        blocks, offsets, node_pos, start = [], {}, {}, 0
        for k, name in enumerate(SHAFTS):
            spec = self.config["shafts"][name]
            xi = np.asarray(spec["x"], float)
            x = np.unique(np.r_[np.linspace(xi[0], xi[-1], int(red["n_elements"]) + 1), xi])
            section = BeamSection(spec["d"], spec["d_inner"], mat["E"] * self.shaft_E_scale, mat["nu"], mat["rho"])
            mesh = ShaftMesh(x, (section,) * (x.size - 1), bool(red["timoshenko"]))
            Kf, Mf = mesh.matrices()
            nodes = np.array([mesh.node_at(v) for v in xi])
            cb = craig_bampton(Kf, Mf, node_dofs(nodes), int(red["n_modes"]))
            blocks.append(cb)
            offsets[name] = start
            for j, v in enumerate(xi):
                node_pos[(name, j)] = np.r_[v, gg["centres"][k]]
            start += cb.K.shape[0]
        offsets["chainring"], offsets["housing"] = start, start + 6
        n = start + 12
        K0 = np.zeros((n, n))
        M = np.zeros((n, n))
        for name, cb in zip(SHAFTS, blocks):
            sl = slice(offsets[name], offsets[name] + cb.K.shape[0])
            K0[sl, sl] = cb.K
            M[sl, sl] = cb.M
        rho = mat["rho"]
        g = self.config["gears"]

        def add_inertia(index: int, mass: float, J_polar: float, J_diametral: float) -> None:
            M[index : index + 6, index : index + 6] += np.diag([mass, mass, mass, J_polar, J_diametral, J_diametral])

        # gears as rigid discs (solidity: share of a solid disc's mass), on their shaft nodes
        for gear, (shaft, node) in enumerate((("rotor", 3), ("intermediate", 2), ("intermediate", 1), ("output", 2))):
            r, b = gg["r"][gear], g["face_width"][gear]
            m = g["solidity"][gear] * rho * np.pi * r**2 * b
            add_inertia(offsets[shaft] + 6 * node, m, m * r**2 / 2, m * r**2 / 4 + m * b**2 / 12)
        rs = self.config["rotor_stack"]
        add_inertia(offsets["rotor"] + 6, rs["mass"], rs["J_polar"], rs["J_diametral"])
        cr = self.config["chainring"]
        add_inertia(offsets["chainring"], cr["mass"], cr["J_polar"], cr["J_diametral"])
        h = self.config["housing"]
        M[offsets["housing"] : offsets["housing"] + 6, offsets["housing"] : offsets["housing"] + 6] += np.diag(
            [h["mass"]] * 3 + list(h["J"])
        )
        node_pos[("chainring", 0)] = node_pos[("output", 1)].copy()
        centroid = np.mean([p for p in node_pos.values()], axis=0)
        return {"blocks": blocks, "offsets": offsets, "node_pos": node_pos, "n": n, "K0": K0, "M": M, "housing_at": centroid}

    @property
    def n_dof(self) -> int:
        return int(self.layout["n"])

    def dofs_of(self, shaft: str, node: int) -> np.ndarray:
        """Global DOF indices of an interface node (or of a rigid body with node 0)."""
        return self.layout["offsets"][shaft] + 6 * node + np.arange(6)

    def housing_point(self, point: np.ndarray) -> np.ndarray:
        """(6, 6) map from the housing DOFs to the motion of a housing point: u + theta x r."""
        r = point - self.layout["housing_at"]
        T = np.eye(6)
        T[:3, 3:] = -_skew(r)
        return T

    # ---------------------------------------------------------------- springs
    @cached_property
    def springs(self) -> dict[str, Any]:
        """Constant spring directions G (S, dof) and the group each spring belongs to."""
        lay, gg = self.layout, self.gear_geometry
        n = lay["n"]
        rows, group = [], []

        def add(pairs: list[tuple[np.ndarray, np.ndarray]], name: str) -> None:
            g = np.zeros(n)
            for index, vector in pairs:
                g[index] += vector
            rows.append(g)
            group.append(name)

        H = lay["offsets"]["housing"] + np.arange(6)
        for shaft in SHAFTS:
            bearing = self.bearing(shaft)
            for node in self.config["shafts"][shaft]["bearings"]:
                T = self.housing_point(lay["node_pos"][(shaft, node)])
                for d in bearing.directions():
                    add([(self.dofs_of(shaft, node), d), (H, -d @ T)], f"bearing:{shaft}:{node}")
        for stage, ((sa, na, ga), (sb, nb, gb)) in enumerate(
            ((("rotor", 3, 0), ("intermediate", 2, 1)), (("intermediate", 1, 2), ("output", 2, 3)))
        ):
            n_vec, _ = self._line_of_action(stage)
            arm_a, arm_b = gg["r_base"][ga], gg["r_base"][gb]
            add([(self.dofs_of(sa, na), np.r_[n_vec, arm_a, 0, 0]), (self.dofs_of(sb, nb), np.r_[-n_vec, arm_b, 0, 0])], f"mesh:{stage}")
        O, C = self.dofs_of("output", 1), self.dofs_of("chainring", 0)
        for dof, name in ((3, "freewheel"), (0, "freewheel_axial"), (4, "freewheel_tilt"), (5, "freewheel_tilt"), (1, "slide_bearing"), (2, "slide_bearing")):
            e = np.eye(6)[dof]
            add([(O, e), (C, -e)], name)
        R = self.config["chainring"]["radius"]
        add([(C, np.r_[0.0, 0.0, -1.0, -R, 0.0, 0.0])], "chain")  # [t, r x t]: leaves at r = (0, R, 0) along t = -z
        for dof in range(6):
            add([(H, np.eye(6)[dof])], "housing")
        return {"G": np.array(rows), "group": np.array(group)}

    def bearing(self, shaft: str) -> BallBearing:
        b = self.config["bearings"][shaft]
        return BallBearing(Z=int(b["Z"]), D_w=b["D_w"], d_m=b["d_m"], alpha_deg=b["alpha_deg"], preload_N=b["preload_N"])

    def _line_of_action(self, stage: int) -> tuple[np.ndarray, np.ndarray]:
        """Unit line of action (3,) pushing the driven gear away, and the pitch point offset (2,)."""
        gg = self.gear_geometry
        c = gg["centres"]
        e = (c[stage + 1] - c[stage]) / np.linalg.norm(c[stage + 1] - c[stage])
        tau = np.array([-e[1], e[0]])
        n2 = np.cos(gg["alpha"]) * tau + np.sin(gg["alpha"]) * e
        return np.r_[0.0, n2], e

    # ---------------------------------------------------------------- static load
    def static_loads(self, torque_Nm: np.ndarray) -> dict[str, np.ndarray]:
        """Static load distribution at output torques T [N m], arrays (n,) or (n, 2) / (n, 3).

        Returns tooth normal forces and loads per face width of both meshes, the chain tension,
        the freewheel torque, and the radial load (y, z) on each bearing (shaft statics on two supports).
        """
        T = np.atleast_1d(np.asarray(torque_Nm, float))
        low, high = self.valid_torque_range
        require_in_range("torque_Nm", T, low, high, unit="N m (the range of the freewheel and chain curves)")
        gg, g = self.gear_geometry, self.config["gears"]
        i1, _ = self.ratios
        T_motor = T / self.i_total
        F = np.stack([T_motor / gg["r_base"][0], T_motor * i1 / gg["r_base"][2]], -1)  # (n, 2)
        w = F / np.asarray(g["face_width"], float)[[0, 2]]
        R = self.config["chainring"]["radius"]
        tension = T / R
        n1, _ = self._line_of_action(0)
        n2, _ = self._line_of_action(1)
        # transverse forces on each shaft: (x, force (n, 3))
        chain_dir = np.array([0.0, 0.0, -1.0])
        xs = {s: np.asarray(self.config["shafts"][s]["x"], float) for s in SHAFTS}
        forces = {
            "rotor": [(xs["rotor"][3], -F[:, :1] * n1)],
            "intermediate": [(xs["intermediate"][2], F[:, :1] * n1), (xs["intermediate"][1], -F[:, 1:] * n2)],
            "output": [(xs["output"][2], F[:, 1:] * n2), (xs["output"][1], tension[:, None] * chain_dir)],
        }
        out = {"tooth_force_N": F, "load_per_width_N_per_m": w, "chain_tension_N": tension, "freewheel_torque_Nm": T}
        for shaft in SHAFTS:
            a, b = (xs[shaft][k] for k in self.config["shafts"][shaft]["bearings"])
            load_a = sum(f * (b - x) / (b - a) for x, f in forces[shaft])
            load_b = sum(f * (x - a) / (b - a) for x, f in forces[shaft])
            out[f"bearing_load_N:{shaft}"] = np.stack([load_a[:, 1:], load_b[:, 1:]], 1)  # (n, 2 bearings, yz)
        return out

    def spring_rates(self, torque_Nm, **scales) -> tuple[np.ndarray, np.ndarray]:
        """Rates k_s (n, S) of all springs at the load points and their damping factors beta_s (S,)."""
        T = np.atleast_1d(np.asarray(torque_Nm, float))
        sc = {name: np.broadcast_to(np.asarray(scales.get(name, getattr(self, name)), float), T.shape) for name in SCALES}
        for name, value in sc.items():
            require_positive(name, value)
        loads = self.static_loads(T)
        group = self.springs["group"]
        k = np.zeros((T.size, group.size))
        cols = {}
        for s, name in enumerate(group):
            cols.setdefault(name, []).append(s)
        for shaft in SHAFTS:
            bearing = self.bearing(shaft)
            for j, node in enumerate(self.config["shafts"][shaft]["bearings"]):
                load = loads[f"bearing_load_N:{shaft}"][:, j]
                _, kb = bearing.solve(load[:, 0], load[:, 1])
                k[:, cols[f"bearing:{shaft}:{node}"]] = kb * sc["bearing_scale"][:, None]
        g = self.config["gears"]
        for stage in range(2):
            c = mesh_stiffness_per_width(loads["load_per_width_N_per_m"][:, stage], g["mesh_c_max"], g["mesh_w_ref"])
            k[:, cols[f"mesh:{stage}"][0]] = c * g["face_width"][2 * stage] * sc["mesh_scale"]
        cl = self.config["clutch"]
        claw = T / (cl["n_claws"] * cl["radius"])
        k_clutch = contact_tangent_stiffness(claw, cl["k"], cl["b"]) * cl["n_claws"] * cl["radius"] ** 2
        k_fw = self.curves["freewheel"](T)
        k[:, cols["freewheel"][0]] = sc["freewheel_scale"] / (1 / k_fw + 1 / k_clutch)
        fw = self.config["freewheel"]
        k[:, cols["freewheel_axial"][0]] = fw["k_axial"] * sc["freewheel_scale"]
        k[:, cols["freewheel_tilt"]] = fw["k_tilt"] * sc["freewheel_scale"][:, None]
        sb = self.config["slide_bearing"]
        k[:, cols["slide_bearing"]] = contact_tangent_stiffness(loads["chain_tension_N"], sb["k"], sb["b"])[:, None]
        k[:, cols["chain"][0]] = self.curves["chain"](loads["chain_tension_N"]) * sc["chain_scale"]
        h = self.config["housing"]
        bushing = Bushing(tuple(h["k_translation"]), tuple(h["k_rotation"]))
        k[:, cols["housing"]] = np.diag(bushing.matrix()) * sc["housing_scale"][:, None]
        damp = self.config["damping"]
        beta = np.array([damp[name.split(":")[0].replace("_axial", "").replace("_tilt", "")] for name in group])
        return k, beta

    def assemble(self, torque_Nm, **scales) -> Assembly:
        """Stacked K, C (n, dof, dof) and M at the output torques; ``scales`` as in :data:`SCALES`."""
        T = np.atleast_1d(np.asarray(torque_Nm, float))
        k, beta = self.spring_rates(T, **scales)
        G = self.springs["G"]
        lay = self.layout
        K_add = (G.T[None] * k[:, None, :]) @ G  # G^T diag(k) G for every load point
        C_add = (G.T[None] * (k * beta)[:, None, :]) @ G
        K0 = lay["K0"]
        beta_shaft = self.config["damping"]["shaft"]
        return Assembly(K=K0 + K_add, C=beta_shaft * K0 + C_add, M=lay["M"], K_shaft=K0, torque_Nm=T)

    def polar_inertias(self) -> np.ndarray:
        """J_1, J_2, J_3 [kg m^2]: each shaft with its gears and rotor stack about its own axis.

        The kinetic energy of a unit rigid rotation rx of all interface nodes of that shaft
        (the constraint modes reproduce it exactly, the modal coordinates stay zero).
        """
        lay = self.layout
        J = []
        for name, cb in zip(SHAFTS, lay["blocks"]):
            r = np.zeros(lay["n"])
            r[lay["offsets"][name] + 3 : lay["offsets"][name] + cb.n_boundary : 6] = 1.0
            J.append(r @ lay["M"] @ r)
        return np.array(J)

    def output_torsional_stiffness(self, torque_Nm, **scales) -> np.ndarray:
        """k_out [N m/rad]: freewheel and clutch in series with the chain (k_chain R^2) at the output."""
        k, _ = self.spring_rates(torque_Nm, **scales)
        group = self.springs["group"]
        R = self.config["chainring"]["radius"]
        k_fw = k[:, np.flatnonzero(group == "freewheel")[0]]
        k_ch = k[:, np.flatnonzero(group == "chain")[0]] * R**2
        return 1.0 / (1.0 / k_fw + 1.0 / k_ch)

    def torsional_relations(self, torque_Nm, **scales) -> dict[str, np.ndarray | float]:
        """Seed Eqs. 18-24: i_total, J_total at the rotor (Eq. 20), J_out (Eq. 22), k_out and its
        value at the rotor k_out / i_total^2 (Eq. 24), and f = sqrt(k_out / i^2 / J_total) / 2 pi [Hz]."""
        i1, i2 = self.ratios
        J1, J2, J3 = self.polar_inertias()
        J_total = J1 + J2 / i1**2 + J3 / (i1 * i2) ** 2
        J_out = J3 + i2**2 * J2 + (i1 * i2) ** 2 * J1
        k_out = self.output_torsional_stiffness(torque_Nm, **scales)
        k_in = k_out / (i1 * i2) ** 2
        return {
            "i_total": i1 * i2, "J_total": J_total, "J_out": J_out, "k_out": k_out, "k_in": k_in,
            "frequency_Hz": np.sqrt(k_in / J_total) / (2 * np.pi),
        }

    def flexible_dofs(self) -> np.ndarray:
        """Indices of the Craig-Bampton modal (flexible) coordinates q_f; the rest are q_r."""
        return np.array([j for j, (_, motion) in enumerate(self.dof_labels()) if motion == "modal"], dtype=int)

    def dof_labels(self) -> list[tuple[str, str]]:
        """(body, motion) of every DOF: motion in axial / lateral / torsion / tilt / modal."""
        motions = ("axial", "lateral", "lateral", "torsion", "tilt", "tilt")
        labels: list[tuple[str, str]] = []
        for name, cb in zip(SHAFTS, self.layout["blocks"]):
            labels += [(name, motions[i % 6]) for i in range(cb.n_boundary)] + [(name, "modal")] * cb.n_modes
        labels += [("chainring", m) for m in motions] + [("housing", m) for m in motions]
        return labels

    def modal(self, torque_Nm=None, *, damped: bool = True, **scales):
        """Modes at the output torque(s) T [N m]: a :class:`physics.drivetrain.modal.ModalResult`.

        A scalar torque gives one load point; an array gives a batch (leading axis n).
        """
        from physics.drivetrain.modal import modal_analysis

        if torque_Nm is None:
            raise ValueError("give torque_Nm, the output torque [N m] of the load point")
        return modal_analysis(self, torque_Nm, damped=damped, **scales)
