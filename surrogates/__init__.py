"""Surrogates of the physics models: Gaussian processes and deep ensembles, with save/load.

>>> from surrogates import GPSurrogate, EnsembleSurrogate, load

The names are imported on first use (PEP 562), so that the light helpers of this package
(:mod:`surrogates.provenance`, used by ``uq.datasets``, also on Dask workers) do not import torch
and scikit-learn. Any surrogate class does: the GP and the ensemble both compute in torch, so
loading a saved GP imports torch too. :func:`load` finds a saved surrogate's class from its
``kind`` among the subclasses of :class:`Surrogate` (see :mod:`surrogates.io`).
"""
from importlib import import_module

_EXPORTS = {
    "GPSurrogate": "surrogates.gp",
    "EnsembleSurrogate": "surrogates.ensemble",
    "MultiFidelitySurrogate": "surrogates.multifidelity",
    "load": "surrogates.io",
    "Surrogate": "surrogates.base",
    "FORMAT_VERSION": "surrogates.base",
}
__all__ = list(_EXPORTS)


def __getattr__(name):
    if name in _EXPORTS:
        return getattr(import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'surrogates' has no attribute {name!r}")


def __dir__():
    return sorted(__all__)
