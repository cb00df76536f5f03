"""Support-model training and test sets shared by the surrogate tests."""
from physics.support.model import SupportModel
from uq.datasets import generate

MODEL = SupportModel.reference()
SPACE = MODEL.default_space()
KC = ["stiffness_N_per_m", "damping_Ns_per_m"]


def support_data(n, sampler, seed):
    """(inputs, K and C) of ``n`` points of the default space."""
    ds = generate(MODEL, SPACE, n, sampler=sampler, seed=seed, progress=False)
    return ds.inputs, ds.outputs[KC]
