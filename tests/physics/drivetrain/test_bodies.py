"""The ``bodies`` hook: factors on each body's mass and inertia, applied by ``effect_modes``."""
from dataclasses import dataclass

import numpy as np
import pytest

from physics.drivetrain import DrivetrainModel, effect_modes
from physics.drivetrain.beam import BeamSection, element_matrices
from physics.effects import DrivetrainEffect, Parameter, catalogue, find_effect
from physics.effects.drivetrain import BODY_EFFECTS

TORQUES = np.array([2.0, 20.0, 100.0])


@pytest.fixture(scope="module")
def model():
    return DrivetrainModel.reference()


@pytest.fixture(scope="module")
def baseline(model):
    return effect_modes(model, TORQUES)


@dataclass(frozen=True)
class Uniform(DrivetrainEffect):
    """Every body's mass and inertia times a (a test effect, not the catalogue's class)."""

    name: str = "uniform"
    parameters: tuple = (Parameter("a", 1.0, (0.1, 10.0), 1.0),)

    def bodies(self, p, mass_factor, inertia_factor, body, T):
        a = p["a"][:, None]
        return mass_factor * a, inertia_factor * a


def test_mass_parts_sum_to_the_mass(model):
    parts = model.layout.mass_parts
    assert parts.shape[0] == model.bodies.size == 10
    # the parts are the mass matrix split, not an approximation of it: round-off only
    assert np.abs(parts.sum(axis=(0, 1)) - model.layout.M).max() <= 1e-12 * np.abs(model.layout.M).max()


def test_beam_mass_terms_split_exactly():
    section = BeamSection(0.02, 0.0, 210e9, 0.3, 7850.0)
    _, M = element_matrices(np.array([0.05, 0.1]), section, timoshenko=True)
    _, Mt = element_matrices(np.array([0.05, 0.1]), section, timoshenko=True, mass_terms="translational")
    _, Mr = element_matrices(np.array([0.05, 0.1]), section, timoshenko=True, mass_terms="rotational")
    assert np.abs(Mt + Mr - M).max() <= 1e-15 * np.abs(M).max()  # one sum of the same terms: round-off
    # torsion (rx, DOF 3) is all rotational: rho J L / 3 on the diagonal
    assert Mr[0, 3, 3] == pytest.approx(section.rho * section.J * 0.05 / 3, rel=1e-12)
    assert Mt[0, 3, 3] == 0.0 and Mr[0, 0, 0] == 0.0  # axial is all translational
    with pytest.raises(ValueError, match="mass_terms"):
        element_matrices(np.array([0.1]), section, mass_terms="axial")


@pytest.mark.parametrize("a", [0.5, 2.0])
def test_uniform_factor_scales_every_frequency(model, baseline, a):
    """M -> a M with K unchanged: w^2 -> w^2 / a exactly, every frequency times 1 / sqrt(a)."""
    lam0, phi0 = baseline
    lam, phi = effect_modes(model, TORQUES, (Uniform(),), {"uniform": {"a": a}})
    # batched per-point Cholesky vs the shared one: round-off; the 24 Hz mode's w^2 is ~1e-9 of the
    # largest, so its relative round-off is ~1e-9 (measured 1.2e-9): 1e-8
    np.testing.assert_allclose(np.sqrt(lam / lam0), 1 / np.sqrt(a), rtol=1e-8)
    np.testing.assert_allclose(np.abs(phi[:, :, :5]), np.abs(phi0[:, :, :5]) / np.sqrt(a), rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize("name, body, parts", [("rotor_inertia", "rotor_stack", (1,)),
                                                ("chainring_mass", "chainring", (0, 1)),
                                                ("housing_mass", "housing", (0, 1))])
def test_one_body_factor_moves_modes_as_first_order_perturbation(model, baseline, name, body, parts):
    """A factor 1 + e on one body's part M_b: d(w^2) = -e w^2 phi^T M_b phi to first order (phi
    mass normalised), so the relative shift of w^2 is -e times the body's kinetic-energy share."""
    lam0, phi0 = baseline
    eps = 1e-4
    lam, _ = effect_modes(model, TORQUES, BODY_EFFECTS, {name: {"factor": 1 + eps}})
    Mb = model.layout.mass_parts[list(model.bodies).index(body)][list(parts)].sum(axis=0)
    share = np.einsum("nim,ij,njm->nm", phi0, Mb, phi0)
    predicted = -eps * share
    rel = lam / lam0 - 1
    touched = share > 1e-3  # modes with a visible share; the others move by less than 1e-7
    # second-order remainder ~ e^2 share: 1e-3 of the first-order shift is ample
    np.testing.assert_allclose(rel[touched], predicted[touched], rtol=2e-3, atol=1e-11)
    assert np.abs(rel[~touched]).max() < 2e-7


def test_rotor_inertia_lowers_the_first_mode_as_the_one_mass_estimate(model, baseline):
    """The first mode is rotor torsion against k_in [E-bike drive units, Eq. 24]: J_total grows by
    (a - 1) J_stack, so f_1 falls about as sqrt(J_total / (J_total + (a - 1) J_stack))."""
    lam0, _ = baseline
    a = 1.3
    lam, _ = effect_modes(model, TORQUES, catalogue("drivetrain"), {"rotor_inertia": {"factor": a}})
    J_stack = model.config["rotor_stack"]["J_polar"]
    J = model.total_inertia
    expected = np.sqrt(J / (J + (a - 1) * J_stack))
    # the one-mass estimate ignores the shaft flexibility and the chainring: within 2 %
    np.testing.assert_allclose(np.sqrt(lam[:, 0] / lam0[:, 0]), expected, rtol=0.02)


def test_neutral_body_effects_bit_identical_and_bad_factor_refused(model, baseline):
    lam, _ = effect_modes(model, TORQUES, catalogue("drivetrain") + BODY_EFFECTS[1:])
    assert np.array_equal(lam, baseline[0])  # unit factors take the baseline M itself
    effect = find_effect("housing_mass", BODY_EFFECTS)
    with pytest.raises(ValueError, match="must be positive"):
        effect_modes(model, TORQUES, (effect,), {"housing_mass": {"factor": 0.0}})
    assert not DrivetrainEffect.acts_on_bodies() and effect.acts_on_bodies()
