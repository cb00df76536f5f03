"""Surrogates of the physics models: Gaussian processes and deep ensembles, with save/load.

>>> from surrogates import GPSurrogate, EnsembleSurrogate, load

The names are imported on first use (PEP 562), so that the light helpers of this package
(used by ``uq.datasets``, also on Dask workers) do not import torch and scikit-learn.
"""
from importlib import import_module

_EXPORTS = {
    "GPSurrogate": "surrogates.gp",
    "EnsembleSurrogate": "surrogates.ensemble",
    "load": "surrogates.base",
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
