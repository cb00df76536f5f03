"""Deep-ensemble surrogate: several torch MLPs trained from different seeds (CPU only).

Each member maps the scaled inputs (unit cube, centred to [-1, 1]) to all standardised latent
outputs at once (see :mod:`surrogates.base`), trained with Adam on mini-batches, the learning
rate halved on a plateau of the validation loss and early stopping on that loss (the best
weights are kept). The validation split (``val_fraction``, drawn from ``seed``) is shared by the
members; their initial weights and batch order differ.

Prediction: the ensemble mean is the members' mean; the latent variance is the spread of the
members' means (plus the mean of their predicted variances with ``nll=True``, a Gaussian
negative-log-likelihood head), multiplied per output by a calibration factor ``c^2`` chosen so
that the validation z-scores have unit mean square (``calibrate=True``; variance scaling).
"""
from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pandas as pd
import torch
from torch import nn

from surrogates.base import Surrogate

ACTIVATIONS = {"silu": nn.SiLU, "tanh": nn.Tanh, "relu": nn.ReLU, "gelu": nn.GELU}


class EnsembleSurrogate(Surrogate):
    """Deep ensemble of MLPs.

    Parameters
    ----------
    n_members : int
        Ensemble size (>= 2; 5 or more recommended).
    hidden : tuple of int
        Widths of the hidden layers.
    activation : {"silu", "tanh", "relu", "gelu"}
    max_epochs, batch_size, learning_rate, weight_decay
        Adam training settings.
    patience : int
        Epochs without a better validation loss before a member stops.
    val_fraction : float
        Share of the training points held out for early stopping and calibration.
    nll : bool
        Add a variance head trained with the Gaussian NLL (heteroscedastic members).
    calibrate : bool
        Scale the predictive std so that validation z-scores have unit mean square.
    transforms : "auto" or dict output -> {"log", "none"}
    seed : int
        Seed of the split, the initial weights and the batch order (same seed, same result).
    n_threads : int
        torch threads used while fitting and predicting (restored afterwards).
    """

    kind = "nn"

    def __init__(
        self,
        n_members: int = 5,
        hidden: tuple = (64, 64),
        activation: str = "silu",
        max_epochs: int = 400,
        batch_size: int = 64,
        learning_rate: float = 3e-3,
        weight_decay: float = 0.0,
        patience: int = 50,
        val_fraction: float = 0.2,
        nll: bool = False,
        calibrate: bool = True,
        transforms="auto",
        seed: int = 0,
        n_threads: int = 1,
    ):
        self.n_members = n_members
        self.hidden = hidden
        self.activation = activation
        self.max_epochs = max_epochs
        self.batch_size = batch_size
        self.learning_rate = learning_rate
        self.weight_decay = weight_decay
        self.patience = patience
        self.val_fraction = val_fraction
        self.nll = nll
        self.calibrate = calibrate
        self.transforms = transforms
        self.seed = seed
        self.n_threads = n_threads

    # -- network -----------------------------------------------------------------------------
    def _network(self, d: int, k: int, generator: torch.Generator | None) -> nn.Sequential:
        if self.activation not in ACTIVATIONS:
            raise ValueError(f"activation = {self.activation!r}; choose one of {sorted(ACTIVATIONS)}")
        widths = [d, *[int(h) for h in self.hidden], 2 * k if self.nll else k]
        layers: list[nn.Module] = []
        for i, (a, b) in enumerate(zip(widths[:-1], widths[1:])):
            linear = nn.Linear(a, b, dtype=torch.float64)
            if generator is not None:  # torch's default init, drawn from our generator
                bound = 1.0 / np.sqrt(a)
                nn.init.uniform_(linear.weight, -bound, bound, generator=generator)
                nn.init.uniform_(linear.bias, -bound, bound, generator=generator)
            layers.append(linear)
            if i < len(widths) - 2:
                layers.append(ACTIVATIONS[self.activation]())
        return nn.Sequential(*layers)

    def _loss(self, out: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
        k = target.shape[1]
        if not self.nll:
            return torch.mean((out - target) ** 2)
        var = nn.functional.softplus(out[:, k:]) + 1e-8
        return nn.functional.gaussian_nll_loss(out[:, :k], target, var)

    # -- fitting -----------------------------------------------------------------------------
    def fit(self, X: pd.DataFrame, y: pd.DataFrame, space=None) -> "EnsembleSurrogate":
        """Fit on inputs ``X`` (n, d) and outputs ``y`` (n, k) DataFrames (see GPSurrogate.fit)."""
        if int(self.n_members) < 2:
            raise ValueError(f"n_members = {self.n_members!r}: an ensemble needs at least 2 members")
        if not 0.0 < float(self.val_fraction) < 0.5:
            raise ValueError(f"val_fraction = {self.val_fraction!r} must be in (0, 0.5)")
        Z, T = self._prepare(X, y, space, self.transforms)
        rng = np.random.default_rng(self.seed)
        order = rng.permutation(len(Z))
        n_val = max(2, int(round(self.val_fraction * len(Z))))
        val, train = order[:n_val], order[n_val:]
        x = torch.as_tensor(2.0 * Z - 1.0)
        t = torch.as_tensor(T)
        threads = torch.get_num_threads()
        torch.set_num_threads(int(self.n_threads))
        try:
            self.members_, self.epochs_ = [], []
            for seed in rng.integers(2**62, size=int(self.n_members)):
                member, epochs = self._train_member(x[train], t[train], x[val], t[val], int(seed))
                self.members_.append(member)
                self.epochs_.append(epochs)
            self.calibration_ = np.ones(T.shape[1])
            if self.calibrate:
                mean, std = self._predict_standardised(Z[val], return_std=True)
                self.calibration_ = np.sqrt(np.mean(((T[val] - mean) / std) ** 2, axis=0))
        finally:
            torch.set_num_threads(threads)
        return self

    def _train_member(self, x, t, x_val, t_val, seed: int) -> tuple[nn.Sequential, int]:
        generator = torch.Generator().manual_seed(seed)
        net = self._network(x.shape[1], t.shape[1], generator)
        optimiser = torch.optim.Adam(net.parameters(), lr=self.learning_rate, weight_decay=self.weight_decay)
        scheduler = torch.optim.lr_scheduler.ReduceLROnPlateau(optimiser, factor=0.5,
                                                               patience=max(1, self.patience // 4))
        best, best_state, waited, epoch = np.inf, copy.deepcopy(net.state_dict()), 0, 0
        for epoch in range(1, int(self.max_epochs) + 1):
            net.train()
            for batch in torch.randperm(len(x), generator=generator).split(int(self.batch_size)):
                optimiser.zero_grad()
                self._loss(net(x[batch]), t[batch]).backward()
                optimiser.step()
            net.eval()
            with torch.no_grad():
                loss = float(self._loss(net(x_val), t_val))
            scheduler.step(loss)
            if loss < best * (1.0 - 1e-4):
                best, best_state, waited = loss, copy.deepcopy(net.state_dict()), 0
            else:
                waited += 1
                if waited >= self.patience:
                    break
        net.load_state_dict(best_state)
        net.eval()
        return net, epoch

    # -- prediction --------------------------------------------------------------------------
    def _predict_standardised(self, Z: np.ndarray, return_std: bool):
        k = len(self.output_names_)
        x = torch.as_tensor(2.0 * Z - 1.0)
        threads = torch.get_num_threads()
        torch.set_num_threads(int(self.n_threads))
        try:
            with torch.no_grad():
                outs = np.stack([member(x).numpy() for member in self.members_])  # (m, n, k or 2k)
        finally:
            torch.set_num_threads(threads)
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
        x = torch.as_tensor(2.0 * Z - 1.0)
        with torch.no_grad():
            outs = np.stack([member(x).numpy()[..., :k] for member in self.members_])
        mean = outs.mean(axis=0)
        order = np.concatenate([rng.permutation(len(outs)) for _ in range(-(-n_draws // len(outs)))])[:n_draws]
        calibration = getattr(self, "calibration_", np.ones(k))
        return mean + (outs[order] - mean) * calibration

    # -- persistence -------------------------------------------------------------------------
    def _extra_metadata(self) -> dict:
        return {"calibration": self.calibration_, "epochs": self.epochs_}

    def save_weights(self, folder: Path) -> None:
        torch.save([member.state_dict() for member in self.members_], folder / "members.pt")

    def load_weights(self, folder: Path, meta: dict) -> None:
        states = torch.load(folder / "members.pt", weights_only=True)
        self.members_ = []
        for state in states:
            net = self._network(len(self.features_), len(self.output_names_), None)
            net.load_state_dict(state)
            net.eval()
            self.members_.append(net)
        self.calibration_ = np.array(meta["calibration"])
        self.epochs_ = meta["epochs"]
