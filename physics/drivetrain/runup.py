"""Run-up of the drivetrain in the time domain [E-bike drive units, Secs. 2.3 and 2.4].

The rotor speed follows the linear ramp of [E-bike drive units, Eq. 25],
alpha = (2 pi / 60)(n_e - n_s)/(t_e - t_s); the brake (output) torque that keeps the ramp linear
is Eq. 26, T_out = alpha J_total + T_in / (i1 i2), with J_total of Eq. 20 (as printed:
docs/drivetrain-model.md shows that the motor torque is multiplied by i1 i2, not divided).
The vibration about the rigid rotation is the linear system M q'' + C q' + K q = B u(t) of the
load point (or with K, C updated along the run), excited by

* motor torque ripple sum_k T_k cos(k phi) at chosen rotor orders k (phi the rotor angle), applied
  to the rotor lamination stack and, as reaction on the stator, to the housing, plus optional white
  torque noise (broadband, so that a steady-state spectrum shows the resonances);
* gear-mesh transmission error e_s = sum_h e_h cos(h z phi_s) of each stage s, which loads the
  mesh spring as f = k_s e_s g_s (g_s the spring's direction over the DOFs); the mesh orders of the
  rotor are z1 and z3 / i1 = z1 z3 / z2.

Outputs ("signals"): bearing forces on the housing [N] (radial y, z and axial, summed over the balls),
the freewheel torque [N m] and the accelerations of the housing at the sensor positions of
[E-bike drive units, Fig. 4] (P2, P3, P5: on the housing at the rotor, intermediate and output
bearings) [m/s^2]; the paper's P5,z is the axial acceleration at P5 (our axis x).
"""
from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from physics.drivetrain.geometry import SHAFTS
from physics.numerics.checks import InputError, require_finite, require_in_range, require_positive
from physics.numerics.generalized_alpha import GeneralizedAlpha, IntegratorSettings, integrate

# sensor positions of [E-bike drive units, Fig. 4]: (name, shaft, interface node of the bearing seat beneath it)
# the seed's integrator: Hilber-Hughes-Taylor in Adams 2023.4 [E-bike drive units, Sec. 2.4], whose default
# ALPHA = -0.3 (Adams Solver INTEGRATOR statement; alpha_f = 0.3 in our sign, rho_inf = 0.7 / 1.3 = 0.54)
SEED_HHT_ALPHA = 0.3
SCHEMES = {"hht": lambda: GeneralizedAlpha.hht(SEED_HHT_ALPHA),
           "chung-hulbert": lambda: GeneralizedAlpha.chung_hulbert(0.8)}
SENSORS = (("P2", "rotor", 2), ("P3", "intermediate", 3), ("P5", "output", 3))
AXES = ("axial", "y", "z")


@dataclass(frozen=True)
class Ramp:
    """Linear speed ramp of the rotor from n_s at t_s to n_e at t_e (constant before and after).

    Attributes
    ----------
    n_start_rpm, n_end_rpm : float
        Rotor speeds n_s, n_e [1/min].
    t_start_s, t_end_s : float
        Start and end of the ramp [s]; the simulation runs from 0 to ``duration_s``.
    duration_s : float or None
        Simulated time [s] (default t_end_s).
    """

    n_start_rpm: float = 0.0
    n_end_rpm: float = 5000.0
    t_start_s: float = 0.0
    t_end_s: float = 10.0
    duration_s: float | None = None

    def __post_init__(self) -> None:
        require_finite(
            n_start_rpm=self.n_start_rpm, n_end_rpm=self.n_end_rpm, t_start_s=self.t_start_s, t_end_s=self.t_end_s
        )
        require_in_range("n_start_rpm", self.n_start_rpm, 0.0, np.inf, unit="1/min")
        require_in_range("n_end_rpm", self.n_end_rpm, 0.0, np.inf, unit="1/min")
        require_in_range("t_start_s", self.t_start_s, 0.0, np.inf, unit="s")
        require_in_range("t_end_s", self.t_end_s, self.t_start_s, np.inf, low_open=True, unit="s (after t_start_s)")
        if self.duration_s is not None:
            require_positive("duration_s", self.duration_s, "s")

    @classmethod
    def steady(cls, n_rpm: float, duration_s: float) -> Ramp:
        """Constant speed n [1/min] for ``duration_s`` [s]."""
        return cls(n_rpm, n_rpm, 0.0, float(duration_s))

    @property
    def alpha(self) -> float:
        """Angular acceleration of [E-bike drive units, Eq. 25] [rad/s^2]."""
        return 2 * np.pi / 60 * (self.n_end_rpm - self.n_start_rpm) / (self.t_end_s - self.t_start_s)

    @property
    def T(self) -> float:
        return float(self.t_end_s if self.duration_s is None else self.duration_s)

    def speed_rpm(self, t: np.ndarray) -> np.ndarray:
        """Rotor speed [1/min] at times t [s]."""
        tau = np.clip(np.asarray(t, float), self.t_start_s, self.t_end_s) - self.t_start_s
        return self.n_start_rpm + self.alpha * 60 / (2 * np.pi) * tau

    def angle(self, t: np.ndarray) -> np.ndarray:
        """Rotor angle phi(t) [rad] (phi(0) = 0): the integral of the speed."""
        t = np.asarray(t, float)
        w0 = 2 * np.pi * self.n_start_rpm / 60
        before = np.minimum(t, self.t_start_s)
        ramp = np.clip(t, self.t_start_s, self.t_end_s) - self.t_start_s
        after = np.maximum(t - self.t_end_s, 0.0)
        return (
            w0 * (before + ramp + after)
            + 0.5 * self.alpha * ramp**2
            + self.alpha * (self.t_end_s - self.t_start_s) * after
        )


def output_torque_eq26(alpha: float, J_total: float, T_in: float, i1: float, i2: float) -> float:
    """Brake torque of [E-bike drive units, Eq. 26] as printed, T_out = alpha J_total + T_in / (i1 i2) [N m].

    The printed equation divides the motor torque by the reduction where statics multiplies it
    (T_out = i1 i2 T_in at alpha = 0; docs/drivetrain-model.md); kept as printed for comparison.
    """
    return alpha * J_total + T_in / (i1 * i2)


@dataclass(frozen=True)
class Excitation:
    """Forcing of the run-up.

    Attributes
    ----------
    motor_orders : tuple of float
        Rotor orders of the motor torque ripple [-].
    motor_ripple_Nm : tuple of float
        Ripple amplitude of each order [N m] (one value for all).
    transmission_error_m : float
        First-harmonic amplitude of each mesh's transmission error [m]; harmonic h has e / h.
    mesh_harmonics : int
        Number of mesh harmonics per stage.
    noise_Nm : float
        Standard deviation of a white motor-torque noise sampled at the output rate [N m].
    """

    motor_orders: tuple[float, ...] = (1.0, 2.0, 6.0, 12.0, 24.0)
    motor_ripple_Nm: tuple[float, ...] = (0.02,)
    transmission_error_m: float = 0.5e-6
    mesh_harmonics: int = 2
    noise_Nm: float = 0.0

    def __post_init__(self) -> None:
        orders, ripple = np.asarray(self.motor_orders, float), np.asarray(self.motor_ripple_Nm, float)
        require_positive("motor_orders", orders)
        require_in_range("motor_ripple_Nm", ripple, 0.0, np.inf, unit="N m")
        if ripple.size not in (1, orders.size):
            raise InputError(
                f"motor_ripple_Nm needs 1 or {orders.size} values (one per motor order); got {ripple.size}"
            )
        require_in_range("transmission_error_m", self.transmission_error_m, 0.0, 1e-3, unit="m")
        require_in_range("noise_Nm", self.noise_Nm, 0.0, np.inf, unit="N m")
        if int(self.mesh_harmonics) != self.mesh_harmonics or self.mesh_harmonics < 0:
            raise InputError(f"mesh_harmonics must be an integer >= 0; got {self.mesh_harmonics}")

    def orders(self, mesh_orders: Mapping[str, float]) -> pd.DataFrame:
        """All excited rotor orders: columns source, order, amplitude (N m or m)."""
        ripple = np.broadcast_to(np.asarray(self.motor_ripple_Nm, float), (len(self.motor_orders),))
        rows = [("motor", float(k), float(a)) for k, a in zip(self.motor_orders, ripple)]
        for name, base in mesh_orders.items():
            rows += [
                (name, h * float(base), self.transmission_error_m / h) for h in range(1, int(self.mesh_harmonics) + 1)
            ]
        return pd.DataFrame(rows, columns=["source", "order", "amplitude"])


@dataclass(frozen=True)
class LinearDrive:
    """A linear drivetrain at a load point with named inputs and outputs.

    Attributes
    ----------
    M, C, K : arrays (dof, dof)
        Mass, damping, stiffness.
    B : array (dof, n_in)
        Input matrix; column ``"motor"`` is a unit motor torque [N m], columns ``"mesh:s"`` a unit
        transmission error [m] of stage s.
    input_names : tuple of str
    observe : array (p, dof)
        Output rows; an output is P q (``output_from`` "q") or P q'' ("a").
    output_names, output_from : tuples of str (p,)
    mesh_orders : mapping
        Fundamental rotor order of each mesh input.
    torque_Nm : float
        Output torque of the load point [N m] (nan if not a drivetrain).
    J_total : float
        Inertia of the rigid gear train at the rotor [kg m^2], [E-bike drive units, Eq. 20]
        (:func:`physics.drivetrain.torsion.total_inertia`; nan if not a drivetrain): with the
        ramp's acceleration it gives the brake torque of Eq. 26.
    """

    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    B: np.ndarray
    input_names: tuple[str, ...]
    observe: np.ndarray
    output_names: tuple[str, ...]
    output_from: tuple[str, ...]
    mesh_orders: Mapping[str, float] = field(default_factory=dict)
    torque_Nm: float = float("nan")
    J_total: float = float("nan")

    def __post_init__(self) -> None:
        n = self.M.shape[0]
        if self.B.shape != (n, len(self.input_names)):
            raise InputError(
                f"B must be ({n}, {len(self.input_names)}) for inputs {self.input_names}; got {self.B.shape}"
            )
        if self.observe.shape[0] != len(self.output_names) or len(self.output_from) != len(self.output_names):
            raise InputError("observe, output_names and output_from must have one row/entry per output")
        bad = set(self.output_from) - {"q", "a"}
        if bad:
            raise InputError(f"output_from entries must be 'q' or 'a'; got {sorted(bad)}")
        if "motor" not in self.input_names:
            raise InputError(f"the inputs need a 'motor' column; got {self.input_names}")
        missing = set(self.mesh_orders) - set(self.input_names)
        if missing:
            raise InputError(f"mesh_orders names inputs that B lacks: {sorted(missing)}")


def drivetrain_drive(model, torque_Nm: float) -> LinearDrive:
    """The :class:`LinearDrive` of a ``physics.drivetrain.DrivetrainModel`` at the output torque [N m]."""
    asm = model.assemble(float(torque_Nm))
    k, _ = model.spring_rates(float(torque_Nm))
    k = k[0]
    springs, lay = model.springs, model.layout
    G = springs.G
    n = lay.n_dof
    H = lay.dofs("housing")
    B = np.zeros((n, 3))
    B[lay.dofs("rotor", 1)[3], 0] = 1.0  # motor torque on the lamination stack (node 1) about x
    B[H[3], 0] = -1.0  # its reaction on the stator / housing
    for s in range(2):
        (index,) = springs.columns(f"mesh:{s}")
        B[:, 1 + s] = k[index] * G[index]
    rows, names, source = [], [], []
    for shaft in SHAFTS:
        d = model.bearing(shaft).directions()[
            :, :3
        ]  # (2 Z, 3): axial, y, z components of each ball's contact direction
        for node in model.config["shafts"][shaft]["bearings"]:
            sel = springs.columns(f"bearing:{shaft}:{node}")
            F = (d * k[sel, None]).T @ G[sel]  # (3, dof): resultant ball force on the outer ring
            for axis, row in zip(AXES, F):
                rows.append(row)
                names.append(f"bearing:{shaft}:{node}:{axis}")
                source.append("q")
    (fw,) = springs.columns("freewheel")
    rows.append(k[fw] * G[fw])
    names.append("freewheel_torque")
    source.append("q")
    for name, shaft, node in SENSORS:
        T = lay.housing_point(lay.node_positions[(shaft, node)])
        for axis, row in zip(AXES, T[:3]):
            full = np.zeros(n)
            full[H] = row
            rows.append(full)
            names.append(f"{name}:{axis}")
            source.append("a")
    return LinearDrive(
        M=asm.M, C=asm.C[0], K=asm.K[0], B=B, input_names=("motor", "mesh:0", "mesh:1"),
        observe=np.array(rows), output_names=tuple(names), output_from=tuple(source),
        mesh_orders=dict(model.gear_geometry.mesh_orders), torque_Nm=float(torque_Nm), J_total=model.total_inertia,
    )


def drivetrain_schedule(
    model, torques_Nm: np.ndarray, times_s: np.ndarray
) -> Callable[[float], tuple[np.ndarray, np.ndarray]]:
    """``schedule(t) -> (K, C)`` of the drivetrain along a torque history, linear between table points.

    torques_Nm, times_s : arrays (n,) with increasing times [s]; K and C are assembled once at
    the n torques and interpolated in time (the input matrix stays that of the first load point).
    """
    T, t = np.asarray(torques_Nm, float), np.asarray(times_s, float)
    if T.shape != t.shape or T.ndim != 1 or T.size < 2 or np.any(np.diff(t) <= 0):
        raise InputError("torques_Nm and times_s must be equal-length 1-D arrays (>= 2) with increasing times")
    asm = model.assemble(T)

    def schedule(time: float) -> tuple[np.ndarray, np.ndarray]:
        j = int(np.clip(np.searchsorted(t, time) - 1, 0, t.size - 2))
        w = float(np.clip((time - t[j]) / (t[j + 1] - t[j]), 0.0, 1.0))
        return (1 - w) * asm.K[j] + w * asm.K[j + 1], (1 - w) * asm.C[j] + w * asm.C[j + 1]

    return schedule


@dataclass(frozen=True)
class RunUp:
    """Simulated signals of a run-up.

    Attributes
    ----------
    t : array (n_t,)
        Output times [s].
    speed_rpm, angle_rad : arrays (n_t,)
        Rotor speed [1/min] and angle [rad].
    signals : array (n_t, p)
        The drive's outputs (bearing forces [N], freewheel torque [N m], accelerations [m/s^2]).
    names : tuple of str (p,)
    orders : DataFrame
        The excited rotor orders (``Excitation.orders``).
    torque_Nm : float
        Output torque of the load point [N m].
    """

    t: np.ndarray
    speed_rpm: np.ndarray
    angle_rad: np.ndarray
    signals: np.ndarray
    names: tuple[str, ...]
    orders: pd.DataFrame
    torque_Nm: float

    @property
    def fs_Hz(self) -> float:
        return 1.0 / (self.t[1] - self.t[0])

    def signal(self, name: str) -> np.ndarray:
        if name not in self.names:
            raise InputError(f"no signal {name!r}; available: {', '.join(self.names)}")
        return self.signals[:, self.names.index(name)]

    def to_frame(self) -> pd.DataFrame:
        frame = pd.DataFrame(self.signals, columns=list(self.names))
        frame.insert(0, "speed_rpm", self.speed_rpm)
        frame.insert(0, "t_s", self.t)
        return frame


def resolve_scheme(scheme: GeneralizedAlpha | str | None) -> GeneralizedAlpha:
    """The integrator: None -> the seed's HHT-alpha, a name of :data:`SCHEMES`, or a GeneralizedAlpha as given."""
    if scheme is None:
        scheme = "hht"
    if isinstance(scheme, str):
        if scheme not in SCHEMES:
            raise InputError(f"scheme {scheme!r}; give one of {sorted(SCHEMES)} or a GeneralizedAlpha")
        return SCHEMES[scheme]()
    return scheme


def simulate_runup(
    drive: LinearDrive,
    ramp: Ramp,
    excitation: Excitation = Excitation(),
    *,
    fs_Hz: float = 20_000.0,
    substeps: int = 16,
    scheme: GeneralizedAlpha | str | None = None,
    schedule: Callable[[float], tuple[np.ndarray, np.ndarray]] | None = None,
    update_s: float | None = 0.01,
    seed=None,
    progress: bool = False,
) -> RunUp:
    """Integrate the drive over the ramp and return its output signals at ``fs_Hz``.

    Parameters
    ----------
    drive : LinearDrive
    ramp : Ramp
    excitation : Excitation
    fs_Hz : float
        Output sampling rate [Hz] (the paper's simulation: 20 kHz).
    substeps : int
        Integration steps per output sample (h = 1 / (fs substeps)); 16 keeps the period error
        (omega h)^2 / 12 of a 5 kHz mode below 0.1 %; the cost per output sample hardly depends on it.
    scheme : GeneralizedAlpha or str
        Default HHT-alpha with alpha = 0.3 as the seed (:data:`SEED_HHT_ALPHA`); ``"chung-hulbert"``
        (rho_inf = 0.8) or any :class:`GeneralizedAlpha`. Both damp a 5 kHz mode
        at h = 1 / 320 kHz by less than 2e-5 of critical (``GeneralizedAlpha.algorithmic_properties``).
    schedule : callable, optional
        K, C along the run (see :func:`drivetrain_schedule`).
    update_s : float or None
        With a schedule: K, C are held for this long [s] (one factorisation each); None updates
        them at every output sample with plain steps (slow, the reference).
    seed : int, Generator or None
        Seed of the torque noise.
    progress : bool
        Show a tqdm progress bar of the time steps.
    """
    require_positive("fs_Hz", fs_Hz, "Hz")
    scheme = resolve_scheme(scheme)
    n_out = int(round(ramp.T * fs_Hz)) + 1
    table = excitation.orders(drive.mesh_orders)
    route = np.zeros((len(table), len(drive.input_names)))  # order k -> its input column
    route[np.arange(len(table)), [drive.input_names.index(s) for s in table["source"]]] = 1.0
    order, amp = table["order"].to_numpy(), table["amplitude"].to_numpy()
    noise = None
    if excitation.noise_Nm > 0:
        noise = np.random.default_rng(seed).normal(0.0, excitation.noise_Nm, n_out + 1)
    motor = drive.input_names.index("motor")

    def inputs(t: np.ndarray) -> np.ndarray:
        u = (amp * np.cos(np.multiply.outer(ramp.angle(t), order))) @ route  # (n, n_in)
        if noise is not None:
            u[:, motor] += np.interp(t * fs_Hz, np.arange(noise.size), noise)
        return u

    response = integrate(
        drive.M, drive.C, drive.K, drive.B, inputs, 1.0 / fs_Hz, n_out, schedule=schedule,
        settings=IntegratorSettings(
            substeps=substeps, scheme=scheme, observe=drive.observe, progress=progress,
            update_every=None if (schedule is None or update_s is None) else max(1, int(round(update_s * fs_Hz))),
        ),
    )
    from_a = np.array([s == "a" for s in drive.output_from])
    signals = np.where(from_a, response.a, response.q)
    return RunUp(
        t=response.t, speed_rpm=ramp.speed_rpm(response.t), angle_rad=ramp.angle(response.t),
        signals=signals, names=drive.output_names, orders=table, torque_Nm=drive.torque_Nm,
    )
