"""Small valid inputs for the reliability tests, each a few milliseconds to make."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from physics.rig.raw_files import write_test

FS = 5120.0  # the rig's sample rate [Hz]
MASS = 311.6  # the support's moving mass [kg]
F0 = 40.0  # excitation [Hz]
K_TRUE, C_TRUE = 2.0e7, 5.0e3  # the synthetic support [N/m], [N s/m]

HEADER = "temperature_C,force_N,frequency_Hz,stiffness_N_per_m,damping_Ns_per_m"


def raw_test(directory: Path, stem: str = "t", *, force_scale: float = 1.0, disp_scale: float = 1.0,
             meta: dict | None = None, duration_s: float = 0.5) -> Path:
    """One raw test of a linear support z = F / (K - m w^2 + i w C), both axes, written as a file pair."""
    t = np.arange(int(duration_s * FS)) / FS
    w = 2 * np.pi * F0
    F = 1200.0
    z = F / (K_TRUE - MASS * w**2 + 1j * w * C_TRUE)
    force = F * np.cos(w * t)
    disp = np.abs(z) * np.cos(w * t + np.angle(z))
    forces = force_scale * np.column_stack([force, np.sin(w * t) * F])
    disps = disp_scale * np.column_stack([disp, np.abs(z) * np.sin(w * t + np.angle(z))])
    sidecar = {"temperature_C": 50.0, "force_N": F, "frequency_Hz": F0, "sample_rate_Hz": FS, "mass_kg": MASS,
               "phase_lag_rad": 0.0, **(meta or {})}
    return write_test(directory, stem, t, forces, disps, sidecar)


def measurements(path: Path, rows: list[str]) -> Path:
    path.write_text("\n".join([HEADER, *rows]) + "\n")
    return path


def sweep(path: Path, repeats: int = 5, seed: int = 0) -> Path:
    """One temperature, one force, five frequencies x ``repeats``: the plan that made grouped_cv divide by zero."""
    from uq.diagnosis.synthetic import hidden_effect_measurements

    cond = pd.DataFrame({"temperature_C": 50.0, "force_N": 1200.0, "frequency_Hz": [20, 40, 80, 160, 320.0]})
    hidden_effect_measurements({}, conditions=cond, repeats=repeats, seed=seed).to_csv(path, index=False)
    return path


def tiny_dataset(path: Path, n: int = 20) -> Path:
    """A twinrig dataset of a cheap analytic 'support' (K, C of T and F) on a 2-D box."""
    from uq.datasets import DatasetFile, generate
    from uq.space import ParameterSpace

    space = ParameterSpace.uniform({"temperature_C": (30.0, 100.0), "force_N": (500.0, 3200.0)})

    def model(X):
        return np.column_stack([1e7 * (1 + X[:, 1] / 3200) / (1 + X[:, 0] / 100), 3e3 * np.exp(-X[:, 0] / 50)])

    generate(model, space, n, progress=False, output_names=["stiffness_N_per_m", "damping_Ns_per_m"],
             save=DatasetFile(path=path))
    return path
