"""The drivetrain's modes with effects acting on its spring rates.

An effect (see :mod:`physics.effects.drivetrain`) has ``name``, ``parameters`` (each with a
``name`` and a ``neutral`` value) and ``rates(p, k, group, T)``, which returns the spring rates
k (n, S) modified at the output torques T (n,) for parameter values p (name -> array (n,)).
The effects act in turn on the model's rates, before the assembly K = K_shafts + G^T diag(k) G.
"""
from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np

from physics.drivetrain.modal import undamped_modes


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
        given = params.get(e.name, {})
        p = {q.name: np.broadcast_to(np.asarray(given.get(q.name, q.neutral), float), T.shape) for q in e.parameters}
        k = e.rates(p, k, group, T)
    return k


def effect_modes(model, torque_Nm, effects=(), params=None, **scales) -> tuple[np.ndarray, np.ndarray]:
    """Undamped eigenvalues w^2 (n, dof) [rad^2/s^2] and shapes (n, dof, dof) with effects acting.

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
    return undamped_modes(model.layout.K_shaft + model.springs.stiffness(k), model.layout.M)
