"""The sweep path, the cached load-independent parts and the one-thread BLAS context of the modal analysis."""
import numpy as np
import pytest

from physics.drivetrain import DrivetrainModel, loads, modal
from physics.drivetrain.modal import modal_analysis, undamped_frequencies
from physics.drivetrain.threads import CONTROLLER, one_blas_thread


@pytest.fixture(scope="module")
def model():
    return DrivetrainModel.reference()


def test_the_sweep_gives_the_frequencies_and_shapes_of_modal_bit_for_bit(model, monkeypatch):
    # chunks of 7 load points (as CHUNK splits a long sweep), scales per point and a scalar one:
    # the same arithmetic in the same order as modal(), so equal to the last bit, not to a tolerance
    monkeypatch.setattr(modal, "CHUNK", 7)
    T = np.linspace(2.0, 100.0, 17)
    scales = {"bearing_scale": np.linspace(0.8, 1.2, 17), "chain_scale": 1.1}
    res = modal_analysis(model, T, damped=False, **scales)
    f, shapes = undamped_frequencies(model, T, **scales)
    np.testing.assert_array_equal(f, res.frequency_Hz)
    np.testing.assert_array_equal(shapes, res.shapes)
    assert f.shape == (17, model.n_dof) and shapes.shape == (17, model.n_dof, model.n_dof)
    other, _ = undamped_frequencies(model, T, bearing_scale=1.2)  # a wrong scale shows
    assert np.abs(other / f - 1).max() > 1e-3


def test_the_kept_parts_are_those_built_anew(model):
    T = np.array([2.0, 37.0, 100.0])
    np.testing.assert_array_equal(model.stiffness(T), model.assemble(T).K)
    sc = loads.resolve_scales({name: 1.0 for name in loads.SCALES}, {"mesh_scale": 0.9}, T.shape)
    kept = loads.spring_rates(model.config, model.gear_geometry, model.springs, T, sc, model.rate_constants)
    fresh = loads.spring_rates(model.config, model.gear_geometry, model.springs, T, sc)
    for a, b in zip(kept, fresh):
        np.testing.assert_array_equal(a, b)
    kept[1][:] = 0.0  # the damping factors handed out are a copy: the kept ones stay
    assert np.all(model.spring_rates(T)[1] > 0)
    L = np.linalg.cholesky(model.layout.M)
    np.testing.assert_allclose(model.inverse_mass_factor @ L, np.eye(model.n_dof), atol=1e-12)


def test_one_blas_thread_sets_one_and_restores():
    before = [lib.num_threads for lib in CONTROLLER.lib_controllers]
    with one_blas_thread():
        assert [lib.num_threads for lib in CONTROLLER.lib_controllers] == [1] * len(before)
    assert [lib.num_threads for lib in CONTROLLER.lib_controllers] == before
