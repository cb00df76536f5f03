"""The torch GP against OpenTURNS Kriging (and GPyTorch), same points, same run (issue 16, item 1).

    python benchmarks/bench_gp_fit.py [--sizes 500 1000] [--n-test 2000] [--n-predict 20000] [--quick]

For each training size (Sobol points of the support model's six-input space, K and C as ln K,
ln C standardised, inputs on the unit cube: the same arrays for every library) it prints the fit
time of

- twinrig's GPSurrogate (both outputs in one batch, one torch thread), Matern 7/2 (the default),
  Matern 5/2 and RBF;
- OpenTURNS Kriging (``GaussianProcessFitter`` + ``GaussianProcessRegression``, constant trend,
  its default optimiser and bounds), MaternModel of the same nu and SquaredExponential, one fit per
  output (its API fits one covariance model per output);
- GPyTorch's batched ExactGP (batch of the two outputs, ScaleKernel * MaternKernel(2.5, ARD) and a
  Gaussian likelihood, torch.optim.LBFGS with a strong-Wolfe line search, exact Cholesky);

with the held-out Q2 of ln K and ln C (``--n-test`` random points) and the coverage of the 68 % and
95 % intervals, then the GP's prediction throughput with std at the largest size (2 outputs), on 1 and 2 threads.
Acceptance: fit time <= 1/4 of OpenTURNS's with Q2 >= OpenTURNS's - 1e-4 (same kernel family);
prediction >= 1e5 points/s at n = 1000; coverage 0.60-0.76 (68 %) and 0.90-0.99 (95 %).
OpenTURNS and GPyTorch are optional: their rows are skipped when the import fails.
Timings on a shared machine are noisy: the ratio is measured on the same points in the same run.
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from benchmarks.timing import best_rate
from physics.support.model import SupportModel
from surrogates import GPSurrogate
from uq.datasets import generate

KC = ["stiffness_N_per_m", "damping_Ns_per_m"]
KERNELS = {"matern": ("matern", 3.5), "matern52": ("matern", 2.5), "rbf": ("rbf", 2.5)}  # name: (kernel, nu)


def scores(latent_true, mean, std):
    """(Q2 per output, coverage 68 %, coverage 95 % per output) in the latent space."""
    q2 = 1 - ((latent_true - mean) ** 2).sum(0) / ((latent_true - latent_true.mean(0)) ** 2).sum(0)
    z = np.abs(latent_true - mean) / std
    return q2, (z <= 1.0).mean(0), (z <= 1.959964).mean(0)


def openturns_fit(Z, T, Zt, kernel, nu=3.5):
    import openturns as ot

    ot.Log.Show(ot.Log.NONE)
    mean, std = [], []
    d = Z.shape[1]
    for j in range(T.shape[1]):
        cov = ot.MaternModel([1.0] * d, [1.0], nu) if kernel == "matern" else ot.SquaredExponential([1.0] * d, [1.0])
        fitter = ot.GaussianProcessFitter(ot.Sample(Z), ot.Sample(T[:, [j]]), cov, ot.ConstantBasisFactory(d).build())
        fitter.run()
        regression = ot.GaussianProcessRegression(fitter.getResult())
        regression.run()
        result = regression.getResult()
        mean.append(np.array(result.getMetaModel()(ot.Sample(Zt))).ravel())
        variance = ot.GaussianProcessConditionalCovariance(result).getConditionalMarginalVariance(ot.Sample(Zt))
        std.append(np.sqrt(np.maximum(np.array(variance).ravel(), 0.0)))
    return np.column_stack(mean), np.column_stack(std)


def gpytorch_fit(Z, T, Zt, max_iter=200):
    import gpytorch
    import torch

    x = torch.as_tensor(Z).expand(T.shape[1], *Z.shape)
    t = torch.as_tensor(T.T)

    class Batched(gpytorch.models.ExactGP):
        def __init__(self, likelihood):
            super().__init__(x, t, likelihood)
            batch = torch.Size([T.shape[1]])
            self.mean_module = gpytorch.means.ZeroMean(batch_shape=batch)
            self.covar_module = gpytorch.kernels.ScaleKernel(
                gpytorch.kernels.MaternKernel(nu=2.5, ard_num_dims=Z.shape[1], batch_shape=batch), batch_shape=batch)

        def forward(self, inputs):
            return gpytorch.distributions.MultivariateNormal(self.mean_module(inputs), self.covar_module(inputs))

    likelihood = gpytorch.likelihoods.GaussianLikelihood(batch_shape=torch.Size([T.shape[1]]))
    model = Batched(likelihood).double()
    mll = gpytorch.mlls.ExactMarginalLogLikelihood(likelihood, model)
    model.train()
    with gpytorch.settings.max_cholesky_size(10**6), gpytorch.settings.fast_computations(False, False, False):
        optimiser = torch.optim.LBFGS(model.parameters(), max_iter=max_iter, line_search_fn="strong_wolfe")

        def closure():
            optimiser.zero_grad()
            loss = -mll(model(x), t).sum()
            loss.backward()
            return loss

        optimiser.step(closure)
        model.eval()
        with torch.no_grad():
            post = likelihood(model(torch.as_tensor(Zt).expand(T.shape[1], *Zt.shape)))
            return post.mean.numpy().T, post.variance.sqrt().numpy().T


def timed(function, *args):
    start = time.perf_counter()
    out = function(*args)
    return out, time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--sizes", type=int, nargs="+", default=[500, 1000])
    parser.add_argument("--n-test", type=int, default=2000)
    parser.add_argument("--n-predict", type=int, default=20000)
    parser.add_argument("--kernels", nargs="+", choices=KERNELS, default=list(KERNELS))
    parser.add_argument("--no-gpytorch", action="store_true", help="skip the GPyTorch row")
    parser.add_argument("--quick", action="store_true", help="sizes 100 200, 500 test points")
    args = parser.parse_args()
    if args.quick:
        args.sizes, args.n_test, args.n_predict = [100, 200], 500, 2000
    import torch

    torch.set_num_threads(1)
    model = SupportModel.reference()
    space = model.default_space()
    test = generate(model, space, args.n_test, sampler="random", seed=2026, progress=False)
    print(f"{'n':>5} {'library':<24} {'fit s':>7} {'/OT':>6} {'Q2 lnK':>9} {'Q2 lnC':>9} "
          f"{'c68 K':>6} {'c68 C':>6} {'c95 K':>6} {'c95 C':>6}")
    for n in args.sizes:
        train = generate(model, space, n, sampler="sobol", seed=0, progress=False)
        for kernel in args.kernels:
            gp, t_fit = timed(GPSurrogate(*KERNELS[kernel]).fit, train.inputs, train.outputs[KC], space)
            Z, T = gp.train_features_, gp.train_targets_
            Zt = (test.inputs[gp.features_].to_numpy() - gp.input_low_) / (gp.input_high_ - gp.input_low_)
            latent = (np.log(test.outputs[KC].to_numpy()) - gp.y_mean_) / gp.y_scale_
            mean, std = gp.predict_latent(test.inputs)
            mean, std = (mean[KC].to_numpy() - gp.y_mean_) / gp.y_scale_, std[KC].to_numpy() / gp.y_scale_
            rows = {f"twinrig torch {kernel}": (t_fit, *scores(latent, mean, std))}
            try:
                (mean, std), t_ot = timed(openturns_fit, Z, T, Zt, *KERNELS[kernel])
                rows[f"OpenTURNS {kernel}"] = (t_ot, *scores(latent, mean, std))
            except ImportError:
                t_ot = np.nan
                print("openturns is not installed: its row is skipped")
            if kernel == "matern52" and not args.no_gpytorch:
                try:
                    (mean, std), t_gpt = timed(gpytorch_fit, Z, T, Zt)
                    rows["GPyTorch matern52"] = (t_gpt, *scores(latent, mean, std))
                except ImportError:
                    print("gpytorch is not installed: its row is skipped")
            for name, (t, q2, c68, c95) in rows.items():
                print(f"{n:>5} {name:<24} {t:>7.2f} {t / t_ot:>6.3f} {q2[0]:>9.6f} {q2[1]:>9.6f} "
                      f"{c68[0]:>6.3f} {c68[1]:>6.3f} {c95[0]:>6.3f} {c95[1]:>6.3f}", flush=True)
        print(f"load average after n = {n}:", open("/proc/loadavg").read().split()[:3], flush=True)

    points = generate(model, space, args.n_predict, sampler="random", seed=7, progress=False).inputs
    for kernel in args.kernels:
        gp = GPSurrogate(*KERNELS[kernel]).fit(train.inputs, train.outputs[KC], space=space)
        for threads in (1, 2):
            gp.n_threads = threads
            rate = best_rate(lambda: gp.predict(points, return_std=True), len(points), repeats=2)
            mean_rate = best_rate(lambda: gp.predict(points), len(points), repeats=2)
            print(f"predict, n = {args.sizes[-1]}, 2 outputs, {kernel}, {threads} thread(s): with std "
                  f"{rate:,.0f} points/s, mean only {mean_rate:,.0f} points/s")
    print("load average", open("/proc/loadavg").read().split()[:3])


if __name__ == "__main__":
    main()
