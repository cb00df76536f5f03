"""Support-model training and test sets shared by the surrogate tests."""
from physics.support.model import SupportModel
from surrogates.validation import validate
from uq.datasets import generate

MODEL = SupportModel.reference()
SPACE = MODEL.default_space()
KC = ["stiffness_N_per_m", "damping_Ns_per_m"]


def support_data(n, sampler, seed):
    """(inputs, K and C) of ``n`` points of the default space."""
    ds = generate(MODEL, SPACE, n, sampler=sampler, seed=seed, progress=False)
    return ds.inputs, ds.outputs[KC]


def acceptance_metrics(surrogate, n_train):
    """Validation metrics of ``surrogate`` fitted on ``n_train`` Sobol points, on 2000 random ones."""
    X, y = support_data(n_train, "sobol", 0)
    Xt, yt = support_data(2000, "random", 2026)
    metrics = validate(surrogate.fit(X, y, space=SPACE), Xt, yt).metrics
    print(metrics.to_string())
    return metrics
