"""The component-modifier chain the solvers use: active effects and their values on the batch of a solve.

:class:`ComponentModifiers` is what the network solve of :class:`physics.support.SupportModel`
and the virtual rig hold while they iterate: each method chains one hook of every active
effect (:mod:`physics.effects.base`) over the batch.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import cast

import numpy as np

from physics.effects.base import HOOKS, Effect, FilmState, effect_values
from physics.effects.hooks import call_hook, call_hook_checked_once
from physics.effects.support import SUPPORT_EFFECTS
from physics.numerics.checks import InputError, require_in_range


@dataclass(frozen=True)
class ComponentModifiers:
    """The active effects and their parameter values flattened to the batch of the solve.

    Build with :meth:`from_spec`; ``take(index)`` selects a subset of points (the iteration
    works on the unconverged points only). Each method chains the hooks of all effects, each
    call checked (:func:`physics.effects.hooks.call_hook`); :meth:`checking_once` gives the
    time-stepping variant.
    """

    effects: tuple = ()
    params: tuple = ()  # one dict name -> (n,) array per effect
    _active: dict = field(default_factory=dict)
    _checked: set | None = field(default=None, compare=False, repr=False)

    def checking_once(self, checked: set) -> ComponentModifiers:
        """The same effects with the catalogue's hooks checked at their first call only, recorded in
        ``checked`` (:func:`physics.effects.hooks.call_hook_checked_once`; a user's effect at every call)."""
        return replace(self, _checked=checked)

    def _call(self, effect, hook: str, *args):
        if self._checked is None:
            return call_hook(effect, hook, *args)
        return call_hook_checked_once(self._checked, effect, hook, *args)

    @classmethod
    def from_spec(cls, spec, shape: tuple[int, ...]) -> ComponentModifiers:
        """``spec``: a sequence of :class:`physics.effects.EffectValues` (or ``(effect, values)`` pairs).

        A name in place of an effect is looked up in the support catalogue. Values broadcast
        against the solve's batch ``shape``; missing parameters take their neutral value;
        unknown parameter names and values outside the bounds are refused.
        """
        effects, params = [], []
        for item in effect_values(spec, SUPPORT_EFFECTS):
            effect, values = cast(Effect, item.effect), item.values  # effect_values checked it
            known = {q.name: q for q in effect.parameters}
            unknown = set(values) - set(known)
            if unknown:
                raise InputError(f"effect {effect.name!r} has no parameters {sorted(unknown)}; it has {sorted(known)}")
            flat = {}
            for name, q in known.items():
                v = require_in_range(f"{effect.name}.{name}", values.get(name, q.neutral), *q.bounds, unit=q.unit)
                flat[name] = np.broadcast_to(v, shape).ravel()
            effects.append(effect)
            params.append(flat)
        return cls.from_flat(effects, params)

    def without_neutral(self) -> ComponentModifiers:
        """The same, less the effects whose parameters sit at their neutral values everywhere
        (by contract those give back the baseline, so the solve may skip them)."""
        keep = [
            (effect, p) for effect, p in zip(self.effects, self.params)
            if any(np.any(p[q.name] != q.neutral) for q in effect.parameters)
        ]
        return ComponentModifiers.from_flat([e for e, _ in keep], [p for _, p in keep])

    def reshape(self, shape) -> ComponentModifiers:
        """The same values with each parameter array reshaped (e.g. (n, 1) against a grid)."""
        params = tuple({k: v.reshape(shape) for k, v in p.items()} for p in self.params)
        return ComponentModifiers.from_flat(self.effects, params)

    def take(self, index: np.ndarray) -> ComponentModifiers:
        params = tuple({k: v[index] for k, v in p.items()} for p in self.params)
        return ComponentModifiers.from_flat(self.effects, params)

    @classmethod
    def from_flat(cls, effects, params) -> ComponentModifiers:
        active = {h: [(e, p) for e, p in zip(effects, params) if h in getattr(e, "hooks", HOOKS)] for h in HOOKS}
        return cls(tuple(effects), tuple(params), active)

    def _chain(self, hook: str, value, *args):
        for effect, p in self._active[hook]:
            value = self._call(effect, hook, p, value, *args)
        return value

    def clearance(self, c, T_f):
        return self._chain("clearance", c, T_f)

    def cage_stiffness(self, K_sc, T_s):
        return self._chain("cage_stiffness", K_sc, T_s)

    def bearing_stiffness(self, K_b, T_s):
        return self._chain("bearing_stiffness", K_b, T_s)

    def film(self, K, C, film: FilmState):
        for effect, p in self._active["film"]:
            K, C = self._call(effect, "film", p, K, C, film)
        return K, C

    def parallel(self, T_s, omega):
        K, C = 0.0, 0.0
        for effect, p in self._active["parallel"]:
            k, c = self._call(effect, "parallel", p, T_s, omega)
            K, C = K + k, C + c
        return K, C

    def added_mass(self, film: FilmState):
        m = 0.0
        for effect, p in self._active["added_mass"]:
            m = m + self._call(effect, "added_mass", p, film)
        return m

    def uses(self, hook: str) -> bool:
        return bool(self._active[hook])
