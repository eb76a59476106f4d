"""Our sparse GP against GPyTorch's SGPR on CPU: ``python -m bench.sparse``.

Both libraries fit the same kernel (``Constant × RBF(ard) + White``, GPyTorch's
``ScaleKernel(RBFKernel(ard))`` with a Gaussian likelihood) on the same rows
of a simulated TerRA-like dataset (standardised inputs and target), with the
same inducing inputs (chosen once, here, by ``--init``; fixed during the fit),
the same start (length scales 1, amplitude 1, noise 0.1), the same
parameterisation (log of each hyperparameter: GPyTorch's constraints are set
to ``exp``) and the same optimiser (scipy L-BFGS-B, ``--max-iter``
iterations; GPyTorch's objective is multiplied by n so both minimise the
same number). Each (library, n, m) runs in its own process, one after the
other, with ``--threads`` BLAS/OpenMP/torch threads (threadpoolctl and
``torch.set_num_threads``), and reports

* ``eval_s``: median CPU time of one bound-and-gradient evaluation at the
  start (3 evaluations after one warm-up);
* ``fit_s``: CPU time of the whole L-BFGS-B fit (``fit_wall_s``: its wall
  time); ``evals``: evaluations it used;
* ``peak_mb``: the process's peak resident memory above its resident memory
  once the data were loaded (and the library imported);
* ``bound``: the fitted bound (exact GP: log marginal likelihood) per row;
  ``nlpd``/``rmse``: test NLPD (noise included) and RMSE in target units.

``--exact-n`` adds exact GPs of both libraries (ours: the lean likelihood of
:mod:`wheelgp.gp`; GPyTorch: ``ExactGP`` with Cholesky) at that n. Run it with
a virtual environment that has torch and gpytorch as well
(``pip install -r environment.txt -r bench/requirements.txt``)::

    python -m bench.sparse --quick

Timings on a shared machine are noisy: compare the ratios of one run.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from wheelgp.evaluate.metrics import nlpd, rmse

KERNEL = "Constant * RBF(ard) + White"
START = {"length_scale": 1.0, "amplitude": 1.0, "noise": 0.1}
FULL = {"n": [5000, 20000, 50000], "m": [256, 512, 1024], "exact_n": 5000}
QUICK = {"n": [5000, 20000], "m": [256, 512], "exact_n": 2000}


#: The repository root, from which ``python -m bench.sparse`` runs its workers.
ROOT = Path(__file__).resolve().parents[1]


def _rss_mb() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def _peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def _our_kernel(d):
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel

    return ConstantKernel(START["amplitude"]) * RBF(np.full(d, START["length_scale"])) + (
        WhiteKernel(START["noise"])
    )


def _limit_threads(threads: int):
    from threadpoolctl import threadpool_limits

    return threadpool_limits(threads)


def _clock():
    """CPU seconds of this process: with one thread per library, a shared machine's load
    stretches wall time but hardly CPU time (the ``*_s`` columns; ``fit_wall_s`` is wall)."""
    return time.process_time()


def _time_evals(fn, repeats=3):
    fn()
    times = []
    for _ in range(repeats):
        start = _clock()
        fn()
        times.append(_clock() - start)
    return float(np.median(times))


def worker_ours(data, Z, kind, max_iter, base_mb):
    from scipy.optimize import minimize

    from wheelgp.gp import FastGaussianProcessRegressor, fast_log_marginal_likelihood
    from wheelgp.sparse import SparseGPRegressor, sgpr_bound

    X, y, Xt, yt = data["X"], data["y"], data["Xt"], data["yt"]
    kernel = _our_kernel(X.shape[1])
    n = len(y)
    if kind == "sparse":
        eval_s = _time_evals(lambda: sgpr_bound(kernel, X, y, Z, 1e-6, True))
        start, wall = _clock(), time.perf_counter()
        model = SparseGPRegressor(
            kernel, len(Z), inducing_points=Z, max_iter=max_iter, normalize_y=False
        )
        model.fit(X, y)
        fit_s, wall = _clock() - start, time.perf_counter() - wall
        evals, bound = model.n_evaluations_, model.log_marginal_likelihood_value_
    else:
        eval_s = _time_evals(lambda: fast_log_marginal_likelihood(kernel, X, y, 1e-10, True))
        model = FastGaussianProcessRegressor(kernel, optimizer=None).fit(X, y)
        counter = {"n": 0}

        def objective(theta):
            counter["n"] += 1
            value, grad = model.log_marginal_likelihood(theta, eval_gradient=True)
            return -value, -grad

        start, wall = _clock(), time.perf_counter()
        res = minimize(
            objective,
            kernel.theta,
            jac=True,
            method="L-BFGS-B",
            bounds=kernel.bounds,
            options={"maxiter": max_iter},
        )
        model = FastGaussianProcessRegressor(kernel.clone_with_theta(res.x), optimizer=None)
        model.fit(X, y)
        fit_s, wall = _clock() - start, time.perf_counter() - wall
        evals, bound = counter["n"], model.log_marginal_likelihood_value_
    mean, std = model.predict(Xt, return_std=True)
    return {
        "eval_s": eval_s,
        "fit_s": fit_s,
        "fit_wall_s": wall,
        "evals": evals,
        "bound": bound / n,
        "nlpd": nlpd(yt, mean, std) + math.log(data["ys"]),
        "rmse": rmse(yt, mean) * data["ys"],
        "peak_mb": _peak_mb() - base_mb,
    }


def worker_gpytorch(data, Z, kind, max_iter, base_mb):
    import gpytorch
    import torch
    from scipy.optimize import minimize

    torch.set_default_dtype(torch.float64)
    X, y, Xt, yt = (torch.from_numpy(np.ascontiguousarray(data[k])) for k in ("X", "y", "Xt", "yt"))
    n, d = X.shape
    exp = gpytorch.constraints.Positive(transform=torch.exp, inv_transform=torch.log)
    exp_noise = gpytorch.constraints.Positive(transform=torch.exp, inv_transform=torch.log)

    class Model(gpytorch.models.ExactGP):
        def __init__(self, likelihood):
            super().__init__(X, y, likelihood)
            self.mean_module = gpytorch.means.ZeroMean()
            base = gpytorch.kernels.ScaleKernel(
                gpytorch.kernels.RBFKernel(ard_num_dims=d, lengthscale_constraint=exp),
                outputscale_constraint=gpytorch.constraints.Positive(torch.exp, torch.log),
            )
            if kind == "sparse":
                self.covar_module = gpytorch.kernels.InducingPointKernel(
                    base, inducing_points=torch.from_numpy(Z).clone(), likelihood=likelihood
                )
                self.covar_module.inducing_points.requires_grad_(False)
            else:
                self.covar_module = base

        def forward(self, x):
            return gpytorch.distributions.MultivariateNormal(
                self.mean_module(x), self.covar_module(x)
            )

    likelihood = gpytorch.likelihoods.GaussianLikelihood(noise_constraint=exp_noise)
    model = Model(likelihood)
    base = model.covar_module.base_kernel if kind == "sparse" else model.covar_module
    base.base_kernel.lengthscale = torch.full((1, d), START["length_scale"])
    base.outputscale = torch.tensor(START["amplitude"])
    likelihood.noise = torch.tensor([START["noise"]])
    params = [p for p in model.parameters() if p.requires_grad]
    mll = gpytorch.mlls.ExactMarginalLogLikelihood(likelihood, model)
    sizes = [p.numel() for p in params]

    def set_flat(x):
        i = 0
        with torch.no_grad():
            for p, s in zip(params, sizes, strict=True):
                p.copy_(torch.from_numpy(x[i : i + s]).reshape(p.shape))
                i += s

    counter = {"n": 0}

    def objective(x):
        counter["n"] += 1
        set_flat(x)
        for p in params:
            p.grad = None
        model.train()
        likelihood.train()
        with gpytorch.settings.max_cholesky_size(10**9):
            loss = -mll(model(X), y) * n
        loss.backward()
        grad = np.concatenate([p.grad.detach().numpy().ravel() for p in params])
        return float(loss.detach()), grad

    x0 = np.concatenate([p.detach().numpy().ravel().copy() for p in params])
    eval_s = _time_evals(lambda: objective(x0))
    counter["n"] = 0
    start, wall = _clock(), time.perf_counter()
    res = minimize(objective, x0, jac=True, method="L-BFGS-B", options={"maxiter": max_iter})
    set_flat(res.x)
    fit_s, wall = _clock() - start, time.perf_counter() - wall
    model.eval()
    likelihood.eval()
    with torch.no_grad(), gpytorch.settings.max_cholesky_size(10**9):
        means, stds = [], []
        for i in range(0, len(yt), 2000):
            pred = likelihood(model(Xt[i : i + 2000]))
            means.append(pred.mean.numpy())
            stds.append(pred.variance.clamp_min(1e-24).sqrt().numpy())
    mean, std = np.concatenate(means), np.concatenate(stds)
    ytn = yt.numpy()
    return {
        "eval_s": eval_s,
        "fit_s": fit_s,
        "fit_wall_s": wall,
        "evals": counter["n"],
        "bound": -res.fun / n,
        "nlpd": nlpd(ytn, mean, std) + math.log(data["ys"]),
        "rmse": rmse(ytn, mean) * data["ys"],
        "peak_mb": _peak_mb() - base_mb,
    }


def _worker(args) -> None:
    folder = Path(args.worker)
    n, m = args.n[0], args.m[0]
    with _limit_threads(args.threads):
        if args.library == "gpytorch":
            import gpytorch  # noqa: F401 - imported before the baseline is read
            import torch

            torch.set_num_threads(args.threads)
            torch.set_num_interop_threads(1)
        else:
            import wheelgp.sparse  # noqa: F401
        raw = np.load(folder / "data.npz")
        data = {k: raw[k][:n] if k in ("X", "y") else raw[k] for k in raw.files}
        data["ys"] = float(raw["ys"])
        Z = np.load(folder / f"Z_{n}_{m}.npy") if args.kind == "sparse" else None
        base_mb = _rss_mb()
        fn = worker_gpytorch if args.library == "gpytorch" else worker_ours
        out = fn(data, Z, args.kind, args.max_iter, base_mb)
    print("RESULT " + json.dumps(out))


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="n = 5k, 20k; m = 256, 512")
    parser.add_argument("--n", type=int, nargs="*", help="rows (default 5k 20k 50k)")
    parser.add_argument("--m", type=int, nargs="*", help="inducing points (default 256 512 1024)")
    parser.add_argument("--exact-n", type=int, help="n of the exact GPs (0: none)")
    parser.add_argument("--max-iter", type=int, default=50, help="L-BFGS-B iterations")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--init", default="greedy_variance", help="inducing initialisation")
    parser.add_argument("--runs", type=int, default=500, help="TerRA-like runs simulated")
    parser.add_argument("--libraries", nargs="*", default=["wheelgp", "gpytorch"])
    parser.add_argument("--worker", help=argparse.SUPPRESS)
    parser.add_argument("--library", help=argparse.SUPPRESS)
    parser.add_argument("--kind", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:
        return _worker(args)
    grid = QUICK if args.quick else FULL
    ns = args.n or grid["n"]
    ms = args.m or grid["m"]
    exact_n = grid["exact_n"] if args.exact_n is None else args.exact_n
    from wheelgp.sparse import initial_inducing

    with tempfile.TemporaryDirectory() as tmp, _limit_threads(args.threads):
        folder = Path(tmp)
        from bench.data import terra_design

        X, y, Xt, yt = terra_design(args.runs)
        n_max = max([*ns, exact_n])
        if n_max > len(y):
            raise SystemExit(f"only {len(y)} training rows; raise --runs for n={n_max}")
        mu, sd = X.mean(0), X.std(0)
        sd[sd == 0] = 1.0
        ym, ys = y.mean(), y.std()
        order = np.random.default_rng(0).permutation(len(y))[:n_max]
        X, y = (X[order] - mu) / sd, (y[order] - ym) / ys
        np.savez(folder / "data.npz", X=X, y=y, Xt=(Xt - mu) / sd, yt=(yt - ym) / ys, ys=ys)
        print(
            f"TerRA-like, {args.runs} runs: {len(order)} training rows used, {len(yt)} test rows, "
            f"{X.shape[1]} inputs; kernel {KERNEL}; {args.threads} thread(s) per library; "
            f"L-BFGS-B <= {args.max_iter} iterations; Z by {args.init}; times in CPU seconds",
            flush=True,
        )
        jobs = [(n, m, "sparse") for n in ns for m in ms]
        if exact_n:
            jobs.append((exact_n, 0, "exact"))
        rows = []
        for n, m, kind in jobs:
            if kind == "sparse":
                start = time.perf_counter()
                Z = initial_inducing(X[:n], m, args.init, _our_kernel(X.shape[1]), 0)
                init_s = time.perf_counter() - start
                np.save(folder / f"Z_{n}_{m}.npy", Z)
            else:
                init_s = 0.0
            for library in args.libraries:
                cmd = [sys.executable, "-m", "bench.sparse", "--worker", tmp]
                cmd += ["--library", library, "--kind", kind, "--n", str(n), "--m", str(m)]
                cmd += ["--max-iter", str(args.max_iter), "--threads", str(args.threads)]
                env = {**os.environ, "OMP_NUM_THREADS": str(args.threads)}
                env["OPENBLAS_NUM_THREADS"] = env["MKL_NUM_THREADS"] = str(args.threads)
                done = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=ROOT)
                lines = [x for x in done.stdout.splitlines() if x.startswith("RESULT ")]
                if done.returncode or not lines:
                    print(f"{library} {kind} n={n} m={m} failed:\n{done.stderr[-2000:]}")
                    continue
                row = {"library": library, "kind": kind, "n": n, "m": m or None}
                row.update(json.loads(lines[-1][7:]))
                row["init_s"] = init_s
                rows.append(row)
                print(" ".join(f"{k}={_fmt(v)}" for k, v in row.items()), flush=True)
    _table(rows)


def _fmt(v):
    return f"{v:.4g}" if isinstance(v, float) else str(v)


def _table(rows) -> None:
    import pandas as pd

    if not rows:
        return
    frame = pd.DataFrame(rows)
    print()
    print(frame.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    ours = frame[frame["library"] == "wheelgp"].set_index(["kind", "n", "m"])
    peer = frame[frame["library"] == "gpytorch"].set_index(["kind", "n", "m"])
    both = ours.add_suffix("_ours").join(peer.add_suffix("_gpytorch"), how="inner")
    if len(both):
        ratio = pd.DataFrame(
            {
                "eval_ratio": both["eval_s_gpytorch"] / both["eval_s_ours"],
                "fit_ratio": both["fit_s_gpytorch"] / both["fit_s_ours"],
                "peak_ratio": both["peak_mb_gpytorch"] / both["peak_mb_ours"],
                "nlpd_ours": both["nlpd_ours"],
                "nlpd_gpytorch": both["nlpd_gpytorch"],
            }
        )
        print("\nratios GPyTorch / ours (> 1: ours faster or smaller)")
        print(ratio.reset_index().to_string(index=False, float_format=lambda v: f"{v:.3g}"))


if __name__ == "__main__":
    main()
