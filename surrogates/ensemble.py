"""Deep-ensemble surrogate: several torch MLPs trained together as one batched network (CPU).

The ``M`` members are one stacked network: layer ``l`` holds weights (M, a, b) and biases
(M, 1, b) and a forward pass is one batched matrix product per layer: no Python loop over
members (the batched pass costs well under M times one member's; the timings of
``benchmarks/bench_ensemble.py`` are in ``docs/surrogate-costs.md``). Each member
maps the scaled inputs (unit cube, centred to [-1, 1]) to all standardised latent outputs at once
(see :mod:`surrogates.base`), trained with Adam on mini-batches of its own order, its learning
rate halved on a plateau of its validation loss and early stopping on that loss (its best weights
are kept); a member that has stopped is frozen while the others go on. The validation split
(``val_fraction``, drawn from ``seed``) is shared by the members; their initial weights and batch
order differ.

Prediction: the ensemble mean is the members' mean; the latent variance is the spread of the
members' means (plus the mean of their predicted variances with ``nll=True``, a Gaussian
negative-log-likelihood head), multiplied per output by a calibration factor ``c^2`` chosen so
that the validation z-scores have unit mean square (``calibrate=True``; variance scaling).
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np
import pandas as pd
import torch
from torch.nn import functional

from physics.numerics.checks import InputError
from surrogates.base import Surrogate, older_save, require_saved
from surrogates.exact_gp import torch_threads
from surrogates.provenance import jsonable

ACTIVATIONS = {"silu": functional.silu, "tanh": torch.tanh, "relu": functional.relu, "gelu": functional.gelu}
ADAM = (0.9, 0.999, 1e-8)  # torch.optim.Adam's defaults: beta1, beta2, eps
DTYPES = {"float32": torch.float32, "float64": torch.float64}
TRAINING_RANGES = {"learning_rate": "> 0", "weight_decay": ">= 0", "val_fraction": "in (0, 0.5)"}


@dataclass(frozen=True, kw_only=True)
class TrainingSettings:
    """How each member of an :class:`EnsembleSurrogate` is trained (Adam, plateau halving, early stopping).

    Attributes
    ----------
    max_epochs : int
        Most passes over the training points, >= 1.
    batch_size : int
        Points per mini-batch, >= 1.
    learning_rate : float
        Adam's initial step size, > 0 (halved on a plateau of the validation loss).
    weight_decay : float
        torch.optim.Adam's L2 term, >= 0.
    patience : int
        Epochs without a better validation loss before a member stops, >= 1.
    val_fraction : float
        Share of the training points held out for early stopping and calibration, in (0, 0.5).
    """

    max_epochs: int = 400
    batch_size: int = 64
    learning_rate: float = 3e-3
    weight_decay: float = 0.0
    patience: int = 50
    val_fraction: float = 0.2

    def __post_init__(self) -> None:
        for name in ("max_epochs", "batch_size", "patience"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
                raise InputError(f"{name} = {value!r} must be an integer >= 1")
        checks = {"learning_rate": lambda v: v > 0.0, "weight_decay": lambda v: v >= 0.0,
                  "val_fraction": lambda v: 0.0 < v < 0.5}
        for name, valid in checks.items():
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.number)) or not valid(float(value)):
                raise InputError(f"{name} = {value!r} must be a number {TRAINING_RANGES[name]}")


class EnsembleSurrogate(Surrogate):
    """Deep ensemble of MLPs, trained as one batch.

    Parameters
    ----------
    n_members : int
        Ensemble size (>= 2; 5 or more recommended).
    hidden : tuple of int
        Widths of the hidden layers.
    activation : {"silu", "tanh", "relu", "gelu"}
    training : TrainingSettings
        Epochs, mini-batch size, learning rate, weight decay, patience and validation share.
    nll : bool
        Add a variance head trained with the Gaussian NLL (heteroscedastic members).
    calibrate : bool
        Scale the predictive std so that validation z-scores have unit mean square.
    transforms : "auto" or dict output -> {"log", "none"}
    seed : int
        Seed of the split, the initial weights and the batch order (same seed, same result).
    n_threads : int
        torch threads used while fitting and predicting (restored afterwards).
    dtype : {"float32", "float64"}
        Precision of the weights and of training. float32 (default) halves the arithmetic of the
        batched products; the members' accuracy is set by the optimisation, not by rounding
        (Q2 of ln K and ln C on the support model unchanged to 1e-5 against float64, see
        benchmarks/bench_ensemble.py). A saved float64 ensemble still predicts in float64.
    """

    kind = "nn"
    saved_keys = ("calibration", "epochs")

    def __init__(
        self,
        n_members: int = 5,
        hidden: tuple = (64, 64),
        activation: str = "silu",
        training: TrainingSettings = TrainingSettings(),
        nll: bool = False,
        calibrate: bool = True,
        transforms="auto",
        seed: int = 0,
        n_threads: int = 1,
        dtype: str = "float32",
    ):
        self.n_members = n_members
        self.hidden = hidden
        self.activation = activation
        self.training = training
        self.nll = nll
        self.calibrate = calibrate
        self.transforms = transforms
        self.seed = seed
        self.n_threads = n_threads
        self.dtype = dtype

    # -- network -----------------------------------------------------------------------------
    def _widths(self, d: int, k: int) -> list[int]:
        return [d, *[int(h) for h in self.hidden], 2 * k if self.nll else k]

    def _initial_weights(self, d: int, k: int, generator: torch.Generator) -> list[torch.Tensor]:
        """[W_1, b_1, W_2, b_2, ...], W (M, a, b), b (M, 1, b): torch's Linear default init."""
        M, out = int(self.n_members), []
        for a, b in zip(self._widths(d, k)[:-1], self._widths(d, k)[1:]):
            bound = 1.0 / np.sqrt(a)
            out.append(torch.empty(M, a, b, dtype=torch.float64).uniform_(-bound, bound, generator=generator))
            out.append(torch.empty(M, 1, b, dtype=torch.float64).uniform_(-bound, bound, generator=generator))
        return [w.to(DTYPES[self.dtype]) for w in out]

    def _forward(self, weights: list[torch.Tensor], x: torch.Tensor) -> torch.Tensor:
        """Outputs (M, n, k or 2k) of every member for inputs x (n, d) or (M, n, d)."""
        act = ACTIVATIONS[self.activation]
        h = x
        for i in range(0, len(weights), 2):
            h = torch.baddbmm(weights[i + 1], h.expand(len(weights[i]), *h.shape[-2:]), weights[i])
            if i < len(weights) - 2:
                h = act(h)
        return h

    def _loss(self, out: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
        """Per-member loss (M,): mean squared error, or the Gaussian NLL (torch's, eps 1e-6)."""
        k = target.shape[-1]
        if not self.nll:
            return ((out - target) ** 2).mean((-2, -1))
        var = (functional.softplus(out[..., k:]) + 1e-8).clamp_min(1e-6)
        return (0.5 * (torch.log(var) + (out[..., :k] - target) ** 2 / var)).mean((-2, -1))

    # -- fitting -----------------------------------------------------------------------------
    def fit(self, X: pd.DataFrame, y: pd.DataFrame, space=None) -> EnsembleSurrogate:
        """Fit on inputs ``X`` (n, d) and outputs ``y`` (n, k) DataFrames (see GPSurrogate.fit)."""
        if int(self.n_members) < 2:
            raise InputError(f"n_members = {self.n_members!r}: an ensemble needs at least 2 members")
        if not isinstance(self.training, TrainingSettings):
            raise InputError(f"training = {self.training!r} must be a TrainingSettings")
        if self.activation not in ACTIVATIONS:
            raise InputError(f"activation = {self.activation!r}; choose one of {sorted(ACTIVATIONS)}")
        if self.dtype not in DTYPES:
            raise InputError(f"dtype = {self.dtype!r}; choose one of {sorted(DTYPES)}")
        Z, T = self._prepare(X, y, space, self.transforms)
        rng = np.random.default_rng(self.seed)
        order = rng.permutation(len(Z))
        n_val = max(2, int(round(self.training.val_fraction * len(Z))))
        val, train = order[:n_val], order[n_val:]
        x = torch.as_tensor(2.0 * Z - 1.0, dtype=DTYPES[self.dtype])
        t = torch.as_tensor(T, dtype=DTYPES[self.dtype])
        with torch_threads(self.n_threads):
            generator = torch.Generator().manual_seed(int(rng.integers(2**62)))
            self.weights_, self.epochs_ = self._train(x[train], t[train], x[val], t[val], generator)
            self.calibration_ = np.ones(T.shape[1])
            if self.calibrate:
                mean, std = self._predict_standardised(Z[val], return_std=True)
                self.calibration_ = np.sqrt(np.mean(((T[val] - mean) / std) ** 2, axis=0))
        return self

    def _train(self, x, t, x_val, t_val, generator: torch.Generator):
        """Batched Adam with per-member learning rate, plateau halving and early stopping.

        All weights of a member are one row of a flat (M, P) tensor (the layers are views of it),
        so that an Adam step is a handful of whole-ensemble operations."""
        M, n, training = int(self.n_members), len(x), self.training
        layers = self._initial_weights(x.shape[1], t.shape[1], generator)
        shapes = [w.shape[1:] for w in layers]
        flat = torch.cat([w.reshape(M, -1) for w in layers], dim=1).requires_grad_()
        sizes = [int(np.prod(shape)) for shape in shapes]

        def unflatten(values: torch.Tensor) -> list[torch.Tensor]:
            return [part.reshape(M, *shape) for part, shape in zip(values.split(sizes, dim=1), shapes)]

        m, v = torch.zeros_like(flat), torch.zeros_like(flat)
        lr = torch.full((M, 1), float(training.learning_rate), dtype=flat.dtype)
        best = torch.full((M,), np.inf, dtype=flat.dtype)
        best_flat = flat.detach().clone()
        waited = torch.zeros(M, dtype=torch.long)
        plateau_best, plateau_wait = best.clone(), torch.zeros(M, dtype=torch.long)
        plateau_patience = max(1, int(training.patience) // 4)
        active = torch.ones(M, dtype=torch.bool)
        epochs = torch.zeros(M, dtype=torch.long)
        beta1, beta2, eps = ADAM
        step = 0
        for epoch in range(1, int(training.max_epochs) + 1):
            epochs[active] = epoch
            orders = torch.argsort(torch.rand(M, n, generator=generator), dim=1)
            step_size = lr * active[:, None]
            for batch in orders.split(int(training.batch_size), dim=1):
                loss = self._loss(self._forward(unflatten(flat), x[batch]), t[batch]).sum()  # members independent
                (grad,) = torch.autograd.grad(loss, flat)
                step += 1
                with torch.no_grad():
                    if training.weight_decay:
                        grad = grad + training.weight_decay * flat
                    m.mul_(beta1).add_(grad, alpha=1 - beta1)
                    v.mul_(beta2).addcmul_(grad, grad, value=1 - beta2)
                    denom = v.div(1 - beta2**step).sqrt_().add_(eps)
                    flat.sub_(m.div(denom).mul_(step_size / (1 - beta1**step)))
            with torch.no_grad():
                val_loss = self._loss(self._forward(unflatten(flat), x_val), t_val)
            improved = val_loss < best * (1.0 - 1e-4)
            keep = improved & active
            best_flat[keep] = flat.detach()[keep]
            best = torch.where(keep, val_loss, best)
            waited = torch.where(improved, 0, waited + 1)
            better = val_loss < plateau_best * (1.0 - 1e-4)  # ReduceLROnPlateau, mode "min", rel 1e-4
            plateau_best = torch.where(better, val_loss, plateau_best)
            plateau_wait = torch.where(better, 0, plateau_wait + 1)
            halve = plateau_wait > plateau_patience
            lr = torch.where(halve[:, None], 0.5 * lr, lr)
            plateau_wait = torch.where(halve, 0, plateau_wait)
            active &= waited < int(training.patience)
            if not active.any():
                break
        return [w.contiguous() for w in unflatten(best_flat)], epochs.tolist()

    # -- prediction --------------------------------------------------------------------------
    def member_predictions(self, Z: np.ndarray) -> np.ndarray:
        """Every member's raw outputs (M, n, k or 2k) at scaled features ``Z`` (unit cube)."""
        with torch_threads(self.n_threads), torch.no_grad():
            x = torch.as_tensor(2.0 * Z - 1.0, dtype=self.weights_[0].dtype)
            return self._forward(self.weights_, x).double().numpy()

    def _predict_standardised(self, Z: np.ndarray, return_std: bool):
        k = len(self.output_names_)
        outs = self.member_predictions(Z)
        means = outs[..., :k]
        mean = means.mean(axis=0)
        var = means.var(axis=0, ddof=1)
        if self.nll:
            var = var + (np.logaddexp(0.0, outs[..., k:]) + 1e-8).mean(axis=0)
        calibration = getattr(self, "calibration_", np.ones(k))
        return mean, np.sqrt(var) * calibration

    def _sample_standardised(self, Z: np.ndarray, n_draws: int, rng: np.random.Generator) -> np.ndarray:
        """Each draw is one member's prediction (members taken in a shuffled cycle), widened
        about the ensemble mean by the calibration factor so that the draws' spread matches the
        calibrated predictive std."""
        k = len(self.output_names_)
        outs = self.member_predictions(Z)[..., :k]
        mean = outs.mean(axis=0)
        order = np.concatenate([rng.permutation(len(outs)) for _ in range(-(-n_draws // len(outs)))])[:n_draws]
        calibration = getattr(self, "calibration_", np.ones(k))
        return mean + (outs[order] - mean) * calibration

    # -- persistence -------------------------------------------------------------------------
    def metadata(self) -> dict:
        """The contents of ``metadata.json``: the training settings saved as their fields."""
        meta = super().metadata()
        meta["params"]["training"] = jsonable(asdict(self.training))
        return meta

    @classmethod
    def from_saved(cls, meta: dict, folder: Path) -> EnsembleSurrogate:
        """Rebuild a saved ensemble (:meth:`surrogates.base.Surrogate.from_saved`), its training settings
        from their saved fields (``params.training``)."""
        require_saved(meta, folder, ("params",))
        params = dict(meta["params"]) if isinstance(meta["params"], dict) else {}
        training = params.get("training")
        names = {f.name for f in fields(TrainingSettings)}
        if not isinstance(training, dict) or set(training) != names:
            raise older_save(folder, f"its training settings are not the fields {sorted(names)} under params.training")
        params["training"] = TrainingSettings(**training)
        return super().from_saved({**meta, "params": params}, folder)

    def _extra_metadata(self) -> dict:
        return {"calibration": self.calibration_, "epochs": self.epochs_}

    def save_weights(self, folder: Path) -> None:
        torch.save({"stacked": [w.detach() for w in self.weights_]}, folder / "members.pt")

    def load_weights(self, folder: Path, meta: dict) -> None:
        saved = torch.load(folder / "members.pt", weights_only=True)
        if not isinstance(saved, dict) or "stacked" not in saved:
            raise older_save(folder, "members.pt holds one network per member, not the stacked members")
        self.weights_ = list(saved["stacked"])
        self.calibration_ = np.array(meta["calibration"])
        self.epochs_ = meta["epochs"]
