"""The drivetrain's modes with effects acting on its spring rates and its bodies' masses.

An effect (see :mod:`physics.effects.drivetrain`) has ``name``, ``parameters`` (each with a
``name`` and a ``neutral`` value) and two hooks:

* ``rates(p, k, group, T)`` returns the spring rates k (n, S) modified at the output torques
  T (n,) for parameter values p (name -> array (n,)); the effects act in turn on the model's
  rates, before the assembly K = K_shafts + G^T diag(k) G;
* ``bodies(p, mass_factor, inertia_factor, body, T)`` returns the factors (n, B) on each body's
  translational mass and rotational inertia (1 = nominal), before the assembly
  M = sum_b (mass_factor_b M_b,translational + inertia_factor_b M_b,rotational)
  (:func:`physics.drivetrain.topology.mass_matrix`; the shafts' parts are projected on the
  nominal Craig-Bampton basis, so a uniform factor a gives exactly a M).
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from physics.drivetrain.modal import undamped_modes
from physics.drivetrain.topology import mass_matrix
from physics.effects.hooks import call_hook
from physics.numerics.checks import InputError


def _values(effect, params: Mapping, shape) -> dict:
    given = params.get(effect.name, {})
    return {q.name: np.broadcast_to(np.asarray(given.get(q.name, q.neutral), float), shape) for q in effect.parameters}


def effect_rates(model, torque_Nm, effects: Sequence[Any] = (), params: Mapping[str, Mapping] | None = None,
                 **scales) -> np.ndarray:
    """Spring rates k (n, S) of ``model`` (a DrivetrainModel) at the output torques with ``effects`` acting.

    ``params``: effect name -> parameter name -> array (n,) or float; a parameter not given is neutral.
    """
    T = np.atleast_1d(np.asarray(torque_Nm, float))
    k, _ = model.spring_rates(T, **scales)
    group = model.springs.group
    params = params or {}
    for e in effects:
        k = call_hook(e, "rates", _values(e, params, T.shape), k, group, T, shape=k.shape)
    return k


def effect_mass(model, torque_Nm, effects: Sequence[Any] = (), params: Mapping[str, Mapping] | None = None
                ) -> np.ndarray:
    """Mass matrix of ``model`` with the effects' ``bodies`` hooks acting: (dof, dof) when every factor
    is 1 (the baseline ``layout.M`` itself), else (n, dof, dof) at the output torques (n,)."""
    T = np.atleast_1d(np.asarray(torque_Nm, float))
    body = model.bodies
    fm = np.ones((T.size, body.size))
    fj = np.ones((T.size, body.size))
    params = params or {}
    for e in effects:
        fm, fj = call_hook(e, "bodies", _values(e, params, T.shape), fm, fj, body, T, shape=fm.shape)
    fm, fj = np.broadcast_to(fm, (T.size, body.size)), np.broadcast_to(fj, (T.size, body.size))
    if np.all(fm == 1.0) and np.all(fj == 1.0):
        return model.layout.M
    if not (np.all(fm > 0) and np.all(fj > 0)):
        raise InputError("a body's mass or inertia factor is not positive; the factors must be > 0")
    return mass_matrix(model.layout.mass_parts, fm, fj)


def effect_modes(model, torque_Nm, effects=(), params=None, **scales) -> tuple[np.ndarray, np.ndarray]:
    """Undamped eigenvalues w^2 (n, dof) [rad^2/s^2] and shapes (n, dof, dof) with effects acting
    on the spring rates (``rates``) and on the bodies' masses and inertias (``bodies``).

    Parameters
    ----------
    model : DrivetrainModel
    torque_Nm : array (n,)
        Output torques [N m] (a batch: several parameter sets are several tiled grids).
    effects : sequence of drivetrain effects
    params : dict effect name -> dict parameter -> array (n,) or float; default neutral
    scales : the model's scale parameters, arrays (n,) or floats
    """
    k = effect_rates(model, torque_Nm, effects, params, **scales)
    M = effect_mass(model, torque_Nm, effects, params)
    return undamped_modes(model.layout.K_shaft + model.springs.stiffness(k), M)
