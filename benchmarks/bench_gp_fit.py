"""The torch GP against OpenTURNS Kriging (and GPyTorch), and its prediction against its ceiling.

    python benchmarks/bench_gp_fit.py [--sizes 500 1000] [--n-test 2000] [--n-predict 20000] [--quick]
    python benchmarks/bench_gp_fit.py --predict-only [--sizes 500 1000 2000] [--kernels matern]   # prediction alone
    python benchmarks/bench_gp_fit.py --predict-only --sizes 1000 --no-sklearn   # the public path's acceptance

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
95 % intervals: for twinrig the intervals it states (its calibrated multipliers), then the plain
Gaussian ones on a row of their own; for the other libraries the Gaussian ones.

Then the prediction with std (2 outputs, ``--n-predict`` random points; every size with
``--predict-only``, else the largest), on 1 and 2 threads (torch's and threadpoolctl's, set as a user
sets them), through the public ``GPSurrogate.predict(X, return_std=True)`` (DataFrames, log-normal
moments) and through the posterior's arrays alone, beside the ceiling of an exact std at that thread
count: the best of 5 single 2000 x 2000 float64 torch products, measured in the same run, over
k n^2 flops a point (|L^-1 k_*|^2 costs n^2 flops a point and output, so no exact std runs faster
than the machine multiplies); the fractions of that ceiling reached (on wall-clock and, for the
public path, on CPU time), the mean alone, and scikit-learn's fixed-kernel predict with std on the
same points (one regressor per output, with this GP's hyper-parameters and training data, on the
same thread count; ``--no-sklearn`` skips it). Each row carries the load average when it was taken.
Acceptance: fit time <= 1/4 of OpenTURNS's with Q2 >= OpenTURNS's - 1e-4 (same kernel family);
the public prediction >= 0.6 of the same-run ceiling at n = 1000 on 1 thread and on 2, and not slower
than scikit-learn's; coverage 0.60-0.76 (68 %) and 0.90-0.99 (95 %).
OpenTURNS and GPyTorch are optional: their rows are skipped when the import fails.
Timings on a shared machine are noisy: the ratios are measured on the same points in the same run.
"""
from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np

from physics.support.model import SupportModel
from surrogates import GPSurrogate, exact_gp
from uq.datasets import generate

KC = ["stiffness_N_per_m", "damping_Ns_per_m"]
KERNELS = {"matern": ("matern", 3.5), "matern52": ("matern", 2.5), "rbf": ("rbf", 2.5)}  # name: (kernel, nu)


def scores(latent_true, mean, std, half_68=1.0, half_95=1.959964):
    """(Q2 per output, coverage 68 %, coverage 95 % per output) in the latent space, of the intervals
    mean +- half * std (the Gaussian's by default; a GPSurrogate states its own multipliers)."""
    q2 = 1 - ((latent_true - mean) ** 2).sum(0) / ((latent_true - latent_true.mean(0)) ** 2).sum(0)
    z = np.abs(latent_true - mean) / std
    return q2, (z <= half_68).mean(0), (z <= half_95).mean(0)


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


def approximate_std_errors(gp, Zs: np.ndarray, ranks=(100, 300, 500, 700, 900), neighbours=(50, 100, 200),
                           love=(100, 300, 1000)) -> None:
    """Relative error of approximate predictive std against the exact one at points ``Zs`` (unit cube).

    - rank r of the eigendecomposition of the noisy K (the r largest eigenpairs, computed once),
      what a truncated or Lanczos (LOVE) cache of K^-1 keeps: var = s^2 + sigma^2 - sum_i (q_i.k*)^2 / lambda_i;
    - the m nearest training points (local kriging: conditioning on fewer points, an upper bound);
    - GPyTorch's LOVE (``fast_pred_var``, root decomposition of size k), where gpytorch is installed.
    The posterior std of these GPs is 1e-5-1e-3 of the prior std, so the quadratic form has to be
    right to ~1e-9 of itself for a 1 % std: every low-rank cache loses that to cancellation."""
    import torch


    post = gp.posterior_
    _, exact = post.predict(Zs, return_std=True)
    prior = (post.amplitude + post.noise).numpy()
    print(f"posterior std / prior std: median {np.median(exact / np.sqrt(prior), axis=0).round(7).tolist()}")

    def report(name, approx):
        rel = np.abs(approx / exact - 1)
        print(f"  {name:<34} max rel std error {rel.max():9.3g}, median {np.median(rel):9.3g}")

    with torch.no_grad():
        K = exact_gp.covariance(post.Z, post.theta, post.nu)
        lam, Q = torch.linalg.eigh(K)
        projections = Q.transpose(1, 2) @ post.cross(torch.as_tensor(Zs)).transpose(1, 2)  # (k, n, m)
        contribution = projections**2 / lam[:, :, None]  # eigenvalues ascending
        for r in [r for r in ranks if r < len(lam[0])]:
            var = torch.as_tensor(prior)[:, None] - contribution[:, -r:].sum(1)
            report(f"rank {r} of {len(lam[0])} (eigen / LOVE-type)", var.clamp_min(0).sqrt().numpy().T)
        scaled = torch.as_tensor(Zs).unsqueeze(0) / post.ell.unsqueeze(1)
        D = torch.cdist(scaled, post.scaled_train)  # (k, m, n)
        for m in [m for m in neighbours if m < len(lam[0])]:
            rows = D.argsort(-1)[..., :m]  # (k, points, m)
            local = np.empty_like(exact)
            for j in range(len(prior)):
                near = post.scaled_train[j][rows[j]]
                Kmm = post.amplitude[j] * exact_gp.correlation(torch.cdist(near, near), post.nu)
                Kmm = Kmm + (post.noise[j] + exact_gp.JITTER) * torch.eye(m, dtype=torch.float64)
                km = post.amplitude[j] * exact_gp.correlation(torch.gather(D[j], 1, rows[j]), post.nu)
                v = torch.linalg.solve_triangular(torch.linalg.cholesky(Kmm), km.unsqueeze(-1), upper=False)
                local[:, j] = (prior[j] - (v.squeeze(-1) ** 2).sum(-1)).clamp_min(0).sqrt().numpy()
            report(f"{m} nearest training points", local)
    try:
        import gpytorch
    except ImportError:
        print("  gpytorch is not installed: LOVE skipped")
        return
    if post.nu not in (0.5, 1.5, 2.5, np.inf):
        print(f"  GPyTorch has no Matern nu = {post.nu}: LOVE skipped")
        return
    xs = torch.as_tensor(Zs)
    for k in love:
        stds = []
        for j in range(len(prior)):
            noise = gpytorch.constraints.GreaterThan(1e-12)
            likelihood = gpytorch.likelihoods.GaussianLikelihood(noise_constraint=noise)
            base = (gpytorch.kernels.RBFKernel(ard_num_dims=Zs.shape[1]) if np.isinf(post.nu)
                    else gpytorch.kernels.MaternKernel(nu=post.nu, ard_num_dims=Zs.shape[1]))
            kernel = gpytorch.kernels.ScaleKernel(base)
            model = _gpytorch_exact()(post.Z, K[j] @ post.alpha[j], likelihood, kernel).double()
            model.covar_module.outputscale = post.amplitude[j]
            model.covar_module.base_kernel.lengthscale = post.ell[j]
            likelihood.noise = post.noise[j] + exact_gp.JITTER
            model.eval()
            likelihood.eval()
            with (torch.no_grad(), gpytorch.settings.fast_pred_var(), gpytorch.settings.max_cholesky_size(0),
                  gpytorch.settings.max_root_decomposition_size(k)):
                stds.append(likelihood(model(xs)).variance.sqrt().numpy())
        report(f"GPyTorch LOVE, root size {k}", np.column_stack(stds))


def _gpytorch_exact():
    import gpytorch

    class Exact(gpytorch.models.ExactGP):
        def __init__(self, x, t, likelihood, kernel):
            super().__init__(x, t, likelihood)
            self.mean_module, self.covar_module = gpytorch.means.ZeroMean(), kernel

        def forward(self, inputs):
            return gpytorch.distributions.MultivariateNormal(self.mean_module(inputs), self.covar_module(inputs))

    return Exact


def sklearn_predict(gps, Zp: np.ndarray) -> None:
    """scikit-learn's fixed-kernel predict with std, one regressor per output (their kernels differ)."""
    for gp in gps:
        gp.predict(Zp, return_std=True)


def clocks(function) -> tuple[float, float]:
    """(wall seconds, CPU seconds of this process) of one call."""
    wall, cpu = time.perf_counter(), time.process_time()
    function()
    return time.perf_counter() - wall, time.process_time() - cpu


def single_product_seconds(A, repeats: int = 5) -> float:
    """Best of ``repeats`` single ``A @ A`` (torch, float64) on the current thread count, in seconds."""
    return min(clocks(lambda: A @ A)[0] for _ in range(repeats))


def prediction_table(gp, points, repeats: int, threads_list=(1, 2), with_sklearn: bool = True) -> None:
    """Prediction with std, through the public path and the posterior's, beside the same-run ceiling.

    On each thread count (torch's and threadpoolctl's, set as a user sets them): the ceiling is the
    best of 5 single 2000 x 2000 float64 torch products, measured at that thread count in the same
    run, over k n^2 flops a point (|L^-1 k_*|^2 of k outputs); the public path is
    ``GPSurrogate.predict(points, return_std=True)`` (DataFrame in, DataFrames out, log-normal
    moments), the posterior's the standardised arrays alone. Each repeat times the products, then
    the public path, the posterior, the mean alone and scikit-learn one after the other, so that a
    change of the machine's load hits all of them; every column is the best of ``repeats``, and the
    load average of the row is printed beside it."""
    import torch
    from threadpoolctl import threadpool_limits

    post = gp.posterior_
    Zp = (points[gp.features_].to_numpy() - gp.input_low_) / (gp.input_high_ - gp.input_low_)
    k, n = post.L.shape[:2]
    references = [gp.sklearn_reference(name) for name in gp.output_names_] if with_sklearn else []
    A = torch.rand(2000, 2000, dtype=torch.float64)
    for threads in threads_list:
        best = {name: [np.inf, np.inf] for name in ("public", "gp", "mean", "sklearn")}
        product = np.inf
        with exact_gp.torch_threads(threads), threadpool_limits(limits=threads):
            gp.predict(points.iloc[:1000], return_std=True)  # warm: the predictor is built at the first call
            for _ in range(repeats):
                product = min(product, single_product_seconds(A))
                calls = [("public", lambda: gp.predict(points, return_std=True)),
                         ("gp", lambda: post.predict(Zp, return_std=True)),
                         ("mean", lambda: post.predict(Zp, return_std=False))]
                if with_sklearn:
                    calls.append(("sklearn", lambda: sklearn_predict(references, Zp)))
                for name, call in calls:
                    best[name] = np.minimum(best[name], clocks(call))
        gflops = 2 * 2000**3 / product / 1e9
        ceiling = gflops * 1e9 / (k * n * n)
        public, rate = len(Zp) / best["public"][0], len(Zp) / best["gp"][0]
        sk = len(Zp) / best["sklearn"][0] if with_sklearn else np.nan
        cpu_fraction = (len(Zp) / best["public"][1]) / ceiling
        print(f"  {n:>5} {threads:>3} {public:>9,.0f} {rate:>9,.0f} {len(Zp) / best['mean'][0]:>9,.0f} {gflops:>6.1f} "
              f"{ceiling:>9,.0f} {public / ceiling:>8.3f} {rate / ceiling:>8.3f} {cpu_fraction:>8.3f} {sk:>9,.0f} "
              f"{public / sk:>7.2f}   {os.getloadavg()[0]:.2f}".replace("nan", "  -"), flush=True)


def prediction_header(n_points: int, repeats: int) -> None:
    print(f"predict with std, 2 outputs, {n_points} random points; points/s, best of {repeats}; ceiling = best of 5 "
          "single 2000 x 2000 float64 torch products at the row's thread count, in the same run, over k n^2 flops a "
          "point; public = GPSurrogate.predict(X, return_std=True), posterior = the standardised arrays alone; "
          "cpu = the public path's fraction on this process's CPU time (the ceiling on wall clock)")
    print(f"  {'n':>5} {'thr':>3} {'public':>9} {'posterior':>9} {'mean':>9} {'GF/s':>6} {'ceiling':>9} "
          f"{'pub/ceil':>8} {'post/ceil':>8} {'cpu':>8} {'sklearn':>9} {'x skl':>7}   load average (1 min)")


def timed(function, *args):
    start = time.perf_counter()
    out = function(*args)
    return out, time.perf_counter() - start


def fit_table(args, model, space) -> None:
    """Fit time, Q2 and coverage of every library and kernel at every size (see the module doc)."""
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
            stated = scores(latent, mean, std, gp.interval_multipliers(0.6827), gp.interval_multipliers(0.95))
            rows = {f"twinrig torch {kernel}": (t_fit, *stated),
                    "  same, Gaussian intervals": (t_fit, *scores(latent, mean, std))}
            try:
                if args.no_openturns:
                    raise ImportError
                (mean, std), t_ot = timed(openturns_fit, Z, T, Zt, *KERNELS[kernel])
                rows[f"OpenTURNS {kernel}"] = (t_ot, *scores(latent, mean, std))
            except ImportError:
                t_ot = np.nan
                print("openturns is not installed or --no-openturns: its row is skipped")
            if kernel == "matern52" and not args.no_gpytorch:
                try:
                    (mean, std), t_gpt = timed(gpytorch_fit, Z, T, Zt)
                    rows["GPyTorch matern52"] = (t_gpt, *scores(latent, mean, std))
                except ImportError:
                    print("gpytorch is not installed: its row is skipped")
            for name, (t, q2, c68, c95) in rows.items():
                print(f"{n:>5} {name:<24} {t:>7.2f} {t / t_ot:>6.3f} {q2[0]:>9.6f} {q2[1]:>9.6f} "
                      f"{c68[0]:>6.3f} {c68[1]:>6.3f} {c95[0]:>6.3f} {c95[1]:>6.3f}", flush=True)
        print(f"load average after n = {n}:", Path("/proc/loadavg").read_text().split()[:3], flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--sizes", type=int, nargs="+")
    parser.add_argument("--n-test", type=int, default=2000)
    parser.add_argument("--n-predict", type=int, default=20000)
    parser.add_argument("--kernels", nargs="+", choices=KERNELS)
    parser.add_argument("--no-gpytorch", action="store_true", help="skip the GPyTorch row")
    parser.add_argument("--no-openturns", action="store_true", help="skip the OpenTURNS rows (no ratio)")
    parser.add_argument("--quick", action="store_true", help="sizes 100 200, 500 test points")
    parser.add_argument("--approximations", action="store_true",
                        help="also the error of low-rank, local and LOVE predictive std at the largest size")
    parser.add_argument("--predict-only", action="store_true",
                        help="only the prediction table, at every size (default sizes 500 1000 2000, Matern 7/2)")
    parser.add_argument("--repeats", type=int, default=5, help="timing repeats of the prediction table (best of)")
    parser.add_argument("--no-sklearn", action="store_true", help="skip scikit-learn's column of the prediction table")
    args = parser.parse_args()
    if args.quick:
        args.sizes, args.n_test, args.n_predict = [100, 200], 500, 2000
    elif args.predict_only:
        args.sizes = args.sizes or [500, 1000, 2000]
        args.kernels = args.kernels or ["matern"]
    args.sizes, args.kernels = args.sizes or [500, 1000], args.kernels or list(KERNELS)
    import torch

    torch.set_num_threads(1)
    model = SupportModel.reference()
    space = model.default_space()
    print("load average at start", Path("/proc/loadavg").read_text().split()[:3])
    if not args.predict_only:
        fit_table(args, model, space)
    points = generate(model, space, args.n_predict, sampler="random", seed=7, progress=False).inputs
    sizes = args.sizes if args.predict_only else args.sizes[-1:]
    for kernel in args.kernels:
        print(f"kernel {kernel}")
        prediction_header(len(points), args.repeats)
        for n in sizes:
            train = generate(model, space, n, sampler="sobol", seed=0, progress=False)
            gp = GPSurrogate(*KERNELS[kernel]).fit(train.inputs, train.outputs[KC], space=space)
            prediction_table(gp, points, args.repeats, with_sklearn=not args.no_sklearn)
        if args.approximations:
            print(f"approximate std against the exact one, {kernel}, n = {sizes[-1]}, 2000 random points:")
            approximate_std_errors(gp, np.random.default_rng(1).uniform(size=(2000, gp.train_features_.shape[1])))


if __name__ == "__main__":
    main()
