"""The drivetrain's tracked modal frequencies as the diagnosis's forward model.

Mode j is the baseline's j-th mode at the lowest measured torque, followed through the torques
by MAC (:func:`physics.drivetrain.modal.track_modes`); at every torque the model's modes are
matched to the baseline's by MAC. The calibration does not use shapes (measurements have
none): at every torque :func:`assign_modes` gives the measured modes the model's modes by a
Hungarian assignment on the squared standardized frequency differences, which keeps the
objective continuous in the parameters (a MAC matching jumps where modes veer).

Nuisances: the five stiffness scales of the drivetrain with informative 5 % priors centred on the
model's own scales (:func:`drivetrain_nuisances`; the reference's, all 1, are :data:`NUISANCES`);
effects act on the spring rates before the assembly
[E-bike drive units, Eq. 20] (:mod:`physics.effects.drivetrain`).
"""
from __future__ import annotations

import warnings
from functools import lru_cache

import numpy as np
from scipy.optimize import linear_sum_assignment
from threadpoolctl import threadpool_limits

from physics.drivetrain import effect_modes
from physics.drivetrain.modal import mac, track_modes, undamped_modes
from physics.drivetrain.model import DrivetrainModel
from physics.drivetrain.with_effects import effect_rates
from physics.effects import DrivetrainEffect, Parameter
from physics.effects.hooks import call_hook
from uq.diagnosis.calibration.parameters import ParameterisedForward

PRIOR_REL = 0.05  # of the model's scale: the prior's sd
# the search box, 0.5-2 times the model's scale (-10 to +20 prior sigmas): wide enough that a scale on its
# bound is a finding (the data would take it beyond any tolerance), not a wall that hides how far it would go
BOUNDS_REL = (0.5, 2.0)
NUISANCES = tuple(Parameter(name, 1.0, BOUNDS_REL, PRIOR_REL, "-") for name in
                  ("bearing_scale", "mesh_scale", "freewheel_scale", "chain_scale", "housing_scale"))
EXTRA_TRACKED = 4  # modes above the highest measured one that the tracking may hand over to


def drivetrain_nuisances(model: DrivetrainModel) -> tuple[Parameter, ...]:
    """The five stiffness scales of ``model`` as nuisances: prior mean its own scale, sd 5 % and box 0.5-2 of it
    (the reference's, :data:`NUISANCES`, exactly)."""
    return tuple(Parameter(q.name, float(v), (v * BOUNDS_REL[0], v * BOUNDS_REL[1]), v * PRIOR_REL, "-")
                 for q in NUISANCES for v in (float(getattr(model, q.name)),))


@lru_cache(maxsize=1)
def reference_drivetrain() -> DrivetrainModel:
    """One shared reference drivetrain."""
    return DrivetrainModel.reference()


class DrivetrainForward(ParameterisedForward):
    """Tracked modal frequencies (P, m torques, n_modes) for a batch of parameter vectors (P, p).

    ``model``: a DrivetrainModel (default the reference); ``nuisances``: its five scales as
    :class:`physics.effects.Parameter` (default :func:`drivetrain_nuisances` of the model).
    """

    def __init__(self, torques, n_modes: int, effects=(), model: DrivetrainModel | None = None, nuisances=None):
        model = model if model is not None else reference_drivetrain()
        super().__init__(drivetrain_nuisances(model) if nuisances is None else nuisances, effects)
        self.model = model
        self.torques = np.sort(np.asarray(torques, float))
        self.n_modes = int(n_modes)
        self.typical = self.vector.typical
        # the baseline's modes, followed by MAC from the lowest torque: mode j at every torque
        with threadpool_limits(1, "blas"):  # many small eigenproblems: one thread each is fastest
            _, phi = effect_modes(self.model, self.torques)
        n_track = self.n_modes + EXTRA_TRACKED
        order = track_modes(phi[..., :n_track], self.model.layout.M)[:, : self.n_modes]  # mass-weighted MAC
        self.reference_shapes = np.take_along_axis(phi[..., :n_track], order[:, None, :], axis=2)  # (m, dof, n_modes)

    def predict(self, theta: np.ndarray, sorted_only: bool = False) -> np.ndarray:
        """Frequencies [Hz] (P, m, n_modes) matched by MAC to the baseline's modes, or with
        ``sorted_only`` the lowest n_modes + EXTRA_TRACKED sorted ones (P, m, n_track)."""
        theta = np.atleast_2d(theta)
        P, m = len(theta), self.torques.size
        values = {name: np.repeat(theta[:, j], m) for j, name in enumerate(self.names)}
        scales = {q.name: values[q.name] for q in self.nuisances}
        params = {ev.effect.name: dict(ev.values) for ev in self.effect_values(values)}
        with threadpool_limits(1, "blas"):  # many small eigenproblems: one thread each is fastest
            lam, phi = modes(self.model, np.tile(self.torques, P), self.effects, params, **scales)
        n_track = self.n_modes + EXTRA_TRACKED
        lam = lam.reshape(P, m, -1)[..., :n_track]
        if sorted_only:
            return np.sqrt(lam) / (2 * np.pi)
        phi = phi.reshape(P, m, phi.shape[1], -1)[..., :n_track]
        # each mode is the one most like the baseline's mode j at the same torque (Hungarian on 1 - MAC)
        anchor = mac(self.reference_shapes[None], phi, self.model.layout.M)  # (P, m, n_modes, n_track)
        out = np.empty((P, m, self.n_modes))
        for r in range(P):  # small assignments, one per load point
            for t in range(m):
                _, cols = linear_sum_assignment(1.0 - anchor[r, t])
                out[r, t] = np.sqrt(lam[r, t, cols]) / (2 * np.pi)
        return out


def body_names(model) -> tuple[str, ...]:
    """The bodies of the drivetrain in the order of its DOF labels."""
    return tuple(dict.fromkeys(b for b, _ in model.dof_labels()))


def _uses_bodies(effect) -> bool:
    hook = getattr(type(effect), "bodies", None)
    return hook is not None and hook is not getattr(DrivetrainEffect, "bodies", None)


def modes(model, T, effects=(), params=None, **scales) -> tuple[np.ndarray, np.ndarray]:
    """Undamped modes with the effects acting on the rates and, through their ``bodies`` hook, on the masses.

    ``bodies(p, mass_factor, inertia_factor, body, T) -> (mass_factor, inertia_factor)``, arrays (n, B)
    of factors on each body's mass and rotational inertia, is the hook added to
    :class:`physics.effects.DrivetrainEffect` and :func:`physics.drivetrain.effect_modes`; until
    ``effect_modes`` applies it, it is applied here: a body's translational DOFs (axial, lateral,
    modal) have their mass rows and columns scaled by sqrt(mass factor), its rotational ones (torsion,
    tilt) by sqrt(inertia factor), M -> D M D, solved as D^-1 K D^-1 against M (shapes D^-1 psi).
    """
    users = [e for e in effects if _uses_bodies(e)]
    if not users or hasattr(DrivetrainEffect, "bodies"):
        return effect_modes(model, T, effects, params, **scales)
    T = np.asarray(T, float)
    k = effect_rates(model, T, effects, params, **scales)
    bodies = np.array(body_names(model))
    mass, inertia = np.ones((T.size, bodies.size)), np.ones((T.size, bodies.size))
    params = params or {}
    for e in users:
        given = params.get(e.name, {})
        p = {q.name: np.broadcast_to(np.asarray(given.get(q.name, q.neutral), float), T.shape) for q in e.parameters}
        mass, inertia = call_hook(e, "bodies", p, mass, inertia, bodies, T, shape=mass.shape)
    labels = model.dof_labels()
    col = np.array([int(np.flatnonzero(bodies == b)[0]) for b, _ in labels])
    rot = np.array([motion in ("torsion", "tilt") for _, motion in labels])
    D = np.sqrt(np.where(rot, inertia[:, col], mass[:, col]))  # (n, dof)
    K = (model.layout.K_shaft + model.springs.stiffness(k)) / (D[:, :, None] * D[:, None, :])
    lam, psi = undamped_modes(K, model.layout.M)
    return lam, psi / D[:, :, None]


def assign_modes(meas, f: np.ndarray) -> np.ndarray:
    """Sorted model mode (m, n_modes) given to each measured mode at each torque: the Hungarian
    assignment on the squared standardized differences of all its rows; ``meas`` a
    :class:`uq.diagnosis.measurements.modal.ModalMeasurements`, f (m, n_track) [Hz]."""
    n_modes = int(meas.mode.max()) + 1
    onehot = np.zeros((meas.n, len(meas.torques), n_modes))
    onehot[np.arange(meas.n), meas.condition, meas.mode] = 1.0
    z2 = ((meas.y[:, None] - f[meas.condition]) / meas.sigma[:, None]) ** 2  # (n, n_track)
    cost = np.einsum("ntj,nk->tjk", onehot, z2)
    return np.array([linear_sum_assignment(c)[1] for c in cost])


def pick_modes(meas, f: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """The model's frequency at each measured row (n,): at the row's torque, the sorted mode ``idx`` gives its
    measured mode (``f`` (m, n_track) [Hz], ``idx`` (m, n_modes) from :func:`assign_modes`)."""
    return f[meas.condition, idx[meas.condition, meas.mode]]


def note_reassigned(meas, idx: np.ndarray) -> list[str]:
    """Warn, and return, where the assignment gives a measured mode another model mode than its label says
    (the labels are read as a hint; a label swapped or shifted is matched by frequency instead)."""
    moved = sorted({(float(meas.torques[t]), int(m), int(idx[t, m])) for t, m in zip(meas.condition, meas.mode)
                    if idx[t, m] != m})
    # counted from 1, as every report counts modes (the CSV's label 0 is mode 1)
    notes = [f"mode {m + 1} at {T:g} N m matched to the model's mode {k + 1}" for T, m, k in moved]
    if notes:
        warnings.warn(f"{meas.source}: the measured mode labels were re-assigned by frequency at {len(notes)} "
                      f"(torque, mode), modes counted from 1 (the CSV's label 0 is mode 1): "
                      f"{'; '.join(notes[:4])}{'; ...' if len(notes) > 4 else ''}", stacklevel=2)
    return notes
